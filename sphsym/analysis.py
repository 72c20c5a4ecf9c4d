"""Roots, limits and leading asymptotics of the derived quantities.

Roots are located on a log-spaced scan of the double-precision closed form,
refined in mpmath and then certified with arb: a root is reported only when arb
proves opposite signs at both ends of an interval of relative width 10**-digits.
Limits are taken by SymPy on the elementary closed form and checked against arb
enclosures far out.
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction
from functools import lru_cache

import mpmath
import numpy as np
import sympy as sp
from flint import ctx

from .backends import compile_expr, to_arb, to_mpf
from .conventions import Convention
from .numerics import Estimate, closed_form_double
from .quantities import derive
from .result import certified_decimal
from .shape import omega

SCAN = (-6.0, 6.0, 1201)  # log10 omega range and points of the scan


@dataclass(frozen=True)
class Root:
    quantity: str
    convention: str
    value: str
    error_bound: str
    method: str


def _arb_sign(f, x: Fraction, prec: int) -> int:
    with ctx.workprec(prec):
        v = f(to_arb(x))
    if v > 0:
        return 1
    if v < 0:
        return -1
    return 0


def roots(name: str, conv: Convention, digits: int = 30) -> list[Root]:
    """Certified sign changes in omega of ``name`` (gamma - 1 > 0 does not move them)."""
    d = derive(name, conv)
    if d.closed_form is None:
        raise ValueError(f"{name} under {conv.name} has no closed form; roots need one")
    # A + B L(s) where it has no cancelling pole (then it is also what the scan uses), else 2F1.
    ef = d.elementary if d.elementary is not None and not d.elementary.pole else None
    expr = ef.expr if ef is not None else d.closed_form.expr
    f_mp = compile_expr(expr, (omega,), "mpmath")
    f_arb = compile_expr(expr, (omega,), "arb")
    grid = np.logspace(*SCAN)
    if ef is not None:
        values = closed_form_double(ef, grid).value
    else:
        f_np = compile_expr(expr, (omega,), "numpy")
        with np.errstate(all="ignore"):
            values = np.array([f_np(w) for w in grid], dtype=float)
    found: list[Root] = []
    for i in np.nonzero(np.sign(values[:-1]) * np.sign(values[1:]) < 0)[0]:
        with mpmath.workdps(digits + 15):
            lo, hi = mpmath.mpf(grid[i]), mpmath.mpf(grid[i + 1])
            x = mpmath.findroot(f_mp, (lo, hi), solver="anderson")
            half = abs(x) * mpmath.mpf(10) ** (-(digits + 1))
            a = _to_fraction(x - half)
            b = _to_fraction(x + half)
        bits = int(digits * 3.33) + 64
        sa, sb = _arb_sign(f_arb, a, bits), _arb_sign(f_arb, b, bits)
        if sa * sb >= 0:
            raise ArithmeticError(f"could not certify the root of {name} near {x}")
        mid = (a + b) / 2
        with mpmath.workdps(digits + 20):
            est = Estimate(to_mpf(mid), to_mpf((b - a) / 2), "", True)
            text, bound = certified_decimal(est, digits)
        found.append(Root(name, conv.name, text, bound,
                          "scan of closed form (double), mpmath findroot, arb sign certificate"))
    return found


def _to_fraction(x: mpmath.mpf) -> Fraction:
    sign, man, exp, _ = x._mpf_
    return (-1) ** sign * Fraction(int(man)) * Fraction(2) ** int(exp)


@dataclass(frozen=True)
class Limit:
    where: str  # "0" or "oo"
    value: sp.Expr  # the limit of the integral (without gamma - 1): a number or +-oo
    leading: sp.Expr | None  # leading term when divergent, in omega


@lru_cache(maxsize=32)
def limits(name: str, conv: Convention) -> tuple[Limit, Limit]:
    """Limits as omega -> 0 and omega -> oo, with the leading term of a divergence."""
    from .cache import cached

    d = derive(name, conv)
    if d.closed_form is None:
        raise ValueError(f"{name} under {conv.name} has no closed form; limits need one")

    def build() -> tuple:
        out = []
        for where in (sp.Integer(0), sp.oo):
            expr = _near(d, where)
            value = sp.limit(expr, omega, where)
            leading = _leading(expr, where) if value in (sp.oo, -sp.oo) else None
            out.append(Limit("0" if where == 0 else "oo", value, leading))
        return tuple(out)

    return cached("limits", (name, conv.code, d.closed_form.expr), build)  # type: ignore[return-value]


def _near(d, where: sp.Expr) -> sp.Expr:
    """The closed form in elementary functions, written for the side of omega = 1 that ``where`` is on.

    With A + B L(s): L = atan(x)/x, x = sqrt(s - 1), where s > 1, and atanh(x)/x,
    x = sqrt(1 - s), where s < 1 (asinh and asin for K); SymPy takes limits of these
    far faster than of the simplified hyperexpansion, and no branch of sqrt(s - 1) is
    involved.
    """
    ef = d.elementary
    if ef is None or ef.b == 0:
        return d.closed_form.elementary() if ef is None else ef.a
    above = bool(sp.limit(ef.s, omega, where) > 1)
    return ef.a + ef.b * ef.basis.real_form(ef.s, above)


def _leading(expr: sp.Expr, where: sp.Expr) -> sp.Expr | None:
    """The first power omega**p (p in halves) or log(omega) with a finite nonzero ratio."""
    candidates = []
    for twice in range(1, 13):
        p = sp.Rational(twice, 2)
        candidates.append(omega ** (-p) if where == 0 else omega**p)
    candidates.append(sp.log(omega) if where == sp.oo else -sp.log(omega))
    for c in sorted(candidates, key=lambda c: 0 if c.has(sp.log) else 1):
        ratio = sp.limit(expr / c, omega, where)
        if ratio.is_finite and ratio != 0:
            lead = ratio * c
            rest = sp.limit(expr - lead, omega, where)
            return lead + rest if rest.is_finite else lead
    return None


def check_limit_numerically(name: str, conv: Convention, lim: Limit, *, digits: int = 20) -> dict:
    """arb enclosures at omega = 10**-+k against the limit or the leading term."""
    d = derive(name, conv)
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
