#!/usr/bin/env bash
# The test suite: the Rust tests, then the Python package built from this tree and its
# pytest suite. Installs Mesa's software drivers (setup.sh), and into .venv (made here when
# missing) the pinned packages of python/requirements-test.txt from PyPI and `./python`.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
cargo test --release --locked
# The Python tests compare against this binary (built by the tests above).
export SKYHAUL_BIN="$PWD/target/release/skyhaul"
python=${PYTHON:-python3}
if [[ ! -x .venv/bin/python ]]; then
  "$python" -m venv .venv || {
    # Debian's python3 lacks venv until python3-venv is installed.
    sudo=""
    [[ $(id -u) -ne 0 ]] && sudo="sudo"
    $sudo apt-get update -qq && $sudo apt-get install -y -qq --no-install-recommends python3-venv
    "$python" -m venv .venv
  }
fi
.venv/bin/python -m pip install -q --disable-pip-version-check -r python/requirements-test.txt
# `pip install ./python` as a user does; the build shares target/ (and its compiled
# dependencies) with the cargo commands above.
.venv/bin/python -m pip install -q --disable-pip-version-check --force-reinstall --no-deps ./python
.venv/bin/python -m pytest -q python/tests
