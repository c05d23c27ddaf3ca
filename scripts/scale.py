#!/usr/bin/env python3
"""Measures how the exhaustive evaluation scales: placements/s against the number of UAVs and
against the number of users (CPU and the GPU backend), bytes per placement on disk, and one
large streamed table with its wall time, Opt and peak memory.

Every scenario is the paper's with only `[candidates]` and `[users]` changed, written to a
scratch folder; every figure comes from running `skyhaul` (`bench`, `table`) and reading what it
prints and writes. The output is a markdown report (`--out`, also printed) for
docs/PERFORMANCE.md.

    scripts/scale.py --out scale.md                      # UAV and user sweeps, bytes per placement
    scripts/scale.py --out big.md --only large --large 100000000
"""

import argparse
import json
import math
import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

# Placements per bench scenario in the UAV sweep: enough for a steady rate. A UAV gets at most
# MAX_PER_UAV candidates: the candidate sums keep a row per pair of candidates (memory grows
# with their square), so K = 1 is measured on fewer placements.
SWEEP_PLACEMENTS = 20000
MAX_PER_UAV = 2000
HEIGHTS = [10.0, 20.0]


def grid(k, uavs, points, radius=250.0, side=240.0, exact=False):
    """The (x, y) axes of UAV k's grid of about `points` ground points (nx × ny, nx ≥ ny;
    `exact`: nx · ny = points, nx the smallest divisor not below the square root), centred at
    `radius` m from the failed site at angle 360·k/uavs: UAVs of one scenario get disjoint
    squares inside the MC area, far from the surviving sites (750 m away)."""
    nx = max(1, math.ceil(math.sqrt(points)))
    if exact:
        nx = next(d for d in range(nx, points + 1) if points % d == 0)
    ny = max(1, math.ceil(points / nx))
    a = 2 * math.pi * k / uavs
    centre = (radius * math.cos(a), radius * math.sin(a))

    def axis(c, n):
        if n == 1:
            return [round(c, 3)]
        return [round(c - side / 2 + i * side / (n - 1), 3) for i in range(n)]

    return axis(centre[0], nx), axis(centre[1], ny)


def scenario(uavs, per_uav, users, name, exact=False):
    """A scenario file: `uavs` UAVs, each with about `per_uav` candidates (grid × heights;
    `exact`: exactly, for an even `per_uav`)."""
    points = max(1, math.ceil(per_uav / len(HEIGHTS)))
    lines = [f'name = "{name}"', "", "[users]", f"count = {users}", "",
             "[candidates]", f"uavs = {uavs}", f"z_m = {HEIGHTS}", ""]
    for k in range(uavs):
        xs, ys = grid(k, uavs, points, exact=exact)
        lines += [f"[candidates.uav{k + 1}]", f"x_m = {xs}", f"y_m = {ys}", ""]
    return "\n".join(lines)


def run(cmd, **kw):
    p = subprocess.run(cmd, capture_output=True, text=True, **kw)
    if p.returncode != 0:
        raise RuntimeError(f"{' '.join(map(str, cmd))}: exit {p.returncode}\n{p.stderr.strip()}")
    return p.stdout


def placements(skyhaul, path):
    out = run([skyhaul, "scenario", "check", str(path)])
    return int(re.search(r"\((\d+) placements", out).group(1))


def bench(skyhaul, path, backend, runs):
    """placements/s of `skyhaul bench` (the median run), or None where the backend is absent
    or refuses the scenario."""
    try:
        out = run([skyhaul, "bench", "--scenario", str(path), "--backend", backend,
                   "--runs", str(runs)])
    except RuntimeError as e:
        print(f"  {backend}: {str(e).splitlines()[-1]}", file=sys.stderr)
        return None
    m = re.search(rf"^\s*{backend}: .*?(\d+) placements/s", out, re.M)
    return int(m.group(1)) if m else None


def load():
    return os.getloadavg()[0]


def sweep(skyhaul, work, runs, backends, cases):
    """Bench rows (label, placements, load, {backend: placements/s}) of `cases`, each a
    (label, scenario text) pair."""
    rows = []
    for label, text in cases:
        path = work / f"sweep-{len(rows)}.toml"
        path.write_text(text)
        n, ld = placements(skyhaul, path), load()
        rates = {b: bench(skyhaul, path, b, runs) for b in backends}
        rows.append((label, n, ld, rates))
        print(f"{label}: {n} placements {rates}", file=sys.stderr)
    return rows


def uav_cases(max_uavs):
    for k in range(1, max_uavs + 1):
        per_uav = min(MAX_PER_UAV, round(SWEEP_PLACEMENTS ** (1 / k)))
        yield k, scenario(k, per_uav, 500, f"scale-uavs{k}")


def user_cases(users_list):
    for u in users_list:
        yield u, f'name = "scale-users{u}"\n\n[users]\ncount = {u}\n'


def table_run(skyhaul, path, out, extra):
    """Runs `skyhaul table` under GNU time; returns (wall s, peak RSS bytes, phase JSON)."""
    t0 = time.monotonic()
    p = subprocess.run(["/usr/bin/time", "-f", "%M", skyhaul, "table", "--scenario", str(path),
                        "--backend", "cpu", "--out", str(out), *extra],
                       capture_output=True, text=True)
    wall = time.monotonic() - t0
    if p.returncode != 0:
        raise RuntimeError(f"table {path}: exit {p.returncode}\n{p.stderr.strip()}")
    rss_kib = int(p.stderr.strip().splitlines()[-1])
    meta = json.loads((out / "phase0.json").read_text())
    return wall, rss_kib * 1024, meta


