"""The Python environments against the Rust environment `skyhaul train` drives, against an
independent reading of the move rule and the table, and against the Gymnasium and
PettingZoo API checkers."""

from __future__ import annotations

import collections
import csv
import tomllib

import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from pettingzoo.test import parallel_api_test, parallel_seed_test, seed_test

import skyhaul
from skyhaul import envs
from skyhaul._skyhaul import _RustEnv

from conftest import SMALL, run_cli

SCHEDULE = [(0, 7), (1, 5), (0, 3)]


def moves_sequence(n, seed=5):
    return np.random.default_rng(seed).integers(0, 27, size=(n, 3))


class IndependentMoves:
    """SPEC.md 10's move rule read from the scenario's grids, not from the Rust move graph:
    x, then y, then z, each step kept only if the grid point it reaches is a candidate."""

    def __init__(self, scenario):
        doc = tomllib.loads(scenario.to_toml())
        z = doc["candidates"]["z_m"]
        pl = scenario.placements
        self.axes, self.cands, self.lookup = [], [], []
        for m in range(3):
            g = doc["candidates"][f"uav{m + 1}"]
            axes = (g["x_m"], g["y_m"], z)
            cands = [tuple(axes[a].index(v) for a, v in enumerate(p)) for p in pl.candidates(m + 1).tolist()]
            self.axes.append(axes)
            self.cands.append(cands)
            self.lookup.append({c: i for i, c in enumerate(cands)})

    def move(self, m, c, a):
        d = skyhaul.move_vector(int(a))
        g = list(self.cands[m][c])
        for axis in range(3):
            to = g[axis] + d[axis]
            if 0 <= to < len(self.axes[m][axis]):
                trial = list(g)
                trial[axis] = to
                if tuple(trial) in self.lookup[m]:
                    g = trial
        return self.lookup[m][tuple(g)]


def expected_rewards(scenario, tables, start, moves, schedule):
    """(R, M1..M3, index, phase, candidates before, after) of every step from the table
    columns and the rule above."""
    im = IndependentMoves(scenario)
    pl = scenario.placements
    c = list(start)
    phases = [p for p, n in schedule for _ in range(n)]
    out = []
    for k, mv in enumerate(moves):
        before = c
        c = [im.move(m, c[m], mv[m]) for m in range(3)]
        i = pl.encode(c)
        t = tables[phases[k]]
        out.append((t["reward"][i], (t["m1"][i], t["m2"][i], t["m3"][i]), i, phases[k], before, c))
    return out


def rust_replay(scenario, tables, start, moves, schedule):
    """The Rust Env driven as skyhaul train's loop drives it: place, set_phase, step."""
    env = _RustEnv(scenario, tables)
    env.place(list(start))
    out, k = [], 0
    for phase, n in schedule:
        env.set_phase(phase)
        for _ in range(n):
            i, r, m = env.step([int(x) for x in moves[k]])
            out.append((r, m, i, phase, env.agent_state(0), env.agent_state(1), env.agent_state(2), env.joint_state()))
            k += 1
    return out


def eq10(m, agent):
    return (m[agent] + sum(m[c] for c in range(3) if c != agent)) / 3


def difference(tables, pl, step, agent):
    """R of the placement reached minus R of the one where `agent` had stayed: the others'
    candidates after the step, the agent's before it (each UAV moves on its own grid)."""
    r, _, _, phase, before, after = step
    held = list(after)
    held[agent] = before[agent]
    return r - tables[phase]["reward"][pl.encode(held)]


def expected_agent_rewards(tables, pl, step, source, exchange):
    r, m = step[0], step[1]
    if source == "global":
        return [r] * 3
    if source == "difference":
        return [difference(tables, pl, step, a) for a in range(3)]
    return [eq10(m, a) for a in range(3)] if exchange else list(m)


def expected_joint_reward(step, source):
    """CRL's reward: the mean of M1..M3 under eq. 10, else R."""
    return pytest.approx(sum(step[1]) / 3, rel=1e-14, abs=0) if source == "eq10" else step[0]


def independent_states(scenario, index):
    """The observations read from the scenario's candidates: every UAV's (x, y, z) normalised
    over the box of all UAVs' candidates; an agent's own (x, y, z) and the others' (x, y)."""
    pl = scenario.placements
    every = np.vstack([pl.candidates(u) for u in (1, 2, 3)])
    lo, span = every.min(axis=0), every.max(axis=0) - every.min(axis=0)
    pos = (pl.positions(index) - lo) / np.where(span > 0, span, 1.0) * (span > 0)
    agents = [list(pos[a]) + [v for c in range(3) if c != a for v in pos[c][:2]] for a in range(3)]
    return agents, list(pos.ravel())


# (reward, exchange) → the source and exchange they mean.
REWARD_OPTIONS = [
    (("global", None), ("global", True)),
    (("eq10", None), ("eq10", True)),
    (("eq10", False), ("eq10", False)),
    (("difference", None), ("difference", True)),
    (("local", None), ("eq10", True)),
    (("own", None), ("eq10", False)),
]


