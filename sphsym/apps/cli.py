"""Command line: ``sphsym value``, ``roots``, ``check``, ``table``, ``bench``, ``cache``.

Every error becomes one line on stderr: bad input or an option that does not apply
exits 2, a value that could not be certified 3, an unwritable output 2, work past its
``--budget`` 4 (:mod:`sphsym.deadline`), a bug 70
(with the traceback only under ``--debug``).  Output paths are checked before any
work and written as :mod:`sphsym.apps.outputs` describes.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import sys
import traceback
from fractions import Fraction
from pathlib import Path

import sphsym.deadline as deadline
from sphsym.api.result import JSON_KEYS, PAPER_PROFILE
from sphsym.apps import options
from sphsym.apps.outputs import companion, folder, output, outputs
from sphsym.errors import BudgetExceeded, SphsymError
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
    from sphsym.api import METHODS
    from sphsym.api.quantities import QUANTITIES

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


def _figure_written(figure) -> None:
    print(f"sphsym: wrote the figure {inputs.printable(str(figure.given))}", file=sys.stderr)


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
    from sphsym.executor import SCHEDULER_ENV, parse_address, reachable, scheduler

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


def _budget(args: argparse.Namespace) -> float:
    """The command's budget (seconds), read and checked; :func:`_hold` enforces it."""
    from sphsym.api.cost import budget_value

    return budget_value(getattr(args, "budget", None))


def _hold(seconds: float, budget: float, what: str, fewer: str) -> None:
    """Refuse work estimated beyond the budget, and only then hold the rest of the command to it
    (:mod:`sphsym.deadline`): the refusal, with its estimate, always comes before the timer can fire."""
    from sphsym.api import cost

    cost.within(seconds, budget, what, fewer)
    deadline.start(budget)


def _setting(args: argparse.Namespace, quantity: str | None = None):
    """(setting, parameters) from --scene and --profile (None, {} when neither is given: the paper's kernel)."""
    if not getattr(args, "scene", None) and not getattr(args, "profile", None):
        return None, {}
    from sphsym.model.setting import make_setting, profile_of

    if args.scene:
        from sphsym.apps import scenes

        scene = scenes.load(args.scene)
        if scene.user_kernel is not None:
            raise inputs.InputError(f"scene {args.scene} names user code ([kernel]); {args.command} evaluates "
                                    f"built-in kernels only; check user code with sphsym check-kernel {args.scene} "
                                    "--allow-code")
        if len(scene.grid) > 1:
            raise inputs.InputError(f"scene {args.scene} has a grid of {len(scene.grid)} points; {args.command} takes "
                                    f"one point (give the parameters as single values), or run the grid with sphsym "
                                    f"run {args.scene}")
        conv = scene.conventions[0]
        setting, point = scene.setting(conv, scene.grid[0])
        if args.profile:
            setting = dataclasses.replace(setting, profile=profile_of(args.profile))
        if "omega" in setting.parameters and getattr(args, "omega", None) is not None:
            point = {k: v for k, v in point.items() if k != "omega"}
        return setting, point
    return make_setting(profile=args.profile), {}


def _bench(args: argparse.Namespace) -> int:
    from sphsym.apps.bench import load

    if args.quick and args.out is None:
        raise inputs.InputError("bench --quick needs --out FOLDER (the full run alone writes reports/)")
    out = folder(args.out or "reports")
    md, js, _ = outputs((out / "bench.md", "bench.md"), (out / "bench.json", "bench.json"),
                        (out / "bench-pareto.png", "plot"))
    bench = load()
    report = bench.run(quick=args.quick)
    md.write(bench.markdown(report))  # type: ignore[union-attr]
    js.write(bench.to_json(report))  # type: ignore[union-attr]
    plotted = bench.pareto_plot(report, out / "bench-pareto.png")
    print(bench.to_json(report) if args.json else bench.markdown(report), end="" if args.json else "\n")
    if not plotted:
        print("sphsym: matplotlib is not installed; no Pareto plot (pip install 'sphsym[bench]')", file=sys.stderr)
    return 0


