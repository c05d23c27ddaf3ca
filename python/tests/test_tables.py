"""Tables from Python against the CLI's files: the same bytes, the same numbers, the same
checks on read."""

from __future__ import annotations

import csv
import filecmp
import json
import shutil

import numpy as np
import pytest

import skyhaul
from conftest import SMALL, run_cli


def read_csv_columns(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    header, body = rows[0], rows[1:]
    return header, {h: [r[i] for r in body] for i, h in enumerate(header)}


def assert_columns_equal_csv(table, path):
    header, cols = read_csv_columns(path)
    assert header == table.column_names
    for name in header:
        got = table[name]
        if got.dtype.kind == "i":
            want = np.array([int(v) for v in cols[name]], dtype=np.int64)
        else:
            # The CSV holds the shortest text that parses back to the same f64.
            want = np.array([float(v) for v in cols[name]], dtype=np.float64)
        assert got.shape == want.shape, name
        assert np.array_equal(got, want), name
        if got.dtype.kind == "f":
            assert got.tobytes() == want.tobytes(), name


@pytest.mark.parametrize("phase", [0, 1])
def test_a_table_built_from_python_is_the_cli_table_to_the_bit(small, cli_small_tables, tmp_path, phase):
    t = skyhaul.build_table(small, phase, backend="cpu")
    assert_columns_equal_csv(t, cli_small_tables / f"phase{phase}.csv")
    t.write(tmp_path)
    assert filecmp.cmp(tmp_path / f"phase{phase}.csv", cli_small_tables / f"phase{phase}.csv", shallow=False)
    cli = json.loads((cli_small_tables / f"phase{phase}.json").read_text())
    for key in ("opt", "reference", "normalisation", "scenario_hash", "placements"):
        assert t.meta[key] == cli[key], key
    assert t.opt == cli["opt"]
    assert t.references == cli["reference"]
    assert t.normalisation == cli["normalisation"]


def test_the_paper_table_of_phase_0_is_the_cli_table_to_the_bit(skyhaul_bin, tmp_path):
    r = run_cli(skyhaul_bin, ["table", "--backend", "cpu", "--out", "cli"], tmp_path)
    assert r.returncode == 0, r.stderr
    t = skyhaul.build_table(skyhaul.Scenario.paper(), 0, backend="cpu")
    assert len(t) == 18928
    t.write(tmp_path / "py")
    assert filecmp.cmp(tmp_path / "py" / "phase0.csv", tmp_path / "cli" / "phase0.csv", shallow=False)
    assert t.opt["index"] == json.loads((tmp_path / "cli" / "phase0.json").read_text())["opt"]["index"]


def test_read_table_gives_the_cli_files_columns(small, small_tables, cli_small_tables):
    for p in range(small.phases):
        r = skyhaul.read_table(cli_small_tables, p, small)
        assert r.phase == p and r.hash == small.hash
        assert_columns_equal_csv(r, cli_small_tables / f"phase{p}.csv")
        for name in r.column_names:
            assert np.array_equal(r[name], small_tables[p][name]), name


def test_columns_are_read_only_arrays_in_the_csv_order(small_tables):
    t = small_tables[0]
    cols = t.columns
    assert list(cols) == t.column_names
    assert cols["index"].dtype == np.int64 and cols["donor_1"].dtype == np.int64
    assert cols["reward"].dtype == np.float64
    assert np.array_equal(cols["index"], np.arange(len(t)))
    with pytest.raises(ValueError):
        cols["reward"][0] = 1.0
    with pytest.raises(KeyError, match='no column "nope"'):
        t["nope"]
    # Opt is the first row of the highest reward.
    assert t.opt["index"] == int(np.argmax(cols["reward"]))
    assert t.opt["reward"] == cols["reward"].max()


def test_a_table_of_another_scenario_is_refused_naming_both_hashes(cli_small_tables):
    other = skyhaul.Scenario.from_toml(SMALL.replace("seed = 11", "seed = 12"))
    mine = skyhaul.Scenario.from_toml(SMALL)
    with pytest.raises(ValueError) as e:
        skyhaul.read_table(cli_small_tables, 0, other)
    msg = str(e.value)
    assert mine.hash[:12] in msg and other.hash[:12] in msg and "different scenario" in msg


def test_a_changed_data_file_is_refused_by_its_checksum(small, cli_small_tables, tmp_path):
    d = tmp_path / "t"
    shutil.copytree(cli_small_tables, d)
    data = bytearray((d / "phase0.csv").read_bytes())
    i = data.index(b"0.", 400)
    data[i + 2] = ord("9") if data[i + 2] != ord("9") else ord("8")
    (d / "phase0.csv").write_bytes(bytes(data))
    with pytest.raises(ValueError, match="SHA-256"):
        skyhaul.read_table(d, 0, small)


def test_missing_files_are_file_not_found_and_bad_phases_value_errors(small, tmp_path, cli_small_tables):
    with pytest.raises(FileNotFoundError, match="phase0.json"):
        skyhaul.read_table(tmp_path / "nowhere", 0, small)
    with pytest.raises(ValueError, match=r"phase 2 does not exist: the scenario has phases 0..=1"):
        skyhaul.read_table(cli_small_tables, 2, small)
    with pytest.raises(ValueError, match="phase -1 does not exist"):
        skyhaul.build_table(small, -1)
    with pytest.raises(ValueError, match="unknown backend"):
        skyhaul.build_table(small, 0, backend="tpu")


def test_evaluate_gives_the_rows_of_the_table(small, small_tables):
    t = small_tables[1]
    # Repeats, any order, and indices far apart (separate ranges) and close (one range).
    idx = [0, 7, 255, 511, 7, 300, 3]
    ev = skyhaul.evaluate(small, 1, idx, table=t, backend="cpu")
    for name in t.column_names:
        assert np.array_equal(ev[name], t[name][idx]), name
    assert skyhaul.evaluate(small, 1, idx, table=t).keys() == ev.keys()
    bare = skyhaul.evaluate(small, 1, idx)
    assert "reward" not in bare and np.array_equal(bare["dl_p5"], t["dl_p5"][idx])
    assert all(len(v) == 0 for v in skyhaul.evaluate(small, 1, []).values())
    with pytest.raises(IndexError, match="placement index 512 is out of range; valid: 0..=511"):
        skyhaul.evaluate(small, 1, [512])
    with pytest.raises(ValueError, match="expected phase 0"):
        skyhaul.evaluate(small, 0, [1], table=t)
    with pytest.raises(ValueError, match="unknown backend"):
        skyhaul.evaluate(small, 1, [1], backend="tpu")


@pytest.fixture(scope="module")
def gpu_table(small):
    """Phase 0 of SMALL on the GPU; skipped where wgpu finds no adapter (lavapipe counts)."""
    try:
        return skyhaul.build_table(small, 0, backend="gpu")
    except RuntimeError as e:
        pytest.skip(f"no GPU adapter: {e}")


def assert_within_spec_tolerance(g, c, names):
    # SPEC.md 11: f32 on the GPU, within 1e-3 relative (or 1e-3 Mbps absolute near 0).
    for name in names:
        if name.startswith(("drop", "dl_", "ul_", "r1_", "r2_", "r3_", "bh_", "mean_")):
            assert np.allclose(g[name], c[name], rtol=1e-3, atol=1e-3), name


def test_evaluate_on_the_gpu_gives_the_gpu_tables_rows_within_spec_of_the_cpu(small, small_tables, gpu_table):
    idx = [5, 0, 511, 130, 5]
    ev = skyhaul.evaluate(small, 0, idx, table=gpu_table, backend="gpu")
    for name in gpu_table.column_names:
        assert np.array_equal(ev[name], gpu_table[name][idx]), name
    assert_within_spec_tolerance(ev, {k: v[idx] for k, v in small_tables[0].columns.items()}, small_tables[0].column_names)


def test_to_pandas_and_to_arrow_when_installed(small_tables):
    t = small_tables[0]
    for lib, method in (("pandas", t.to_pandas), ("pyarrow", t.to_arrow)):
        try:
            __import__(lib)
        except ImportError:
            with pytest.raises(ImportError, match=lib):
                method()
            continue
        df = method()
        assert list(df.column_names if lib == "pyarrow" else df.columns) == t.column_names
        assert len(df) == len(t)
        for name in t.column_names:
            col = df[name].to_numpy()
            assert np.array_equal(col, t[name]), name


def test_the_gpu_backend_agrees_with_the_cpu_within_spec_tolerance(small_tables, gpu_table):
    assert gpu_table.meta["backend"] == "gpu"
    assert_within_spec_tolerance(gpu_table, small_tables[0], small_tables[0].column_names)


def test_a_dynamic_table_with_three_arrival_sequences_is_the_cli_table_with_its_spread(skyhaul_bin, tmp_path):
    # docs/TRAFFIC.md §T9: the mean of three sequences, and the Opt's reward under each.
    text = SMALL + '[traffic]\nmodel = "dynamic"\nduration_s = 0.2\nseeds = 3\n'
    (tmp_path / "s.toml").write_text(text)
    r = run_cli(skyhaul_bin, ["table", "--scenario", "s.toml", "--backend", "cpu", "--out", "cli"], tmp_path)
    assert r.returncode == 0, r.stderr
    t = skyhaul.build_table(skyhaul.Scenario.from_toml(text), 0, backend="cpu")
    assert_columns_equal_csv(t, tmp_path / "cli" / "phase0.csv")
    cli = json.loads((tmp_path / "cli" / "phase0.json").read_text())
    spread = t.meta["traffic_spread"]
    assert spread == cli["traffic_spread"]
    assert spread["arrival_streams"] == [0, 1, 2]
    assert np.mean(spread["opt_reward"]) == pytest.approx(t.opt["reward"], abs=1e-12)
