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