def _report(args: argparse.Namespace) -> int:
    from sphsym.apps import document
    from sphsym.apps.figures import all_figures
    from sphsym.ledger import run as ledger

    out = folder(args.out, "--out")
    # The checks the report shows are written beside it as `sphsym check --out` writes them: the
    # main command runs them once, in the process that reports them, not once per command.
    tex_out, json_out, md_out = outputs((out / "report.tex", "report.tex"), (out / "check.json", "check.json"),
                                        (out / "check.md", "check.md"))
    checks = ledger.run()
    json_out.write(_checks_rendered(checks, "json"))  # type: ignore[union-attr]
    md_out.write(_checks_rendered(checks, "markdown"))  # type: ignore[union-attr]
    problems = ledger.failures(checks)
    for p in problems:
        print(f"PROBLEM {p}", file=sys.stderr)
    reasons = {k: v.get("reason", "") for k, v in ledger.recorded().items()}
    print("sphsym: drawing the figures", file=sys.stderr)
    figures = all_figures(out)
    print("sphsym: writing report.tex", file=sys.stderr)
    tex_out.write(document.build(checks, reasons, figures, out))  # type: ignore[union-attr]
    for title, command in document.missing_sections(out):
        print(f"sphsym: left out the section {title!r}: its input is not in {inputs.printable(str(out))}; write it "
              f"with: {command}",
              file=sys.stderr)
    if args.no_pdf:
        print(f"wrote {inputs.printable(str(out / 'report.tex'))}, check.json, check.md and {len(figures)} figures")
        return 1 if problems else 0
    done, message = document.compile_pdf(out / "report.tex")
    print(f"sphsym: {inputs.printable(message)}", file=sys.stderr if not done else sys.stdout)
    return 2 if not done else 1 if problems else 0


def _check_kernel(args: argparse.Namespace) -> int:
    """The verdict of every point and convention of the scene (or of the user's code): the table on
    stdout, each defect with its measured value, bound and tolerance on stderr; exit 0 when every
    kernel works, 1 when one does not (for CI), 2 for bad input."""
    from sphsym.apps import scenes

    scene = scenes.load(args.scene)
    fmt = options.table_format(args, ("csv", "json"))
    machine = options.machine_stdout(args)  # the moments on stdout, in place of the verdict table
    target = output(args.out or "-", "--out")
    if scene.user_kernel is not None:
        if args.figure not in (None, "none"):
            raise inputs.InputError("--figure: a scene with user code ([kernel]) gets no figure; drop --figure")
        return _check_user_kernel(args, scene, target, fmt, machine)
    figure = companion(target, args.figure)  # the consistency figure beside the table, checked now
    checked = scenes.kernel_check(scene)
    if not machine:
        print(scenes.summary_text(scenes.verdict_summary(checked)))
    for line in scenes.defect_lines(checked):
        print(f"sphsym: {line}", file=sys.stderr)
    if figure is not None:  # the consistency figure beside the table
        from sphsym.apps.figures import consistency_figure

        consistency_figure(scenes.verdict_rows(checked),
                           f"{scene.name}: distance from $F=-I$, $N=1$, $\\int\\nabla W=0$", Path(figure.given))
        _figure_written(figure)
    if machine or args.out is not None:
        text = scenes.kernel_check_csv(scene, checked, " ".join(["sphsym", *_without_out(args.argv)]))
        target.write(options.json_of_csv(text) if fmt == "json" else text)
    return max(v.exit_status for _, _, v in checked)


