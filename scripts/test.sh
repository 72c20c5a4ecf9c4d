#!/usr/bin/env bash
# The test suite: set up, then run pytest.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
# Both cores (pytest-xdist; SPHSYM_TEST_WORKERS=0 runs in one process): tests that share an
# expensive fixture stay on one worker (tests/conftest.py groups them).
workers=${SPHSYM_TEST_WORKERS:-2}
if [ "$workers" = 0 ]; then
  .venv/bin/python -m pytest -q "$@"
else
  .venv/bin/python -m pytest -q -n "$workers" --dist loadgroup "$@"
fi
