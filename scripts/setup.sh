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
# TeX for the report's PDF (Debian's packages): installed when running as root with apt,
# otherwise one line says how; without it sphsym report still writes report.tex.
if ! command -v pdflatex >/dev/null 2>&1 || ! command -v pdftotext >/dev/null 2>&1; then
  if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then
    echo "setup: installing TeX and poppler-utils from Debian's packages (log: $log)" >&2
    if ! { apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq \
           texlive-latex-recommended lmodern latexmk poppler-utils; } >>"$log" 2>&1; then
      echo "setup: apt-get failed (see $log); the report will be written as .tex only" >&2
    fi
  else
    echo "setup: no pdflatex; for the report's PDF run (as root) apt-get install texlive-latex-recommended latexmk poppler-utils" >&2
  fi
fi
# gfortran for the exported Fortran kernel's tests (tests/test_export.py skips them, saying why, without it).
if ! command -v gfortran >/dev/null 2>&1 && [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then
  echo "setup: installing gfortran from Debian's packages (log: $log)" >&2
  { apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq gfortran; } >>"$log" 2>&1 ||
    echo "setup: apt-get could not install gfortran (see $log); the Fortran export tests will be skipped" >&2
fi
# Byte-compile the package as a regular (non-editable) install would: the editable install
# does not, and with PYTHONDONTWRITEBYTECODE set every process would compile it again.
.venv/bin/python -m compileall -q sphsym derivations benchmarks >/dev/null
echo "setup: ready in $((SECONDS - start)) s" >&2
