"""Hostile inputs from Python: every one is a Python exception with a message, never a crash
of the interpreter (a panic would be a RuntimeError naming a bug, and fails these tests)."""

from __future__ import annotations

import os
import shutil
import socket
import subprocess
import sys

import numpy as np
import pytest

import skyhaul
from skyhaul import envs

ERRORS = (ValueError, TypeError, IndexError, OverflowError, OSError)


def refused(f, *args, **kwargs):
    with pytest.raises(ERRORS) as e:
        f(*args, **kwargs)
    assert "internal error" not in str(e.value)
    return e.value


@pytest.fixture
def env(small, small_tables):
    e = envs.PlacementEnv(scenario=small, tables=small_tables, schedule=[0], episode_length=5)
    e.reset(seed=0)
    return e


BAD_ACTIONS = [
    [27, 0, 0], [-1, 0, 0], [0, 0], [0, 0, 0, 0], np.array([1.5, 0, 0]), np.array([np.nan, 0, 0]),
    np.zeros((2, 3), dtype=np.int64), "abc", None, 2**70, [2**70, 0, 0], [1.0, 2.0, 3.0],
    np.array([0, 0, 27], dtype=np.uint8), np.array([], dtype=np.int64), {"a": 1},
]


@pytest.mark.parametrize("action", BAD_ACTIONS, ids=range(len(BAD_ACTIONS)))
def test_bad_actions_are_refused(env, action):
    refused(env.step, action)
    # The environment is still usable afterwards.
    env.step([13, 13, 13])


@pytest.mark.parametrize("actions", [
    {"uav1": 27, "uav2": 0, "uav3": 0}, {"uav1": 0, "uav2": 0}, {"uav1": 1.0, "uav2": 0, "uav3": 0},
    {"uav1": None, "uav2": 0, "uav3": 0}, {"uav1": -5, "uav2": 0, "uav3": 0}, {"uav1": True, "uav2": 0, "uav3": 0},
])
def test_bad_agent_actions_are_refused(small, small_tables, actions):
    p = envs.parallel_env(scenario=small, tables=small_tables, schedule=[0], episode_length=5)
    p.reset(seed=0)
    refused(p.step, actions)
    p.step({a: 13 for a in envs.AGENTS})


@pytest.mark.parametrize("actions", [
    np.full((4, 3), 27), np.full((4, 3), -1), np.zeros((3, 3), dtype=np.int64), np.zeros((4, 2), dtype=np.int64),
    np.zeros((4, 3)), np.zeros(12, dtype=np.int64), "x", np.full((4, 3), 2**40),
])
def test_bad_vector_actions_are_refused(small, small_tables, actions):
    v = envs.VectorPlacementEnv(num_envs=4, scenario=small, tables=small_tables, schedule=[0], episode_length=5)
    v.reset(seed=0)
    refused(v.step, actions)
    v.step(np.full((4, 3), 13))


@pytest.mark.parametrize("kwargs", [
    dict(num_envs=0), dict(num_envs=-1), dict(num_envs=2**40), dict(num_envs=1.5), dict(schedule=[]),
    dict(schedule=[5]), dict(schedule=[-1]), dict(schedule=[(0, 0)]), dict(schedule=[(0, -3)]), dict(schedule=[(0,)]),
    dict(schedule="fast"), dict(schedule=42), dict(schedule=[0], episode_length=0), dict(schedule=[0], episode_length=2**70),
    dict(start=512), dict(start=-1), dict(start=(0, 0, 8)), dict(start=(0, 0)), dict(start="middle"), dict(start=[0.5, 0, 0]),
    dict(reward="best"), dict(render_mode="human"), dict(tables=[1, 2]), dict(tables="/nonexistent/tables"),
    dict(scenario="[users]\ncount = 0\n"), dict(scenario=3.14),
])
def test_bad_options_are_refused(small, small_tables, kwargs):
    opts = dict(scenario=small, tables=small_tables, schedule=[0, 1], episode_length=5)
    opts.update(kwargs)
    refused(envs.VectorPlacementEnv, **opts)
    if "num_envs" not in opts or kwargs.get("num_envs") is None:
        opts.pop("num_envs", None)
        refused(envs.PlacementEnv, **opts)
        refused(envs.parallel_env, **opts)


