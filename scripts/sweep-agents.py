#!/usr/bin/env python3
"""Sweeps the agent settings on one chain of other drops' training phases, without looking at
the paper scenario: the first step of choosing the `tuned` preset (docs/AGENTS.md, "The tuned
preset").

The sweep trains DecRL-AE&VAS on a *chain of training phases*: the phase-0 table of user
drop 1 of the list, then the phase-0 tables of the next drops as phases 1..5 (each
relabelled, its rows untouched). Every phase it sees is a training phase of another user
drop; a change of phase redraws every user, which tests the same tracking a validation phase
does. The paper scenario's seed is refused, so none of its tables can enter.

It is a coordinate descent, run from each of `STARTS` (the `paper` preset and an earlier
choice): each knob in turn takes every value of its axis with the others at the best so far,
and keeps the best; further passes revisit every knob, since an early choice (γ with eq. 10)
may stop being best once later knobs change. The best eligible setting of all descents is
the sweep's choice; `compare-presets.py` then weighs it against other candidates on more
chains, and on fresh ones held out (docs/AGENTS.md, "The tuned preset"). The score of a
setting is the mean over the chain's phases of final R / Opt (mean over the runs); a setting
is eligible only if its gradient work per agent and iteration (steps_per_iteration x
gradient_steps x batch size x the hidden layers' multiply-adds, relative to `paper`) is at
most `--max-cost`, so that `skyhaul reproduce` keeps its time budget. Every tried setting and
its outcome is written as a Markdown table (OUT/sweep.md) and as JSON (OUT/sweep.json).

Usage: scripts/sweep-agents.py --drops 11,12,13,14,15,16 --out sweep [--runs 10]
"""

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

# (key, values) in the order the descent visits them.
AXES = [
    ("gamma", [0.99, 0.9, 0.5, 0.0]),
    ("reward", ["eq10", "global", "difference"]),
    ("learning_rate", [5e-5, 3e-4, 1e-3, 3e-3]),
    ("steps_per_iteration", [1, 2, 3]),
    ("gradient_steps", [1, 2, 3]),
    ("stay_shaping", [True, False]),
    ("ae_upper_reference", ["best_ever", "since_restart"]),
    ("epsilon_end", [1e-4, 0.01, 0.03]),
    ("epsilon_decay", [0.995, 0.99]),
    ("epsilon_restart", [0.1, 0.3]),
    ("ae_drop_threshold", [0.1, 0.05]),
    ("replay_capacity", [1000, 300]),
    ("double_dqn", [False, True]),
    ("target_sync", [100, 10]),
    ("averaging", [True, False]),
    ("hidden", [[16, 16], [32, 32]]),
    ("batch_size", [32, 64]),
]


# The descents' starting points: the `paper` preset, and the setting an earlier sweep of
# these drops chose with 5 runs per setting (a coordinate descent ends where its path leads,
# so a second start guards against an early greedy choice).
STARTS = [
    {},
    {"gamma": 0.0, "reward": "difference", "learning_rate": 3e-3, "steps_per_iteration": 3,
     "stay_shaping": False, "epsilon_end": 0.01},
]


def toml_value(v):
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return f'"{v}"'
    if isinstance(v, list):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    return repr(v)


def run(cmd):
    done = subprocess.run(cmd, capture_output=True, text=True)
    if done.returncode != 0:
        sys.exit(f"sweep-agents: {' '.join(map(str, cmd))} failed:\n{done.stderr}")
    return done


def scenario_seed(skyhaul):
    """The `paper` scenario's seed, as the binary resolves it (`skyhaul scenario show`)."""
    for line in run([skyhaul, "scenario", "show"]).stdout.splitlines():
        key, _, value = line.partition("=")
        if key.strip() == "seed":
            return int(value.split("#")[0])
    sys.exit("sweep-agents: `skyhaul scenario show` printed no seed")


