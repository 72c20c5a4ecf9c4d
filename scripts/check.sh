#!/usr/bin/env bash
# The main job: set up, then write the 50-digit reference table and the default tables, run the
# scenes and the particle study, and regenerate the report (reports/report.{tex,pdf}, figures),
# whose run of every equation check also writes reports/check.{json,md}.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
source scripts/timing.sh
timing_start
# The regeneration is the long job the budget exists to refuse to users by default (600 s): here
# every step may take as long as a loaded machine needs.
budget=(--budget 7200)
.venv/bin/sphsym table --points 1000 --digits 50 --out reports/table-paper-50digits.csv "${budget[@]}"
# The default reference tables (reports/tables/): the grid of Figs. 1-2, the extremes, roots and limits.
mkdir -p reports/tables
.venv/bin/sphsym table --quantity dvx,dvz --convention paper,consistent --omega-range 0.5 2 61 --digits 50 \
  --out reports/tables/dv-0.5-2.csv "${budget[@]}"
.venv/bin/sphsym table --quantity Sxx,Szz,Ez,Ezcorr --convention paper,consistent --omega-range 0.5 2 61 --digits 50 \
  --out reports/tables/S-E-0.5-2.csv "${budget[@]}"
.venv/bin/sphsym table --quantity dvx,dvz,Sxx,Szz,Ez,Ezcorr --convention paper,consistent --digits 50 \
  --omega 1e-12,1e-9,1e-6,1e-3,1,1e3,1e6,1e9,1e12 --out reports/tables/extremes.csv "${budget[@]}"
.venv/bin/sphsym table --roots-and-limits --digits 100 --out reports/tables/roots-limits-100digits.json "${budget[@]}"
# Which results depend on the kernel profile, and the shipped scenes that write report sections.
.venv/bin/sphsym profiles --out reports/profile-dependence.csv
mkdir -p reports/scenes
for scene in fig2 triaxial-sweep wendland-c2-analysis; do
  .venv/bin/sphsym run "scenes/$scene.toml" --out reports/scenes "${budget[@]}"
done
# The particle-lattice study (its figures and summary go into the report).
mkdir -p reports/kernels
for scene in kernel-paper-ellipsoid kernel-triaxial kernel-rotated-tensor kernel-egg; do
  # Exit 1 is a verdict (these scenes show kernels that fail on purpose), not an error of the run.
  status=0
  .venv/bin/sphsym check-kernel "scenes/$scene.toml" --out "reports/kernels/$scene.csv" \
    --figure "reports/kernels/$scene.png" || status=$?
  [ "$status" -le 1 ] || exit "$status"
done
.venv/bin/sphsym conservation --out reports/conservation.csv --figure reports/conservation.png
.venv/bin/sphsym lattice scenes/particles.toml --out reports "${budget[@]}"
# The report runs every equation check once and writes reports/check.{json,md} beside report.{tex,pdf}
# (what `sphsym check --out reports/check.json --out reports/check.md` writes).
.venv/bin/sphsym report --out reports
# What the whole regeneration cost (setup excluded), for `sphsym bench`'s "main command" target.
timing_record main-command 0
