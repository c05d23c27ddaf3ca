"""Type stubs of the compiled module (python/src/*.rs). Units: positions [m]; drop rates
[fraction]; throughputs and backhaul rates [Mbps]; rewards [-]."""

import os
from typing import Any, Dict, List, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

CONSTANTS: Dict[str, Any]  # "uavs", "moves" (int), "reward_sources" (list of str)

def version() -> str: ...
def agent_reward(local: Tuple[float, float, float], agent: int, neighbours: List[int]) -> float:
    """Eq. 10 of agent ``agent`` (0-based) with ``neighbours`` (0-based)."""
def move_vector(a: int) -> Tuple[int, int, int]:
    """The grid step (dx, dy, dz) of move ``a`` (0-26)."""

class Placements:
    """Each UAV's candidates (x slowest, z fastest; a point list in its order) and the
    placement index (UAV1 slowest), for the scenario's K UAVs."""
    @property
    def count(self) -> int: ...
    @property
    def counts(self) -> Tuple[int, ...]:
        """Candidates of each of the K UAVs, UAV1 first."""
    def __len__(self) -> int: ...
    def decode(self, index: int) -> Tuple[int, ...]:
        """K per-UAV candidate indices of a placement index (IndexError out of range)."""
    def encode(self, candidates: Sequence[int]) -> int:
        """Placement index of K per-UAV candidate indices (ValueError out of range)."""
    def positions(self, index: int) -> npt.NDArray[np.float64]:
        """(K, 3): row m is UAV m+1's (x, y, z) [m]."""
    def candidates(self, uav: int) -> npt.NDArray[np.float64]:
        """(n, 3): UAV ``uav``'s (1..K) candidate positions [m]."""

class Scenario:
    """A resolved, validated scenario."""
    @staticmethod
    def paper() -> "Scenario": ...
    @staticmethod
    def from_toml(source: Union[str, "os.PathLike[str]"]) -> "Scenario":
        """TOML text (holding a line break, ``=`` or ``[``), a path, or ``"paper"``.
        ValueError names the field and its valid range; FileNotFoundError / OSError for
        files."""
    def to_toml(self) -> str: ...
    @property
    def hash(self) -> str:
        """Model hash (hex SHA-256 of everything but ``name`` and ``[agents]``)."""
    @property
    def name(self) -> str: ...
    @property
    def phases(self) -> int: ...
    @property
    def placements(self) -> Placements: ...
    @property
    def agents(self) -> Dict[str, Any]:
        """The ``[agents]`` settings."""

class Table:
    """One phase's table: columns as read-only NumPy arrays, Opt, references, bounds."""
    @property
    def phase(self) -> int: ...
    @property
    def hash(self) -> str: ...
    @property
    def scenario_name(self) -> str: ...
    def __len__(self) -> int: ...
    @property
    def column_names(self) -> List[str]: ...
    @property
    def columns(self) -> Dict[str, npt.NDArray[Any]]:
        """name -> array in the CSV's order; ``index`` and ``donor_1..K`` int64, the rest
        float64."""
    def __getitem__(self, name: str) -> npt.NDArray[Any]: ...
    def __contains__(self, name: str) -> bool: ...
    @property
    def opt(self) -> Dict[str, Any]:
        """``index``, ``pos``, ``kpi``, ``reward``, ``m`` of the best row."""
    @property
    def references(self) -> Dict[str, Any]:
        """``seven_macro`` and ``six_macro`` reference KPIs."""
    @property
    def normalisation(self) -> Dict[str, Any]:
        """Eq. 9's min-max bounds: ``mc`` and ``region`` (``min``/``max`` each)."""
    @property
    def meta(self) -> Dict[str, Any]: ...
    def write(self, folder: Union[str, "os.PathLike[str]"]) -> None:
        """``phase{P}.csv`` and ``phase{P}.json`` as ``skyhaul table`` writes them."""
    def to_pandas(self) -> Any: ...
    def to_arrow(self) -> Any: ...

def build_table(scenario: Scenario, phase: int = 0, backend: str = "auto") -> Table:
    """Every placement of ``phase`` on ``backend`` (``"auto"``, ``"cpu"``, ``"gpu"``)."""