def _check_user_kernel(args: argparse.Namespace, scene, target, fmt: str, machine: bool) -> int:
    """The user's kernel code through the same verdict: imported only with --allow-code, from the
    file the scene names beside it (no search path), and said so on stderr."""
    import importlib.util

    from sphsym.api.user_kernel import UserKernel
    from sphsym.api.verdict import check_user_kernel
    from sphsym.apps import scenes

    code = scene.user_kernel
    if not args.allow_code:
        raise inputs.InputError(f"scene {args.scene} names user code ([kernel] python = {code.describe()}); importing "
                                "it runs it, so it runs only with --allow-code")
    print(f"sphsym: running user code: {inputs.printable(code.describe())}", file=sys.stderr)
    spec = importlib.util.spec_from_file_location(f"sphsym_user_kernel_{abs(hash(code.module))}", code.module)
    module = importlib.util.module_from_spec(spec)  # type: ignore[arg-type]
    try:
        spec.loader.exec_module(module)  # type: ignore[union-attr]
    except (Exception, SystemExit) as exc:  # noqa: BLE001 - the user's code: its failure is reported, not ours
        raise inputs.InputError(f"user kernel module {code.module} failed to import: {type(exc).__name__}: "
                                f"{inputs.short_input(str(exc))}") from None
    functions = []
    for name in (code.grad, code.w):
        if name is None:
            functions.append(None)
            continue
        if not callable(getattr(module, name, None)):
            raise inputs.InputError(f"user kernel module {code.module} has no function {name}")
        functions.append(getattr(module, name))
    kernel = UserKernel(Path(code.module).stem, functions[0], functions[1], code.reach)
    spec_p = scene.particles or scenes.Particles(("fcc",), (2.0, 4.0, 8.0))
    verdict = check_user_kernel(kernel, lattices=spec_p.lattices, ratios=spec_p.h_ratios, offset=spec_p.offset)
    table = scenes.summary_text([{"lattice": r.lattice, "h0_dx": format(r.h0_dx, "g"),
                                "N": format(r.normalisation, ".10f") if r.normalisation is not None else "-",
                                "max |sum grad W|": format(max(abs(x) for x in r.zeroth), ".2e"),
                                "F = -I to digits": format(_digits(r.error), ".1f"),
                                "corrected": format(_digits(r.corrected_error), ".1f")} for r in verdict.lattices])
    if not machine:
        print(f"{table}\nverdict: {verdict.summary}")
    for line in scenes.defect_lines([({}, kernel.name, verdict)]):
        print(f"sphsym: {line}", file=sys.stderr)
    if machine or args.out is not None:
        text = scenes.user_kernel_csv(scene, verdict, " ".join(["sphsym", *_without_out(args.argv)]))
        target.write(options.json_of_csv(text) if fmt == "json" else text)
    return verdict.exit_status


def _digits(error: float) -> float:
    """-log10 of an error: how many digits of the target a sum gives."""
    import math

    return float("inf") if error == 0 else max(0.0, -math.log10(error))


def _conservation(args: argparse.Namespace) -> int:
    from sphsym.api.conservation import conserves, measure
    from sphsym.api.lattices import LATTICES
    from sphsym.apps.tables import commented_csv

    if args.lattice not in LATTICES:
        raise inputs.InputError(f"unknown lattice {args.lattice!r}; accepted: {', '.join(LATTICES)}")
    if not args.seed.isascii() or not args.seed.isdigit() or len(args.seed) > 9:
        raise inputs.InputError(f"seed = {inputs.short_input(args.seed)}; accepted: an integer 0..999999999")
    fmt = options.table_format(args, ("csv", "json"))
    target = output(args.out or "-", "--out")
    figure = companion(target, args.figure)  # against h0/dx and the anisotropy, checked now
    rows = measure(lattice=args.lattice, seed=int(args.seed))
    if figure is not None:
        from sphsym.api.conservation import sweeps
        from sphsym.apps.figures import conservation_figure

        conservation_figure(sweeps(lattice=args.lattice, seed=int(args.seed)), Path(figure.given))
        _figure_written(figure)
    meta = {"generator": f"sphsym {__version__}", "command": " ".join(["sphsym", *_without_out(args.argv)]),
            "setting": "unit density and mass, u = 1 + C.x with C = (0.1, 0.2, 0.3), gamma = 5/3, cubic spline, "
                       "every particle its own tensor G(x) (det G = 1), h0 = 1.3 spacings",
            "linear": "|sum_i dv_i| / sum_i |dv_i|", "angular": "|sum_i x_i x dv_i| / sum_i |x_i x dv_i|",
            "pair_defect": "max |F_ij + F_ji| / max(|F_ij|, |F_ji|)",
            "conserves": "yes where the relative total is at rounding level (<= 1e-12)"}
    header = ["form", "dh/dx terms", "particles", "pairs", "linear", "conserves linear", "angular",
              "conserves angular", "pair_defect"]
    body = [[r["form"], r["dh/dx terms"], r["particles"], r["pairs"], f"{r['linear']:.3e}", conserves(r["linear"]),
             f"{r['angular']:.3e}", conserves(r["angular"]), f"{r['pair_defect']:.3e}"] for r in rows]
    text = commented_csv(meta, header, body)
    target.write(options.json_of_csv(text) if fmt == "json" else text)
    return 0


def _profiles(args: argparse.Namespace) -> int:
    from sphsym.apps import profile_dependence

    fmt = options.table_format(args, ("csv", "json"))
    target = output(args.out or "-", "--out")
    rows = profile_dependence.table()
    text = profile_dependence.csv_text(rows, " ".join(["sphsym", *_without_out(args.argv)]))
    target.write(options.json_of_csv(text) if fmt == "json" else text)
    return 0


