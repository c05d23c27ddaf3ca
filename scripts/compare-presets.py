#!/usr/bin/env python3
"""Compares candidate agent settings on several chains of training phases, never the paper
scenario: the second step of choosing the `tuned` preset (docs/AGENTS.md, "The tuned preset").

`sweep-agents.py` scores settings on one chain, so its choice can fit that chain's phases. This
script trains each candidate (DecRL-AE&VAS, `--runs` seeds) on every chain given and counts
the phase ends within 6 % of Opt (`near_opt_seeds` of the summary: the target's own measure),
per chain and in total. Run once on the chains used for selection, then once on fresh chains
for the held-out check. A chain is built as the sweep builds it: the phase-0 tables of six
user drops, relabelled as phases 0-5. The paper scenario's seed is refused in any chain.

CANDIDATES is a JSON object {name: settings}, each settings object the changes from the `paper`
preset (as `sweep.json` writes them). Writes OUT/compare.md and OUT/compare.json.

Usage: scripts/compare-presets.py --candidates c.json --chains 11-16 --chains 17-20,24,25
       --out cmp [--only NAME ...]
"""

import argparse
import importlib.util
import json
import os
import sys
import tempfile
from pathlib import Path

_spec = importlib.util.spec_from_file_location(
    "sweep_agents", Path(__file__).with_name("sweep-agents.py"))
sweep = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(sweep)


def parse_chain(text):
    """`11-16` or `17-20,24,25`: six different user-drop seeds."""
    drops = []
    try:
        for part in text.split(","):
            lo, _, hi = part.partition("-")
            drops += list(range(int(lo), int(hi or lo) + 1))
    except ValueError:
        sys.exit(f"compare-presets: --chains {text!r}: expected seeds and ranges such as 17-20,24")
    if len(drops) != 6 or len(set(drops)) != 6:
        sys.exit(f"compare-presets: --chains {text!r}: a chain needs 6 different seeds, "
                 "one per phase")
    return drops


def read_candidates(path):
    try:
        cands = json.loads(Path(path).read_text())
    except (OSError, ValueError) as e:
        sys.exit(f"compare-presets: --candidates {path}: cannot read it as JSON ({e})")
    if not isinstance(cands, dict) or not cands or not all(
            isinstance(v, dict) for v in cands.values()):
        sys.exit(f"compare-presets: --candidates {path}: expected a non-empty object "
                 "{name: {key: value}}")
    return cands


def near_opt(skyhaul, scenario, chain, settings, runs, out):
    """Phase ends within 6 % of Opt and final R / Opt, per phase, of one training."""
    report = sweep.train_report(skyhaul, scenario, chain, settings, runs, out)
    phases = report["methods"][0]["phases"]
    return {"near_opt_seeds": [p["near_opt_seeds"] for p in phases],
            "final_ratio": [p["final_ratio"] for p in phases]}


def markdown(rows, names, runs):
    lines = [
        f"DecRL-AE&VAS, {runs} runs per candidate and chain; each cell: phase ends within 6 % "
        f"of Opt (of {6 * runs}), then per phase.",
        "",
        "| candidate | cost | " + " | ".join(f"drops {c}" for c in names) + " | total |",
        "|---|---|" + "---|" * len(names) + "---|",
    ]
    for name, r in rows.items():
        cells = [f"{sum(x['near_opt_seeds'])} ({' '.join(map(str, x['near_opt_seeds']))})"
                 for x in r["chains"]]
        lines.append(f"| {name} | {sweep.cost(r['settings']):g} | " + " | ".join(cells)
                     + f" | {r['total']} of {6 * runs * len(names)} |")
    return "\n".join(lines) + "\n"


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--candidates", required=True, type=Path)
    ap.add_argument("--chains", required=True, action="append",
                    help="six user-drop seeds, e.g. 11-16 or 17-20,24,25; repeat for each chain")
    ap.add_argument("--out", required=True, type=Path)
    ap.add_argument("--runs", type=int, default=10, help="training runs (seeds) per candidate")
    ap.add_argument("--only", action="append",
                    help="train only this candidate of the file; repeat for more")
    ap.add_argument("--skyhaul", default=os.environ.get("SKYHAUL", "target/release/skyhaul"))
    a = ap.parse_args()
    chains = [parse_chain(c) for c in a.chains]
    paper_seed = sweep.scenario_seed(a.skyhaul)
    if any(paper_seed in c for c in chains):
        sys.exit(f"compare-presets: --chains holds {paper_seed}, the paper scenario's seed: the "
                 "preset must be chosen without the paper scenario's tables (no peeking)")
    cands = read_candidates(a.candidates)
    unknown = sorted(set(a.only or []) - set(cands))
    if unknown:
        sys.exit(f"compare-presets: --only {unknown[0]!r}: no such candidate in "
                 f"{a.candidates} (it has {', '.join(map(repr, cands))})")
    if a.only:
        cands = {n: s for n, s in cands.items() if n in a.only}
    if a.out.exists():
        sys.exit(f"compare-presets: --out {a.out} exists; choose a new folder")
    rows = {name: {"settings": s, "chains": [], "total": 0} for name, s in cands.items()}
    with tempfile.TemporaryDirectory() as tmp:
        for i, drops in enumerate(chains):
            work = Path(tmp) / f"chain-{i}"
            work.mkdir()
            scenario, chain = sweep.build_chain(a.skyhaul, drops, work)
            for name, r in rows.items():
                got = near_opt(a.skyhaul, scenario, chain, r["settings"], a.runs,
                               work / f"train-{name}")
                r["chains"].append(got)
                r["total"] += sum(got["near_opt_seeds"])
                print(f"{name} drops {a.chains[i]}: {sum(got['near_opt_seeds'])} "
                      f"{got['near_opt_seeds']}", flush=True)
    a.out.mkdir(parents=True)
    (a.out / "compare.json").write_text(json.dumps(
        {"chains": a.chains, "runs": a.runs, "candidates": rows}, indent=1))
    (a.out / "compare.md").write_text(markdown(rows, a.chains, a.runs))
    best = max(rows, key=lambda n: (rows[n]["total"], -sweep.cost(rows[n]["settings"])))
    print(f"most phase ends within 6 % of Opt: {best} ({rows[best]['total']}); "
          f"table in {a.out / 'compare.md'}")


if __name__ == "__main__":
    main()
