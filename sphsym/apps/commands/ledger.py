"""``sphsym check``, ``report`` and ``show``: the ledger's checks as tables, the LaTeX report, one entry."""

from __future__ import annotations

import argparse
import json
import os
import sys

from sphsym.apps import document, figures, options
from sphsym.apps.outputs import folder, outputs
from sphsym.apps.report import markdown_table, summary, text_table
from sphsym.ledger import run as ledger
from sphsym.model import inputs


def checks_rendered(checks: list, fmt: str) -> str:
    """The checks as ``sphsym check`` writes them in ``fmt`` (json, markdown or text)."""
    if fmt == "json":
        return json.dumps([c.as_dict() for c in checks], indent=2) + "\n"
    if fmt == "markdown":
        return "# sphsym check\n\n" + markdown_table(checks) + "\n"
    return text_table(checks) + "\n"


def check_command(args: argparse.Namespace) -> int:
    files = list(args.out or [])
    if args.markdown:
        options.deprecated(f"--markdown {args.markdown}", f"--out {args.markdown}")
        files.append(args.markdown)
    if args.format and len(files) > 1:
        raise inputs.InputError(f"--format {args.format} names the format of one --out FILE; with several, each "
                                "takes its format from its suffix (.json, .md, .txt)")
    if args.json and (files or args.format not in (None, "json")):
        raise inputs.InputError("--json prints the checks as JSON on standard output; to write a file give --out "
                                "FILE.json (and drop --format)")
    targets = outputs(*((f, "--out") for f in files))
    formats = [args.format or next((k for k in ("json", "markdown", "text") if os.path.splitext(f)[1].lower() in
                                    options.FORMATS[k]), None) for f in files]
    for f, k in zip(files, formats):
        if k is None:
            raise inputs.InputError(f"--out {f}: no format for its suffix; name it .json, .md or .txt, or give "
                                    "--format json|markdown|text")
    stdout_format = "json" if args.json else (args.format if not files and args.format else "text")
    checks = ledger.run()
    for target, fmt in zip(targets, formats):
        target.write(checks_rendered(checks, fmt))  # type: ignore[union-attr]
    problems = ledger.failures(checks)
    if stdout_format != "text":
        sys.stdout.write(checks_rendered(checks, stdout_format))
    elif not args.quiet:
        print(text_table(checks))
    print(f"{summary(checks)}; {len(problems)} problems", file=sys.stdout if stdout_format == "text" else sys.stderr)
    for p in problems:
        print(f"PROBLEM {p}", file=sys.stderr)
    return 1 if problems else 0


def report_command(args: argparse.Namespace) -> int:
    out = folder(args.out, "--out")
    # The checks the report shows are written beside it as `sphsym check --out` writes them: the
    # main command runs them once, in the process that reports them, not once per command.
    tex_out, json_out, md_out = outputs((out / "report.tex", "report.tex"), (out / "check.json", "check.json"),
                                        (out / "check.md", "check.md"))
    checks = ledger.run()
    json_out.write(checks_rendered(checks, "json"))  # type: ignore[union-attr]
    md_out.write(checks_rendered(checks, "markdown"))  # type: ignore[union-attr]
    problems = ledger.failures(checks)
    for p in problems:
        print(f"PROBLEM {p}", file=sys.stderr)
    reasons = {k: v.get("reason", "") for k, v in ledger.recorded().items()}
    print("sphsym: drawing the figures", file=sys.stderr)
    drawn = figures.all_figures(out)
    print("sphsym: writing report.tex", file=sys.stderr)
    tex_out.write(document.build(checks, reasons, drawn, out))  # type: ignore[union-attr]
    for title, command in document.missing_sections(out):
        print(f"sphsym: left out the section {title!r}: its input is not in {inputs.printable(str(out))}; write it "
              f"with: {command}",
              file=sys.stderr)
    if args.no_pdf:
        print(f"wrote {inputs.printable(str(out / 'report.tex'))}, check.json, check.md and {len(drawn)} figures")
        return 1 if problems else 0
    done, message = document.compile_pdf(out / "report.tex")
    print(f"sphsym: {inputs.printable(message)}", file=sys.stderr if not done else sys.stdout)
    return 2 if not done else 1 if problems else 0


def show_command(args: argparse.Namespace) -> int:
    known = ledger.recorded()
    if args.id not in known:  # refused before any check runs: the ledger names every id
        raise inputs.InputError(f"unknown ledger id {inputs.short_input(args.id)}; accepted: "
                                f"{options.id_ranges(list(known))}")
    c, _ = ledger.find(args.id)
    if c is None:
        raise inputs.InputError(f"ledger id {args.id!r} is recorded but no check produced it; run sphsym check")
    printed, derived = document.forms(c.section, c.id)
    reason = ledger.recorded().get(c.id, {}).get("reason", "")
    if args.latex:
        print("\n".join(document.entry(c, reason, printed.get(c.id), derived.get(c.id, {}), display="multline*")))
        return 0
    print(f"{c.id}  ({c.equation})\nstep: {c.step}   exact: {c.exact}\npaper states: {c.paper}")
    if c.id in printed:
        print(f"{'as printed, with the missing factor restored' if c.id.endswith('-restored') else 'as printed'}: "
              f"{printed[c.id]}")
    for reading, expr in derived.get(c.id, {}).items():
        print(f"derived ({reading}): {expr}")
    if c.id not in derived:
        for reading, text in c.derived.items():
            print(f"derived ({reading}): {text}")
    print(f"why: {reason}\nevidence: {c.evidence}")
    return 0
