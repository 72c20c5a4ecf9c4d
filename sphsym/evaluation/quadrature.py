"""Quadrature of the u-integrand: mpmath (tanh-sinh, Gauss-Legendre; an estimate) and acb.integral (certified).

The independent check on every closed form: these integrate the integrand itself,
on panels fitted to its peak, and share no algebra with the hypergeometric reduction.
"""

from __future__ import annotations

from collections.abc import Callable
from fractions import Fraction

import mpmath
import numpy as np
import sympy as sp
from flint import acb, arb, ctx

import sphsym.deadline as deadline
from sphsym.errors import NotCertified, Unsupported
from sphsym.evaluation.backends import compile_expr, to_mpf
from sphsym.evaluation.closed import compiled
from sphsym.evaluation.estimate import Estimate, from_arb, from_mpmath, to_arb
from sphsym.evaluation.kinks import smooth_pieces
from sphsym.evaluation.precision import bits, certify
from sphsym.evaluation.program import acb_integral
from sphsym.model import inputs
from sphsym.model.symbols import phi as _phi
from sphsym.model.symbols import theta as _theta
from sphsym.model.symbols import u
from sphsym.symbolic.cartesian import gauss_legendre


def panels(w: mpmath.mpf) -> list[mpmath.mpf]:
    """Interior break points in u for the ellipsoid integrands at omega = ``w``.

    The denominator a + (1 - a) u^2, a = omega^3, is small near u = 0 (width
    omega^(3/2)) for omega < 1 and near u = +-1 (distance omega^-3) for omega > 1;
    between that scale and 1 the integrand decays like a power, so one panel per
    decade keeps every panel smooth.
    """
    cube = w**3
    scale = mpmath.sqrt(cube) if cube < 1 else 1 / cube
    decades = int(mpmath.ceil(-mpmath.log10(scale))) + 2 if scale < 1 else 0
    steps = [scale * mpmath.mpf(10) ** j for j in range(-1, decades) if scale * 10**j < 1]
    marks = steps if cube < 1 else [1 - s for s in steps]
    return sorted({*(-m for m in marks), mpmath.mpf(0), *marks})


def _cancelled_digits(w: mpmath.mpf) -> int:
    """The digits 1 - u^2 loses next to u = +-1 at the peak of the u-integrand for omega = ``w`` > 1
    (the peak's distance from +-1 is omega^-3, :func:`panels`)."""
    return int(mpmath.ceil(3 * mpmath.log10(w))) if w > 1 else 0


def _checked(value: mpmath.mpf) -> mpmath.mpf:
    """``value``, after the budget's clock is read (the integrand is called thousands of times per
    quadrature, each call far costlier than a clock read): a long quadrature stops in time."""
    deadline.check()
    return value


def quad_mpmath(integrand: sp.Expr, param: sp.Symbol, omega: Fraction, digits: int, *,
                method: str = "tanh-sinh", var: sp.Symbol = u,
                interval: tuple = (-1, 1)) -> Estimate:
    """mpmath.quad of int integrand d(var) with its own error estimate.

    Fails silently (a wrong value with a small error estimate) when the integrand
    varies on a scale far below the interval -- far out in omega the u-integrand
    has a peak of width ~omega^(-3/2); the interval is therefore split at the peak.
    """
    # A kinked integrand (abs() in the shape) is integrated piece by piece, each piece smooth
    # (sphsym.evaluation.kinks); without a kink there is one piece, the integrand itself.
    pieces = [(compiled(p.expr, (var, param), "mpmath"), (p.lo, p.hi)) for p in smooth_pieces(integrand, var, interval)]
    # For omega > 1 the peak sits at 1 - u ~ omega^-3, where a + (1 - a) u^2 loses log10(omega^3)
    # digits to cancellation: without them mpmath never converged there (omega = 1e8 at 15 digits:
    # 8.4 s and 1e-9 of error, against 1 s and the digits asked for with them).
    digits += _cancelled_digits(to_mpf(omega)) if var == u else 0
    with mpmath.workdps(digits + 10):
        w = to_mpf(omega)
        runs = [(f, _points(ends, var, w, digits)) for f, ends in pieces]
        first = [mpmath.quad(lambda x, f=f: _checked(f(x, w)), points, method=method, error=True)
                 for f, points in runs]
        value, err = sum(v for v, _ in first), sum(abs(e) for _, e in first)
    deadline.done(f"the first mpmath quadrature at {digits + 10} digits (of two)", inner=True)
    # mpmath's own estimate can be optimistic near a peak (seen: 3e-21 actual against
    # 2e-21 stated at omega = 1e7); a second run at more precision and degree is added.
    with mpmath.workdps(digits + 20):
        w = to_mpf(omega)
        again = sum(mpmath.quad(lambda x, f=f: _checked(f(x, w)), [mpmath.mpf(p) for p in points], method=method,
                                maxdegree=10) for f, points in runs)
        err = 2 * (abs(err) + abs(again - value))
    return from_mpmath(again, err, f"quadrature, mpmath {method}")


