"""Command line: the parser and the table of commands (``sphsym value``, ``roots``, ``check``, ``table``, ...).

Each command's logic is in :mod:`sphsym.apps.commands` (one module per group, imported only when
its command runs, so ``sphsym --help`` and ``sphsym value`` load no more than they need).

Every error becomes one line on stderr: bad input or an option that does not apply
exits 2, a value that could not be certified 3, an unwritable output 2, work past its
``--budget`` 4 (:mod:`sphsym.deadline`), a bug 70
(with the traceback only under ``--debug``).  Output paths are checked before any
work and written as :mod:`sphsym.apps.outputs` describes.
"""

from __future__ import annotations

import argparse
import os
import sys
import traceback
from importlib import import_module

import sphsym.deadline as deadline
from sphsym.apps import options
from sphsym.errors import BudgetExceeded, SphsymError
from sphsym.executor import SCHEDULER_ENV, parse_address, reachable, scheduler
from sphsym.model import inputs
from sphsym.version import __version__

#: Exit status for an unexpected exception (a bug), after one line on stderr (sysexits' EX_SOFTWARE).
INTERNAL_ERROR = 70


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # one line, exit 2, no usage dump
        print(f"sphsym: {inputs.printable(message)}", file=sys.stderr)  # an argument may hold an ESC
        raise SystemExit(2)


def _names(full: bool) -> tuple[dict, dict]:
    """The quantity and method registries for the help texts, or stand-ins: importing them costs
    SymPy's import (0.3 s), which only --help needs (commands check their names themselves)."""
    if not full:
        return {"QUANTITY": None}, {"METHOD": None}
    from sphsym.api import METHODS  # lazy: SymPy's import (0.3 s), paid only by a command's --help
    from sphsym.api.quantities import QUANTITIES  # lazy: as above

    return QUANTITIES, METHODS


