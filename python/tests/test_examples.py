"""The pure-NumPy example runs and its printed ratios are the tables' own numbers."""

from __future__ import annotations

import re
import subprocess
import sys

import skyhaul
from conftest import ROOT


def test_the_q_learning_example_prints_each_phase_ratio_to_opt():
    r = subprocess.run(
        [sys.executable, str(ROOT / "examples" / "python" / "q_learning.py"), "--seed", "1"],
        capture_output=True, text=True, timeout=300,
    )
    assert r.returncode == 0, r.stderr
    lines = re.findall(r"phase (\d+): final R ([\d.]+) = ([\d.]+) % of Opt ([\d.]+) \(placement #(\d+)\)", r.stdout)
    s = skyhaul.Scenario.paper()
    assert [int(l[0]) for l in lines] == list(range(s.phases)), r.stdout
    for p, reward, ratio, opt, index in lines:
        t = skyhaul.build_table(s, int(p), backend="cpu")
        assert f"{t['reward'][int(index)]:.4f}" == reward
        assert f"{t.opt['reward']:.4f}" == opt
        assert 0.0 < float(ratio) <= 100.0