def test_a_start_in_reset_options_is_refused_not_ignored(small, small_tables):
    opts = dict(scenario=small, tables=small_tables, schedule=[0, 1], episode_length=5)
    for e in (envs.PlacementEnv(**opts), envs.parallel_env(**opts), envs.VectorPlacementEnv(num_envs=2, **opts)):
        for start in (10**12, 0):
            err = refused(e.reset, seed=1, options={"start": start})
            assert "not read by reset" in str(err) and "start=" in str(err), err
        refused(e.reset, seed=1, options=[("start", 0)])
        # None, an empty dict and keys the environment does not know are what Gymnasium's and
        # PettingZoo's API tests pass: accepted.
        for fine in (None, {}, {"options": 1}):
            e.reset(seed=1, options=fine)


def test_bad_seeds_are_refused(env):
    for seed in (-1, 1.5, "x"):
        refused(env.reset, seed=seed)
    env.reset(seed=2**64 - 1)


def test_hostile_table_folders_are_refused(small, cli_small_tables, tmp_path):
    def copy(name):
        d = tmp_path / name
        shutil.copytree(cli_small_tables, d)
        return d

    d = copy("truncated")
    data = (d / "phase0.csv").read_bytes()
    (d / "phase0.csv").write_bytes(data[: len(data) // 2])
    refused(skyhaul.read_table, d, 0, small)

    d = copy("badjson")
    (d / "phase0.json").write_text("{ not json")
    refused(skyhaul.read_table, d, 0, small)

    d = copy("escape")
    j = (d / "phase0.json").read_text().replace('"file": "phase0.csv"', '"file": "../phase0.csv"')
    (d / "phase0.json").write_text(j)
    refused(skyhaul.read_table, d, 0, small)

    d = copy("nodata")
    os.remove(d / "phase1.csv")
    e = refused(skyhaul.read_table, d, 1, small)
    assert isinstance(e, FileNotFoundError)

    d = copy("dir")
    os.remove(d / "phase0.json")
    os.mkdir(d / "phase0.json")
    assert isinstance(refused(skyhaul.read_table, d, 0, small), OSError)

    refused(skyhaul.read_table, cli_small_tables, 0, "not a scenario")
    refused(skyhaul.read_table, 42, 0, small)


def test_table_write_refuses_what_is_not_a_folder(small_tables, tmp_path):
    f = tmp_path / "file"
    f.write_text("ours")
    refused(small_tables[0].write, f)
    assert f.read_text() == "ours"
    if hasattr(socket, "AF_UNIX"):
        s = socket.socket(socket.AF_UNIX)
        s.bind(str(tmp_path / "sock"))
        refused(small_tables[0].write, tmp_path / "sock")
        s.close()


def test_a_fresh_interpreter_survives_every_refusal():
    # The whole list again in a child: its exit status is 0 only if it was never killed.
    code = """
import numpy as np, skyhaul
from skyhaul import envs
s = skyhaul.Scenario.from_toml('[candidates]\\nuav1 = { x_m = [257.0, 428.0], y_m = [-342.0, -171.0] }\\nuav2 = { x_m = [-428.0, -257.0], y_m = [-342.0, -171.0] }\\nuav3 = { x_m = [-85.0, 85.0], y_m = [171.0, 342.0] }\\n[phases]\\ncount = 1\\n[users]\\ncount = 120\\n[teams]\\ncount = 2\\nsize = 10\\n')
e = envs.PlacementEnv(scenario=s, schedule=[0], episode_length=3)
e.reset(seed=0)
n = 0
for a in ([27, 0, 0], [-1, 0, 0], np.array([np.inf, 0, 0]), object(), [[1, 2, 3]], b"abc"):
    try:
        e.step(a)
    except (ValueError, TypeError, IndexError, OverflowError):
        n += 1
for t in ("[layout]\\nisd_m = nan\\n", "[[x]]\\n", "\\x00", "[users]\\ncount = 1e400\\n", "a" * 100000 + " = 1\\n"):
    try:
        skyhaul.Scenario.from_toml(t)
    except (ValueError, OSError):  # "\\x00" reads as a path
        n += 1
print(n)
"""
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip() == "11", r.stdout + r.stderr