def _show(args: argparse.Namespace) -> int:
    from sphsym.apps import document
    from sphsym.ledger import run as ledger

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


#: Options that say where or how long the work ran, not what it is: left out of a table's recorded command.
_NOT_RECORDED = ("--out", "--figure", "--budget", "--scheduler")


def _without_out(argv: list[str]) -> list[str]:
    """The command as recorded in a table: where it was written, how long it was allowed and where it
    ran are not what it is (so the same table is the same bytes, however it was run)."""
    out, skip = [], False
    for a in argv:
        if skip:
            skip = False
        elif a == "--scene" or a.startswith("--scene="):  # recorded as the positional SCENE it is the same as
            out += [a[len("--scene="):]] if "=" in a else []
        elif a in _NOT_RECORDED:
            skip = True
        elif not a.startswith(tuple(f"{o}=" for o in _NOT_RECORDED)):
            out.append(a)
    return out


def _run(args: argparse.Namespace) -> int:
    from sphsym.apps import scenes

    scene = scenes.load(args.scene)
    if scene.user_kernel is not None:
        raise inputs.InputError(f"scene {args.scene} names user code ([kernel]); check it with sphsym check-kernel "
                                f"{args.scene} --allow-code")
    if args.explain:
        print("\n".join(scenes.plan(scene)))
        return 0

    _hold(scenes.estimated_seconds(scene), _budget(args), f"scene {scene.name}",
                "ask for fewer grid points, conventions or digits (sphsym run SCENE --explain shows the plan)")
    command = " ".join(["sphsym", *_without_out(args.argv)])
    fmt = options.table_format(args, ("csv", "json"))
    if args.out not in (None, "-") and os.path.isdir(args.out):
        if args.format or args.json:
            raise inputs.InputError(f"--out {args.out} is a folder: the scene's own files go there (its table as "
                                    "CSV); --format and --json apply to a table file or standard output")
        where = folder(args.out, "--out")
        scenes.check_outputs(scene, where)
        rows = scenes.compute(scene)
        for path in scenes.write_outputs(scene, rows, where, command):
            print(f"wrote {inputs.printable(str(path))}", file=sys.stderr)
        return _missing(rows)
    extra = sorted(set(scene.outputs) - {"table"})
    if extra and args.out not in (None, "-"):
        raise inputs.InputError(f"scene {args.scene} also writes {', '.join(extra)}; give --out FOLDER (an existing folder)")
    target = output(args.out or "-", "--out")
    rows = scenes.compute(scene)
    text = scenes.csv_text(scene, rows, command)
    target.write(options.json_of_csv(text) if fmt == "json" else text)
    if extra:
        print(f"sphsym: skipped the scene's {' and '.join(extra)} (written only with --out FOLDER)", file=sys.stderr)
    return _missing(rows)


def _missing(rows: list[dict]) -> int:
    """Exit status 3 (with one line) when a requested value is missing from the rows written (not
    certified, or no method for it); 0 when every row has its value or is not applicable there."""
    missing = [r for r in rows if r.get("value") == "" and r.get("estimate", "") is None
               and not str(r.get("method", "")).startswith("not applicable")]
    if not missing:
        return 0
    first = missing[0]
    where = ", ".join(f"{k} = {first[k]}" for k in first if k not in
                      ("convention", "component", "quantity", "value", "error_bound", "method", "rigorous",
                       "momentum", "estimate"))
    print(f"sphsym: {len(missing)} requested value{'s' * (len(missing) > 1)} missing, written blank with the "
          f"reason (first: {first['quantity']}{first['component']} under {first['convention']}"
          f"{' at ' + where if where else ''}: {inputs.printable(str(first['method'])[:100])})", file=sys.stderr)
    return 3


_SCENE_KEYS = {"lattice": "lattice", "conventions": "convention", "omega": "omega", "h_ratios": "h_ratios",
               "offset": "offset", "sigmas": "sigma", "realisations": "realisations", "noise_h": "noise_h",
               "noise_lattice": "noise_lattice"}


