"""``sphsym bench`` and ``profiles``: the benchmark runner and the profile table."""

from __future__ import annotations

import argparse
import sys

from sphsym.apps import bench, options, profile_dependence
from sphsym.apps.commands.common import recorded_command
from sphsym.apps.outputs import folder, output, outputs
from sphsym.model import inputs


def bench_command(args: argparse.Namespace) -> int:
    if args.quick and args.out is None:
        raise inputs.InputError("bench --quick needs --out FOLDER (the full run alone writes reports/)")
    out = folder(args.out or "reports")
    md, js, _ = outputs((out / "bench.md", "bench.md"), (out / "bench.json", "bench.json"),
                        (out / "bench-pareto.png", "plot"))
    runner = bench.load()  # benchmarks/, through sphsym.apps.bench (a test replaces it)
    report = runner.run(quick=args.quick)
    md.write(runner.markdown(report))  # type: ignore[union-attr]
    js.write(runner.to_json(report))  # type: ignore[union-attr]
    plotted = runner.pareto_plot(report, out / "bench-pareto.png")
    print(runner.to_json(report) if args.json else runner.markdown(report), end="" if args.json else "\n")
    if not plotted:
        print("sphsym: matplotlib is not installed; no Pareto plot (pip install 'sphsym[bench]')", file=sys.stderr)
    return 0


def profiles_command(args: argparse.Namespace) -> int:
    fmt = options.table_format(args, ("csv", "json"))
    target = output(args.out or "-", "--out")
    rows = profile_dependence.table()
    text = profile_dependence.csv_text(rows, recorded_command(args))
    target.write(options.json_of_csv(text) if fmt == "json" else text)
    return 0
