"""The sweep that chooses the `tuned` preset never sees the paper scenario (no peeking)."""

from __future__ import annotations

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