def _scene(args: argparse.Namespace) -> None:
    """Options from a particle scene: plain TOML values, checked like the command line's."""
    from sphsym.apps.scenes import read_toml

    data = read_toml(args.scene)
    particles = data.get("particles", data)
    if not isinstance(particles, dict):
        raise inputs.InputError(f"scene {args.scene}: [particles] must be a table of {', '.join(_SCENE_KEYS)}")
    unknown = set(particles) - set(_SCENE_KEYS) - {"name", "description"}
    if unknown:
        raise inputs.InputError(f"scene {args.scene}: unknown keys {', '.join(sorted(unknown))}; "
                                f"accepted: {', '.join(_SCENE_KEYS)}")
    for table in {id(data): data, id(particles): particles}.values():  # the rule of every scene's names
        if "name" in table:
            inputs.name(table["name"], f"scene {args.scene}: name")
    for key, attr in _SCENE_KEYS.items():
        if key in particles:
            v = particles[key]
            if isinstance(v, bool) or not isinstance(v, (str, int, float, list)):
                raise inputs.InputError(f"scene {args.scene}: {key} must be a string, number or list")
            setattr(args, attr.replace("-", "_"), ",".join(map(str, v)) if isinstance(v, list) else str(v))


def _lattice(args: argparse.Namespace) -> int:
    from sphsym.apps import particles
    from sphsym.apps.figures import lattice_convergence, lattice_noise
    from sphsym.apps.lattices import LATTICES

    if args.scene:
        _scene(args)
    out = folder(args.out, "--out")
    files = outputs(*((out / n, n) for n in ("lattice-convergence.csv", "lattice-noise.csv", "lattice.json")))

    def numbers(text: str, what: str, *, positive: bool, most: int) -> list[float]:
        """Exact decimals, each checked against its range before any float is made (1e4000 overflows)."""
        vals = []
        for part in text.split(","):
            x = inputs.exact(part.strip(), what)
            if (positive and x <= 0) or x < 0 or x > most:
                raise inputs.InputError(f"{what} = {inputs.short_input(part.strip())}; accepted: numbers "
                                        f"{'> 0' if positive else '>= 0'} and at most {most}")
            vals.append(float(x))
        return vals

    lats = [s.strip() for s in args.lattice.split(",")]
    for lat in [*lats, args.noise_lattice]:
        if lat not in LATTICES:
            raise inputs.InputError(f"unknown lattice {lat!r}; accepted: {', '.join(LATTICES)}")
    w = inputs.positive(args.omega, "omega")
    if not Fraction(1, 1000) <= w <= 1000:
        raise inputs.InputError(f"omega = {inputs.short_input(args.omega)}; accepted for particle sums: 0.001..1000 "
                                "(the support's extent grows as max(omega, omega^-1/2))")
    convs = (list(particles.APPLICABLE) if args.convention == "chain"
             else [particles.kernel(args.omega, c.strip()).convention for c in args.convention.split(",")])
    ratios = numbers(args.h_ratios, "h0/dx", positive=True, most=64)
    sigmas = numbers(args.sigma, "sigma", positive=True, most=10)  # sigma 0: no noise to measure (the ratio was 0/0)
    noise_h = numbers(args.noise_h, "noise h0/dx", positive=True, most=64)[0]
    if not args.realisations.isascii() or not args.realisations.isdigit() or not 2 <= int(args.realisations) <= 10_000:
        raise inputs.InputError(f"realisations = {inputs.short_input(args.realisations)}; give 2..10000")
    from sphsym.apps.lattices import check_memory

    # Both studies' memory is checked before either starts (the noise study's was found only after the first).
    check_memory(max(ratios) * particles.kernel(args.omega, convs[0], args.profile).reach + 1)
    check_memory(noise_h * max(particles.kernel(x, "consistent").reach for x in particles.NOISE_OMEGAS) + 1)
    # Every h0/dx must let the kernel reach a neighbour, or its sum is 0 and measures nothing.
    particles.check_reaches(particles.kernel(args.omega, convs[0], args.profile), ratios, lattices=lats,
                            offset=args.offset)
    particles.check_reaches(min((particles.kernel(x, "consistent") for x in particles.NOISE_OMEGAS),
                                key=lambda k: k.reach), [noise_h], lattices=[args.noise_lattice])
    from sphsym.api import cost

    reaches = [r * particles.kernel(args.omega, c, args.profile).reach for c in convs for r in ratios] * len(lats)
    noise_reach = noise_h * max(particles.kernel(x, "consistent").reach for x in particles.NOISE_OMEGAS)
    _hold(cost.lattice_seconds(sums=reaches, realisations=int(args.realisations), sigmas=len(sigmas),
                                     noise_reach=noise_reach, glass="glass" in [*lats, args.noise_lattice]),
                _budget(args), "the lattice study", "ask for fewer realisations, sigmas or h0/dx values")
    print("sphsym: lattice sums (convergence)", file=sys.stderr)
    conv_rows = particles.convergence(lattices=lats, conventions=convs, omega=args.omega, ratios=ratios,
                                      offset=args.offset, profile=args.profile)
    deadline.done("the lattice sums (convergence)")
    print("sphsym: perturbed lattices (noise)", file=sys.stderr)
    noise_rows = particles.noise(lattice=args.noise_lattice, sigmas=sigmas, h=noise_h,
                                 realisations=int(args.realisations))
    meta = {"generator": f"sphsym {__version__}", "command": " ".join(["sphsym", *_without_out(args.argv)]),
            "setting": f"unit number density, u_i = 0, C^k = 1, gamma = 5/3, profile {args.profile or 'monaghan-lattanzio'}"
                       " (convergence; the noise study uses the Monaghan-Lattanzio spline), paper ellipsoid",
            "not_applicable": ", ".join(c.code for c in particles.NOT_APPLICABLE) + " (reciprocal Jacobian: not a "
                              "vector field)"}
    files[0].write(particles.csv_text(conv_rows, meta))  # type: ignore[union-attr]
    files[1].write(particles.csv_text(noise_rows, meta))  # type: ignore[union-attr]
    summary = particles.summary(conv_rows, noise_rows)
    files[2].write(json.dumps({"metadata": meta, **summary}, indent=1) + "\n")  # type: ignore[union-attr]
    lattice_convergence(conv_rows, out)
    lattice_noise(noise_rows, out)
    if args.json:
        print(json.dumps({"metadata": meta, **summary}, indent=1))
        return 0
    for e in summary["convergence"]:  # an order the fit does not support in brackets, as in the README
        print(f"{e['lattice']:6} {e['convention']:20} " + "  ".join(
            f"dv{a}: continuum {e[a]['continuum']:.6f} sum {e[a]['sum']:.6f} order {particles.order_text(e[a])}"
            for a in "xz"))
    return 0


