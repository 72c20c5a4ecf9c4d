"""``sphsym value``: one certified value, printed or as JSON.

Kept light at import: ``sphsym value dvz --omega 2`` is the command line's fast start (a stored
program answers a process's first value without SymPy's reduction)."""

from __future__ import annotations

import argparse
import json

from sphsym.api import cost
from sphsym.api.result import JSON_KEYS, PAPER_PROFILE
from sphsym.api.values import value  # the one route
from sphsym.apps.commands.common import budget, hold, setting_of
from sphsym.model import inputs


def value_command(args: argparse.Namespace) -> int:
    options = {"gamma": args.gamma, "digits": args.digits, "convention": args.convention, "method": args.method}
    seconds = budget(args)
    digits = inputs.digits_value(args.digits)
    family = not args.scene
    hold(cost.value_seconds(digits, args.method or "auto", family=family), seconds,
                f"{args.quantity} at {digits} digits by {args.method or 'auto'}",
                "ask for fewer digits" + (" or the default method (auto)" if args.method else ""))
    setting, point = setting_of(args)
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