def build_chain(skyhaul, drops, work):
    """Phase-0 tables of `drops`, relabelled as phases 0..n-1 of the first drop's scenario."""
    chain = work / "chain"
    chain.mkdir()
    first = None
    for p, seed in enumerate(drops):
        scenario = work / f"drop-{seed}.toml"
        scenario.write_text(f'name = "drop-{seed}"\nseed = {seed}\n')
        tables = work / f"tables-{seed}"
        run([skyhaul, "table", "--scenario", scenario, "--phase", "0", "--backend", "cpu",
             "--out", tables])
        meta = json.loads((tables / "phase0.json").read_text())
        if first is None:
            first = meta
        meta["phase"] = p
        meta["scenario_hash"] = first["scenario_hash"]
        meta["scenario_name"] = first["scenario_name"]
        data = meta["data"]["file"]
        new_data = data.replace("phase0", f"phase{p}")
        meta["data"]["file"] = new_data
        shutil.copy(tables / data, chain / new_data)
        (chain / f"phase{p}.json").write_text(json.dumps(meta))
    return work / f"drop-{drops[0]}.toml", chain


def train_report(skyhaul, scenario, chain, settings, runs, out):
    """`train-report.json` of DecRL-AE&VAS trained for `runs` seeds on `chain` with `settings`
    (the changes from `paper`); the training's folder `out` is removed afterwards."""
    sets = []
    for k, v in settings.items():
        sets += ["--set", f"{k}={toml_value(v)}"]
    run([skyhaul, "train", "--scenario", scenario, "--tables", chain, "--method",
         "decrl-ae-vas", "--seeds", str(runs), "--preset", "paper", *sets, "--out", out])
    report = json.loads((out / "train-report.json").read_text())
    shutil.rmtree(out)
    return report


def train(skyhaul, scenario, chain, settings, runs, work, n):
    started = time.time()
    report = train_report(skyhaul, scenario, chain, settings, runs, work / f"train-{n}")
    wall = time.time() - started
    phases = report["methods"][0]["phases"]
    finals = [p["final_ratio"] for p in phases]
    return {
        "settings": dict(settings),
        "score": sum(finals) / len(finals),
        "final_ratio": finals,
        "average_ratio": [p["average_mean"] / p["opt_reward"] for p in phases],
        "iterations_to_95": phases[0]["iterations_to_95_mean"],
        "never_95": phases[0]["never_reached_95"],
        "cpu_seconds": report["methods"][0]["seconds"],
        "wall_seconds": wall,
    }


def cost(settings):
    """Gradient work per agent and iteration relative to `paper`: lookups x gradient steps x
    batch size x the multiply-adds of one sample through the hidden layers (DecRL-AE&VAS's 7
    inputs, one taken output), which is what a step's forward and backward passes scale with."""
    s = {"steps_per_iteration": 1, "gradient_steps": 1, "hidden": [16, 16], "batch_size": 32,
         **settings}

    def madds(hidden):
        widths = [7, *hidden, 1]
        return sum(a * b for a, b in zip(widths, widths[1:]))

    work = s["steps_per_iteration"] * s["gradient_steps"] * s["batch_size"] / 32
    return work * madds(s["hidden"]) / madds([16, 16])


def markdown(tried, chosen, runs, drops):
    lines = [
        f"Chain of the phase-0 tables of user drops {', '.join(drops.split(','))}; "
        f"DecRL-AE&VAS, {runs} runs per setting; score = mean over the phases of final "
        "R / Opt. Each row changes one key from the best setting so far of its descent; "
        "a descent's first row is its start.",
        "",
        "| # | setting (changes from `paper`) | score | final R / Opt per phase | "
        "95 % in phase 0 at (never) | cost | CPU s |",
        "|---|---|---|---|---|---|---|",
    ]
    for i, t in enumerate(tried):
        diff = ", ".join(f"{k} = {toml_value(v)}" for k, v in t["settings"].items()) or "the paper preset"
        mark = " **chosen**" if t["settings"] == chosen else ""
        t95 = t["iterations_to_95"]  # NaN (JSON null) when no run reached 95 %
        t95 = "–" if t95 is None or t95 != t95 else f"{t95:.0f}"
        lines.append(
            f"| {i + 1} | {diff}{mark} | {t['score']:.3f} | "
            f"{' '.join(f'{x:.3f}' for x in t['final_ratio'])} | {t95} ({t['never_95']}) | "
            f"{cost(t['settings']):g}{'' if t['eligible'] else ' (over)'} | {t['cpu_seconds']:.1f} |"
        )
    return "\n".join(lines) + "\n"


