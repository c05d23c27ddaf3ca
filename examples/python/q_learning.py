"""Tabular Q-learning in pure NumPy on skyhaul's PettingZoo environment: one Q-table per UAV
agent over its own candidate (info["candidate"]) and its 27 moves, learning from eq. 10
(reward="local"), epsilon-greedy, through the paper's schedule (phase 0, then the validation
phases, positions kept across a switch). Prints each phase's final placement as a ratio to
the phase's Opt.

    python examples/python/q_learning.py                 # the paper scenario, tables built in memory
    python examples/python/q_learning.py --tables tables # the tables `skyhaul table --all-phases` wrote
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import skyhaul
from skyhaul import envs


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--scenario", default="paper", help='"paper", a TOML file or TOML text')
    ap.add_argument("--tables", default=None, help="folder of `skyhaul table --all-phases` (default: build in memory)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--alpha", type=float, default=0.2, help="learning rate")
    ap.add_argument("--gamma", type=float, default=0.9, help="discount")
    ap.add_argument("--epsilon-decay", type=float, default=0.995, help="per step, from 1 (the paper's)")
    ap.add_argument("--epsilon-floor", type=float, default=0.01)
    a = ap.parse_args(argv)

    t0 = time.perf_counter()
    env = envs.parallel_env(scenario=skyhaul.Scenario.from_toml(a.scenario), tables=a.tables, reward="local")
    rng = np.random.default_rng(a.seed)
    counts = env.scenario.placements.counts
    q = [np.zeros((n, envs.MOVES)) for n in counts]
    obs, infos = env.reset(seed=a.seed)
    cand = [infos[ag]["candidate"] for ag in envs.AGENTS]
    eps = 1.0
    last: dict = {}
    final = {}
    while env.agents:
        acts = {}
        for m, ag in enumerate(envs.AGENTS):
            if rng.random() < eps:
                acts[ag] = int(rng.integers(envs.MOVES))
            else:
                row = q[m][cand[m]]
                acts[ag] = int(rng.choice(np.flatnonzero(row == row.max())))
        obs, rewards, term, trunc, infos = env.step(acts)
        new = [infos[ag]["candidate"] for ag in envs.AGENTS]
        for m, ag in enumerate(envs.AGENTS):
            target = rewards[ag] + a.gamma * q[m][new[m]].max()
            q[m][cand[m], acts[ag]] += a.alpha * (target - q[m][cand[m], acts[ag]])
        cand = new
        eps = max(a.epsilon_floor, eps * a.epsilon_decay)
        info = infos["uav1"]
        final[info["phase"]] = info  # the last step of each phase overwrites
    seconds = time.perf_counter() - t0
    for p, info in sorted(final.items()):
        print(
            f"phase {p}: final R {info['reward_global']:.4f} = {100 * info['ratio_to_opt']:.1f} % of Opt "
            f"{info['opt_reward']:.4f} (placement #{info['placement']})"
        )
    print(f"{sum(n for _, n in env.schedule)} steps in {seconds:.2f} s (tables included)")
    return {p: i["ratio_to_opt"] for p, i in final.items()}


if __name__ == "__main__":
    main()
