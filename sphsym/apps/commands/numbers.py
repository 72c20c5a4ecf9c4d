"""``sphsym roots`` and ``sphsym table``: certified roots, and reference tables over a grid of omega."""

from __future__ import annotations

import argparse
import json

from sphsym.api import cost
from sphsym.api.analysis import roots
from sphsym.api.quantities import QUANTITIES
from sphsym.apps import options
from sphsym.apps.commands.common import budget, hold, recorded_command, setting_of
from sphsym.apps.outputs import output
from sphsym.apps.tables import grid, roots_and_limits, table
from sphsym.model import inputs
from sphsym.model.conventions import ALL, parse
from sphsym.model.setting import make_setting


def roots_command(args: argparse.Namespace) -> int:
    setting, _ = setting_of(args)
    if setting is None:
        setting = make_setting(convention=args.convention or "paper")
    elif args.convention:
        setting = setting.with_convention(parse(args.convention))
    digits = inputs.digits_value(args.digits)
    hold(cost.roots_seconds(digits), budget(args), f"the roots of dvx and dvz at {digits} digits",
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


def table_command(args: argparse.Namespace) -> int:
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
        target.write(roots_and_limits(inputs.digits_value(args.digits)))
        return 0
    if args.omega and args.omega_range:
        raise inputs.InputError("give --omega or --omega-range, not both")
    refuse_unused(args)
    if args.convention.strip() == "chain":
        args.convention = ",".join(c.name for c in ALL if c.is_vector_field)
    setting, _ = setting_of(args)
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
    hold(cost.table_seconds(cells, digits, family=setting is None or setting.parameters == ("omega",),
                                   quadrature=integrated), budget(args),
                f"a table of {cells} values at {digits} digits", "ask for fewer points or digits")
    if args.omega:
        omegas = explicit
    elif args.omega_range:
        lo, hi, _n = args.omega_range
        omegas = grid(lo, hi, points, spacing=args.spacing or "log")
    else:
        omegas = grid(args.omega_min or "0.5", args.omega_max or "2", points)
    text = table([q.strip() for q in args.quantity.split(",")], omegas, digits=digits,
                 convention=[c.strip() for c in args.convention.split(",")], gamma=args.gamma,
                 fmt=fmt,
                 command=recorded_command(args), setting=setting)
    target.write(text)
    return 0


def refuse_unused(args: argparse.Namespace) -> None:
    """An option that would be ignored is refused with the reason (a silent no-op hides a typo)."""
    grid_options = [o for o, v in (("--points", args.points), ("--omega-min", args.omega_min),
                                   ("--omega-max", args.omega_max)) if v is not None]
    if (args.omega or args.omega_range) and grid_options:
        raise inputs.InputError(f"{', '.join(grid_options)} set the default grid, which --omega and --omega-range "
                                "replace; give one or the other")
    if args.spacing is not None and not args.omega_range:
        raise inputs.InputError("--spacing applies to --omega-range only")
    if args.gamma is not None:
        names = [q.strip() for q in args.quantity.split(",")]
        unused = [q for q in names if q in QUANTITIES and not QUANTITIES[q].uses_gamma]
        if unused and len(unused) == len(names):
            raise inputs.InputError(f"--gamma does not apply to {', '.join(unused)} (gamma cancels in S and E_z); "
                                    "it applies to dvx, dvy and dvz")