def disk_bytes(skyhaul, work):
    """Bytes per placement of the full table as CSV and as Parquet (paper scenario)."""
    paper = work / "paper.toml"
    paper.write_text('name = "paper"\n')
    n = placements(skyhaul, paper)
    sizes = {}
    for fmt in ["csv", "parquet"]:
        out = work / f"disk-{fmt}"
        table_run(skyhaul, paper, out, ["--format", fmt])
        sizes[fmt] = (out / f"phase0.{fmt}").stat().st_size / n
    return n, sizes


def large(skyhaul, work, target, users, top):
    """One streamed table of at least `target` placements: four UAVs, equal candidate sets."""
    per_uav = 2 * math.ceil(target ** (1 / 4) / 2)
    path = work / "large.toml"
    while True:
        path.write_text(scenario(4, per_uav, users, "scale-large", exact=True))
        n = placements(skyhaul, path)
        if n >= target:
            break
        per_uav += 2
    wall, rss, meta = table_run(skyhaul, path, work / "large", ["--top", str(top)])
    return n, users, per_uav, wall, rss, meta


def fmt_rate(r):
    return "–" if r is None else f"{r:,}".replace(",", " ")


def rate_table(title, first, rows, backends):
    """The markdown lines of a sweep's rows: label (load), placements, a rate per backend."""
    o = [title, "", f"| {first} | placements | " +
         " | ".join(f"{b} [placements/s]" for b in backends) + " |",
         "|---|---|" + "---|" * len(backends)]
    for label, n, ld, rates in rows:
        o.append(f"| {label} ({ld:.1f}) | {n} | " +
                 " | ".join(fmt_rate(rates[b]) for b in backends) + " |")
    return o + [""]


def report(a, uav_rows, user_rows, disk, big):
    o = [f"Measured by `scripts/scale.py {' '.join(sys.argv[1:])}` "
         f"({os.cpu_count()} CPUs; load average at each row's start in brackets).", ""]
    if uav_rows:
        o += rate_table("Placements/s against the number of UAVs K (500 users, each UAV about "
                        f"min({MAX_PER_UAV}, {SWEEP_PLACEMENTS}^(1/K)) candidates):", "K",
                        uav_rows, a.backends)
    if user_rows:
        o += rate_table("Placements/s against the number of users (the paper's candidates):",
                        "users", user_rows, a.backends)
    if disk:
        n, sizes = disk
        o += [f"Bytes per placement on disk (paper scenario, {n} rows): CSV "
              f"{sizes['csv']:.1f}, Parquet {sizes['parquet']:.1f}.", ""]
    if big:
        n, users, per_uav, wall, rss, meta = big
        opt = meta.get("opt", {})
        o += [f"Large table: 4 UAVs × {per_uav} candidates, {users} users, {n} placements, "
              f"`--top {a.top}`: wall {wall:.0f} s ({n / wall:,.0f} placements/s), peak RSS "
              f"{rss / 2**20:.0f} MiB, Opt #{opt.get('index')} reward {opt.get('reward')}.", ""]
    return "\n".join(o)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", required=True, type=Path)
    ap.add_argument("--only", choices=["uavs", "users", "disk", "large"], action="append",
                    help="measure only these parts (repeatable; default: uavs, users, disk)")
    ap.add_argument("--runs", type=int, default=3, help="timed bench runs per scenario")
    ap.add_argument("--max-uavs", type=int, default=6)
    ap.add_argument("--users", default="500,5000,50000")
    ap.add_argument("--backends", default="cpu,gpu",
                    type=lambda s: [b for b in s.split(",") if b])
    ap.add_argument("--large", type=int, default=100_000_000,
                    help="placements of the large table (part `large`)")
    ap.add_argument("--large-users", type=int, default=100)
    ap.add_argument("--top", type=int, default=100)
    ap.add_argument("--skyhaul", default=os.environ.get("SKYHAUL", "target/release/skyhaul"))
    a = ap.parse_args()
    parts = a.only or ["uavs", "users", "disk"]
    if a.out.exists():
        sys.exit(f"scale: --out {a.out} exists; choose a new path")
    with tempfile.TemporaryDirectory(dir=a.out.parent.resolve()) as tmp:
        work = Path(tmp)
        users = [int(u) for u in a.users.split(",")]
        uav_rows = sweep(a.skyhaul, work, a.runs, a.backends, uav_cases(a.max_uavs)) \
            if "uavs" in parts else []
        user_rows = sweep(a.skyhaul, work, a.runs, a.backends, user_cases(users)) \
            if "users" in parts else []
        disk = disk_bytes(a.skyhaul, work) if "disk" in parts else None
        big = large(a.skyhaul, work, a.large, a.large_users, a.top) if "large" in parts else None
    text = report(a, uav_rows, user_rows, disk, big)
    a.out.write_text(text + "\n")
    print(text)


if __name__ == "__main__":
    main()
