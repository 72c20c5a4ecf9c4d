#!/usr/bin/env bash
# The main job: set up, then run every equation check (reports/check.{json,md}), write the
# 50-digit reference table, and regenerate the report (reports/report.{tex,pdf}, figures).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
.venv/bin/sphsym check --recompute --json reports/check.json --markdown reports/check.md
.venv/bin/sphsym table --points 1000 --digits 50 --out reports/table-paper-50digits.csv
.venv/bin/sphsym report --out reports
