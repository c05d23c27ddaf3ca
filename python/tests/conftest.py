"""Shared fixtures: the CLI binary the Python results are compared with, and a small
scenario (512 placements, 2 phases) whose tables build in well under a second."""

from __future__ import annotations

import os
import pathlib
import subprocess

import pytest

import skyhaul

ROOT = pathlib.Path(__file__).resolve().parents[2]

# The small scenario of tests/integration/util.rs (`SMALL`): a 2 x 2 grid per UAV.
SMALL = """
name = "small"
seed = 11
[users]
count = 120
[teams]
count = 2
size = 10
[phases]
count = 2
[candidates]
uav1 = { x_m = [257.0, 428.0], y_m = [-342.0, -171.0] }
uav2 = { x_m = [-428.0, -257.0], y_m = [-342.0, -171.0] }
uav3 = { x_m = [-85.0, 85.0], y_m = [171.0, 342.0] }
"""


@pytest.fixture(scope="session")
def skyhaul_bin() -> pathlib.Path:
    """The CLI built from the same tree (SKYHAUL_BIN overrides); scripts/test.sh builds it."""
    p = pathlib.Path(os.environ.get("SKYHAUL_BIN", ROOT / "target" / "release" / "skyhaul"))
    assert p.is_file(), f"{p} is missing: build it with `cargo build --release --locked`"
    return p


def run_cli(bin: pathlib.Path, args, cwd) -> subprocess.CompletedProcess:
    return subprocess.run([str(bin), *args], cwd=cwd, capture_output=True, text=True, timeout=300)


@pytest.fixture(scope="session")
def small() -> skyhaul.Scenario:
    return skyhaul.Scenario.from_toml(SMALL)


@pytest.fixture(scope="session")
def small_tables(small):
    return [skyhaul.build_table(small, p, backend="cpu") for p in range(small.phases)]


@pytest.fixture(scope="session")
def cli_small_tables(skyhaul_bin, tmp_path_factory):
    """The folder `skyhaul table --all-phases` wrote for SMALL."""
    d = tmp_path_factory.mktemp("cli")
    (d / "small.toml").write_text(SMALL)
    r = run_cli(skyhaul_bin, ["table", "--scenario", "small.toml", "--all-phases", "--backend", "cpu", "--out", "tables"], d)
    assert r.returncode == 0, r.stderr
    return d / "tables"