def _table(args: argparse.Namespace) -> int:
    from sphsym.apps.tables import grid, table

    def count(text: str, what: str) -> int:
        if len(text) > 8 or not (text.isascii() and text.isdigit()):  # int() would take 1_0, "²" and "١٢"
            raise inputs.InputError(f"{what} = {inputs.short_input(text)} is not an integer; accepted: 2..1000000 "
                                    "in the digits 0-9")
        return int(text)

    fmt = options.table_format(args, ("csv", "json"))
    target = output(args.out or "-", "--out")
    if args.roots_and_limits:
        if args.format == "csv":
            raise inputs.InputError("--roots-and-limits writes JSON; drop --format csv (or give a .json --out file)")
        from sphsym.apps.tables import roots_and_limits

        target.write(roots_and_limits(inputs.digits_value(args.digits)))
        return 0
    if args.omega and args.omega_range:
        raise inputs.InputError("give --omega or --omega-range, not both")
    _refuse_unused(args)
    if args.convention.strip() == "chain":
        from sphsym.model.conventions import ALL

        args.convention = ",".join(c.name for c in ALL if c.is_vector_field)
    setting, _ = _setting(args)
    from sphsym.api import cost

    # Count, estimate and refuse before the grid is built (a million exact omegas take a minute).
    digits = inputs.digits_value(args.digits)
    if args.omega:
        explicit = [w.strip() for given in args.omega for w in given.split(",")]
        if not explicit or any(not w for w in explicit):
            raise inputs.InputError(f"--omega {','.join(args.omega)!r} has an empty entry; give comma-separated "
                                    "decimals such as --omega 0.5,1,2")
        points = len(explicit)
    else:
        points = count(args.omega_range[2] if args.omega_range else args.points,
                       "N of --omega-range" if args.omega_range else "points") if args.omega_range or args.points \
            else 1000
    per_point = len(args.convention.split(","))
    cells = points * len(args.quantity.split(",")) * per_point
    integrated = points * per_point * sum(q.strip() in ("Ez", "Ezcorr") for q in args.quantity.split(","))
    _hold(cost.table_seconds(cells, digits, family=setting is None or setting.parameters == ("omega",),
                                   quadrature=integrated), _budget(args),
                f"a table of {cells} values at {digits} digits", "ask for fewer points or digits")
    if args.omega:
        omegas = explicit
    elif args.omega_range:
        lo, hi, _n = args.omega_range
        omegas = grid(lo, hi, points, spacing=args.spacing or "log")
    else:
        omegas = grid(args.omega_min or "0.5", args.omega_max or "2", points)
    text = table([q.strip() for q in args.quantity.split(",")], omegas, digits=digits,
                 convention=[c.strip() for c in args.convention.split(",")], gamma=args.gamma or "5/3",
                 fmt=fmt,
                 command=" ".join(["sphsym", *_without_out(args.argv)]), setting=setting)
    target.write(text)
    return 0