def _parser(full_help: bool = True) -> argparse.ArgumentParser:
    QUANTITIES, METHODS = _names(full_help)  # noqa: N806 - the registries, under their own names
    p = _Parser(prog="sphsym", description="Check, equation by equation, Selhammar's 'The Use of Non-Spherical "
                "Kernels in SPH'; certified values of its quantities.",
                epilog="Exit status: 0 ok, 1 a check failed, 2 bad input or unwritable output, 3 not certified "
                       "within the precision cap, 4 the --budget ran out while working (one line says what was "
                       "finished), 70 an internal error (a bug: please report it).")
    p.add_argument("--version", action="version", version=f"sphsym {__version__}")
    p.add_argument("--debug", action="store_true", help="show the traceback of an internal error")
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser, metavar="COMMAND",
                           title="commands")

    v = sub.add_parser("value", help="a certified value of a quantity")
    v.add_argument("quantity", help=", ".join(QUANTITIES))
    v.add_argument("--omega", help="axis ratio (decimal, exact), > 0; not taken by eq32.*")
    v.add_argument("--gamma", help="adiabatic index (default 5/3); dvx and dvz only")
    v.add_argument("--digits", default="30", help=f"significant digits, {inputs.MIN_DIGITS}..{inputs.MAX_DIGITS}")
    v.add_argument("--convention", help="paper (default), consistent or J-N-G (see README); not taken by eq32.*")
    v.add_argument("--method", help="auto (default: certified) or, for dvx and dvz, one of " + ", ".join(METHODS))
    v.add_argument("--json", action="store_true", help="print one JSON object")
    _setting_options(v)
    _budget_option(v)

    r = sub.add_parser("roots", help="certified sign changes of dvx and dvz in omega")
    r.add_argument("--digits", default="30", help=f"digits of each root, {inputs.MIN_DIGITS}..{inputs.MAX_DIGITS} "
                   "(default 30)")
    r.add_argument("--convention", default=None, help="paper (default), consistent or J-N-G (see README)")
    r.add_argument("--json", action="store_true", help="print one JSON object")
    _setting_options(r)
    _budget_option(r)

    c = sub.add_parser("check", help="run every equation check of the ledger")
    options.json_flag(c, "the checks (a list; the summary goes to stderr)")
    c.add_argument("--out", action="append", metavar="FILE", help="also write the checks to FILE (repeatable): JSON "
                   "for .json, Markdown for .md, the text table for .txt, or as --format says")
    c.add_argument("--format", choices=("text", "json", "markdown"), help="of the one --out FILE, or of standard "
                   "output without --out (default text)")
    c.add_argument("--markdown", metavar="FILE", help=argparse.SUPPRESS)  # deprecated: --out FILE.md
    c.add_argument("--quiet", action="store_true", help="print only the summary")
    options.gone(c, "--recompute", "check recomputes every check on every run; drop it")
    with_omega = ", ".join(n for n, e in QUANTITIES.items() if e is None or e.needs_omega)
    t = sub.add_parser("table", help="a certified reference table (CSV or JSON, with metadata)")
    t.add_argument("--quantity", default="dvx,dvz", help=f"comma-separated, from {with_omega} (default dvx,dvz)")
    t.add_argument("--omega", action="append", metavar="W[,W...]",
                   help="exact decimal omegas (repeatable); replaces the grid")
    t.add_argument("--omega-range", nargs=3, metavar=("LO", "HI", "N"), help="N omegas from LO to HI (see --spacing)")
    t.add_argument("--spacing", choices=["log", "linear"], help="of --omega-range (default log)")
    t.add_argument("--omega-min", help="first omega of the default grid (default 0.5)")
    t.add_argument("--omega-max", help="last omega of the default grid (default 2)")
    t.add_argument("--points", help="omegas of the default log grid, 2..1000000 (default 1000)")
    t.add_argument("--digits", default="50", help=f"digits, {inputs.MIN_DIGITS}..{inputs.MAX_DIGITS} (default 50)")
    t.add_argument("--convention", default="paper", help="comma-separated: paper (default), consistent or J-N-G; "
                   "'chain' for the four chain-rule conventions")
    t.add_argument("--gamma", help="adiabatic index for dvx and dvz (default 5/3)")
    t.add_argument("--roots-and-limits", action="store_true",
                   help="instead: every convention's roots and limits of dvx and dvz as JSON (--digits applies)")
    options.table_options(t, ("csv", "json"), "output file (default: standard output)")
    _setting_options(t)
    _budget_option(t)
    _scheduler_option(t)

    rp = sub.add_parser("report", help="the derivation as LaTeX and PDF, with the paper's figures redrawn")
    rp.add_argument("--out", default="reports", help="folder for report.tex, report.pdf and the figures "
                    "(default reports)")
    options.gone(rp, "--recompute", "report runs every check once, on every run; drop it")
    rp.add_argument("--no-pdf", action="store_true", help="write report.tex and the figures only")

    sh = sub.add_parser("show", help="one ledger entry: printed and derived forms, conventions, verdicts")
    sh.add_argument("id", help="a ledger id, e.g. eq20.line2 (see sphsym check)")
    sh.add_argument("--latex", action="store_true", help="LaTeX ready to paste instead of plain text")

    rn = sub.add_parser("run", help="compute exactly what a scene file (TOML) asks for")
    options.scene_argument(rn, required=True, what="the scene file (docs/scenes.md)")
    rn.add_argument("--explain", action="store_true", help="print the plan without computing")
    options.table_options(rn, ("csv", "json"), "a folder: the scene's table, figure and report section are written "
                          "there; or a table file (default: the table on standard output, its figure and report "
                          "section skipped, said on stderr)")
    _budget_option(rn)
    _scheduler_option(rn)

    ck = sub.add_parser("check-kernel", help="does the kernel work? normalisation, int grad W and F^kl of a scene's "
                        "kernel, with the verdict; exit 0 when it works, 1 when it does not, 2 for bad input")
    options.scene_argument(ck, required=True, what="the scene file (its profile, shape, conventions, grid and digits)")
    options.table_options(ck, ("csv", "json"), "file for the moments; the verdict table stays on standard output "
                          "(default: the verdict table only; - or --format/--json: the moments on standard output "
                          "instead of the verdict table)", "the moments")
    _figure_option(ck)
    ck.add_argument("--allow-code", action="store_true", help="let a scene's [kernel] python = \"MODULE:FUNCTION\" "
                    "run: importing the user's module runs its code")

    cs = sub.add_parser("conservation", help="linear and angular momentum of pair forces when every particle has "
                        "its own kernel, for each symmetrisation codes use")
    cs.add_argument("--lattice", default="glass", help="sc, bcc, fcc or glass (default glass)")
    cs.add_argument("--seed", default="0", help="seed of the tensor field (default 0)")
    options.table_options(cs, ("csv", "json"), "output file (default: standard output)")
    _figure_option(cs)

    ek = sub.add_parser("export-kernel", help="w and grad w of a kernel as C, Fortran or numba source, with its verdict")
    options.scene_argument(ek, required=False, what="a scene file (its profile, shape and first convention; one "
                           "grid point)")
    ek.add_argument("--profile", help="kernel profile (default monaghan-lattanzio)")
    ek.add_argument("--shape", help="sphere or paper-ellipsoid (with --omega); tensors and rotations by a scene")
    ek.add_argument("--omega", help="axis ratio of paper-ellipsoid (exact decimal)")
    ek.add_argument("--tensor", action="store_true", help="the ASPH form W = det G kappa f(|G d|), G per call")
    ek.add_argument("--convention", help="a chain-rule convention (default consistent)")
    ek.add_argument("--lang", required=True, choices=["c", "fortran", "numba"], help="c, fortran or numba")
    ek.add_argument("--out", required=True, help="the source file to write, or - for standard output")
    ek.add_argument("--with-test", action="store_true", help="append a main/program printing w, grad w at offsets")

    pf = sub.add_parser("profiles", help="which results depend on the kernel profile, computed for every profile")
    options.table_options(pf, ("csv", "json"), "output file (default: standard output)")

    la = sub.add_parser("lattice", help="the continuum results tested by SPH sums over particle lattices")
    options.scene_argument(la, required=False, what="a particle scene (TOML): the options below from its [particles]")
    options.json_flag(la, "the summary (lattice.json's content; the files are written as without it)")
    la.add_argument("--lattice", default="sc,bcc,fcc,glass", help="comma-separated: sc, bcc, fcc, glass")
    la.add_argument("--convention", default="chain", help="comma-separated chain-rule conventions, or 'chain' for all "
                    "four (the reciprocal ones are not vector fields)")
    la.add_argument("--omega", default="2", help="axis ratio of the ellipsoid (default 2)")
    la.add_argument("--h-ratios", default="1,1.5,2,3,4,6,8,11,16", help="h0/dx values of the convergence study")
    la.add_argument("--offset", default="origin", choices=["origin", "random"], help="the particle's position")
    la.add_argument("--sigma", default="0.02,0.05,0.1", help="displacements of the noise study, in dx")
    la.add_argument("--realisations", default="32", help="perturbed lattices per sigma (default 32)")
    la.add_argument("--noise-h", default="2", help="h0/dx of the noise study (default 2)")
    la.add_argument("--noise-lattice", default="sc", help="lattice of the noise study (default sc)")
    la.add_argument("--out", default="reports", help="folder for lattice-*.csv, lattice.json and the figures")
    la.add_argument("--profile", help="kernel profile of the convergence study (default monaghan-lattanzio)")
    _budget_option(la)
    _scheduler_option(la)

    k = sub.add_parser("cache", help="the on-disk cache of symbolic derivations")
    k.add_argument("action", choices=["clear", "path"], help="clear: empty it; path: print where it is")

    b = sub.add_parser("bench", help="time against correct digits for every method (writes bench.md, bench.json, "
                       "bench-pareto.png)")
    b.add_argument("--quick", action="store_true", help="8-50 digits, two omega, no check timing (about a minute)")
    b.add_argument("--out", help="folder for bench.md, bench.json and bench-pareto.png (default: reports for the "
                   "full run; --quick needs --out, so it never overwrites the committed full-run reports)")
    options.json_flag(b, "the rows (bench.json's content) instead of the Markdown tables")
    # --debug is a global option, but people put it where they put every other option: after
    # the command.  SUPPRESS leaves the global value alone when it is not given there.
    for command in sub.choices.values():
        command.add_argument("--debug", action="store_true", default=argparse.SUPPRESS, help=argparse.SUPPRESS)
    return p