def test_replay_through_every_python_env_equals_the_rust_env_reward_for_reward(small, small_tables):
    start = (3, 6, 1)
    n = sum(s for _, s in SCHEDULE)
    moves = moves_sequence(n)
    rust = rust_replay(small, small_tables, start, moves, SCHEDULE)
    indep = expected_rewards(small, small_tables, start, moves, SCHEDULE)
    assert [r[:4] for r in rust] == [tuple(x[:4]) for x in indep]
    # The moves visit blocked corners and the grid's edges: some coordinates were kept.
    assert len({r[2] for r in rust}) > 5
    for r in rust:
        agents, joint = independent_states(small, r[2])
        assert [r[4], r[5], r[6]] == agents and r[7] == joint
    pl = small.placements
    # Some UAV's move changed R and some UAV could not move: the difference reward is 0 for
    # some agents and steps, not for all.
    diffs = [difference(small_tables, pl, x, a) for x in indep for a in range(3)]
    assert any(d == 0 for d in diffs) and any(d != 0 for d in diffs)

    opts = dict(scenario=small, tables=small_tables, schedule=SCHEDULE, start=start)
    for (reward, exchange), (source, ex) in REWARD_OPTIONS:
        kw = dict(opts, reward=reward, exchange=exchange)
        single = envs.PlacementEnv(**kw)
        single.reset(seed=0)
        par = envs.parallel_env(**kw)
        par.reset(seed=0)
        vec = envs.VectorPlacementEnv(num_envs=4, **kw)
        vec.reset(seed=0)
        for k, mv in enumerate(moves):
            r_g, m, index, phase, s0, s1, s2, joint = rust[k]
            per_agent = expected_agent_rewards(small_tables, pl, indep[k], source, ex)
            joint_reward = expected_joint_reward(indep[k], source)

            o, r, term, trunc, info = single.step(mv)
            assert r == joint_reward, (reward, exchange, k)
            assert o.tolist() == joint
            assert (info["placement"], info["phase"], info["reward_global"]) == (index, phase, r_g)
            assert info["local_metrics"] == m
            assert info["ratio_to_opt"] == r_g / small_tables[phase].opt["reward"]
            assert (term, trunc) == (False, k == n - 1)

            po, pr, pterm, ptrunc, pinfo = par.step({a: int(x) for a, x in zip(envs.AGENTS, mv)})
            assert [pr[a] for a in envs.AGENTS] == per_agent, (reward, exchange, k)
            assert [po[a].tolist() for a in envs.AGENTS] == [s0, s1, s2]
            assert all(pinfo[a]["placement"] == index for a in envs.AGENTS)
            assert all(ptrunc[a] == (k == n - 1) for a in envs.AGENTS)

            vo, vr, vterm, vtrunc, vinfo = vec.step(np.tile(mv, (4, 1)))
            assert vr.tolist() == [joint_reward] * 4
            assert vo.tolist() == [joint] * 4
            assert vinfo["placement"].tolist() == [index] * 4
            assert vtrunc.tolist() == [k == n - 1] * 4 and not vterm.any()
        assert par.agents == []
        # Next-step autoreset: the vector env starts over, reward 0.
        vo, vr, _, vtrunc, vinfo = vec.step(np.zeros((4, 3), dtype=np.int64))
        assert vr.tolist() == [0.0] * 4 and not vtrunc.any()
        assert vinfo["placement"].tolist() == [small.placements.encode(list(start))] * 4
        with pytest.raises(ValueError, match="reset"):
            single.step([13, 13, 13])


def test_reward_options_are_the_scenarios_sources_and_contradictions_are_refused(small, small_tables):
    assert envs.REWARD_SOURCES == ("eq10", "global", "difference")
    opts = dict(scenario=small, tables=small_tables, schedule=[0], episode_length=3)
    for bad, msg in [
        (dict(reward="best"), "expected one of 'eq10', 'global', 'difference', 'local', 'own'"),
        (dict(reward="own", exchange=True), "contradicts"),
        (dict(reward="local", exchange=False), "contradicts"),
        (dict(reward="eq10", exchange="yes"), "exchange 'yes'"),
    ]:
        with pytest.raises(ValueError, match=msg):
            envs.parallel_env(**opts, **bad)
    with pytest.raises(ValueError, match="the scenario's \\[agents\\] reward"):
        skyhaul._skyhaul._Episodes(small, small_tables, [(0, 3)], None, 1, 0, "local", True, False)