def _refuse_unused(args: argparse.Namespace) -> None:
    """An option that would be ignored is refused with the reason (a silent no-op hides a typo)."""
    grid_options = [o for o, v in (("--points", args.points), ("--omega-min", args.omega_min),
                                   ("--omega-max", args.omega_max)) if v is not None]
    if (args.omega or args.omega_range) and grid_options:
        raise inputs.InputError(f"{', '.join(grid_options)} set the default grid, which --omega and --omega-range "
                                "replace; give one or the other")
    if args.spacing is not None and not args.omega_range:
        raise inputs.InputError("--spacing applies to --omega-range only")
    if args.gamma is not None:
        from sphsym.api.quantities import QUANTITIES

        names = [q.strip() for q in args.quantity.split(",")]
        unused = [q for q in names if q in QUANTITIES and not QUANTITIES[q].uses_gamma]
        if unused and len(unused) == len(names):
            raise inputs.InputError(f"--gamma does not apply to {', '.join(unused)} (gamma cancels in S and E_z); "
                                    "it applies to dvx, dvy and dvz")


def _cache(args: argparse.Namespace) -> int:
    from sphsym.api import cache

    if args.action == "path":
        print(cache.cache_dir() or "disabled (SPHSYM_CACHE_DIR=off)")
        return 0
    try:
        n = cache.clear()
    except OSError as exc:
        raise inputs.InputError(f"cannot clear the cache: {exc.strerror or exc} ({exc.filename})") from None
    print(f"removed {n} cached entries from {cache.cache_dir()}")
    return 0


def _value(args: argparse.Namespace) -> int:
    from sphsym.api import cost

    options = {"gamma": args.gamma, "digits": args.digits, "convention": args.convention, "method": args.method}
    budget = _budget(args)
    digits = inputs.digits_value(args.digits)
    family = not args.scene
    _hold(cost.value_seconds(digits, args.method or "auto", family=family), budget,
                f"{args.quantity} at {digits} digits by {args.method or 'auto'}",
                "ask for fewer digits" + (" or the default method (auto)" if args.method else ""))
    from sphsym.api.values import value  # the one route (a stored program answers a first value without SymPy)

    setting, point = _setting(args)
    omega = args.omega
    if setting is not None and "omega" in point:
        omega = point.pop("omega")
    result = value(args.quantity, omega, setting=setting, parameters=point or None, **options)
    if args.json:
        d = result.as_dict()
        print(json.dumps({k: d[k] for k in JSON_KEYS}))
    else:
        bound = "<=" if result.rigorous else "~ (the method's own estimate, not a bound)"
        kernel = "" if result.profile == PAPER_PROFILE else f", {result.profile}"
        print(f"{result.quantity}(omega={result.omega}, gamma={result.gamma}, {result.convention}{kernel}) = "
              f"{result.value}  (|error| {bound} {result.error_bound}; {result.method})")
    return 0


def _roots(args: argparse.Namespace) -> int:
    from sphsym.api.analysis import roots
    from sphsym.model.conventions import parse
    from sphsym.model.setting import make_setting

    setting, _ = _setting(args)
    if setting is None:
        setting = make_setting(convention=args.convention or "paper")
    elif args.convention:
        setting = setting.with_convention(parse(args.convention))
    digits = inputs.digits_value(args.digits)
    from sphsym.api import cost

    _hold(cost.roots_seconds(digits), _budget(args), f"the roots of dvx and dvz at {digits} digits",
                "ask for fewer digits")
    out = {name: roots(name, digits=digits, setting=setting) for name in ("dvx", "dvz")}
    if args.json:
        print(json.dumps({name: [r.as_dict() for r in rs] for name, rs in out.items()}))
        return 0
    for name, rs in out.items():
        if not rs:
            print(f"{name} ({setting.convention.name}): no sign change for 1e-6 <= omega <= 1e6")
        for root in rs:
            print(f"{name} ({setting.convention.name}): omega = {root.value}  (|error| <= {root.error_bound}; {root.method})")
    return 0