def descend(a, scenario, chain, work, start, tried, visited):
    """One coordinate descent from the settings `start`, adding every newly tried setting to
    `tried` (a setting tried before, by an earlier descent or a `--reuse`d sweep, keeps its
    score and is not rerun) and every setting it visits to `visited`, in visiting order."""

    def score(settings):
        t = next((t for t in tried if t["settings"] == settings), None)
        if t is None:
            t = train(a.skyhaul, scenario, chain, settings, a.runs, work, len(tried))
            t["eligible"] = cost(settings) <= a.max_cost
            tried.append(t)
            print(f"{t['score']:.4f} {'' if t['eligible'] else '(too costly) '}{settings}",
                  flush=True)
        if all(v is not t for v in visited):
            visited.append(t)
            # Written after every setting, so that an interrupted sweep keeps its rows.
            write(a, visited, None)
        return t

    best = dict(start)
    best_score = score(best)["score"]
    for key, values in AXES * a.passes:
        for v in values:
            candidate = {**best, key: v}
            default = next(vals[0] for k, vals in AXES if k == key)
            if v == default:
                candidate.pop(key)
            t = score(candidate)
            if t["eligible"] and t["score"] > best_score:
                best_score, best = t["score"], candidate


def write(a, tried, chosen):
    (a.out / "sweep.json").write_text(json.dumps(
        {"drops": a.drops, "runs": a.runs, "max_cost": a.max_cost, "chosen": chosen,
         "tried": tried}, indent=1))
    (a.out / "sweep.md").write_text(markdown(tried, chosen, a.runs, a.drops))


def reused(a):
    """The rows of an earlier sweep.json (`--reuse`) made with the same drops and runs: the
    same settings would train to the same numbers (every draw is seeded). A row's score does
    not depend on the cost limit, so its eligibility is judged again under this one."""
    if a.reuse is None:
        return []
    try:
        old = json.loads(Path(a.reuse).read_text())
    except (OSError, ValueError) as e:
        sys.exit(f"sweep-agents: --reuse {a.reuse}: cannot read it as a sweep.json ({e})")
    same = (old.get("drops"), old.get("runs"))
    if same != (a.drops, a.runs):
        sys.exit(f"sweep-agents: --reuse {a.reuse}: made with drops, runs {same}, "
                 f"not {(a.drops, a.runs)}")
    return [{**t, "eligible": cost(t["settings"]) <= a.max_cost} for t in old["tried"]]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--drops", required=True,
                    help="comma-separated user-drop seeds, one per phase of the chain")
    ap.add_argument("--out", required=True, type=Path)
    ap.add_argument("--runs", type=int, default=10, help="training runs (seeds) per setting")
    ap.add_argument("--passes", type=int, default=3,
                    help="passes over the knobs (a setting already tried is not rerun)")
    ap.add_argument("--max-cost", type=float, default=12.0,
                    help="most gradient work per agent and iteration of an eligible setting, "
                         "in units of the paper preset's (steps x gradient steps x batch x "
                         "hidden multiply-adds); 12 keeps `skyhaul reproduce` within its 30 s "
                         "(docs/AGENTS.md)")
    ap.add_argument("--reuse", type=Path,
                    help="an earlier sweep.json of the same drops and runs, whose rows are "
                         "taken instead of retrained (and judged under this cost limit)")
    ap.add_argument("--skyhaul", default=os.environ.get("SKYHAUL", "target/release/skyhaul"))
    a = ap.parse_args()
    try:
        drops = [int(x) for x in a.drops.split(",")]
    except ValueError:
        sys.exit(f"sweep-agents: --drops {a.drops!r}: expected comma-separated integers")
    paper_seed = scenario_seed(a.skyhaul)
    if paper_seed in drops:
        sys.exit(f"sweep-agents: --drops holds {paper_seed}, the paper scenario's seed: the "
                 "preset must be chosen without the paper scenario's tables (no peeking)")
    if len(drops) != 6 or len(set(drops)) != 6:
        sys.exit("sweep-agents: --drops needs 6 different seeds, one per phase of the chain")
    if a.out.exists():
        sys.exit(f"sweep-agents: --out {a.out} exists; choose a new folder")
    earlier = reused(a)
    a.out.mkdir(parents=True)
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        scenario, chain = build_chain(a.skyhaul, drops, work)
        visited = []
        for start in STARTS:
            descend(a, scenario, chain, work, start, earlier, visited)
        eligible = [t for t in visited if t["eligible"]]
        chosen = max(eligible, key=lambda t: t["score"])
        best, best_score = chosen["settings"], chosen["score"]
        write(a, visited, best)
        print(f"chosen: {best} (score {best_score:.4f}); table in {a.out / 'sweep.md'}")


if __name__ == "__main__":
    main()
