"""skyhaul from Python: the scenarios, the reward tables as NumPy arrays, and the paper's
environments (Gymnasium, PettingZoo) over skyhaul's Rust core.

Everything is computed by the Rust library the ``skyhaul`` command line is built on: a table
built here is the CLI's to the last bit, and the environments step the Rust ``Env`` that
``skyhaul train`` trains against. See docs/PYTHON.md.

Units: positions [m]; drop rates [fraction of MC users]; throughputs and backhaul rates
[Mbps]; rewards [-] (eq. 9 and the local metrics M1..M3, each in [0, 1]).
"""

from __future__ import annotations

from ._skyhaul import (
    CONSTANTS,
    Placements,
    Scenario,
    Table,
    agent_reward,
    build_shard,
    build_table,
    check_shard,
    evaluate,
    merge_shards,
    move_vector,
    paper_schedule,
    read_table,
    version,
)

__version__ = version()

__all__ = [
    "CONSTANTS",
    "Placements",
    "Scenario",
    "Table",
    "agent_reward",
    "build_shard",
    "build_table",
    "check_shard",
    "evaluate",
    "merge_shards",
    "move_vector",
    "paper_schedule",
    "read_table",
    "__version__",
]
