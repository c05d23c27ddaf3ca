"""skyhaul.distributed on a real two-node Ray cluster on loopback (a head and one worker
node, each started with `ray start` and one CPU): the merged tables against the ones the CLI
writes in a single run, byte for byte; resuming recomputes nothing, and a damaged shard only.
"""

from __future__ import annotations

import json
import os
import pathlib
import socket
import subprocess
import sys
import time

import pytest

import skyhaul
from conftest import SMALL, run_cli
from skyhaul.distributed import build_tables

# The JSON fields that say how and where a table was computed, not what it holds.
RUN_FIELDS = {"adapter", "backend", "eval_seconds", "kpi_store", "peak_rss_bytes", "shards", "fallback"}


def test_without_ray_the_import_error_names_pip_install(monkeypatch):
    from skyhaul import distributed

    monkeypatch.setitem(sys.modules, "ray", None)  # `import ray` raises ImportError
    with pytest.raises(ImportError, match=r"pip install ray"):
        distributed.build_tables("paper", shards=2, out="unused")


def test_a_seed_copy_differs_from_the_scenario_in_its_seed_only(small):
    from skyhaul.distributed import with_seed

    other = with_seed(small, 12)
    assert other.hash != small.hash
    assert with_seed(small, 11) == small  # SMALL's own seed
    assert with_seed(other, 11) == small
    with pytest.raises(ValueError, match="seed"):
        with_seed(small, -1)




def test_build_shard_writes_the_cli_shard_and_merge_shards_checks(small, skyhaul_bin, cli_small_tables, tmp_path):
    (tmp_path / "small.toml").write_text(SMALL)
    r = run_cli(skyhaul_bin, ["table", "--scenario", "small.toml", "--all-phases", "--backend", "cpu", "--shard", "1/3", "--out", "cli"], tmp_path)
    assert r.returncode == 0, r.stderr
    py = tmp_path / "py"
    for p in range(small.phases):
        for i in range(3):
            m = skyhaul.build_shard(small, p, i, 3, py)
            assert (m["phase"], m["shard"], m["shards"]) == (p, i, 3)
            assert skyhaul.check_shard(small, p, i, 3, py)["sha256"] == m["sha256"]
        name = f"phase{p}-shard1-of-3"
        assert (py / f"{name}.kpis").read_bytes() == (tmp_path / "cli" / f"{name}.kpis").read_bytes()
        a = json.loads((py / f"{name}.json").read_text())
        b = json.loads((tmp_path / "cli" / f"{name}.json").read_text())
        keys = (set(a) | set(b)) - RUN_FIELDS
        assert {k: a.get(k) for k in keys} == {k: b.get(k) for k in keys}
    tables = skyhaul.merge_shards(py, tmp_path / "merged")
    assert [t.phase for t in tables] == [0, 1]
    same_tables(tmp_path / "merged", cli_small_tables, small.phases)
    some = [py / f"phase0-shard{i}-of-3.json" for i in (0, 2)]
    with pytest.raises(ValueError, match="shard 1/3 of phase 0 is missing"):
        skyhaul.merge_shards(some, tmp_path / "partial")
    with pytest.raises(ValueError, match="shard 3/3"):
        skyhaul.build_shard(small, 0, 3, 3, py)
    # Another slice's JSON under this slice's name.
    (py / "phase0-shard0-of-3.json").write_text((py / "phase0-shard2-of-3.json").read_text())
    with pytest.raises(ValueError, match="expected 0/3"):
        skyhaul.check_shard(small, 0, 0, 3, py)
    with pytest.raises(FileNotFoundError):
        skyhaul.check_shard(small, 0, 0, 4, py)


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    """A head node and a worker node, one CPU each, on 127.0.0.1; their address."""
    ray = pytest.importorskip("ray", reason="ray is not installed (pip install ray==2.49.2)")
    bin_ray = pathlib.Path(sys.executable).with_name("ray")
    assert bin_ray.is_file(), f"{bin_ray} is missing: the ray CLI comes with `pip install ray`"
    port = free_port()
    address = f"127.0.0.1:{port}"
    env = {k: v for k, v in os.environ.items() if k != "RAY_ADDRESS"}
    env["RAY_USAGE_STATS_ENABLED"] = "0"
    common = ["--num-cpus=1", "--node-ip-address=127.0.0.1", "--disable-usage-stats"]
    stop = [str(bin_ray), "stop", "--force"]
    try:
        subprocess.run(
            [str(bin_ray), "start", "--head", f"--port={port}", "--include-dashboard=false", *common],
            env=env, check=True, capture_output=True, text=True, timeout=120,
        )
        subprocess.run(
            [str(bin_ray), "start", f"--address={address}", *common],
            env=env, check=True, capture_output=True, text=True, timeout=120,
        )
        ray.init(address=address, log_to_driver=False)
        try:
            deadline = time.monotonic() + 60
            while sum(n["Alive"] for n in ray.nodes()) < 2:
                assert time.monotonic() < deadline, f"two Ray nodes expected: {ray.nodes()}"
                time.sleep(0.5)
            assert ray.cluster_resources().get("CPU") == 2
        finally:
            ray.shutdown()
        yield address
    except subprocess.CalledProcessError as e:
        pytest.fail(f"`{' '.join(e.cmd)}` failed:\n{e.stdout}\n{e.stderr}")
    finally:
        subprocess.run(stop, env=env, capture_output=True, timeout=120)


