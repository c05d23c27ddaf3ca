"""The paper's environment (SPEC.md 10) for Gymnasium and PettingZoo.

The dynamics are the Rust ``Env`` that ``skyhaul train`` trains against, stepped in Rust: three
UAVs each pick one of 27 moves (dx, dy, dz) in {-1, 0, 1}^3 of one grid step; a coordinate
whose step leaves the grid or lands on an excluded candidate keeps its value; a step is one
lookup in the phase's table. An episode runs through a phase schedule (by default the
paper's: the training phase 0, then each validation phase), the UAVs keeping their positions
across a phase switch; it is truncated after the schedule's last step.

- :class:`PlacementEnv`: ``gymnasium.Env``, the centralised view.
- :func:`parallel_env`: a PettingZoo ``ParallelEnv``, one agent per UAV.
- :class:`VectorPlacementEnv`: ``gymnasium.vector.VectorEnv``, N episodes stepped in one
  call into Rust.

Options shared by all three:

``scenario``
    a :class:`skyhaul.Scenario`, TOML text or a path (default: the paper scenario).
``tables``
    a folder that ``skyhaul table --all-phases`` wrote (read with the CLI's checks), a list
    of :class:`skyhaul.Table` for phases 0, 1, ... in order, or None: built in memory on the
    CPU (once per process and scenario).
``schedule``
    ``"paper"``: the schedule ``skyhaul train`` runs its learners through
    (:func:`skyhaul.paper_schedule`): phase 0 for ``train_iterations`` iterations, then each
    further phase for ``validation_iterations``, each iteration ``steps_per_iteration``
    environment steps (the scenario's ``[agents]``); or a list whose items are a phase
    (lasting ``episode_length`` steps) or a ``(phase, steps)`` pair.
``episode_length``
    steps of each bare phase of a list schedule (default: ``validation_iterations`` ×
    ``steps_per_iteration``); with ``"paper"`` it replaces every phase's steps.
``start``
    ``"random"`` (uniform per UAV, from the seeded stream), a placement index, or three
    per-UAV candidate indices.
``reward``
    what each agent learns from, the sources of the scenario's ``[agents] reward``:
    ``"eq10"``: eq. 10 (with ``exchange``, every other UAV a registered neighbour: what DecRL
    learns from; without, the agent's own M_m: IRL); ``"global"``: R (eq. 9);
    ``"difference"``: R minus R of the placement where that UAV had stayed and the others
    moved as they did. ``"local"`` is ``"eq10"`` with exchange, ``"own"`` ``"eq10"``
    without. The rewards are the Rust learners' (``rewards::step_rewards``). The
    centralised views get CRL's: the mean of M1..M3 under ``"eq10"``, else R.
``exchange``
    whether the agents exchange their metrics (DecRL, CRL: True; IRL: False); it changes
    only ``"eq10"``. Default: True, False for ``"own"``.
``observe_phase``
    append the phase index to each observation.
``render_mode``
    ``"rgb_array"``: ``render()`` draws the scenario map with the UAVs where they stand.

Observations are positions in the common frame of the Rust environment: every coordinate
normalised to [0, 1] over the box of all UAVs' candidates. ``info`` holds the placement
index, per-UAV candidates, phase, step, the global reward R, M1..M3, Opt's reward and the
ratio of R to it, and the placement's MC-user KPIs (drop rates [fraction], 5th/50th
percentile throughputs [Mbps]) and all-user means [Mbps].
"""

from __future__ import annotations

import os
from typing import Any, Dict, List, Optional, Sequence, Tuple, Union

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from pettingzoo import ParallelEnv

from . import _skyhaul
from ._skyhaul import Scenario, Table, build_table, read_table

__all__ = [
    "PlacementEnv",
    "VectorPlacementEnv",
    "SkyhaulParallelEnv",
    "parallel_env",
    "aec_env",
    "AGENTS",
    "MOVES",
    "REWARD_SOURCES",
]

#: The agents of the multi-agent view, one per UAV.
AGENTS = ("uav1", "uav2", "uav3")
#: Moves per UAV.
MOVES = int(_skyhaul.CONSTANTS["moves"])

_TABLE_CACHE: Dict[Tuple[str, int], Table] = {}


def _scenario(s: Any) -> Scenario:
    if s is None:
        return Scenario.paper()
    if isinstance(s, Scenario):
        return s
    return Scenario.from_toml(s)


