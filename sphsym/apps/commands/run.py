"""``sphsym run SCENE``: the options read at the door, the scene loaded and run by
:mod:`sphsym.api.scene`, every output it asks for written by :mod:`sphsym.apps.scenes`."""

from __future__ import annotations

import argparse
import os
import sys
from typing import NamedTuple

from sphsym.api import scene as scenes_api
from sphsym.api.scene import Row
from sphsym.api.scene_file import load
from sphsym.apps import options, scenes
from sphsym.apps.commands.common import budget, recorded_command
from sphsym.model import inputs


class Request(NamedTuple):
    """What ``sphsym run`` was asked, read from the options once, before the scene is read."""

    scene: str  # the scene file's path
    explain: bool
    out: str | None  # an existing folder (every output the scene names), a file or - (its table alone)
    fmt: str  # the table's format when it is not written into a folder: csv or json
    command: str  # as the table records it
    budget: float  # seconds


def request_of(args: argparse.Namespace) -> Request:
    """The options of ``sphsym run`` as one :class:`Request`; a contradiction among them is refused here."""
    fmt = options.table_format(args, ("csv", "json"))
    if args.out not in (None, "-") and os.path.isdir(args.out) and (args.format or args.json):
        raise inputs.InputError(f"--out {args.out} is a folder: the scene's own files go there (its table as "
                                "CSV); --format and --json apply to a table file or standard output")
    return Request(args.scene, args.explain, args.out, fmt, recorded_command(args), budget(args))


def run_command(args: argparse.Namespace) -> int:
    """One request from the options, the scene loaded, where its outputs go checked, the scene run
    within the budget, its outputs written; exit 3 when a requested value is missing (:func:`missing`)."""
    request = request_of(args)
    scene = load(request.scene)
    if scene.user_kernel is not None:  # api.scene.run refuses it too; here before --explain, naming the file
        raise inputs.InputError(f"scene {request.scene} names user code ([kernel]); check it with sphsym "
                                f"check-kernel {request.scene} --allow-code")
    plan = scenes_api.plan(scene)  # what --explain prints, and the report's list of steps
    if request.explain:
        print("\n".join(plan))
        return 0
    where = scenes.destination(scene, request.out, request.scene)
    rows = scenes_api.run(scene, request.budget)
    for line in scenes.write(scene, plan, rows, where, request.command, request.fmt):
        print(line, file=sys.stderr)
    return missing(rows)


def missing(rows: list[Row]) -> int:
    """Exit status 3 (with one line) when a requested value is missing from the rows written (not
    certified, or no method for it: :attr:`Row.missing`); 0 when every row has its value or is not
    applicable there."""
    blank = [r for r in rows if r.missing]
    if not blank:
        return 0
    first = blank[0]
    where = ", ".join(f"{k} = {v}" for k, v in {**first.point, **first.extra}.items())
    print(f"sphsym: {len(blank)} requested value{'s' * (len(blank) > 1)} missing, written blank with the "
          f"reason (first: {first.quantity}{first.component} under {first.convention}"
          f"{' at ' + where if where else ''}: {inputs.printable(first.method[:100])})", file=sys.stderr)
    return 3