def _points(interval: tuple, var: sp.Symbol, w: mpmath.mpf, digits: int) -> list[mpmath.mpf]:
    """The ends of ``interval`` in mpmath and, for the u-integral, the panels strictly between."""
    a, b = (mpmath.mpf(x) if not isinstance(x, sp.Expr) else mpmath.mpf(sp.N(x, digits + 20)) for x in interval)
    return [a, *[p for p in panels(w) if a < p < b], b] if var == u else [a, b]


def quad_arb(integrand: sp.Expr, param: sp.Symbol, omega: Fraction, digits: int, *,
             var: sp.Symbol = u, interval: tuple = (-1, 1), absolute: bool = False) -> Estimate:
    """Rigorous enclosure by python-flint's ``acb.integral``.

    ``acb.integral`` does not raise when it fails to converge; it returns a wide
    ball.  The radius is checked by :func:`~sphsym.evaluation.precision.certify` and a
    failure reported as :class:`~sphsym.errors.NotCertified`.
    """
    stray = integrand.free_symbols - {var, param}
    if stray:  # a symbol left unbound would reach acb.integral as a KeyError inside its callback

        raise Unsupported(f"the integrand still depends on {', '.join(sorted(map(str, stray)))}; give those "
                          "parameters values")
    # Cut at the kinks of abs() (sphsym.evaluation.kinks): acb.integral sees a smooth piece each time.
    pieces = [(compiled(p.expr, (var, param), "acb"), (p.lo, p.hi)) for p in smooth_pieces(integrand, var, interval)]
    start = bits(digits) + 20
    ball, status = certify(lambda prec: _acb_pieces(pieces, omega, var, prec, digits), digits=digits,
                           absolute=absolute, start_bits=start, cap_bits=4 * start + 256,
                           what=f"acb.integral at omega = {inputs.short(omega)}")
    return from_arb(ball, "quadrature, arb acb.integral", status=status)


def _acb_pieces(pieces: list[tuple[Callable, tuple]], omega: Fraction, var: sp.Symbol, prec: int,
                digits: int) -> arb:
    """The sum of the pieces' integrals (one piece where the integrand has no kink)."""
    total = _acb_integral(*pieces[0], omega, var, prec, digits)
    for f, interval in pieces[1:]:
        part = _acb_integral(f, interval, omega, var, prec, digits)
        with ctx.workprec(prec):  # the sum at the integrals' precision (not the default 53 bits)
            total += part
    return total


def _acb_integral(f: Callable, interval: tuple, omega: Fraction, var: sp.Symbol, prec: int,
                  digits: int) -> arb:
    # acb.integral keeps the Gauss-Legendre nodes of earlier integrals (at whatever precision
    # they were made) and reuses them, so the same integral at the same precision came back
    # with a radius that depended on what the process integrated before (seen: a scene's
    # bound printed 4.6E-25 warm, 4.7E-25 cold).  Freeing flint's caches first makes every
    # bound a function of its inputs alone, and regenerated reports byte-identical; beside
    # an integral it costs nothing measurable.  (Closed forms do not need it: their bounds
    # were already the same across processes, and there it would cost a third of a value.)
    ctx.cleanup()
    with ctx.workprec(prec):
        w = acb(to_arb(omega))
        ends = [acb(to_arb(Fraction(int(x.p), int(x.q)))) if isinstance(x, sp.Rational)
                else acb(to_arb(Fraction(x))) if isinstance(x, int)
                else _arb_of_const(x) for x in interval]

        def g(x: acb, analytic: bool) -> acb:
            deadline.check()  # also in a worker, which the budget's timer does not reach
            return f(x, w, analytic=analytic)

        cuts = [ends[0]]
        if var == u:
            with mpmath.workdps(digits + 20):
                lo, hi = (mpmath.mpf(sp.N(x, digits + 20)) for x in interval)
                cuts += [acb(arb(p)) for p in panels(to_mpf(omega)) if lo < p < hi]
        cuts.append(ends[1])
        # acb_integral: an exception inside g (the budget's SIGALRM, a Ctrl-C) comes out as itself
        # (seen: ``sphsym value dvx --omega 1e-3 --method quad-arb --digits 700 --budget 4`` ended in
        # an internal error, exit 70, not exit 4).
        return sum((acb_integral(g, lo, hi) for lo, hi in zip(cuts, cuts[1:])), acb(0)).real


