#!/usr/bin/env bash
# Create .venv (if missing) and install sphsym with its test and bench extras into it.
# Needs access to the package index (PyPI or a mirror) the first time.
# One line per phase; pip's own output goes to .venv/setup.log (shown if pip fails).
set -euo pipefail
cd "$(dirname "$0")/.."
start=$SECONDS
if [ ! -x .venv/bin/python ]; then
  echo "setup: creating .venv" >&2
  python3 -m venv .venv
fi
log=.venv/setup.log
: > "$log"
echo "setup: installing sphsym and its dependencies into .venv (log: $log)" >&2
.venv/bin/python -m pip install --disable-pip-version-check --upgrade pip >>"$log" 2>&1 || true
if ! .venv/bin/python -m pip install --disable-pip-version-check -e '.[test,bench]' >>"$log" 2>&1; then
  echo "setup: pip failed; the end of $log:" >&2
  tail -n 30 "$log" >&2
  exit 1
fi
echo "setup: ready in $((SECONDS - start)) s" >&2
