"""Tables on a Ray cluster: shards x phases (x user-drop seeds) as Ray tasks, then merged.

Each task evaluates one shard of one phase with ``skyhaul.build_shard`` (the Rust core
``skyhaul table --shard i/N`` runs) and writes it into the output folder; the driver then
merges each seed's shards with ``skyhaul.merge_shards`` (``skyhaul merge``), which gives the
table a single run gives, bit for bit. The output folder must be one every node sees (a
shared file system): tasks write their shards there and the driver reads them back.

Layout of ``out``: ``shards/`` and ``tables/`` for the scenario as given; with ``seeds``,
``seed{S}/shards/`` and ``seed{S}/tables/`` for each seed S (the scenario with ``seed = S``:
another user drop).

Resuming: before submitting a shard the driver runs ``skyhaul.check_shard`` on the files
already there (the JSON names this scenario's hash, phase and slice, and the rows file has
the length and SHA-256 the JSON records; the JSON is written after the rows, so a shard cut
off mid-write fails); a shard that passes is not recomputed, any other is computed again.

Ray is optional (``pip install ray``); the rest of the package does not import it.

CLI: ``python -m skyhaul.distributed --scenario FILE|paper --shards N --out DIR
[--phases 0,1] [--seeds 1,2,3] [--address ADDR] [--backend cpu]``.
"""

from __future__ import annotations

import argparse
import os
import re
import sys
from pathlib import Path
from typing import Dict, List, Optional, Sequence, Tuple, Union

import skyhaul

PathLike = Union[str, "os.PathLike[str]"]

RAY_MISSING = (
    "skyhaul.distributed runs on Ray, which is not installed: `pip install ray` "
    "(the tests use ray==2.49.2)"
)


def _ray():
    try:
        import ray  # noqa: PLC0415 (optional dependency)
    except ImportError as e:
        raise ImportError(RAY_MISSING) from e
    return ray


def with_seed(scenario: skyhaul.Scenario, seed: int) -> skyhaul.Scenario:
    """A copy of ``scenario`` whose user drop uses ``seed``."""
    if not isinstance(seed, int) or isinstance(seed, bool) or seed < 0 or seed >= 2**64:
        raise ValueError(f"seed {seed!r}: expected an integer in 0..=18446744073709551615")
    text = scenario.to_toml()
    # `seed` is a top-level key: replace it before the first table header.
    head, sep, rest = text.partition("\n[")
    head, count = re.subn(r"(?m)^seed\s*=\s*[^\n#]*", f"seed = {seed} ", head, count=1)
    if count != 1:
        head = f"seed = {seed}\n" + head
    return skyhaul.Scenario.from_toml(head + sep + rest)


def _shard_task(toml: str, expected_hash: str, phase: int, i: int, n: int, folder: str, backend: str):
    import skyhaul as sk  # noqa: PLC0415 (runs in a Ray worker)

    s = sk.Scenario.from_toml(toml)
    if s.hash != expected_hash:
        raise RuntimeError(
            f"the scenario read back in the worker has hash {s.hash[:12]}, the driver's "
            f"{expected_hash[:12]}: the worker runs another skyhaul ({sk.__version__})"
        )
    sk.build_shard(s, phase, i, n, folder, backend)
    return (phase, i)


def _shard_json(folder: Path, phase: int, i: int, n: int) -> Path:
    return folder / f"phase{phase}-shard{i}-of-{n}.json"


