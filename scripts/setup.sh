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
# TeX for the report's PDF (Debian's packages): pdflatex, pdftotext, and every file the report
# loads -- each .sty of the \usepackage lines in sphsym/apps (scripts/tex_packages.py lists them
# with the Debian package of each), looked up with kpsewhich, so a partial TeX install is named
# here and not by pdflatex at the end of the main command.  Installed when running as root with
# apt; otherwise one line per missing file says which package brings it (without them
# sphsym report still writes report.tex).
tex_missing() {  # stdout: the Debian packages still needed; stderr: what each brings
  local need=()
  command -v pdflatex >/dev/null 2>&1 || need+=(texlive-latex-base)
  command -v pdftotext >/dev/null 2>&1 || need+=(poppler-utils)
  if command -v kpsewhich >/dev/null 2>&1; then
    while read -r file package; do
      if ! kpsewhich "$file" >/dev/null 2>&1; then
        echo "setup: TeX: $file is missing (Debian package $package)" >&2
        need+=("$package")
      fi
    done < <(.venv/bin/python scripts/tex_packages.py)
  else  # no TeX to ask: every package the report's files come from
    while read -r _ package; do need+=("$package"); done < <(.venv/bin/python scripts/tex_packages.py)
  fi
  if [ "${#need[@]}" -gt 0 ]; then printf '%s\n' "${need[@]}" | sort -u | tr '\n' ' '; fi
}
tex_needed=$(tex_missing 2>/dev/null)
if [ -n "$tex_needed" ]; then
  if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then
    echo "setup: installing TeX packages from Debian ($tex_needed; log: $log)" >&2
    # shellcheck disable=SC2086 # one word per package
    { apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq $tex_needed; } >>"$log" 2>&1 ||
      echo "setup: apt-get failed (see $log)" >&2
  fi
  tex_needed=$(tex_missing)  # what is still missing, each file named on stderr
  if [ -n "$tex_needed" ]; then
    echo "setup: the report's PDF needs (as root) apt-get install ${tex_needed% }; without it sphsym report writes report.tex only" >&2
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