def test_the_paper_schedule_is_the_one_skyhaul_train_runs(small, skyhaul_bin, tmp_path):
    # The curves list one row per iteration; every iteration is steps_per_iteration steps.
    agents = "[agents]\ntrain_iterations = 5\nvalidation_iterations = 3\nsteps_per_iteration = 2\n"
    s = skyhaul.Scenario.from_toml(SMALL + agents)
    assert skyhaul.paper_schedule(s) == [(0, 10), (1, 6)]
    (tmp_path / "s.toml").write_text(SMALL + agents)
    for args in (["table", "--scenario", "s.toml", "--all-phases", "--backend", "cpu", "--out", "tables"],
                 ["train", "--scenario", "s.toml", "--tables", "tables", "--method", "decrl-ae-vas", "--seeds", "1",
                  "--out", "train"]):
        r = run_cli(skyhaul_bin, args, tmp_path)
        assert r.returncode == 0, r.stderr
    with open(tmp_path / "train" / "decrl-ae-vas-curves.csv") as f:
        rows = list(csv.DictReader(f))
    per_phase = collections.Counter(int(r["phase"]) for r in rows)
    assert [(p, per_phase[p] * 2) for p in sorted(per_phase)] == skyhaul.paper_schedule(s)
    tables = [skyhaul.read_table(tmp_path / "tables", p, s) for p in range(2)]
    e = envs.PlacementEnv(scenario=s, tables=tables)
    assert e.schedule == skyhaul.paper_schedule(s)
    assert e.reset(seed=0) and e._core.episode_steps == 16
    short = envs.PlacementEnv(scenario=s, tables=tables, schedule=[1, (0, 4)], episode_length=9)
    assert short.schedule == [(1, 9), (0, 4)]
    assert envs.PlacementEnv(scenario=s, tables=tables, episode_length=4).schedule == [(0, 4), (1, 4)]
    assert envs.PlacementEnv(scenario=s, tables=tables, schedule=[1]).schedule == [(1, 6)]


def test_random_starts_follow_the_seed(small, small_tables):
    e = envs.PlacementEnv(scenario=small, tables=small_tables, schedule=[0], episode_length=5)
    starts = {e.reset(seed=s)[1]["placement"] for s in range(20)}
    assert len(starts) > 10
    assert e.reset(seed=3)[1] == e.reset(seed=3)[1]
    v = envs.VectorPlacementEnv(num_envs=3, scenario=small, tables=small_tables, schedule=[0], episode_length=5)
    _, info = v.reset(seed=10)
    assert info["placement"].tolist() == [e.reset(seed=10 + i)[1]["placement"] for i in range(3)]


def test_gymnasium_check_env_passes(small, small_tables):
    for observe_phase in (False, True):
        e = envs.PlacementEnv(
            scenario=small, tables=small_tables, schedule=[0, 1], episode_length=20, observe_phase=observe_phase, render_mode="rgb_array"
        )
        check_env(e, skip_render_check=False)


def test_gymnasium_check_env_passes_on_the_paper_scenario():
    check_env(envs.PlacementEnv(schedule=[0], episode_length=50, reward="local"))


def test_pettingzoo_parallel_api_and_seed_tests_pass(small, small_tables):
    parallel_api_test(envs.parallel_env(scenario=small, tables=small_tables, schedule=[0, 1], episode_length=30), num_cycles=200)
    parallel_api_test(envs.parallel_env(scenario=small, tables=small_tables, schedule=[0], episode_length=30, observe_phase=True), num_cycles=50)
    opts = dict(scenario=small, tables=small_tables, schedule=[0, 1], episode_length=30)
    parallel_seed_test(lambda: envs.parallel_env(**opts), num_cycles=100)
    seed_test(lambda: envs.aec_env(**opts), num_cycles=100)


def test_render_draws_the_map_with_the_uavs(small, small_tables):
    e = envs.PlacementEnv(scenario=small, tables=small_tables, schedule=[0], episode_length=5, render_mode="rgb_array")
    e.reset(seed=1)
    img = e.render()
    assert img.dtype == np.uint8 and img.ndim == 3 and img.shape[2] == 3
    # Not blank: white background, drawn marks in the UAV colours (UAV1 blue 31,119,180).
    assert (img == 255).all(axis=2).mean() > 0.3
    assert ((img == [31, 119, 180]).all(axis=2)).sum() > 50
    e2 = envs.PlacementEnv(scenario=small, tables=small_tables, schedule=[0], episode_length=5)
    assert e2.render() is None


def test_tables_from_a_folder_or_another_scenario(small, cli_small_tables, small_tables):
    e = envs.PlacementEnv(scenario=small, tables=cli_small_tables, schedule=[0, 1], episode_length=3, start=0)
    o, info = e.reset(seed=0)
    assert info["placement"] == 0
    other = skyhaul.Scenario.from_toml(small.to_toml().replace("seed = 11", "seed = 12"))
    with pytest.raises(ValueError, match=other.hash[:12]):
        envs.PlacementEnv(scenario=other, tables=small_tables, schedule=[0])
    with pytest.raises(ValueError, match="different scenario"):
        envs.PlacementEnv(scenario=other, tables=cli_small_tables, schedule=[0])
    with pytest.raises(ValueError, match="the schedule needs phases 0..=1"):
        envs.PlacementEnv(scenario=small, tables=small_tables[:1], schedule=[1])
    with pytest.raises(ValueError, match="holds phase 1"):
        envs.PlacementEnv(scenario=small, tables=small_tables[::-1], schedule=[1])