def _schedule(s: Scenario, schedule: Any, episode_length: Optional[int]) -> List[Tuple[int, int]]:
    if episode_length is not None:
        episode_length = _positive_int(episode_length, "episode_length")
    a = s.agents
    if isinstance(schedule, str):
        if schedule != "paper":
            raise ValueError(f'schedule {schedule!r}: expected "paper" or a list of phases / (phase, steps) pairs')
        out = [tuple(e) for e in _skyhaul.paper_schedule(s)]
        if episode_length is not None:
            out = [(p, episode_length) for p, _ in out]
        return out
    spi = int(a["steps_per_iteration"])
    default = episode_length if episode_length is not None else int(a["validation_iterations"]) * spi
    try:
        items = list(schedule)
    except TypeError:
        raise ValueError(f"schedule {schedule!r}: expected \"paper\" or a list of phases / (phase, steps) pairs") from None
    if not items:
        raise ValueError("schedule: the list is empty; give at least one phase")
    out = []
    for i, item in enumerate(items):
        if isinstance(item, (tuple, list)):
            if len(item) != 2:
                raise ValueError(f"schedule entry {i} {item!r}: expected a phase or a (phase, steps) pair")
            p, n = _index(item[0], f"schedule entry {i} phase"), _positive_int(item[1], f"schedule entry {i} steps")
        else:
            p, n = _index(item, f"schedule entry {i} phase"), default
        if p >= s.phases:
            raise ValueError(f"schedule entry {i}: phase {p} does not exist: the scenario has phases 0..={s.phases - 1}")
        out.append((p, n))
    return out


#: The sources of ``[agents] reward``, as the scenario spells them.
REWARD_SOURCES = tuple(_skyhaul.CONSTANTS["reward_sources"])
#: Spellings of eq. 10 with and without the agents' exchange of metrics.
_EQ10_ALIASES = {"local": True, "own": False}


def _reward(reward: Any, exchange: Optional[bool]) -> Tuple[str, bool]:
    """(``[agents] reward`` source, exchange) of the ``reward`` and ``exchange`` options."""
    if exchange is not None and not isinstance(exchange, (bool, np.bool_)):
        raise ValueError(f"exchange {exchange!r}: expected True, False or None")
    if isinstance(reward, str) and reward in _EQ10_ALIASES:
        implied = _EQ10_ALIASES[reward]
        if exchange is not None and bool(exchange) != implied:
            raise ValueError(f"reward {reward!r} is eq10 with exchange={implied}; exchange={exchange} contradicts it")
        return "eq10", implied
    if not isinstance(reward, str) or reward not in REWARD_SOURCES:
        names = ", ".join(repr(r) for r in REWARD_SOURCES + tuple(_EQ10_ALIASES))
        raise ValueError(f"reward {reward!r}: expected one of {names}")
    return reward, True if exchange is None else bool(exchange)


def _index(v: Any, what: str) -> int:
    if isinstance(v, bool) or not isinstance(v, (int, np.integer)):
        raise ValueError(f"{what}: {v!r} is not an integer")
    if v < 0:
        raise ValueError(f"{what}: {v} is out of range; valid: integer ≥ 0")
    return int(v)


def _positive_int(v: Any, what: str) -> int:
    i = _index(v, what)
    if i < 1:
        raise ValueError(f"{what}: {v} is out of range; valid: integer ≥ 1")
    return i


def _tables(s: Scenario, tables: Any, last_phase: int) -> List[Table]:
    if tables is None:
        out = []
        for p in range(last_phase + 1):
            key = (s.hash, p)
            if key not in _TABLE_CACHE:
                _TABLE_CACHE[key] = build_table(s, p, backend="cpu")
            out.append(_TABLE_CACHE[key])
        return out
    if isinstance(tables, (str, os.PathLike)):
        return [read_table(tables, p, s) for p in range(last_phase + 1)]
    tables = list(tables)
    if len(tables) < last_phase + 1:
        raise ValueError(f"tables: {len(tables)} given, the schedule needs phases 0..={last_phase}")
    for p, t in enumerate(tables):
        if not isinstance(t, Table):
            raise ValueError(f"tables[{p}]: a skyhaul.Table expected, not {type(t).__name__}")
        if t.hash != s.hash:
            raise ValueError(
                f"tables[{p}] was made from another scenario (hash {t.hash[:12]}, this scenario has {s.hash[:12]}); "
                "rebuild it with skyhaul.build_table for this scenario"
            )
        if t.phase != p:
            raise ValueError(f"tables[{p}] holds phase {t.phase}; pass the tables of phases 0, 1, ... in order")
    return tables


