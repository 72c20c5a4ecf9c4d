#!/usr/bin/env bash
# The test suite: set up, then run pytest.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
source scripts/timing.sh
timing_start
# Both cores (pytest-xdist; SPHSYM_TEST_WORKERS=0 runs in one process): tests that share an
# expensive fixture stay on one worker (tests/conftest.py groups them).
workers=${SPHSYM_TEST_WORKERS:-2}
# Bytecode written (this machine sets PYTHONDONTWRITEBYTECODE): otherwise every worker rewrites the
# asserts of every test module and every `sphsym` subprocess compiles the package again (measured:
# collection 9.3 -> 5.6 s CPU per worker; about 0.25 s per subprocess that imports most of sphsym).
unset PYTHONDONTWRITEBYTECODE
status=0
if [ "$workers" = 0 ]; then
  .venv/bin/python -m pytest -q "$@" || status=$?
else
  .venv/bin/python -m pytest -q -n "$workers" --dist loadgroup "$@" || status=$?
fi
# The suite's cost (setup excluded), for `sphsym bench`'s "test suite" target; only a whole run counts.
if [ $# = 0 ]; then timing_record test-suite "$status"; fi
exit "$status"
