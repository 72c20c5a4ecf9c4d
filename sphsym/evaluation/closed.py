"""Closed forms evaluated: certified in arb, estimated in mpmath.

The expression is A + B L(s) where it exists and has no pole near omega (one atan or
log1p), else the 2F1 sum, whose cost grows without bound as t -> -1.
"""

from __future__ import annotations

from collections.abc import Callable
from fractions import Fraction
from functools import lru_cache
from typing import Any

import mpmath
import sympy as sp
from flint import ctx

from sphsym.evaluation.backends import compile_expr, to_mpf
from sphsym.evaluation.estimate import Estimate, from_mpmath, to_arb
from sphsym.evaluation.precision import certified_form
from sphsym.symbolic.closedform import ClosedForm, ElementaryForm


@lru_cache(maxsize=256)
def compiled(expr: sp.Expr, symbols: tuple[sp.Symbol, ...], backend: str) -> Callable:
    return compile_expr(expr, symbols, backend)


def form(cf: ClosedForm, elementary: ElementaryForm | None, omega: Fraction) -> tuple[sp.Expr, str]:
    """The expression to evaluate: A + B L(s) unless it has a pole that cancels near omega."""
    if elementary is None:
        return cf.expr, "2F1"
    if elementary.pole:
        with mpmath.workdps(15):  # mpmath, not float: omega may be 1e-400
            t = compiled(cf.t, (cf.param,), "mpmath")(to_mpf(omega))
        if abs(t) < 0.25:  # A and B cancel here; 2F1 is fast for small |t|
            return cf.expr, "2F1"
    return elementary.expr, elementary.basis.kind


def ball_at(cf: ClosedForm, elementary: ElementaryForm | None, omega: Fraction) -> tuple[Callable[[int], Any], str]:
    """(at, kind): ``at(prec)`` is the closed form's arb ball at ``omega`` with ``prec`` bits."""
    expr, kind = form(cf, elementary, omega)
    f = compiled(expr, (cf.param,), "arb")

    def at(prec: int) -> Any:
        with ctx.workprec(prec):
            return f(to_arb(omega))

    return at, kind


def closed_form_arb(cf: ClosedForm, omega: Fraction, digits: int, *,
                    elementary: ElementaryForm | None = None, absolute: bool = True,
                    max_bits: int | None = None) -> Estimate:
    """Certified closed form: a ball whose relative radius is below 10**-digits.

    With ``elementary`` the form A + B L(s) is used.  Near a zero of the value only an
    absolute bound may be reachable; it is returned with status ``absolute`` unless
    ``absolute`` is False, in which case :class:`~sphsym.errors.NotCertified` is raised.
    """
    at, kind = ball_at(cf, elementary, omega)
    return certified_form(at, kind, omega, digits, absolute=absolute, max_bits=max_bits)


def closed_form_mpmath(cf: ClosedForm, omega: Fraction, digits: int, *,
                       elementary: ElementaryForm | None = None) -> Estimate:
    """The closed form in mpmath at ``digits`` + guard digits (no rigorous bound).

    The error is estimated by re-evaluating with 20 more digits.
    """
    expr, kind = form(cf, elementary, omega)
    f = compiled(expr, (cf.param,), "mpmath")
    with mpmath.workdps(digits + 10):
        low = f(to_mpf(omega))
    with mpmath.workdps(digits + 30):
        high = f(to_mpf(omega))
        err = abs(high - low)
    return from_mpmath(high, err, f"closed form ({kind}), mpmath")


__all__ = ["ball_at", "closed_form_arb", "closed_form_mpmath", "compiled", "form"]
