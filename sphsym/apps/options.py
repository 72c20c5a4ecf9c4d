"""The option vocabulary every command shares (issue 27), defined once so no command drifts:

* ``--json`` is a flag: JSON on standard output, and nothing else there.
* ``--out FILE`` writes a file; its format is ``--format`` or, without it, the file's suffix
  (:data:`FORMATS`, the output-format registry), else the command's default.
* A scene is positional (``sphsym run SCENE``); ``--scene SCENE`` is the same, and giving both
  is refused.
* An option that did nothing is gone: refused with one line that says so and what to do.
"""

from __future__ import annotations

import argparse
import csv
import io
import json
import os
import re
import sys

from sphsym.errors import InputError

#: The output-format registry: a format's name and the file suffixes that imply it.
FORMATS: dict[str, tuple[str, ...]] = {"csv": (".csv",), "json": (".json",), "markdown": (".md", ".markdown"),
                                       "text": (".txt",)}


def scene_argument(p: argparse.ArgumentParser, *, required: bool, what: str) -> None:
    """SCENE positional and ``--scene SCENE`` as its alias; :func:`one_scene` merges them."""
    p.add_argument("scene_file", nargs="?", metavar="SCENE", help=f"{what} (the same as --scene SCENE)")
    p.add_argument("--scene", metavar="SCENE", help="the same as the positional SCENE")
    p.set_defaults(scene_required=required)


def one_scene(args: argparse.Namespace) -> None:
    """``args.scene`` from SCENE or ``--scene`` (both at once, or neither where one is required: refused)."""
    if not hasattr(args, "scene_file"):
        return
    if args.scene_file is not None and args.scene is not None:
        raise InputError(f"give the scene once: sphsym {args.command} SCENE or --scene SCENE, not both")
    args.scene = args.scene if args.scene is not None else args.scene_file
    args.scene_file = None
    if args.scene is None and args.scene_required:
        raise InputError(f"sphsym {args.command} needs a scene file: sphsym {args.command} SCENE.toml "
                         "(see docs/scenes.md; shipped ones are in scenes/)")


def json_flag(p: argparse.ArgumentParser, what: str) -> None:
    p.add_argument("--json", action="store_true", help=f"JSON on standard output, nothing else there: {what}")


def table_options(p: argparse.ArgumentParser, formats: tuple[str, ...], out_help: str, what: str = "the table") -> None:
    """``--out FILE``, ``--format`` (from :data:`FORMATS`) and ``--json`` for a command that writes a table."""
    unknown = set(formats) - set(FORMATS)
    assert not unknown, unknown  # a format is registered before a command offers it
    p.add_argument("--out", metavar="FILE", help=out_help)
    p.add_argument("--format", choices=formats, help=f"{' or '.join(formats)} (default: from the --out file's "
                   f"suffix, else {formats[0]})")
    json_flag(p, what)


def table_format(args: argparse.Namespace, formats: tuple[str, ...]) -> str:
    """The format a table is written in: ``--json``, ``--format``, the ``--out`` suffix, else the first."""
    out = getattr(args, "out", None)
    if args.json:
        if out not in (None, "-"):
            raise InputError(f"--json prints JSON on standard output; to write {out} give --out {out} --format json")
        if args.format not in (None, "json"):
            raise InputError(f"--json and --format {args.format} ask for two formats; give one")
        return "json"
    if args.format:
        return args.format
    suffix = os.path.splitext(out or "")[1].lower()
    return next((f for f in formats if suffix in FORMATS[f]), formats[0])


def machine_stdout(args: argparse.Namespace) -> bool:
    """True when standard output carries the table itself in a machine format (``--json``,
    ``--format``, or ``--out -``): then no human table goes there."""
    return bool(args.json or (args.format and args.out in (None, "-")) or args.out == "-")


class _Gone(argparse.Action):
    """An option that did nothing: refused with what to do instead."""

    why = ""

    def __call__(self, parser, namespace, values, option_string=None):  # noqa: ANN001 - argparse's signature
        parser.error(f"{option_string} is gone: {self.why}")


def gone(p: argparse.ArgumentParser, option: str, why: str) -> None:
    p.add_argument(option, nargs=0, action=type("Gone", (_Gone,), {"why": why}), default=argparse.SUPPRESS,
                   help=argparse.SUPPRESS)


def deprecated(option: str, instead: str) -> None:
    print(f"sphsym: {option} is deprecated; write {instead}", file=sys.stderr)


def json_of_csv(text: str) -> str:
    """A commented CSV (``# key: value`` lines, header, rows) as one JSON object: ``metadata``,
    ``columns``, ``rows`` (cells kept as the strings written, so no digit is added or lost)."""
    lines = text.splitlines()
    meta = {}
    while lines and lines[0].startswith("# "):
        key, _, value = lines.pop(0)[2:].partition(": ")
        meta[key] = value
    rows = list(csv.reader(io.StringIO("\n".join(lines))))
    return json.dumps({"metadata": meta, "columns": rows[0] if rows else [], "rows": rows[1:]}, indent=1) + "\n"


def id_ranges(ids: list[str]) -> str:
    """Every ledger id, short: runs of whole equations as ``eq1..eq10``, the parts of one
    equation and the claims in braces (``eq20.{line1,line2}``, ``claim.{iff,omega1}``)."""
    whole = sorted(int(i[2:]) for i in ids if re.fullmatch(r"eq\d+", i))
    runs: list[list[int]] = []
    for n in whole:
        if runs and n == runs[-1][-1] + 1:
            runs[-1].append(n)
        else:
            runs.append([n])
    parts: dict[str, list[str]] = {}
    for i in ids:
        if "." in i:
            head, _, tail = i.partition(".")
            parts.setdefault(head, []).append(tail)
    text = [f"eq{r[0]}..eq{r[-1]}" if len(r) > 2 else ", ".join(f"eq{n}" for n in r) for r in runs]
    text += [f"{head}.{{{','.join(tails)}}}" if len(tails) > 1 else f"{head}.{tails[0]}"
             for head, tails in sorted(parts.items(), key=lambda kv: (kv[0] == "claim", _number(kv[0])))]
    return ", ".join(text)


def _number(head: str) -> int:
    return int(head[2:]) if re.fullmatch(r"eq\d+", head) else 0
