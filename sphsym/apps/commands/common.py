"""What the commands share: the budget, the setting from --scene/--profile, the recorded command.

Kept light (no SymPy, numpy or matplotlib at import): ``sphsym value`` imports it on its fast start.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys

import sphsym.deadline as deadline
from sphsym.api import cost
from sphsym.model import inputs
from sphsym.model.setting import Setting, make_setting, profile_of


def figure_written(figure) -> None:  # noqa: ANN001 - an outputs.Output
    """The one line that says where a figure beside a table went."""
    print(f"sphsym: wrote the figure {inputs.printable(str(figure.given))}", file=sys.stderr)


def budget(args: argparse.Namespace) -> float:
    """The command's budget (seconds), read and checked; :func:`hold` enforces it."""
    return cost.budget_value(getattr(args, "budget", None))


def hold(seconds: float, budget: float, what: str, fewer: str) -> None:
    """Refuse work estimated beyond the budget, and only then hold the rest of the command to it
    (:mod:`sphsym.deadline`): the refusal, with its estimate, always comes before the timer can fire."""
    cost.within(seconds, budget, what, fewer)
    deadline.start(budget)


def setting_of(args: argparse.Namespace) -> tuple[Setting | None, dict]:
    """(setting, parameters) from --scene and --profile (None, {} when neither is given: the paper's kernel)."""
    if not getattr(args, "scene", None) and not getattr(args, "profile", None):
        return None, {}
    if args.scene:
        from sphsym.api import scene as scenes  # SymPy (0.3 s): only a command given --scene pays it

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


def recorded_command(args: argparse.Namespace) -> str:
    """The command as a table's metadata records it (:func:`_without_out`)."""
    return " ".join(["sphsym", *_without_out(args.argv)])