def _start(s: Scenario, start: Any) -> Optional[List[int]]:
    if isinstance(start, str):
        if start != "random":
            raise ValueError(f'start {start!r}: expected "random", a placement index or 3 candidate indices')
        return None
    if isinstance(start, (int, np.integer)) and not isinstance(start, bool):
        return list(s.placements.decode(int(start)))
    try:
        c = [int(x) if isinstance(x, (int, np.integer)) and not isinstance(x, bool) else x for x in start]
    except TypeError:
        raise ValueError(f'start {start!r}: expected "random", a placement index or 3 candidate indices') from None
    if len(c) != 3 or not all(isinstance(x, int) for x in c):
        raise ValueError(f"start {start!r}: expected 3 integer candidate indices")
    s.placements.encode(c)  # raises ValueError naming the UAV out of range
    return c


class _Setup:
    """The options resolved and the Rust episodes made (shared by the three views)."""

    def __init__(
        self,
        scenario: Any,
        tables: Any,
        schedule: Any,
        episode_length: Optional[int],
        start: Any,
        reward: str,
        exchange: Optional[bool],
        observe_phase: bool,
        render_mode: Optional[str],
        num_envs: int,
    ) -> None:
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f'render_mode {render_mode!r}: expected None or "rgb_array"')
        self.reward, self.exchange = _reward(reward, exchange)
        self.scenario = _scenario(scenario)
        self.schedule = _schedule(self.scenario, schedule, episode_length)
        last = max(p for p, _ in self.schedule)
        self.tables = _tables(self.scenario, tables, last)
        self.start = _start(self.scenario, start)
        self.observe_phase = bool(observe_phase)
        self.render_mode = render_mode
        self.core = _skyhaul._Episodes(
            self.scenario,
            self.tables,
            self.schedule,
            self.start,
            num_envs,
            0,
            self.reward,
            self.exchange,
            self.observe_phase,
        )

    def box(self, dim: int) -> spaces.Box:
        low = np.zeros(dim, dtype=np.float64)
        high = np.ones(dim, dtype=np.float64)
        if self.observe_phase:
            high[-1] = float(self.core.phases - 1)
        return spaces.Box(low=low, high=high, dtype=np.float64)


def _check_options(options: Optional[dict]) -> None:
    """``reset``'s ``options``: other keys are ignored, as Gymnasium and PettingZoo expect of
    an environment, but ``start``, which a user may take for the constructor's, is refused
    rather than silently ignored."""
    if options is None:
        return
    if not isinstance(options, dict):
        raise TypeError(f"options: {type(options).__name__}, expected a dict or None")
    if "start" in options:
        raise ValueError(
            f"options: start = {options['start']!r} is not read by reset: the start placement is "
            "the constructor's `start=` (a placement index, candidate indices or \"random\")"
        )


def _seed_of(seed: Optional[int], rng: np.random.Generator) -> int:
    if seed is None:
        return int(rng.integers(0, 2**63 - 1))
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"seed {seed!r}: expected an integer ≥ 0 or None")
    return int(seed) % 2**64


class PlacementEnv(gym.Env):
    """The centralised view: one action moves all three UAVs.

    Action: ``MultiDiscrete([27, 27, 27])``, one move per UAV (move a is
    ``skyhaul.move_vector(a)``). Observation: ``Box(0, 1, (9,))`` float64, each UAV's
    normalised (x, y, z) (10 values with ``observe_phase``). Reward: CRL's, R (eq. 9) with
    ``reward="global"`` or ``"difference"``, the mean of M1..M3 with ``"eq10"``. Never
    terminated; truncated after the schedule's last step. Options: see the module.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 4}

    def __init__(
        self,
        scenario: Any = None,
        tables: Any = None,
        schedule: Any = "paper",
        episode_length: Optional[int] = None,
        start: Any = "random",
        reward: str = "global",
        exchange: Optional[bool] = None,
        observe_phase: bool = False,
        render_mode: Optional[str] = None,
    ) -> None:
        self._setup = _Setup(scenario, tables, schedule, episode_length, start, reward, exchange, observe_phase, render_mode, 1)
        self._core = self._setup.core
        self.scenario = self._setup.scenario
        self.schedule = self._setup.schedule
        self.render_mode = render_mode
        self.action_space = spaces.MultiDiscrete([MOVES, MOVES, MOVES])
        self.observation_space = self._setup.box(self._core.joint_dim)
        self._ready = False

    def reset(self, *, seed: Optional[int] = None, options: Optional[dict] = None):
        _check_options(options)
        if seed is not None:
            _seed_of(seed, self.np_random)  # a ValueError for a seed Gymnasium would refuse
        super().reset(seed=seed)
        s = None if (seed is None and self._ready) else _seed_of(seed, self.np_random)
        self._ready = True
        return self._core.reset(0, s)

    def step(self, action):
        if not self._ready:
            raise RuntimeError("call reset() before step()")
        return self._core.step(action)

    def render(self):
        if self.render_mode == "rgb_array":
            return self._core.render(0)
        return None

    @property
    def opt_rewards(self) -> List[float]:
        """Opt's reward of each phase table."""
        return self._core.opt_rewards


