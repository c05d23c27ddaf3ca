"""The machine's limits from Python: under an address-space limit (`ulimit -v`) a table too
large for it raises an exception naming the limit, and the interpreter lives on (no SIGABRT).
Each case runs in a child interpreter, since the limit cannot be lifted once set."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap

# One UAV on a 200 x 200 grid: 69 168 candidates x 500 users, about 2.8 GiB of gains.
CHILD = textwrap.dedent(
    """
    import resource, sys
    import skyhaul
    axis = ", ".join(f"{-600 + i * 1200 / 199:.3f}" for i in range(200))
    toml = f"[candidates]\\nuavs = 1\\n[candidates.uav1]\\nx_m = [{axis}]\\ny_m = [{axis}]\\n"
    s = skyhaul.Scenario.from_toml(toml)
    limit = int(sys.argv[1])
    resource.setrlimit(resource.RLIMIT_AS, (limit, limit))
    try:
        skyhaul.build_table(s, 0, backend="cpu")
    except (MemoryError, ValueError) as e:
        print(type(e).__name__, e)
        sys.exit(3)
    print("built")
    """
)


def test_build_table_under_an_address_space_limit_raises_and_the_interpreter_lives():
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1", RAYON_NUM_THREADS="2")
    r = subprocess.run(
        [sys.executable, "-c", CHILD, str(2 << 30)],
        capture_output=True,
        text=True,
        timeout=300,
        env=env,
    )
    # Exit 3: the exception reached Python (not -6, SIGABRT, nor a crash).
    assert r.returncode == 3, (r.returncode, r.stdout, r.stderr)
    assert r.stdout.startswith("ValueError"), r.stdout
    assert "RLIMIT_AS" in r.stdout and "users.count" in r.stdout, r.stdout


def test_a_fifo_is_refused_at_once_where_a_file_is_read(tmp_path):
    import skyhaul

    fifo = tmp_path / "scenario.toml"
    os.mkfifo(fifo)
    # No writer ever opens it: reading it would wait forever.
    for call in (
        lambda: skyhaul.Scenario.from_toml(fifo),
        lambda: skyhaul.Scenario.from_toml(str(fifo)),
    ):
        try:
            call()
        except OSError as e:
            assert "is a FIFO" in str(e) and "only a regular file" in str(e), e
        else:
            raise AssertionError("a FIFO scenario was accepted")
