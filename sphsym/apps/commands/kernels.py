"""``sphsym check-kernel``, ``export-kernel`` and ``conservation``: does a kernel work, its source, and
the momentum of pair forces."""

from __future__ import annotations

import argparse
import dataclasses
import importlib.util
import math
import sys
from pathlib import Path

from sphsym.api import scene as scenes_api
from sphsym.api.conservation import conserves, measure, sweeps
from sphsym.api.export import export_kernel
from sphsym.api.lattices import LATTICES
from sphsym.api.scene_file import Particles
from sphsym.api.user_kernel import UserKernel
from sphsym.api.verdict import check_user_kernel
from sphsym.apps import options, scenes
from sphsym.apps.commands.common import figure_written, recorded_command
from sphsym.apps.figures import conservation_figure, consistency_figure
from sphsym.apps.outputs import companion, output
from sphsym.apps.tables import commented_csv
from sphsym.model import inputs
from sphsym.model.setting import make_setting, profile_of
from sphsym.model.shape import sphere
from sphsym.version import __version__


def check_kernel_command(args: argparse.Namespace) -> int:
    """The verdict of every point and convention of the scene (or of the user's code): the table on
    stdout, each defect with its measured value, bound and tolerance on stderr; exit 0 when every
    kernel works, 1 when one does not (for CI), 2 for bad input."""
    scene = scenes_api.load(args.scene)
    fmt = options.table_format(args, ("csv", "json"))
    machine = options.machine_stdout(args)  # the moments on stdout, in place of the verdict table
    target = output(args.out or "-", "--out")
    if scene.user_kernel is not None:
        if args.figure not in (None, "none"):
            raise inputs.InputError("--figure: a scene with user code ([kernel]) gets no figure; drop --figure")
        return check_user_kernel_command(args, scene, target, fmt, machine)
    figure = companion(target, args.figure)  # the consistency figure beside the table, checked now
    checked = scenes_api.kernel_check(scene)
    if not machine:
        print(scenes.summary_text(scenes.verdict_summary(checked)))
    for line in scenes.defect_lines(checked):
        print(f"sphsym: {line}", file=sys.stderr)
    if figure is not None:  # the consistency figure beside the table
        consistency_figure(scenes.verdict_rows(checked),
                           f"{scene.name}: distance from $F=-I$, $N=1$, $\\int\\nabla W=0$", Path(figure.given))
        figure_written(figure)
    if machine or args.out is not None:
        text = scenes.kernel_check_csv(scene, checked, recorded_command(args))
        target.write(options.json_of_csv(text) if fmt == "json" else text)
    return max(v.exit_status for _, _, v in checked)


def check_user_kernel_command(args: argparse.Namespace, scene, target, fmt: str, machine: bool) -> int:
    """The user's kernel code through the same verdict: imported only with --allow-code, from the
    file the scene names beside it (no search path), and said so on stderr."""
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
    spec_p = scene.particles or Particles(("fcc",), (2.0, 4.0, 8.0))
    verdict = check_user_kernel(kernel, lattices=spec_p.lattices, ratios=spec_p.h_ratios, offset=spec_p.offset)
    table = scenes.summary_text([{"lattice": r.lattice, "h0_dx": format(r.h0_dx, "g"),
                                "N": format(r.normalisation, ".10f") if r.normalisation is not None else "-",
                                "max |sum grad W|": format(max(abs(x) for x in r.zeroth), ".2e"),
                                "F = -I to digits": format(digits_of(r.error), ".1f"),
                                "corrected": format(digits_of(r.corrected_error), ".1f")} for r in verdict.lattices])
    if not machine:
        print(f"{table}\nverdict: {verdict.summary}")
    for line in scenes.defect_lines([({}, kernel.name, verdict)]):
        print(f"sphsym: {line}", file=sys.stderr)
    if machine or args.out is not None:
        text = scenes.user_kernel_csv(scene, verdict, recorded_command(args))
        target.write(options.json_of_csv(text) if fmt == "json" else text)
    return verdict.exit_status


def digits_of(error: float) -> float:
    """-log10 of an error: how many digits of the target a sum gives."""
    return float("inf") if error == 0 else max(0.0, -math.log10(error))


def conservation_command(args: argparse.Namespace) -> int:
    if args.lattice not in LATTICES:
        raise inputs.InputError(f"unknown lattice {args.lattice!r}; accepted: {', '.join(LATTICES)}")
    if not args.seed.isascii() or not args.seed.isdigit() or len(args.seed) > 9:
        raise inputs.InputError(f"seed = {inputs.short_input(args.seed)}; accepted: an integer 0..999999999")
    fmt = options.table_format(args, ("csv", "json"))
    target = output(args.out or "-", "--out")
    figure = companion(target, args.figure)  # against h0/dx and the anisotropy, checked now
    rows = measure(lattice=args.lattice, seed=int(args.seed))
    if figure is not None:
        conservation_figure(sweeps(lattice=args.lattice, seed=int(args.seed)), Path(figure.given))
        figure_written(figure)
    meta = {"generator": f"sphsym {__version__}", "command": recorded_command(args),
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


def export_kernel_command(args: argparse.Namespace) -> int:
    """Parse the setting, check the output, then write what sphsym.api.export generates."""

    if args.tensor and args.shape:
        raise inputs.InputError("--tensor and --shape exclude each other; give one (--tensor: G per call)")
    target = output(args.out, "--out")
    values: dict = {} if args.omega is None else {"omega": inputs.positive(args.omega, "--omega")}
    name = None
    if args.scene:
        scene = scenes_api.load(args.scene)
        if len(scene.grid) != 1:
            raise inputs.InputError(f"scene {args.scene} has {len(scene.grid)} grid points; export-kernel takes one")
        setting, values = scene.setting(scene.conventions[0], scene.grid[0])
        setting = setting.with_convention(args.convention) if args.convention else setting
        if args.profile:
            setting = dataclasses.replace(setting, profile=profile_of(args.profile))
        name = scene.name
    else:
        if args.shape not in (None, "sphere", "paper-ellipsoid"):
            raise inputs.InputError(f"--shape {inputs.short_input(args.shape)}: accepted sphere, paper-ellipsoid; "
                                    "a tensor or rotated shape comes from a scene file")
        setting = make_setting(profile=args.profile, shape=sphere() if args.shape == "sphere" else None,
                               convention=args.convention or "consistent")
    target.write(export_kernel(setting, args.lang, tensor=args.tensor, values=values, scene=name,
                               with_test=args.with_test))
    return 0