def build_tables(
    scenario: Union[skyhaul.Scenario, PathLike],
    phases: Optional[Sequence[int]] = None,
    shards: int = 4,
    out: PathLike = "tables",
    seeds: Optional[Sequence[int]] = None,
    address: Optional[str] = None,
    backend: str = "cpu",
    format: str = "auto",
) -> Union[List[skyhaul.Table], Dict[int, List[skyhaul.Table]]]:
    """Builds the tables of ``phases`` (default: all) of ``scenario`` (a ``Scenario``, a TOML
    file or ``"paper"``) as ``shards`` Ray tasks per phase and seed, and merges them.

    ``address``: the Ray cluster (``"host:port"``, ``"auto"``); ``None`` connects to the one
    ``RAY_ADDRESS`` names, else starts a local one. Returns the merged tables in phase order
    (``read_table``'s checks applied), or with ``seeds`` a dict seed -> tables. Shards already
    in ``out`` that pass ``check_shard`` are kept (see the module's docstring).
    """
    if not isinstance(scenario, skyhaul.Scenario):
        scenario = skyhaul.Scenario.from_toml(scenario)
    if isinstance(shards, bool) or not isinstance(shards, int) or shards < 1:
        raise ValueError(f"shards {shards!r}: expected an integer >= 1")
    if phases is None:
        phases = list(range(scenario.phases))
    phases = list(phases)
    for p in phases:
        if isinstance(p, bool) or not isinstance(p, int) or not 0 <= p < scenario.phases:
            raise ValueError(
                f"phase {p!r} does not exist: the scenario has phases 0..={scenario.phases - 1}"
            )
    if not phases:
        raise ValueError("phases: at least one phase is needed")
    phases = sorted(set(phases))
    out = Path(out)
    runs: List[Tuple[Optional[int], skyhaul.Scenario, Path]] = []
    if seeds is None:
        runs.append((None, scenario, out))
    else:
        seeds = list(seeds)
        if not seeds or len(set(seeds)) != len(seeds):
            raise ValueError(f"seeds {seeds!r}: expected one or more distinct seeds")
        runs.extend((s, with_seed(scenario, s), out / f"seed{s}") for s in seeds)

    ray = _ray()
    started = False
    if not ray.is_initialized():
        ray.init(address=address, log_to_driver=False)
        started = True
    try:
        task = ray.remote(num_cpus=1, max_retries=2)(_shard_task)
        pending = []
        for _, s, folder in runs:
            sd = folder / "shards"
            toml = s.to_toml()
            for p in phases:
                for i in range(shards):
                    if _shard_json(sd, p, i, shards).exists():
                        try:
                            skyhaul.check_shard(s, p, i, shards, sd)
                            continue
                        except (ValueError, OSError):
                            pass  # damaged or foreign: computed again below
                    pending.append(task.remote(toml, s.hash, p, i, shards, str(sd.resolve()), backend))
        ray.get(pending)
        result: Dict[Optional[int], List[skyhaul.Table]] = {}
        for seed, s, folder in runs:
            sd = folder / "shards"
            jsons = [_shard_json(sd, p, i, shards) for p in phases for i in range(shards)]
            result[seed] = skyhaul.merge_shards(jsons, folder / "tables", format)
    finally:
        if started:
            ray.shutdown()
    return result[None] if seeds is None else {k: v for k, v in result.items() if k is not None}


def _int_list(text: str) -> List[int]:
    try:
        return [int(x) for x in text.split(",") if x.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: expected comma-separated integers, e.g. 0,1")


def main(argv: Optional[Sequence[str]] = None) -> int:
    ap = argparse.ArgumentParser(
        prog="python -m skyhaul.distributed",
        description="Build skyhaul tables as shards on a Ray cluster and merge them.",
    )
    ap.add_argument("--scenario", default="paper", help="`paper` or a TOML file")
    ap.add_argument("--shards", type=int, required=True, help="shards per phase (N >= 1)")
    ap.add_argument("--out", required=True, help="output folder, shared by every node")
    ap.add_argument("--phases", type=_int_list, help="phases, e.g. 0,1 (default: all)")
    ap.add_argument("--seeds", type=_int_list, help="user-drop seeds, e.g. 1,2,3 (default: the scenario's)")
    ap.add_argument("--address", help="Ray cluster address (default: RAY_ADDRESS, else a local Ray)")
    ap.add_argument("--backend", default="cpu", help="cpu, gpu or auto (default: cpu)")
    ap.add_argument("--format", default="auto", help="csv, parquet or auto (default: auto)")
    a = ap.parse_args(argv)
    try:
        got = build_tables(
            a.scenario,
            phases=a.phases,
            shards=a.shards,
            out=a.out,
            seeds=a.seeds,
            address=a.address,
            backend=a.backend,
            format=a.format,
        )
    except (ImportError, ValueError, OSError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    by_seed = got if isinstance(got, dict) else {None: got}
    for seed, tables in by_seed.items():
        folder = Path(a.out) if seed is None else Path(a.out) / f"seed{seed}"
        for t in tables:
            o = t.opt
            print(
                f"{'' if seed is None else f'seed {seed} '}phase {t.phase}: {len(t)} placements; "
                f"Opt #{o['index']} reward {o['reward']:.4f}; wrote {folder / 'tables'}"
            )
    return 0


if __name__ == "__main__":
    sys.exit(main())
