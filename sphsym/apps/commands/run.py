"""``sphsym run SCENE``: the scene loaded and run by :mod:`sphsym.api.scene`, its rows written by
:mod:`sphsym.apps.scenes`."""

from __future__ import annotations

import argparse
import os
import sys

from sphsym.api import scene as scenes_api
from sphsym.apps import options, scenes
from sphsym.apps.commands.common import budget, recorded_command
from sphsym.apps.outputs import folder, output
from sphsym.model import inputs


def run_command(args: argparse.Namespace) -> int:
    """Load the scene, check where its files go, run it within the budget, write its rows; exit 3
    when a requested value is missing (:func:`missing`)."""
    scene = scenes_api.load(args.scene)
    if scene.user_kernel is not None:
        raise inputs.InputError(f"scene {args.scene} names user code ([kernel]); check it with sphsym check-kernel "
                                f"{args.scene} --allow-code")
    if args.explain:
        print("\n".join(scenes_api.plan(scene)))
        return 0
    command = recorded_command(args)
    fmt = options.table_format(args, ("csv", "json"))
    if args.out not in (None, "-") and os.path.isdir(args.out):
        if args.format or args.json:
            raise inputs.InputError(f"--out {args.out} is a folder: the scene's own files go there (its table as "
                                    "CSV); --format and --json apply to a table file or standard output")
        where = folder(args.out, "--out")
        scenes.check_outputs(scene, where)
        rows = scenes_api.run(scene, budget(args))
        for path in scenes.write_outputs(scene, rows, where, command):
            print(f"wrote {inputs.printable(str(path))}", file=sys.stderr)
        return missing(rows)
    extra = sorted(set(scene.outputs) - {"table"})
    if extra and args.out not in (None, "-"):
        raise inputs.InputError(f"scene {args.scene} also writes {', '.join(extra)}; give --out FOLDER (an existing folder)")
    target = output(args.out or "-", "--out")
    rows = scenes_api.run(scene, budget(args))
    text = scenes.csv_text(scene, rows, command)
    target.write(options.json_of_csv(text) if fmt == "json" else text)
    if extra:
        print(f"sphsym: skipped the scene's {' and '.join(extra)} (written only with --out FOLDER)", file=sys.stderr)
    return missing(rows)


def missing(rows: list[dict]) -> int:
    """Exit status 3 (with one line) when a requested value is missing from the rows written (not
    certified, or no method for it); 0 when every row has its value or is not applicable there."""
    blank = [r for r in rows if r.get("value") == "" and r.get("estimate", "") is None
             and not str(r.get("method", "")).startswith("not applicable")]
    if not blank:
        return 0
    first = blank[0]
    where = ", ".join(f"{k} = {first[k]}" for k in first if k not in
                      ("convention", "component", "quantity", "value", "error_bound", "method", "rigorous",
                       "momentum", "estimate"))
    print(f"sphsym: {len(blank)} requested value{'s' * (len(blank) > 1)} missing, written blank with the "
          f"reason (first: {first['quantity']}{first['component']} under {first['convention']}"
          f"{' at ' + where if where else ''}: {inputs.printable(str(first['method'])[:100])})", file=sys.stderr)
    return 3
