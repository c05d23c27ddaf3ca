#!/usr/bin/env python3
"""Compares a GPU table with the CPU table of the same scenario and phase under SPEC.md 11, from
the files `skyhaul table` wrote: the index, positions and donors identical; every KPI within
1e-3 relative or 1e-3 Mbps absolute; the GPU's Opt placement scored on the CPU within 1e-4 of
the CPU's Opt reward.

As in the `gpu` test binary's parity tests, f32 and f64 may take a discrete decision apart
where it sits on a near-tie, in at most 1 % of the placements: a drop decision (a SINR on
Υmin) for one user of a group (a region, or all MC users), the group's drop rate then
differing by exactly that user and its percentiles not compared. One rule wider than those
tests: a placement that breaks these rules anywhere else is counted among that 1 % too, not
failed at once. Over tens of thousands of placements a user's two best cells can lie within
f32's precision of each other (an RSRP ratio of 1 + 2.6e-8 between a UAV at 50 m and one at
300 m in the heights table of scripts/gpu-check.sh), and the cell it picks moves the cells'
loads, the interference, and with them percentiles and other users' drop decisions. The
group sizes come from `skyhaul scenario export`. Prints one line per table and the first
disagreeing placements; exits 1 when the table fails.

    scripts/compare-tables.py --scenario s.toml --phase 0 cpu-tables gpu-tables
"""

import argparse
import csv
import json
import subprocess
import sys
import tempfile
from pathlib import Path

KPI_REL = 1e-3
KPI_ABS_MBPS = 1e-3
OPT_REWARD_TOL = 1e-4
MAX_DROP_FLIPS_PER_GROUP = 1
MAX_FLIPPED_PLACEMENT_FRACTION = 0.01
# The groups' column prefixes: all MC users, then regions 1-3.
GROUPS = ["", "r1_", "r2_", "r3_"]
PERCENTILES = {"drop_dl": ["dl_p5", "dl_p50"], "drop_ul": ["ul_p5", "ul_p50"]}
SHOWN = 5


def close(a, b):
    return abs(a - b) <= max(KPI_ABS_MBPS, KPI_REL * max(abs(a), abs(b)))


def group_sizes(skyhaul, scenario, phase):
    """Users of each group of `GROUPS`: all MC users (regions 1-3), then each region."""
    with tempfile.TemporaryDirectory() as d:
        subprocess.run([skyhaul, "scenario", "export", "--scenario", scenario, "--phase", str(phase), "--dir", d],
                       check=True, stdout=subprocess.DEVNULL)
        with open(Path(d) / "users.csv", newline="") as f:
            regions = [int(r["region"]) for r in csv.DictReader(f)]
    per = [sum(1 for r in regions if r == k) for k in (1, 2, 3)]
    return [sum(per), *per]


def fail(msg):
    print(f"compare-tables: {msg}", file=sys.stderr)
    sys.exit(1)


def row_verdict(c, g, sizes, means):
    """None if the rows agree; "drop" if they agree but for drop flips the rules allow; else
    the first column that disagrees."""
    drop = False
    for prefix, n in zip(GROUPS, sizes):
        for d, pcts in PERCENTILES.items():
            a, b = float(c[prefix + d]), float(g[prefix + d])
            users = abs(a - b) * max(n, 1)
            flips = round(users)
            if flips > MAX_DROP_FLIPS_PER_GROUP or abs(users - flips) >= 1e-3:
                return f"{prefix}{d}: cpu {a} gpu {b} ({n} users)"
            drop |= flips > 0
            for p in pcts if flips == 0 else []:
                if not close(float(c[prefix + p]), float(g[prefix + p])):
                    return f"{prefix}{p}: cpu {c[prefix + p]} gpu {g[prefix + p]}"
    for h in means:
        if not close(float(c[h]), float(g[h])):
            return f"{h}: cpu {c[h]} gpu {g[h]}"
    return "drop" if drop else None


def compare(cpu_dir, gpu_dir, phase, sizes):
    name = f"phase{phase}.csv"
    worst, drops, others, rows = 0.0, 0, [], 0
    cpu_reward = []
    with open(cpu_dir / name, newline="") as fc, open(gpu_dir / name, newline="") as fg:
        rc, rg = csv.DictReader(fc), csv.DictReader(fg)
        if rc.fieldnames != rg.fieldnames:
            fail(f"{name}: the columns differ")
        cols = rc.fieldnames
        exact = [h for h in cols if h == "index" or h.startswith("donor_") or (h.startswith("uav") and h[-2] == "_")]
        means = [h for h in cols if h.startswith("bh_") or h.startswith("mean_")]
        for i, (c, g) in enumerate(zip(rc, rg, strict=True)):
            rows += 1
            for h in exact:
                if c[h] != g[h]:
                    fail(f"{name} placement {i} {h}: cpu {c[h]} gpu {g[h]}")
            v = row_verdict(c, g, sizes, means)
            if v == "drop":
                drops += 1
            elif v is not None:
                others.append(f"placement {i} {v}")
            if v is None:
                for h in means:
                    a = float(c[h])
                    if abs(a) > 1.0:
                        worst = max(worst, abs(a - float(g[h])) / abs(a))
            cpu_reward.append(float(c["reward"]))
    for o in others[:SHOWN]:
        print(f"  {name} {o}")
    if drops + len(others) > MAX_FLIPPED_PLACEMENT_FRACTION * rows:
        fail(f"{name}: {drops} of {rows} placements with a drop flip and {len(others)} disagreeing otherwise, "
             f"above {MAX_FLIPPED_PLACEMENT_FRACTION:.0%}")
    opt = {k: json.loads((d / f"phase{phase}.json").read_text())["opt"]["index"] for k, d in (("cpu", cpu_dir), ("gpu", gpu_dir))}
    gap = cpu_reward[opt["cpu"]] - cpu_reward[opt["gpu"]]
    if gap > OPT_REWARD_TOL:
        fail(f"{name}: the GPU's Opt {opt['gpu']} scores {cpu_reward[opt['gpu']]} on the CPU, the CPU's Opt "
             f"{opt['cpu']} {cpu_reward[opt['cpu']]}")
    return rows, worst, drops, len(others), opt, gap


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--scenario", required=True)
    ap.add_argument("--phase", type=int, default=0)
    ap.add_argument("--skyhaul", default=str(Path(__file__).resolve().parents[1] / "target/release/skyhaul"))
    ap.add_argument("cpu", type=Path)
    ap.add_argument("gpu", type=Path)
    a = ap.parse_args()
    sizes = group_sizes(a.skyhaul, a.scenario, a.phase)
    rows, worst, drops, others, opt, gap = compare(a.cpu, a.gpu, a.phase, sizes)
    print(f"{a.scenario} phase {a.phase}: {rows} placements, {sizes[0]} MC users, parity ok; worst relative error of "
          f"bh/mean columns {worst:.2e}; {drops} placements with a drop flip, {others} disagreeing otherwise; "
          f"Opt cpu {opt['cpu']} gpu {opt['gpu']} (reward gap {gap:.2e})")


if __name__ == "__main__":
    main()