def _setting_options(p: argparse.ArgumentParser) -> None:
    """The setting's options, the same for every command that takes a kernel."""
    p.add_argument("--profile", help="kernel profile (default monaghan-lattanzio; see sphsym profiles)")
    options.scene_argument(p, required=False, what="take the profile, shape, convention and gamma from a scene "
                           "file; the command's own options replace the scene's grid")


def _figure_option(p: argparse.ArgumentParser) -> None:
    p.add_argument("--figure", metavar="PATH", help="the figure beside the CSV (default: the --out path with .png, "
                   "which must not exist yet; a PATH named here is replaced; none: no figure; no figure when --out "
                   "is - or a device). Both files are checked before the work")


def _budget_option(p: argparse.ArgumentParser) -> None:
    p.add_argument("--budget", metavar="SECONDS", help="refuse work estimated to take longer, and stop work that "
                   "runs longer (wall clock; exit status 4 with what was finished) (default 600); the "
                   "estimate is printed with the refusal")


def _scheduler_option(p: argparse.ArgumentParser) -> None:
    p.add_argument("--scheduler", metavar="ADDRESS", help="run the independent tasks on this Dask scheduler "
                   "(tcp://HOST:PORT; default $SPHSYM_SCHEDULER, else local processes); needs sphsym[dask]")