def _arb_of_const(x: sp.Expr) -> acb:
    return acb(compile_expr(x, (), "arb")())


__all__ = ["panels", "quad_arb", "quad_mpmath"]


def sphere_product_rule(n_u: int = 96, n_phi: int = 64):
    """(theta, phi, weights) grids for int over the unit sphere of f(theta, phi) dOmega:
    Gauss-Legendre in u = cos(theta) times midpoints in phi (spectral for smooth periodic f).
    Double precision; its error is estimated by the caller (halving the grid)."""
    gu, wu = gauss_legendre(n_u)
    ph = (np.arange(n_phi) + 0.5) * 2 * np.pi / n_phi
    T, P = np.meshgrid(np.arccos(gu), ph, indexing="ij")
    return T, P, np.outer(wu, np.full(n_phi, 2 * np.pi / n_phi))


#: The grids (n_u, n_phi) of the 2-D rule, each twice the last: the error of one is estimated
#: by its distance from the one before.
#: The most digits the double-precision 2-D rule is asked for (its floor is about 1e-13 relative).
DOUBLE_DIGITS = 13
PRODUCT_GRIDS = ((24, 16), (48, 32), (96, 64), (192, 128), (384, 256), (768, 512))


def _small(err: float, value: float, digits: int) -> bool:
    """err ten times below the last of ``digits`` significant digits of ``value`` (absolute below 1)."""
    return err <= 0.1 * 10.0 ** -digits * max(abs(value), 1.0) if abs(value) < 1 else err <= 0.1 * 10.0 ** -digits * abs(value)


def product_rule_2d(angular: sp.Expr, digits: int) -> Estimate:
    """int over the unit sphere of ``angular``(theta, phi) dOmega, in double, refined until the
    estimated error is ten times below the last of ``digits`` significant digits.

    The rule (Gauss-Legendre in u = cos(theta) times midpoints in phi) converges
    spectrally for a smooth, periodic integrand; the error of each grid is estimated by
    its distances from the two grids before it (an estimate, not a bound:
    ``rigorous=False``), plus the double rounding of the sum.  When even the finest grid
    does not reach the digits, :class:`~sphsym.errors.NotCertified` says how many it gives.
    """
    if digits > DOUBLE_DIGITS:  # refused before any work: double precision cannot give them
        raise NotCertified(f"the 2-D product rule is in double precision: at most {DOUBLE_DIGITS} digits for a "
                           f"phi-dependent shape, not {digits}; ask for {DOUBLE_DIGITS} digits or fewer")
    f = sp.lambdify((_theta, _phi), angular, "numpy")
    values: list[float] = []
    err, value = float("inf"), float("nan")
    for n_u, n_phi in PRODUCT_GRIDS:
        T, P, W = sphere_product_rule(n_u, n_phi)
        with np.errstate(all="ignore"):
            terms = W * f(T, P) * np.ones_like(T)
        value = float(np.sum(terms))
        if not np.isfinite(value):
            raise NotCertified("the 2-D product rule met a non-finite integrand value (h = 0 or a pole on the sphere)")
        values.append(value)
        if len(values) >= 3:
            # Two successive halvings must both agree: the rule's nodes and weights and the integrand's
            # own cancellation near the poles leave a floor (seen: 5e-13 at 768 x 512, growing with
            # the grid) that one halving alone can mistake for convergence.
            err = abs(values[-1] - values[-2]) + abs(values[-2] - values[-3]) + 4e-16 * float(np.sum(np.abs(terms)))
            if _small(err, value, digits):
                status = "absolute" if abs(value) <= err else "relative"  # zero within the error: decimals, not digits
                return Estimate(Fraction(value), Fraction(err), f"2-D product rule {n_u} x {n_phi}, double (estimate)",
                                False, status)
    reached = max(0, int(-np.log10(max(err, 1e-300) / max(abs(value), 1.0))) - 1)
    raise NotCertified(f"the 2-D product rule in double reaches about {reached} digits for this phi-dependent shape "
                       f"(estimated error {err:.1e} at {PRODUCT_GRIDS[-1][0]} x {PRODUCT_GRIDS[-1][1]}); ask for "
                       f"{reached} digits or fewer")
