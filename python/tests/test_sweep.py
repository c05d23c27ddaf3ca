"""The sweep that chooses the `tuned` preset never sees the paper scenario (no peeking), and
refuses what it cannot use before it writes anything."""

from __future__ import annotations

import json
import subprocess
import sys

from conftest import ROOT

SWEEP = ROOT / "scripts" / "sweep-agents.py"


def sweep(skyhaul_bin, out, drops):
    return subprocess.run(
        [sys.executable, str(SWEEP), "--drops", drops, "--out", str(out),
         "--skyhaul", str(skyhaul_bin)],
        capture_output=True, text=True, timeout=60,
    )


def paper_seed(skyhaul_bin) -> int:
    shown = subprocess.run([str(skyhaul_bin), "scenario", "show"], capture_output=True,
                           text=True, check=True).stdout
    return next(int(l.split("=")[1].split("#")[0]) for l in shown.splitlines()
                if l.startswith("seed"))


def test_the_sweep_refuses_the_paper_scenarios_seed(skyhaul_bin, tmp_path):
    seed = paper_seed(skyhaul_bin)
    others = [seed + 10 * k for k in range(1, 6)]
    for drops in ([seed, *others], [*others, seed]):
        r = sweep(skyhaul_bin, tmp_path / "out", ",".join(map(str, drops)))
        assert r.returncode == 1, r.stderr
        assert "paper scenario's seed" in r.stderr and "no peeking" in r.stderr, r.stderr
        assert not (tmp_path / "out").exists()


def test_the_sweep_refuses_a_chain_of_the_wrong_length(skyhaul_bin, tmp_path):
    r = sweep(skyhaul_bin, tmp_path / "out", "11,12,13")
    assert r.returncode == 1 and "6 different seeds" in r.stderr, r.stderr


def test_the_sweep_refuses_rows_of_another_sweep_and_writes_nothing(skyhaul_bin, tmp_path):
    earlier = tmp_path / "sweep.json"
    earlier.write_text(json.dumps({"drops": "11,12,13,14,15,16", "runs": 5, "max_cost": 6.0,
                                   "chosen": {}, "tried": []}))
    r = subprocess.run(
        [sys.executable, str(SWEEP), "--drops", "11,12,13,14,15,16", "--out",
         str(tmp_path / "out"), "--runs", "10", "--reuse", str(earlier),
         "--skyhaul", str(skyhaul_bin)],
        capture_output=True, text=True, timeout=60,
    )
    assert r.returncode == 1 and "--reuse" in r.stderr and "runs" in r.stderr, r.stderr
    assert not (tmp_path / "out").exists()
    missing = subprocess.run(
        [sys.executable, str(SWEEP), "--drops", "11,12,13,14,15,16", "--out",
         str(tmp_path / "out"), "--reuse", str(tmp_path / "none.json"),
         "--skyhaul", str(skyhaul_bin)],
        capture_output=True, text=True, timeout=60,
    )
    assert missing.returncode == 1 and "cannot read" in missing.stderr, missing.stderr
    assert not (tmp_path / "out").exists()


COMPARE = ROOT / "scripts" / "compare-presets.py"


def compare(skyhaul_bin, tmp_path, *chains, candidates=None):
    if candidates is None:
        candidates = tmp_path / "candidates.json"
        candidates.write_text(json.dumps({"batch 64": {"batch_size": 64}}))
    args = [a for c in chains for a in ("--chains", c)]
    return subprocess.run(
        [sys.executable, str(COMPARE), "--candidates", str(candidates), *args, "--out",
         str(tmp_path / "out"), "--skyhaul", str(skyhaul_bin)],
        capture_output=True, text=True, timeout=60,
    )


def test_the_comparison_refuses_the_paper_scenarios_seed_in_any_chain(skyhaul_bin, tmp_path):
    seed = paper_seed(skyhaul_bin)
    clean = ",".join(str(seed + 10 * k) for k in range(1, 7))
    tainted = ",".join(str(s) for s in [seed + 100 * k for k in range(1, 6)] + [seed])
    r = compare(skyhaul_bin, tmp_path, clean, tainted)
    assert r.returncode == 1, r.stderr
    assert "paper scenario's seed" in r.stderr and "no peeking" in r.stderr, r.stderr
    assert not (tmp_path / "out").exists()


def test_the_comparison_refuses_bad_chains_and_candidates_and_writes_nothing(skyhaul_bin,
                                                                            tmp_path):
    short = compare(skyhaul_bin, tmp_path, "11-13")
    assert short.returncode == 1 and "6 different seeds" in short.stderr, short.stderr
    garbled = compare(skyhaul_bin, tmp_path, "11-1x")
    assert garbled.returncode == 1 and "--chains" in garbled.stderr, garbled.stderr
    missing = compare(skyhaul_bin, tmp_path, "11-16", candidates=tmp_path / "none.json")
    assert missing.returncode == 1 and "cannot read" in missing.stderr, missing.stderr
    empty = tmp_path / "empty.json"
    empty.write_text("{}")
    nothing = compare(skyhaul_bin, tmp_path, "11-16", candidates=empty)
    assert nothing.returncode == 1 and "non-empty object" in nothing.stderr, nothing.stderr
    assert not (tmp_path / "out").exists()


def test_reused_rows_are_judged_again_under_this_sweeps_cost_limit(tmp_path):
    import argparse
    import importlib.util

    spec = importlib.util.spec_from_file_location("sweep_agents", SWEEP)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    # Work relative to `paper`: 3 lookups x 3 gradient steps = 9; 2 x 1 x a batch of 64 = 4.
    rows = [{"settings": {"steps_per_iteration": 3, "gradient_steps": 3}, "score": 0.9,
             "eligible": False},
            {"settings": {"steps_per_iteration": 2, "batch_size": 64}, "score": 0.8,
             "eligible": True}]
    earlier = tmp_path / "sweep.json"
    earlier.write_text(json.dumps({"drops": "11,12,13,14,15,16", "runs": 10, "max_cost": 6.0,
                                   "chosen": {}, "tried": rows}))
    for limit, eligible in ((12.0, [True, True]), (4.0, [False, True]), (3.0, [False, False])):
        a = argparse.Namespace(reuse=earlier, drops="11,12,13,14,15,16", runs=10,
                               max_cost=limit)
        got = module.reused(a)
        assert [r["eligible"] for r in got] == eligible, limit
        assert [r["score"] for r in got] == [0.9, 0.8]
