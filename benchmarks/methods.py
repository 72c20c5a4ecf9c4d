"""What is measured per value: each quantity as a closed form and as an integral, by every
evaluation method sphsym has and by the hand-written baselines a user would write.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from fractions import Fraction

import mpmath
import numpy as np
import scipy.integrate
import sympy as sp
from flint import ctx

from sphsym.api.quantities import integral
from sphsym.api.values import value
from sphsym.evaluation.backends import compile_expr
from sphsym.evaluation.closed import closed_form_arb, closed_form_mpmath
from sphsym.evaluation.estimate import to_arb
from sphsym.evaluation.quadrature import quad_arb, quad_mpmath
from sphsym.model.conventions import parse
from sphsym.model.shape import omega as omega_symbol
from sphsym.model.shape import paper_ellipsoid, theta
from sphsym.symbolic.integrand import Integrand, u
from sphsym.symbolic.noise import derive as derive_noise
from sphsym.symbolic.noise import noise_expression


@dataclass
class Case:
    """One quantity: its closed forms, its integrand, and how the integral maps to it."""

    name: str
    closed: Callable[[Fraction, int], mpmath.mpf]  # the default certified path
    reference: Callable[[Fraction, int], mpmath.mpf]  # independent of ``closed`` where possible
    methods: Callable[[Fraction, int], dict[str, Callable[[], object]]]
    double: Callable[[float], tuple[Callable[[], object], Callable[[], object]]]  # (scipy, numpy)
    numpy_label: str = "numpy closed form, one value"


def _plain_quad(integrand: sp.Expr, var: sp.Symbol, interval: tuple, w: Fraction, digits: int,
                post: Callable = lambda x: x) -> Callable[[], object]:
    """mpmath.quad of the integrand with no help: the baseline a user would write first.

    Written as a user would: ``sympy.lambdify`` to mpmath (pi becomes ``mpmath.pi``,
    not a SymPy evaluation per call) and the interval's ends computed once.
    """
    f = sp.lambdify((var, omega_symbol), integrand, "mpmath")
    with mpmath.workdps(digits):
        a, b = (mpmath.mpf(sp.N(e, digits + 5)) for e in interval)

    def go():
        with mpmath.workdps(digits):
            x = mpmath.mpf(w.numerator) / w.denominator
            return post(mpmath.quad(lambda t: f(t, x), [a, b]))
    return go


def _split_quad(integrand: sp.Expr, var: sp.Symbol, w: Fraction, digits: int) -> Callable[[], object]:
    """mpmath.quad of the printed theta-integrand split at theta = pi/2 (where the flattened
    kernel's integrand peaks): the first thing a user adds when the plain call is slow."""
    f = sp.lambdify((var, omega_symbol), integrand, "mpmath")

    def go():
        with mpmath.workdps(digits):
            x = mpmath.mpf(w.numerator) / w.denominator
            return mpmath.quad(lambda t: f(t, x), [0, mpmath.pi / 2, mpmath.pi])
    return go


def _plain_acb(integrand: sp.Expr, var: sp.Symbol, w: Fraction, digits: int) -> Callable[[], object]:
    """python-flint's acb.integral of the printed theta-integrand on [0, pi], at the precision
    of the digits asked, no panels, no precision loop: what a flint user writes."""
    from flint import acb

    from sphsym.evaluation.precision import bits

    f = compile_expr(integrand, (var, omega_symbol), "acb")

    def go():
        with ctx.workprec(bits(digits) + 20):
            x = acb(to_arb(w))
            return acb.integral(lambda t, analytic: f(t, x, analytic=analytic), 0, acb.pi()).real.mid()
    return go


def velocity_case(name: str) -> Case:
    conv = parse("paper")
    d = integral(name, conv)
    cf, ef = d.closed_form, d.elementary
    printed = Integrand(paper_ellipsoid(), conv).reduced(*((0, 0) if name == "dvx" else (2, 2)))
    g_np = compile_expr(d.integrand, (u, omega_symbol), "numpy")
    f_2f1_np = compile_expr(cf.expr, (omega_symbol,), "numpy")

    def methods(w: Fraction, digits: int) -> dict[str, Callable[[], object]]:
        from sphsym.evaluation.closed import ball_at
        from sphsym.evaluation.precision import bits

        bare, _ = ball_at(cf, ef, w)
        return {
            "closed form (atan), arb": lambda: closed_form_arb(cf, w, digits, elementary=ef).mid,
            "closed form (2F1), arb": lambda: closed_form_arb(cf, w, digits, max_bits=200_000).mid,
            "closed form (atan), mpmath": lambda: closed_form_mpmath(cf, w, digits, elementary=ef).mid,
            "closed form (2F1), mpmath": lambda: closed_form_mpmath(cf, w, digits).mid,
            "arb acb.integral": lambda: quad_arb(d.integrand, omega_symbol, w, digits).mid,
            "mpmath tanh-sinh": lambda: quad_mpmath(d.integrand, omega_symbol, w, digits).mid,
            "mpmath Gauss-Legendre": lambda: quad_mpmath(d.integrand, omega_symbol, w, digits,
                                                         method="gauss-legendre").mid,
            "plain mpmath.quad (printed integrand)": _plain_quad(printed, theta, (0, sp.pi), w, digits),
            "plain mpmath.quad split at pi/2 (printed integrand)": _split_quad(printed, theta, w, digits),
            "plain acb.integral (printed integrand)": _plain_acb(printed, theta, w, digits),
            # gamma = 2 makes the (gamma - 1) prefactor 1, so the value is the integral itself.
            "sphsym.value (end to end)": lambda: value(name, w, gamma=2, digits=digits).estimate.mid,
            "bare arb A + B L(s) at the final precision": lambda: bare(bits(digits + 2) + 30).mid(),
        }

    def double(x: float):
        return (lambda: scipy.integrate.quad(lambda v: g_np(v, x), -1, 1, limit=200)[0],
                lambda: f_2f1_np(np.full(1, x))[0])

    return Case(
        name,
        closed=lambda w, digits: closed_form_arb(cf, w, digits, elementary=ef).mid,
        reference=lambda w, digits: closed_form_arb(cf, w, digits, max_bits=400_000).mid,
        methods=methods, double=double, numpy_label="numpy closed form (2F1 by scipy hyp2f1), one value",
    )


def noise_case() -> Case:
    """E_z = sqrt(J(omega)/J(1)), J = int_0^pi I_z^2 dtheta (Eq. 29)."""
    conv = parse("paper")
    n = derive_noise(conv)
    square = sp.expand(n.contribution**2)
    j1 = n.second_moment.subs(omega_symbol, 1)
    expr = noise_expression(conv)
    f_arb = compile_expr(expr, (omega_symbol,), "arb")
    f_mp = compile_expr(expr, (omega_symbol,), "mpmath")
    f_np = compile_expr(expr, (omega_symbol,), "numpy")
    sq_np = compile_expr(square, (theta, omega_symbol), "numpy")
    sq_mp = compile_expr(square, (theta, omega_symbol), "mpmath")
    sq_acb = compile_expr(square, (theta, omega_symbol), "acb")
    j1_np = float(j1)

    def closed(w: Fraction, digits: int) -> mpmath.mpf:
        with ctx.workdps(digits + 20):
            return mpmath.mpf(f_arb(to_arb(w)).mid())

    def post(integral):
        return mpmath.sqrt(integral / mpmath.mpf(sp.N(j1, mpmath.mp.dps + 5)))

    def quad(w: Fraction, digits: int, method: str):
        def go():
            with mpmath.workdps(digits + 10):
                x = mpmath.mpf(w.numerator) / w.denominator
                return post(mpmath.quad(lambda t: sq_mp(t, x), [0, mpmath.pi / 2, mpmath.pi], method=method))
        return go

    def acb_integral(w: Fraction, digits: int):
        def go():
            from flint import acb
            with ctx.workdps(digits + 10):
                x = acb(to_arb(w))
                total = acb.integral(lambda t, a: sq_acb(t, x, analytic=a), 0, acb.pi())
                return post(mpmath.mpf(total.real.mid()))
        return go

    def methods(w: Fraction, digits: int) -> dict[str, Callable[[], object]]:
        def mp_closed():
            with mpmath.workdps(digits + 10):
                return f_mp(mpmath.mpf(w.numerator) / w.denominator)
        return {
            "closed form (algebraic), arb": lambda: closed(w, digits),
            "closed form (algebraic), mpmath": mp_closed,
            "arb acb.integral": acb_integral(w, digits),
            "mpmath tanh-sinh": quad(w, digits, "tanh-sinh"),
            "mpmath Gauss-Legendre": quad(w, digits, "gauss-legendre"),
            "plain mpmath.quad (printed integrand)": _plain_quad(square, theta, (0, sp.pi), w, digits, post),
        }

    def double(x: float):
        return (lambda: float(np.sqrt(scipy.integrate.quad(lambda t: sq_np(t, x), 0, np.pi, limit=200)[0] / j1_np)),
                lambda: f_np(np.full(1, x))[0])

    # Algebraic closed form: the reference is the same expression at twice the digits.
    return Case("Ez", closed=closed, reference=closed, methods=methods, double=double,
                numpy_label="numpy closed form (algebraic), one value")