def read_table(folder: Union[str, "os.PathLike[str]"], phase: int, scenario: Scenario) -> Table:
    """The CLI's table with its checks (hash: ValueError naming both; missing:
    FileNotFoundError)."""
def evaluate(
    scenario: Scenario,
    phase: int,
    placements: Sequence[int],
    table: Optional[Table] = None,
    backend: str = "cpu",
) -> Dict[str, npt.NDArray[Any]]:
    """KPI columns of the given placements only, on ``backend`` (``"auto"``, ``"cpu"``,
    ``"gpu"``): those rows of ``build_table``'s table on that backend (with ``table``:
    reward and m1..m3 too, under its bounds)."""
def paper_schedule(scenario: Scenario) -> List[Tuple[int, int]]:
    """``skyhaul train``'s schedule: (phase, environment steps) of every phase, from the
    scenario's ``[agents]`` iterations × ``steps_per_iteration``."""

def build_shard(
    scenario: Scenario,
    phase: int,
    i: int,
    n: int,
    folder: Union[str, "os.PathLike[str]"],
    backend: str = "cpu",
) -> Dict[str, Any]:
    """Shard ``i`` of ``n`` of ``phase`` into ``folder``, as ``skyhaul table --shard i/n``
    writes it; returns the shard's JSON."""
def check_shard(
    scenario: Scenario, phase: int, i: int, n: int, folder: Union[str, "os.PathLike[str]"]
) -> Dict[str, Any]:
    """The shard's JSON if its files in ``folder`` pass merge's checks (scenario hash, phase,
    slice, rows length and SHA-256); else ValueError / FileNotFoundError."""
def merge_shards(
    shards: Union[str, "os.PathLike[str]", Sequence[Union[str, "os.PathLike[str]"]]],
    out: Union[str, "os.PathLike[str]"],
    format: str = "auto",
) -> List[Table]:
    """``skyhaul merge``: the shards (a folder, or shard JSONs and folders) merged into
    ``out``; the merged tables, read back with read_table's checks, in phase order."""

class _Episodes:
    def __init__(
        self,
        scenario: Scenario,
        tables: List[Table],
        schedule: List[Tuple[int, int]],
        start: Optional[List[int]],
        num_envs: int,
        seed: int,
        reward: str,
        exchange: bool,
        observe_phase: bool,
    ) -> None: ...
    num_envs: int
    episode_steps: int
    phases: int
    joint_dim: int
    agent_dim: int
    opt_rewards: List[float]
    def candidates(self, i: int) -> Tuple[int, int, int]: ...
    def state(self, i: int) -> npt.NDArray[np.float64]: ...
    def reset(self, i: int, seed: Optional[int] = None) -> Tuple[npt.NDArray[np.float64], Dict[str, Any]]: ...
    def step(self, action: Any) -> Tuple[npt.NDArray[np.float64], float, bool, bool, Dict[str, Any]]: ...
    def reset_agents(self, seed: Optional[int] = None) -> Tuple[npt.NDArray[np.float64], Dict[str, Any]]: ...
    def step_agents(
        self, moves: List[int]
    ) -> Tuple[npt.NDArray[np.float64], Tuple[float, float, float], bool, Dict[str, Any]]: ...
    def reset_all(self, seed: Optional[int] = None) -> Tuple[npt.NDArray[np.float64], Dict[str, Any]]: ...
    def step_all(self, actions: npt.NDArray[np.int64]) -> Tuple[Any, Any, Any, Any, Dict[str, Any]]: ...
    def render(self, i: int) -> npt.NDArray[np.uint8]: ...

class _RustEnv:
    """``skyhaul::agents::env::Env`` as ``skyhaul train`` drives it (for replay tests)."""
    def __init__(self, scenario: Scenario, tables: List[Table]) -> None: ...
    def place(self, candidates: Sequence[int]) -> Tuple[int, float, Tuple[float, float, float]]: ...
    def set_phase(self, phase: int) -> None: ...
    def step(self, moves: Sequence[int]) -> Tuple[int, float, Tuple[float, float, float]]: ...
    def candidates(self) -> Tuple[int, int, int]: ...
    def agent_state(self, m: int) -> List[float]: ...
    def joint_state(self) -> List[float]: ...
