"""Four candidate heights on both sides of 22.5 m (SPEC.md 4.1) through the Python package:
the tables `skyhaul.build_table` makes against the CLI's files, and the environments'
moves and observations against the move rule and the normalisation read from the
scenario's own axes."""

from __future__ import annotations

import filecmp
import json
import tomllib

import numpy as np
import pytest

import skyhaul
from skyhaul import envs

from conftest import SMALL, run_cli

HEIGHTS = [10.0, 20.0, 50.0, 150.0]
# SMALL (2 x 2 ground points per UAV) at four heights: 16 candidates per UAV, 4096 placements.
TALL = SMALL.replace("[candidates]\n", "[candidates]\nz_m = [10.0, 20.0, 50.0, 150.0]\n", 1)
A2G = '[propagation]\nuav_access = "a2g"\n'


@pytest.fixture(scope="module")
def tall():
    return skyhaul.Scenario.from_toml(TALL)


@pytest.fixture(scope="module")
def tall_tables(tall):
    return [skyhaul.build_table(tall, p, backend="cpu") for p in range(tall.phases)]


@pytest.mark.parametrize("name,text", [("uma-av", TALL), ("a2g", TALL + A2G)])
def test_tables_over_four_heights_are_the_cli_tables_to_the_bit(skyhaul_bin, tmp_path, name, text):
    s = skyhaul.Scenario.from_toml(text)
    assert len(s.placements) == 16**3
    (tmp_path / "s.toml").write_text(text)
    r = run_cli(skyhaul_bin, ["table", "--scenario", "s.toml", "--all-phases", "--backend", "cpu", "--out", "cli"], tmp_path)
    assert r.returncode == 0, r.stderr
    for p in range(s.phases):
        t = skyhaul.build_table(s, p, backend="cpu")
        t.write(tmp_path / "py")
        assert filecmp.cmp(tmp_path / "py" / f"phase{p}.csv", tmp_path / "cli" / f"phase{p}.csv", shallow=False), (name, p)
        assert t.opt == json.loads((tmp_path / "cli" / f"phase{p}.json").read_text())["opt"]
        assert sorted(set(t["uav1_z"].tolist())) == HEIGHTS
        back = skyhaul.read_table(tmp_path / "cli", p, s)
        assert np.array_equal(back["reward"], t["reward"])


def expected_step(axes, pos, move):
    """SPEC.md 10's move rule on a full grid (every grid point a candidate): each of x, y, z
    steps one level of its own axis, or keeps its value at the grid's edge."""
    out = []
    for m in range(3):
        d = skyhaul.move_vector(int(move[m]))
        new = []
        for a in range(3):
            i = axes[m][a].index(pos[m][a]) + d[a]
            new.append(axes[m][a][min(max(i, 0), len(axes[m][a]) - 1)])
        out.append(new)
    return out


def test_env_moves_step_one_height_and_observe_z_normalised_over_the_heights(tall, tall_tables):
    doc = tomllib.loads(tall.to_toml())
    assert doc["candidates"]["z_m"] == HEIGHTS
    axes = [(doc["candidates"][f"uav{m + 1}"]["x_m"], doc["candidates"][f"uav{m + 1}"]["y_m"], HEIGHTS) for m in range(3)]
    # The frame of the observations: the box of every UAV's candidates.
    lo = [min(a[k][0] for a in axes) for k in range(3)]
    hi = [max(a[k][-1] for a in axes) for k in range(3)]
    norm = [lambda v, k=k: (v - lo[k]) / (hi[k] - lo[k]) for k in range(3)]

    pl = tall.placements
    n = 400
    # Mostly z moves (dz = -1 or +1, dx = dy = 0: moves 12 and 14), some of every kind.
    rng = np.random.default_rng(7)
    moves = np.where(rng.random((n, 3)) < 0.6, rng.choice([12, 14], size=(n, 3)), rng.integers(0, 27, size=(n, 3)))
    start = (0, 5, 10)
    opts = dict(scenario=tall, tables=tall_tables, schedule=[(0, n // 2), (1, n // 2)], start=start)
    single = envs.PlacementEnv(**opts)
    par = envs.parallel_env(**opts)
    vec = envs.VectorPlacementEnv(num_envs=2, **opts)
    _, info = single.reset(seed=0)
    par.reset(seed=0)
    vec.reset(seed=0)
    pos = pl.positions(info["placement"]).tolist()
    assert info["placement"] == pl.encode(list(start))
    seen, crossed = [set(), set(), set()], 0
    for k, mv in enumerate(moves):
        want = expected_step(axes, pos, mv)
        o, r, _, _, info = single.step(mv)
        got = pl.positions(info["placement"]).tolist()
        assert got == want, (k, mv, pos)
        phase = 0 if k < n // 2 else 1
        assert info["phase"] == phase and info["reward_global"] == tall_tables[phase]["reward"][info["placement"]]
        # Joint observation: every UAV's (x, y, z) in the common frame; z over 10..150 m.
        assert o.tolist() == [norm[a](want[m][a]) for m in range(3) for a in range(3)]
        po, *_ = par.step({a: int(x) for a, x in zip(envs.AGENTS, mv)})
        for m, a in enumerate(envs.AGENTS):
            others = [norm[j](want[c][j]) for c in range(3) if c != m for j in range(2)]
            assert po[a].tolist() == [norm[j](want[m][j]) for j in range(3)] + others
        vo, *_ = vec.step(np.tile(mv, (2, 1)))
        assert vo.tolist() == [o.tolist()] * 2
        for m in range(3):
            before, after = HEIGHTS.index(pos[m][2]), HEIGHTS.index(want[m][2])
            assert abs(after - before) <= 1
            crossed += {before, after} == {1, 2}
            seen[m].add(want[m][2])
        pos = want
    # Every UAV stood at every height, and many steps crossed 22.5 m (between 20 and 50 m).
    assert all(s == set(HEIGHTS) for s in seen), seen
    assert crossed > 20
    assert sorted({norm[2](h) for h in HEIGHTS}) == [0.0, 10 / 140, 40 / 140, 1.0]
