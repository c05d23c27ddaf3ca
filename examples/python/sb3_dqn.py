"""Stable-Baselines3 DQN on skyhaul's Gymnasium environment (the centralised view).

SB3's DQN needs a Discrete action space, so the three UAVs' MultiDiscrete([27, 27, 27])
moves are flattened into one of 27^3 = 19683 joint actions (the size of CRL's joint head).
Trains on phase 0, then prints the ratio to Opt of the greedy policy's placement after an
episode of each phase. Needs `pip install stable-baselines3` (and its PyTorch).

    python examples/python/sb3_dqn.py --steps 20000
"""

from __future__ import annotations

import argparse

import gymnasium as gym
import numpy as np

import skyhaul
from skyhaul import envs


class FlatActions(gym.ActionWrapper):
    """Discrete(27^3) → the three moves (UAV1 slowest)."""

    def __init__(self, env: gym.Env) -> None:
        super().__init__(env)
        self.action_space = gym.spaces.Discrete(envs.MOVES**3)

    def action(self, a):
        a = int(a)
        return np.array([a // envs.MOVES**2, (a // envs.MOVES) % envs.MOVES, a % envs.MOVES], dtype=np.int64)


def main(argv=None) -> dict:
    from stable_baselines3 import DQN

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--scenario", default="paper")
    ap.add_argument("--tables", default=None)
    ap.add_argument("--steps", type=int, default=20000, help="training steps on phase 0")
    ap.add_argument("--episode-length", type=int, default=100)
    ap.add_argument("--seed", type=int, default=0)
    a = ap.parse_args(argv)

    s = skyhaul.Scenario.from_toml(a.scenario)
    train = FlatActions(envs.PlacementEnv(scenario=s, tables=a.tables, schedule=[0], episode_length=a.episode_length))
    model = DQN("MlpPolicy", train, learning_rate=5e-4, buffer_size=50_000, learning_starts=1000, exploration_fraction=0.3, seed=a.seed, verbose=0)
    model.learn(total_timesteps=a.steps)
    out = {}
    for p in range(s.phases):
        ev = FlatActions(envs.PlacementEnv(scenario=s, tables=a.tables, schedule=[p], episode_length=a.episode_length))
        obs, info = ev.reset(seed=a.seed + 1)
        done = False
        while not done:
            act, _ = model.predict(obs, deterministic=True)
            obs, r, term, trunc, info = ev.step(act)
            done = term or trunc
        out[p] = info["ratio_to_opt"]
        print(f"phase {p}: greedy placement #{info['placement']}: R {info['reward_global']:.4f} = {100 * out[p]:.1f} % of Opt")
    return out


if __name__ == "__main__":
    main()