class SkyhaulParallelEnv(ParallelEnv):
    """The decentralised view as a PettingZoo ``ParallelEnv`` (made by :func:`parallel_env`).

    Agents ``uav1..uav3``, each ``Discrete(27)``. Agent m's observation is what the paper's
    DecRL agent sees (Algorithm 3): its own normalised (x, y, z) and the other UAVs'
    normalised (x, y), 7 float64 values (8 with ``observe_phase``). Its reward: eq. 10 with
    every other UAV a registered neighbour (``reward="eq10"``, the default; with
    ``exchange=False`` or ``"own"`` its own M_m), R (``"global"``) or the difference reward
    (``"difference"``). ``state()`` is the joint observation of :class:`PlacementEnv`.
    """

    metadata = {"render_modes": ["rgb_array"], "name": "skyhaul_placement_v0", "is_parallelizable": True, "render_fps": 4}

    def __init__(
        self,
        scenario: Any = None,
        tables: Any = None,
        schedule: Any = "paper",
        episode_length: Optional[int] = None,
        start: Any = "random",
        reward: str = "eq10",
        exchange: Optional[bool] = None,
        observe_phase: bool = False,
        render_mode: Optional[str] = None,
    ) -> None:
        self._setup = _Setup(scenario, tables, schedule, episode_length, start, reward, exchange, observe_phase, render_mode, 1)
        self._core = self._setup.core
        self.scenario = self._setup.scenario
        self.schedule = self._setup.schedule
        self.render_mode = render_mode
        self.possible_agents = list(AGENTS)
        self.agents: List[str] = []
        obs = self._setup.box(self._core.agent_dim)
        self.observation_spaces = {a: obs for a in AGENTS}
        self.action_spaces = {a: spaces.Discrete(MOVES) for a in AGENTS}
        self.state_space = self._setup.box(self._core.joint_dim)
        self._np_random = np.random.default_rng()
        self._seeded = False

    def observation_space(self, agent: str) -> spaces.Space:
        return self.observation_spaces[agent]

    def action_space(self, agent: str) -> spaces.Space:
        return self.action_spaces[agent]

    @property
    def num_agents(self) -> int:
        return len(self.agents)

    @property
    def max_num_agents(self) -> int:
        return len(self.possible_agents)

    @property
    def unwrapped(self) -> "SkyhaulParallelEnv":
        return self

    def reset(self, seed: Optional[int] = None, options: Optional[dict] = None):
        _check_options(options)
        if seed is not None:
            self._np_random = np.random.default_rng(_seed_of(seed, np.random.default_rng()))
        s = None if (seed is None and self._seeded) else _seed_of(seed, self._np_random)
        self._seeded = True
        obs, info = self._core.reset_agents(s)
        self.agents = list(AGENTS)
        return self._split(obs, info)

    def step(self, actions: Dict[str, Any]):
        if not self.agents:
            raise RuntimeError("the episode is over (or never began): call reset() first")
        missing = [a for a in self.agents if a not in actions]
        if missing:
            raise ValueError(f"actions: no action for {', '.join(missing)}; one per agent of {AGENTS} expected")
        moves = [actions[a] for a in AGENTS]
        for a, m in zip(AGENTS, moves):
            if isinstance(m, (bool, np.bool_)) or not isinstance(m, (int, np.integer)):
                if isinstance(m, np.ndarray) and m.shape == () and m.dtype.kind in "iu":
                    continue
                raise ValueError(f"actions[{a!r}]: {m!r} is not an integer move in 0..=26")
        obs, rewards, truncated, info = self._core.step_agents([int(m) for m in moves])
        o, infos = self._split(obs, info)
        r = dict(zip(AGENTS, rewards))
        term = {a: False for a in AGENTS}
        trunc = {a: truncated for a in AGENTS}
        if truncated:
            self.agents = []
        return o, r, term, trunc, infos

    def _split(self, obs: np.ndarray, info: dict):
        o = {a: obs[m] for m, a in enumerate(AGENTS)}
        cand = info["candidates"]
        infos = {a: dict(info, candidate=cand[m]) for m, a in enumerate(AGENTS)}
        return o, infos

    def state(self) -> np.ndarray:
        """The joint observation: every UAV's normalised (x, y, z) (and the phase)."""
        return self._core.state(0)

    def render(self):
        if self.render_mode == "rgb_array":
            return self._core.render(0)
        return None

    def close(self) -> None:
        pass

    @property
    def opt_rewards(self) -> List[float]:
        """Opt's reward of each phase table."""
        return self._core.opt_rewards