def _use_scheduler(args: argparse.Namespace) -> None:
    """--scheduler, else $SPHSYM_SCHEDULER, names where the tasks go: parsed now, before any work
    (tcp://HOST:PORT only), and its port asked within two seconds; the executor reads it from
    the environment."""
    if not hasattr(args, "scheduler"):
        return
    address = args.scheduler
    if address is None:
        address = scheduler()  # raises for a malformed $SPHSYM_SCHEDULER
        if address is not None:
            reachable(address)
        return
    parse_address(address, "--scheduler")
    reachable(address)
    os.environ[SCHEDULER_ENV] = address


#: Each command: the module of :mod:`sphsym.apps.commands` and the function in it that runs it.
COMMANDS = {
    "value": ("value", "value_command"), "roots": ("numbers", "roots_command"),
    "table": ("numbers", "table_command"), "check": ("ledger", "check_command"),
    "report": ("ledger", "report_command"), "show": ("ledger", "show_command"),
    "run": ("run", "run_command"), "check-kernel": ("kernels", "check_kernel_command"),
    "export-kernel": ("kernels", "export_kernel_command"), "conservation": ("kernels", "conservation_command"),
    "lattice": ("lattice", "lattice_command"), "profiles": ("tools", "profiles_command"),
    "bench": ("tools", "bench_command"), "cache": ("cache", "cache_command"),
}


def _command_help(given: list[str]) -> bool:
    """Whether a command's own help is asked for (``sphsym value --help``): only that lists the
    registries' names; ``sphsym --help`` lists the commands without importing them."""
    asked = [i for i, a in enumerate(given) if a in ("-h", "--help")]
    return bool(asked) and any(a in COMMANDS for a in given[:asked[0]])


def main(argv: list[str] | None = None) -> int:
    # A terminal that cannot encode a character (PYTHONIOENCODING=ascii, LANG=C) gets an escape, not a crash.
    for stream in (sys.stdout, sys.stderr):
        if hasattr(stream, "reconfigure"):
            stream.reconfigure(errors="backslashreplace")
    given = list(sys.argv[1:] if argv is None else argv)
    args = _parser(full_help=_command_help(given)).parse_args(argv)
    args.argv = list(sys.argv[1:] if argv is None else argv)  # recorded in a table's metadata
    before = os.environ.get(SCHEDULER_ENV)
    try:
        return _dispatch(args)
    finally:  # --scheduler and the budget hold for this command only (main() may be called again in-process)
        deadline.stop()
        if before is None:
            os.environ.pop(SCHEDULER_ENV, None)
        else:
            os.environ[SCHEDULER_ENV] = before


def _dispatch(args: argparse.Namespace) -> int:
    try:
        if sys.stdout is None:  # started with stdout closed (>&-): every command writes to it
            raise inputs.InputError("cannot write stdout: it is closed; give >/dev/null to discard the output")
        options.one_scene(args)
        _use_scheduler(args)
        from sphsym.api import cache  # lazy: 0.1 s that sphsym --help, which exits in the parser, does not pay

        cache.cache_dir()  # a relative $SPHSYM_CACHE_DIR is refused now, before any work
        module, function = COMMANDS[args.command]
        return getattr(import_module(f"sphsym.apps.commands.{module}"), function)(args)
    except SphsymError as err:  # bad input, unsupported option (2) or not certified (3)
        print(f"sphsym: {inputs.printable(str(err))}", file=sys.stderr)  # a name from a file may hold an ESC
        return err.exit_status
    except BudgetExceeded as err:  # the budget ran out while working (4): what was finished is said
        deadline.stop()
        print(f"sphsym: {inputs.printable(str(err))}", file=sys.stderr)
        return err.exit_status
    except OSError as err:  # an output that cannot be written
        target = err.filename or _named_output(args)
        print(f"sphsym: cannot write {inputs.printable(str(target))}: {err.strerror or err}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("sphsym: interrupted", file=sys.stderr)
        return 130
    except Exception as err:  # noqa: BLE001 - a bug: still one line, and a status that says so
        if args.debug:
            traceback.print_exc()
        print(f"sphsym: internal error ({type(err).__name__}: {inputs.printable(str(err)[:200])}); this is a bug: please report it "
              "with the command that caused it (rerun with --debug for the traceback)", file=sys.stderr)
        return INTERNAL_ERROR


def _named_output(args: argparse.Namespace) -> str:
    """The output the user named (an error raised by a write or a flush, such as ENOSPC on
    /dev/full, often carries no file name)."""
    for name in ("out", "json", "markdown"):
        given = getattr(args, name, None)
        if isinstance(given, str) and given != "-":
            return given
    return "the output"


if __name__ == "__main__":
    raise SystemExit(main())