def same_tables(merged: pathlib.Path, single: pathlib.Path, phases: int) -> None:
    """The data files byte for byte and every JSON field but how the table was run."""
    for p in range(phases):
        assert (merged / f"phase{p}.csv").read_bytes() == (single / f"phase{p}.csv").read_bytes(), p
        a = json.loads((merged / f"phase{p}.json").read_text())
        b = json.loads((single / f"phase{p}.json").read_text())
        keys = (set(a) | set(b)) - RUN_FIELDS
        assert {k: a.get(k) for k in keys} == {k: b.get(k) for k in keys}, p


def mtimes(folder: pathlib.Path):
    return {f.name: f.stat().st_mtime_ns for f in sorted(folder.iterdir())}


def test_ray_tables_equal_the_single_run_and_resume(cluster, small, cli_small_tables, tmp_path):
    out = tmp_path / "run"
    tables = build_tables(small, phases=[0, 1], shards=3, out=out, address=cluster)
    assert [t.phase for t in tables] == [0, 1]
    same_tables(out / "tables", cli_small_tables, small.phases)
    for t in tables:
        single = skyhaul.read_table(cli_small_tables, t.phase, small)
        assert t.opt == single.opt
        assert (t["reward"] == single["reward"]).all()
    shards = out / "shards"
    assert len(list(shards.glob("*.kpis"))) == 6
    before = mtimes(shards)

    build_tables(small, phases=[0, 1], shards=3, out=out, address=cluster)
    assert mtimes(shards) == before, "a resumed run recomputed a finished shard"
    same_tables(out / "tables", cli_small_tables, small.phases)

    # A shard whose rows no longer match its recorded SHA-256 is computed again, alone.
    damaged = shards / "phase1-shard2-of-3.kpis"
    data = bytearray(damaged.read_bytes())
    data[0] ^= 0xFF
    damaged.write_bytes(bytes(data))
    with pytest.raises(ValueError, match="SHA-256"):
        skyhaul.check_shard(small, 1, 2, 3, shards)
    before = mtimes(shards)
    build_tables(small, phases=[0, 1], shards=3, out=out, address=cluster)
    after = mtimes(shards)
    changed = {f for f in before if before[f] != after[f]}
    assert changed == {"phase1-shard2-of-3.kpis", "phase1-shard2-of-3.json"}
    same_tables(out / "tables", cli_small_tables, small.phases)


