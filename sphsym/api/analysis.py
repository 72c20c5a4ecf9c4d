"""Roots, limits and leading asymptotics of the derived quantities.

Roots are located on a log-spaced scan whose signs arb proves, then narrowed by
bisection in arb: every bracket is certified by opposite signs at its ends, so a
root is reported only inside an interval of relative width 10**-digits that arb
proved to hold a sign change.  No double or mpmath step decides anything (a double
2F1 scan gave NaN and false sign changes under the reciprocal-volume conventions).
Limits are taken by SymPy on the elementary closed form and checked against arb
enclosures far out.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from fractions import Fraction

import numpy as np
from flint import ctx

from sphsym.api.quantities import integral, integral_names
from sphsym.errors import InputError, NotCertified, Unsupported
from sphsym.evaluation.backends import compile_expr
from sphsym.evaluation.closed import ball_at
from sphsym.evaluation.estimate import Estimate, render, to_arb
from sphsym.evaluation.precision import certify
from sphsym.model import inputs
from sphsym.model.conventions import Convention
from sphsym.model.setting import Setting, make_setting
from sphsym.model.symbols import omega
from sphsym.symbolic.limits import Limit, limits_of

SCAN = (-6.0, 6.0, 1201)  # log10 omega range and points of the scan
ROOT_METHOD = "arb sign scan, arb bisection"


@dataclass(frozen=True)
class Root:
    quantity: str
    convention: str
    value: str
    error_bound: str
    method: str
    estimate: Estimate | None = field(default=None, repr=False, compare=False)

    def as_dict(self) -> dict:
        return {k: getattr(self, k) for k in ("quantity", "convention", "value", "error_bound", "method")}


def _sign(d, x: Fraction, *, cap: int = 1 << 15) -> int:
    """The sign of the integral at x, proved by arb (0 only if arb cannot tell below ``cap`` bits).

    A relative accuracy of one digit excludes zero from the ball, so the shared
    precision loop with ``digits=1`` is a sign certificate.
    """
    at, _ = ball_at(d.closed_form, d.elementary, x)
    try:
        ball, _ = certify(at, digits=1, absolute=False, start_bits=64, cap_bits=cap, what="sign")
    except NotCertified:
        return 0
    return 1 if ball > 0 else -1


def _setting_of(conv: str | Convention | None, profile: object, setting: Setting | None) -> Setting:
    """The one Setting of a call: ``setting`` as it is, or one built from the loose arguments (both
    at once refused: the setting's convention is the one used, never a default beside it)."""
    if setting is not None:
        if conv is not None or profile is not None:
            raise InputError("give setting= or conv/profile, not both (the setting carries its convention and profile)")
        return setting
    return make_setting(profile=profile, convention="paper" if conv is None else conv)


def roots(name: str, conv: str | Convention | None = None, digits: int = 30, *, profile: object = None,
          setting: Setting | None = None) -> list[Root]:
    """Certified sign changes in omega of ``name`` for 1e-6 <= omega <= 1e6 (gamma - 1 > 0 does not move them).

    ``conv`` is a name (``paper``, the default, ``consistent``, ``J-N-G``) or a Convention and
    ``profile`` a profile; or ``setting`` names the whole kernel (its shape a family in omega).
    Each root is labelled with the setting's convention.
    """
    if name not in integral_names():
        raise Unsupported(f"roots are found for {', '.join(integral_names())}, not {name}")
    digits = inputs.digits_value(digits)
    base = _setting_of(conv, profile, setting)
    conv = base.convention
    d = integral(name, conv, base)
    if d.closed_form is None:
        raise Unsupported(f"{name} under {conv.name} has no closed form; roots need one")
    grid = [Fraction(float(w)) for w in np.logspace(*SCAN)]
    signs = [_sign(d, w) for w in grid]
    found: list[Root] = []
    for i in range(len(grid) - 1):
        if signs[i] * signs[i + 1] >= 0:
            if signs[i] == 0 or signs[i + 1] == 0:
                raise NotCertified(f"arb could not decide the sign of {name} near omega = {float(grid[i]):.6g}")
            continue
        lo, hi, s_lo = grid[i], grid[i + 1], signs[i]
        tolerance = Fraction(1, 10 ** (digits + 1))
        while hi - lo > tolerance * lo:
            mid = (lo + hi) / 2
            s = _sign(d, mid)
            if s == 0:
                raise NotCertified(f"arb could not decide the sign of {name} at omega = {float(mid):.17g}")
            if s == s_lo:
                lo = mid
            else:
                hi = mid
        est = Estimate((lo + hi) / 2, (hi - lo) / 2, ROOT_METHOD, True)
        text, bound, _ = render(est, digits)
        found.append(Root(name, conv.name, text, bound, ROOT_METHOD, est))
    return found


def limits(name: str, conv: str | Convention | None = None, *, setting: Setting | None = None) -> tuple[Limit, Limit]:
    """Limits of ``name`` as omega -> 0 and omega -> oo, with the leading term of a divergence,
    under ``conv`` (default ``paper``) or the ``setting``'s convention and profile."""
    base = _setting_of(conv, None, setting)
    conv = base.convention
    d = integral(name, conv, base)
    if d.closed_form is None:
        raise Unsupported(f"{name} under {conv.name} has no closed form; limits need one")
    return limits_of(d)


def check_limit_numerically(name: str, conv: Convention, lim: Limit, *, digits: int = 20) -> dict:
    """arb enclosures at omega = 10**-+k against the limit or the leading term."""
    d = integral(name, conv)
    f = compile_expr(d.closed_form.expr, (omega,), "arb")
    target = lim.leading if lim.leading is not None else lim.value
    g = compile_expr(target, (omega,), "arb")
    rows = []
    for k in (4, 8, 12):
        w = Fraction(1, 10**k) if lim.where == "0" else Fraction(10**k)
        with ctx.workdps(digits + 40):
            v = f(to_arb(w))
            t = g(to_arb(w))
            rows.append((k, float(v), float(t), float(abs(v - t))))
    return {"points": rows, "converging": rows[-1][3] < rows[0][3] or rows[-1][3] < 1e-6}
