"""Speed of the Python package, a plain timer (not a test): single-environment steps/s,
vector-environment agent-steps/s (one env step moves 3 UAV agents), and build_table against
`skyhaul table` on the same scenario and backend, each the median of --runs runs.

    .venv/bin/python python/bench.py [--runs 5] [--bin target/release/skyhaul]
"""

from __future__ import annotations

import argparse
import json
import pathlib
import statistics
import subprocess
import sys
import tempfile
import time

HERE = pathlib.Path(__file__).resolve().parent
ROOT = HERE.parent
# Run as a script, python/ is first on the path and its skyhaul/ has no compiled module:
# import the installed package instead.
sys.path = [p for p in sys.path if pathlib.Path(p or ".").resolve() != HERE]

import numpy as np  # noqa: E402

import skyhaul  # noqa: E402
from skyhaul import envs  # noqa: E402


def median_time(f, runs):
    ts = []
    for _ in range(runs):
        t0 = time.perf_counter()
        f()
        ts.append(time.perf_counter() - t0)
    return statistics.median(ts), min(ts), max(ts)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--bin", default=str(ROOT / "target" / "release" / "skyhaul"))
    ap.add_argument("--backend", default="cpu")
    ap.add_argument("--steps", type=int, default=200_000, help="single-env steps per run")
    ap.add_argument("--num-envs", type=int, default=4096)
    ap.add_argument("--vector-steps", type=int, default=200, help="vector steps per run")
    a = ap.parse_args()

    s = skyhaul.Scenario.paper()
    tables = [skyhaul.build_table(s, p, backend="cpu") for p in range(s.phases)]
    print(f"scenario paper: {s.placements.count} placements, {s.phases} phases; {a.runs} runs each, median (min, max)")

    # Single env: Gymnasium's step with the actions drawn beforehand.
    e = envs.PlacementEnv(tables=tables, schedule="paper")
    acts = np.random.default_rng(0).integers(0, 27, size=(a.steps, 3))
    lst = acts.tolist()

    def single():
        e.reset(seed=0)
        step = e.step
        for x in lst:
            _, _, _, trunc, _ = step(x)
            if trunc:
                e.reset()

    m, lo, hi = median_time(single, a.runs)
    print(f"single env (PlacementEnv.step, info included): {a.steps / m:12,.0f} steps/s  ({a.steps / hi:,.0f}, {a.steps / lo:,.0f})")

    # Vector env: one call steps every env.
    v = envs.VectorPlacementEnv(num_envs=a.num_envs, tables=tables, schedule="paper")
    va = np.random.default_rng(1).integers(0, 27, size=(a.vector_steps, a.num_envs, 3))

    def vector():
        v.reset(seed=0)
        for k in range(a.vector_steps):
            v.step(va[k])

    m, lo, hi = median_time(vector, a.runs)
    n = a.vector_steps * a.num_envs
    print(
        f"vector env ({a.num_envs} envs, VectorPlacementEnv.step): {3 * n / m:12,.0f} agent-steps/s"
        f"  ({3 * n / hi:,.0f}, {3 * n / lo:,.0f}); {n / m:,.0f} env-steps/s"
    )

    # build_table against the CLI, alternating so both see the same machine load.
    # Also each side's own evaluation time (phase{P}.json's eval_seconds, the "in X s" the
    # CLI prints): the same work without the CLI's process start and CSV writing.
    py, cli, py_eval, cli_eval = [], [], [], []
    with tempfile.TemporaryDirectory() as d:
        for i in range(a.runs):
            t0 = time.perf_counter()
            t = skyhaul.build_table(s, 0, backend=a.backend)
            py.append(time.perf_counter() - t0)
            py_eval.append(t.meta["eval_seconds"])
            t0 = time.perf_counter()
            subprocess.run([a.bin, "table", "--backend", a.backend, "--out", f"{d}/t{i}"], check=True, capture_output=True)
            cli.append(time.perf_counter() - t0)
            with open(f"{d}/t{i}/phase0.json") as f:
                cli_eval.append(json.load(f)["eval_seconds"])
    mp, mc = statistics.median(py), statistics.median(cli)
    print(f"build_table(paper, 0, {a.backend!r}): {mp:.3f} s  ({min(py):.3f}, {max(py):.3f})")
    print(f"skyhaul table --backend {a.backend} (process, CSV written): {mc:.3f} s  ({min(cli):.3f}, {max(cli):.3f})")
    print(f"build_table / skyhaul table: {mp / mc:.2f}")
    pe, ce = statistics.median(py_eval), statistics.median(cli_eval)
    print(f"evaluation alone (eval_seconds): build_table {pe:.3f} s, skyhaul table {ce:.3f} s, ratio {pe / ce:.2f}")


if __name__ == "__main__":
    main()