def test_ray_seeds_are_user_drops_of_their_own(cluster, small, cli_small_tables, skyhaul_bin, tmp_path):
    out = tmp_path / "seeds"
    got = build_tables(small, shards=2, out=out, seeds=[11, 12], address=cluster)
    assert sorted(got) == [11, 12]
    # Seed 11 is SMALL's own: the CLI's tables of SMALL.
    same_tables(out / "seed11" / "tables", cli_small_tables, small.phases)
    # Seed 12: the CLI's tables of SMALL with `seed = 12`, a different drop.
    (tmp_path / "s12.toml").write_text(SMALL.replace("seed = 11", "seed = 12"))
    r = run_cli(skyhaul_bin, ["table", "--scenario", "s12.toml", "--all-phases", "--backend", "cpu", "--out", "t12"], tmp_path)
    assert r.returncode == 0, r.stderr
    same_tables(out / "seed12" / "tables", tmp_path / "t12", small.phases)
    assert (out / "seed12" / "tables" / "phase0.csv").read_bytes() != (
        out / "seed11" / "tables" / "phase0.csv"
    ).read_bytes()


def test_cli_runs_on_the_cluster(cluster, small, cli_small_tables, tmp_path):
    (tmp_path / "small.toml").write_text(SMALL)
    r = subprocess.run(
        [sys.executable, "-m", "skyhaul.distributed", "--scenario", "small.toml", "--shards", "3",
         "--out", "cli", "--address", cluster],
        cwd=tmp_path, capture_output=True, text=True, timeout=300,
    )
    assert r.returncode == 0, r.stderr
    assert "phase 1: 512 placements" in r.stdout
    same_tables(tmp_path / "cli" / "tables", cli_small_tables, small.phases)
    bad = subprocess.run(
        [sys.executable, "-m", "skyhaul.distributed", "--scenario", "small.toml", "--shards", "0",
         "--out", "cli", "--address", cluster],
        cwd=tmp_path, capture_output=True, text=True, timeout=300,
    )
    assert bad.returncode == 2 and "shards 0" in bad.stderr


# Four UAVs, UAV2 with a downtilt axis and UAV4 on a list of points: 4·6·2·4 placements.
FOUR = """
name = "four"
seed = 11
[users]
count = 80
[teams]
count = 2
size = 10
[phases]
count = 2
[candidates]
uavs = 4
z_m = [10.0, 20.0]
uav1 = { x_m = [171.0, 257.0], y_m = [-171.0] }
uav2 = { x_m = [-257.0], y_m = [-171.0], downtilt_deg = [0.0, 5.0, 20.0] }
uav3 = { x_m = [-171.0], y_m = [171.0] }
uav4 = { points_m = [[85.0, 171.0], [150.0, 240.0]] }
"""


def test_ray_four_uavs_with_a_tilt_axis_and_a_point_list_equal_the_single_run(cluster, skyhaul_bin, tmp_path):
    (tmp_path / "four.toml").write_text(FOUR)
    r = run_cli(skyhaul_bin, ["table", "--scenario", "four.toml", "--all-phases", "--backend", "cpu", "--out", "single"], tmp_path)
    assert r.returncode == 0, r.stderr
    four = skyhaul.Scenario.from_toml(FOUR)
    assert four.placements.counts == (4, 6, 2, 4)
    tables = build_tables(four, shards=7, out=tmp_path / "run", address=cluster)
    same_tables(tmp_path / "run" / "tables", tmp_path / "single", four.phases)
    for t in tables:
        single = skyhaul.read_table(tmp_path / "single", t.phase, four)
        assert t.opt == single.opt
        assert (t["uav4_x"] == single["uav4_x"]).all() and set(t["uav4_x"]) == {85.0, 150.0}
    assert len(list((tmp_path / "run" / "shards").glob("*.kpis"))) == 2 * 7
