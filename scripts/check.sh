#!/usr/bin/env bash
# The main job: set up, then run every equation check and write reports/check.json.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
.venv/bin/sphsym check --recompute --json reports/check.json --markdown reports/check.md
.venv/bin/sphsym table --points 1000 --digits 50 --out reports/table-paper-50digits.csv