def _checks_rendered(checks: list, fmt: str) -> str:
    """The checks as ``sphsym check`` writes them in ``fmt`` (json, markdown or text)."""
    from sphsym.apps.report import markdown_table, text_table

    if fmt == "json":
        return json.dumps([c.as_dict() for c in checks], indent=2) + "\n"
    if fmt == "markdown":
        return "# sphsym check\n\n" + markdown_table(checks) + "\n"
    return text_table(checks) + "\n"


def _check(args: argparse.Namespace) -> int:
    from sphsym.apps.report import summary, text_table
    from sphsym.ledger import run as ledger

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
        target.write(_checks_rendered(checks, fmt))  # type: ignore[union-attr]
    problems = ledger.failures(checks)
    if stdout_format != "text":
        sys.stdout.write(_checks_rendered(checks, stdout_format))
    elif not args.quiet:
        print(text_table(checks))
    print(f"{summary(checks)}; {len(problems)} problems", file=sys.stdout if stdout_format == "text" else sys.stderr)
    for p in problems:
        print(f"PROBLEM {p}", file=sys.stderr)
    return 1 if problems else 0


def _export_kernel(args: argparse.Namespace) -> int:
    """Parse the setting, check the output, then write what sphsym.api.export generates."""
    from sphsym.api.export import export_kernel
    from sphsym.model.setting import make_setting

    if args.tensor and args.shape:
        raise inputs.InputError("--tensor and --shape exclude each other; give one (--tensor: G per call)")
    target = output(args.out, "--out")
    values: dict = {} if args.omega is None else {"omega": inputs.positive(args.omega, "--omega")}
    name = None
    if args.scene:
        from sphsym.apps import scenes

        scene = scenes.load(args.scene)
        if len(scene.grid) != 1:
            raise inputs.InputError(f"scene {args.scene} has {len(scene.grid)} grid points; export-kernel takes one")
        setting, values = scene.setting(scene.conventions[0], scene.grid[0])
        setting = setting.with_convention(args.convention) if args.convention else setting
        if args.profile:
            setting = scenes.replace(setting, profile=make_setting(profile=args.profile).profile)
        name = scene.name
    else:
        if args.shape not in (None, "sphere", "paper-ellipsoid"):
            raise inputs.InputError(f"--shape {inputs.short_input(args.shape)}: accepted sphere, paper-ellipsoid; "
                                    "a tensor or rotated shape comes from a scene file")
        from sphsym.model.shape import sphere

        setting = make_setting(profile=args.profile, shape=sphere() if args.shape == "sphere" else None,
                               convention=args.convention or "consistent")
    target.write(export_kernel(setting, args.lang, tensor=args.tensor, values=values, scene=name,
                               with_test=args.with_test))
    return 0


def main(argv: list[str] | None = None) -> int:
    # A terminal that cannot encode a character (PYTHONIOENCODING=ascii, LANG=C) gets an escape, not a crash.
    for stream in (sys.stdout, sys.stderr):
        if hasattr(stream, "reconfigure"):
            stream.reconfigure(errors="backslashreplace")
    given = list(sys.argv[1:] if argv is None else argv)
    args = _parser(full_help=any(a in ("-h", "--help") for a in given)).parse_args(argv)
    args.argv = list(sys.argv[1:] if argv is None else argv)  # recorded in a table's metadata
    from sphsym.executor import SCHEDULER_ENV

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
        from sphsym.api import cache

        cache.cache_dir()  # a relative $SPHSYM_CACHE_DIR is refused now, before any work
        return {"value": _value, "roots": _roots, "check": _check, "bench": _bench,
                "cache": _cache, "table": _table, "report": _report, "show": _show,
                "lattice": _lattice, "run": _run, "profiles": _profiles,
                "check-kernel": _check_kernel, "conservation": _conservation,
                "export-kernel": _export_kernel}[args.command](args)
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