def parallel_env(**kwargs: Any) -> SkyhaulParallelEnv:
    """The PettingZoo ``ParallelEnv`` of the paper's decentralised agents; keyword options as
    :class:`SkyhaulParallelEnv` (the module's)."""
    return SkyhaulParallelEnv(**kwargs)


def aec_env(**kwargs: Any):
    """:func:`parallel_env` as a PettingZoo AEC environment (agents move one after another in
    the API, the UAVs together in the environment: PettingZoo's ``parallel_to_aec``)."""
    from pettingzoo.utils.conversions import parallel_to_aec

    return parallel_to_aec(parallel_env(**kwargs))


def _autoreset_metadata() -> dict:
    mode = getattr(gym.vector, "AutoresetMode", None)
    md: Dict[str, Any] = {"render_modes": ["rgb_array"], "render_fps": 4}
    if mode is not None:
        md["autoreset_mode"] = mode.NEXT_STEP
    return md


class VectorPlacementEnv(gym.vector.VectorEnv):
    """``num_envs`` :class:`PlacementEnv` episodes stepped together in one call into Rust
    (Gymnasium's vector API, next-step autoreset: the step after an episode's last one
    resets it, with reward 0 and its actions ignored). ``info`` holds arrays:
    ``placement``, ``phase``, ``reward_global``, ``ratio_to_opt`` (and their ``_`` masks).
    ``reset(seed=s)`` seeds episode i with ``s + i``."""

    metadata = _autoreset_metadata()

    def __init__(
        self,
        num_envs: int = 1,
        scenario: Any = None,
        tables: Any = None,
        schedule: Any = "paper",
        episode_length: Optional[int] = None,
        start: Any = "random",
        reward: str = "global",
        exchange: Optional[bool] = None,
        observe_phase: bool = False,
        render_mode: Optional[str] = None,
    ) -> None:
        n = _positive_int(num_envs, "num_envs")
        self._setup = _Setup(scenario, tables, schedule, episode_length, start, reward, exchange, observe_phase, render_mode, n)
        self._core = self._setup.core
        self.scenario = self._setup.scenario
        self.schedule = self._setup.schedule
        self.num_envs = n
        self.render_mode = render_mode
        self.single_action_space = spaces.MultiDiscrete([MOVES, MOVES, MOVES])
        self.action_space = spaces.MultiDiscrete(np.full((n, 3), MOVES))
        self.single_observation_space = self._setup.box(self._core.joint_dim)
        self.observation_space = gym.vector.utils.batch_space(self.single_observation_space, n)
        self._ready = False
        self._np_random_v = np.random.default_rng()

    def reset(self, *, seed: Optional[int] = None, options: Optional[dict] = None):
        _check_options(options)
        if seed is not None:
            self._np_random_v = np.random.default_rng(_seed_of(seed, np.random.default_rng()))
        s = None if (seed is None and self._ready) else _seed_of(seed, self._np_random_v)
        self._ready = True
        return self._core.reset_all(s)

    def step(self, actions):
        if not self._ready:
            raise RuntimeError("call reset() before step()")
        a = np.asarray(actions)
        if a.dtype.kind not in "iu":
            raise ValueError(f"actions: dtype {a.dtype}, integer moves in 0..=26 expected")
        if a.dtype != np.int64:
            a = a.astype(np.int64)
        return self._core.step_all(a)

    def render(self):
        if self.render_mode == "rgb_array":
            return tuple(self._core.render(i) for i in range(self.num_envs))
        return None

    def close_extras(self, **kwargs: Any) -> None:
        pass

    @property
    def opt_rewards(self) -> List[float]:
        """Opt's reward of each phase table."""
        return self._core.opt_rewards
