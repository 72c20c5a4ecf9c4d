"""Values with bounds: closed forms and quadrature in mpmath and arb.

Every function returns an :class:`Estimate` -- a midpoint, a bound on its error, the
method, and whether the bound is rigorous (arb) or an estimate (mpmath's own).
Working precision is raised for the call and restored in ``finally`` blocks (the
context managers of mpmath and python-flint do this).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from fractions import Fraction
from functools import lru_cache

import mpmath
import numpy as np
import sympy as sp
from flint import acb, arb, ctx

from .backends import compile_expr, to_arb, to_mpf
from .closedform import ClosedForm, ElementaryForm
from .integrand import u


class NotCertified(ArithmeticError):
    """arb could not reach the requested accuracy within the precision cap."""


@dataclass(frozen=True)
class Estimate:
    """A value and a bound on |value - truth|.

    ``rigorous`` is True only for arb enclosures; mpmath's error is its own estimate.
    ``relative`` is False when only an absolute bound could be reached (near a zero).
    """

    mid: mpmath.mpf
    radius: mpmath.mpf
    method: str
    rigorous: bool
    relative: bool = True

    def contains(self, other: Estimate, *, slack: float = 1.0) -> bool:
        """Whether the two intervals overlap (each widened by ``slack``)."""
        return abs(self.mid - other.mid) <= slack * (self.radius + other.radius)


def _bits(digits: int) -> int:
    return int(math.ceil(digits * math.log2(10))) + 10


def _from_arb(x: arb, method: str, relative: bool = True) -> Estimate:
    return Estimate(mpmath.mpf(x.mid()), mpmath.mpf(x.rad()), method, True, relative)


@lru_cache(maxsize=256)
def _compiled(expr: sp.Expr, symbols: tuple[sp.Symbol, ...], backend: str) -> Callable:
    return compile_expr(expr, symbols, backend)


def _form(cf: ClosedForm, elementary: ElementaryForm | None, omega: Fraction) -> tuple[sp.Expr, str]:
    """The expression to evaluate: A + B L(s) unless it has a pole that cancels near omega."""
    if elementary is None:
        return cf.expr, "2F1"
    if elementary.pole:
        with mpmath.workdps(15):  # mpmath, not float: omega may be 1e-400
            t = _compiled(cf.t, (cf.param,), "mpmath")(to_mpf(omega))
        if abs(t) < 0.25:  # A and B cancel here; 2F1 is fast for small |t|
            return cf.expr, "2F1"
    return elementary.expr, elementary.basis.kind


def closed_form_arb(cf: ClosedForm, omega: Fraction, digits: int, *,
                    elementary: ElementaryForm | None = None, max_bits: int | None = None) -> Estimate:
    """Certified closed form: arb at rising precision until the relative radius is
    below 10**-(digits+2).

    With ``elementary`` the form A + B L(s) is used (one atan or log1p instead of
    2F1, whose cost grows without bound as t -> -1).  Fails (``NotCertified``) only
    when the value is so close to zero that the cap ``max_bits`` is reached; the
    caller may then accept an absolute bound.
    """
    expr, kind = _form(cf, elementary, omega)
    f = _compiled(expr, (cf.param,), "arb")
    goal = _bits(digits + 2)
    cap = max_bits or 8 * goal + 2000
    prec = goal + 30
    last = None
    while prec <= cap:
        with ctx.workprec(prec):
            value = f(to_arb(omega))
        if value.is_finite():
            last = value
            accuracy = value.rel_accuracy_bits()
            if accuracy >= goal:
                return _from_arb(value, f"closed form ({kind}), arb")
            # Cancellation costs about (prec - accuracy) bits; ask for that much more.
            prec = max(prec + 32, prec + (goal - accuracy) + 32)
        else:
            prec *= 2
    if last is None:
        raise NotCertified(f"arb gave no finite enclosure at omega = {omega}")
    raise NotCertified(f"closed form at omega = {omega} only certified to +/- {last.rad()}")


def closed_form_arb_absolute(cf: ClosedForm, omega: Fraction, digits: int, *,
                             elementary: ElementaryForm | None = None) -> Estimate:
    """An absolute bound: radius below 10**-(digits+2); used at or near a zero."""
    expr, kind = _form(cf, elementary, omega)
    f = _compiled(expr, (cf.param,), "arb")
    prec = _bits(digits + 2) + 30
    tol = arb(10) ** (-(digits + 2))
    while True:
        with ctx.workprec(prec):
            value = f(to_arb(omega))
        if value.is_finite() and value.rad() < tol:
            return _from_arb(value, f"closed form ({kind}), arb (absolute bound)", relative=False)
        prec *= 2
        if prec > 64 * _bits(digits + 2) + 4000:
            raise NotCertified(f"closed form at omega = {omega}: no enclosure reached")


def closed_form_mpmath(cf: ClosedForm, omega: Fraction, digits: int, *,
                       elementary: ElementaryForm | None = None) -> Estimate:
    """The closed form in mpmath at ``digits`` + guard digits (no rigorous bound).

    The error is estimated by re-evaluating with 20 more digits.
    """
    expr, kind = _form(cf, elementary, omega)
    f = _compiled(expr, (cf.param,), "mpmath")
    with mpmath.workdps(digits + 10):
        low = f(to_mpf(omega))
    with mpmath.workdps(digits + 30):
        high = f(to_mpf(omega))
        err = abs(high - low)
    return Estimate(+high, err, f"closed form ({kind}), mpmath", False)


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


def quad_mpmath(integrand: sp.Expr, param: sp.Symbol, omega: Fraction, digits: int, *,
                method: str = "tanh-sinh", var: sp.Symbol = u,
                interval: tuple = (-1, 1)) -> Estimate:
    """mpmath.quad of int integrand d(var) with its own error estimate.

    Fails silently (a wrong value with a small error estimate) when the integrand
    varies on a scale far below the interval -- far out in omega the u-integrand
    has a peak of width ~omega^(-3/2); the interval is therefore split at the peak.
    """
    f = _compiled(integrand, (var, param), "mpmath")
    with mpmath.workdps(digits + 10):
        w = to_mpf(omega)
        a, b = (mpmath.mpf(x) if not isinstance(x, sp.Expr) else mpmath.mpf(sp.N(x, digits + 20))
                for x in interval)
        points = [a, *[p for p in panels(w) if a < p < b], b] if var == u else [a, b]
        value, err = mpmath.quad(lambda x: f(x, w), points, method=method, error=True)
    # mpmath's own estimate can be optimistic near a peak (seen: 3e-21 actual against
    # 2e-21 stated at omega = 1e7); a second run at more precision and degree is added.
    with mpmath.workdps(digits + 20):
        w = to_mpf(omega)
        again = mpmath.quad(lambda x: f(x, w), [mpmath.mpf(p) for p in points], method=method,
                            maxdegree=10)
        err = 2 * (abs(err) + abs(again - value))
    return Estimate(+again, err, f"quadrature, mpmath {method}", False)


def quad_arb(integrand: sp.Expr, param: sp.Symbol, omega: Fraction, digits: int, *,
             var: sp.Symbol = u, interval: tuple = (-1, 1)) -> Estimate:
    """Rigorous enclosure by python-flint's ``acb.integral``.

    ``acb.integral`` does not raise when it fails to converge; it returns a wide
    ball.  The radius is checked here and a failure reported as ``NotCertified``.
    """
    f = _compiled(integrand, (var, param), "acb")
    goal = _bits(digits) - 6
    prec = _bits(digits + 2) + 20
    for _ in range(4):  # cancellation between panels costs bits: retry with what was lost
        value = _acb_integral(f, omega, interval, var, prec, digits)
        if value.is_finite() and value.rel_accuracy_bits() >= goal:
            break
        lost = goal - value.rel_accuracy_bits() if value.is_finite() else prec
        prec += max(lost, 0) + 64
    if not value.is_finite() or value.rel_accuracy_bits() < goal:
        raise NotCertified(f"acb.integral reached only +/- {value.rad()} at omega = {omega}")
    return _from_arb(value, "quadrature, arb acb.integral")


def _acb_integral(f: Callable, omega: Fraction, interval: tuple, var: sp.Symbol, prec: int,
                  digits: int) -> arb:
    with ctx.workprec(prec):
        w = acb(to_arb(omega))
        ends = [acb(to_arb(Fraction(int(x.p), int(x.q)))) if isinstance(x, sp.Rational)
                else acb(to_arb(Fraction(x))) if isinstance(x, int)
                else _arb_of_const(x) for x in interval]

        def g(x: acb, analytic: bool) -> acb:
            return f(x, w, analytic=analytic)

        cuts = [ends[0]]
        if var == u:
            with mpmath.workdps(digits + 20):
                cuts += [acb(arb(p)) for p in panels(to_mpf(omega)) if -1 < p < 1]
        cuts.append(ends[1])
        return sum((acb.integral(g, lo, hi) for lo, hi in zip(cuts, cuts[1:])), acb(0)).real


def _arb_of_const(x: sp.Expr) -> acb:
    return acb(compile_expr(x, (), "arb")())


# --- Double precision, vectorised ---------------------------------------------------


@dataclass(frozen=True)
class DoubleEstimate:
    """Values at an array of omega, each with an a-priori bound on its rounding error.

    The bound comes from counting roundings (``u`` = 2**-53 per operation, with the
    cancellation in A + B L priced by |A| + |B L| rather than |A + B L|), so it is an
    estimate, not an enclosure; the tests check it against arb at hypothesis-chosen
    points.  Where the value is near a zero the bound is absolute by nature.
    """

    omega: np.ndarray
    value: np.ndarray
    error: np.ndarray
    method: str
    #: (|A| + |B L|) / |A + B L|: how much the final sum cancels (1 = not at all).
    condition: np.ndarray
    rigorous: bool = False


_U = 2.0**-53
#: |t| below which a form with a cancelling pole is summed as its Taylor series.
SERIES_RADIUS = 0.4


def _operations(expr: sp.Expr) -> int:
    return sum(1 for node in sp.preorder_traversal(expr) if isinstance(node, (sp.Add, sp.Mul, sp.Pow, sp.Function)))


#: Extended precision for the ill-conditioned entries, where numpy has it (x86: 64-bit mantissa).
_EXTENDED = np.finfo(np.longdouble).nmant >= 63
_UL = float(np.finfo(np.longdouble).eps) / 2
#: Condition above which an entry is redone in longdouble (at or below it double stays within 4 ulp).
REFINE_ABOVE = 2.0


def _in_s(ef: ElementaryForm, expr: sp.Expr, sigma: sp.Symbol) -> sp.Expr | None:
    """``expr`` as a function of s (for the ellipsoid 3/omega^3 becomes 3 s), or None.

    Saves recomputing powers of omega for A and B in the double path; accepted only
    if it agrees with ``expr`` at a few omega.
    """
    for root in sp.solve(sp.Eq(ef.s, sigma), ef.param):
        candidate = sp.simplify(expr.subs(ef.param, root))
        points = (sp.Rational(1, 3), sp.Rational(7, 5), sp.Integer(4))
        if all(abs(sp.N(candidate.subs(sigma, ef.s.subs(ef.param, w)) - expr.subs(ef.param, w), 30)) < 1e-25
               for w in points):
            return candidate
    return None


@lru_cache(maxsize=64)
def _double_plan(ef: ElementaryForm) -> tuple:
    x = sp.Dummy("s")
    sigma = sp.Symbol("sigma", positive=True)
    a_s, b_s = _in_s(ef, ef.a, sigma), _in_s(ef, ef.b, sigma)
    plan = {}
    for backend in ("numpy", "longdouble"):
        if a_s is not None and b_s is not None:
            fa, fb = _compiled(a_s, (sigma,), backend), _compiled(b_s, (sigma,), backend)
            a_fn, b_fn = (lambda f: lambda w, s: f(s))(fa), (lambda f: lambda w, s: f(s))(fb)
        else:
            fa, fb = _compiled(ef.a, (ef.param,), backend), _compiled(ef.b, (ef.param,), backend)
            a_fn, b_fn = (lambda f: lambda w, s: f(w))(fa), (lambda f: lambda w, s: f(w))(fb)
        plan[backend] = (a_fn, b_fn, _compiled(ef.s, (ef.param,), backend), compile_expr(ef.basis(x), (x,), backend))
    series = np.array([float(c) for c in ef.series][::-1]) if ef.pole else None
    # L has at most 4 roundings of its own (tested) plus the error s brings in (|s L'/L| <= 1).
    cost = (_operations(ef.a) + 1, _operations(ef.b) + _operations(ef.s) + 6)
    return plan, series, cost


def _sum(plan: tuple, w: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(A, B L) at w in the precision of w's dtype."""
    a_fn, b_fn, s_fn, L_fn = plan
    s = np.asarray(s_fn(w), dtype=w.dtype)
    if s.shape != w.shape:
        s = np.broadcast_to(s, w.shape)
    a = np.broadcast_to(np.asarray(a_fn(w, s), dtype=w.dtype), w.shape)
    return a, b_fn(w, s) * L_fn(s)


def closed_form_double(ef: ElementaryForm, omega: np.ndarray, *, extended: bool = True) -> DoubleEstimate:
    """A + B L(s) in numpy double precision over an array of omega.

    The sum A + B L cancels near a zero of the value and, for the paper's dv_z, on
    all of 0.5 <= omega <= 2 (-4 + 3L with L near 1); there the double result carries
    ``condition`` times L's own rounding.  With ``extended`` the entries whose
    condition exceeds REFINE_ABOVE are recomputed in ``np.longdouble`` (64-bit mantissa on x86;
    skipped where longdouble is double), which keeps them within a few ulp unless
    the condition exceeds about 2000.  Where A and B have a cancelling pole
    (|t| < SERIES_RADIUS about t = 0) the Taylor series of the whole form is used.
    Entries where A or B overflow (omega^6 beyond 1e308) are evaluated in arb.
    """
    shape = np.shape(omega)
    w = np.asarray(omega, dtype=float).reshape(-1)  # 1-d inside, so masks can assign
    plan, series, (cost_a, cost_b) = _double_plan(ef)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        a, bl = _sum(plan["numpy"], w)
        value = a + bl
        size_a, size_bl = np.abs(a), np.abs(bl)
        size_v = np.abs(value)
        condition = size_a + size_bl
        condition /= size_v
        error = cost_a * size_a
        error += cost_b * size_bl
        error += size_v
        error *= _U
        near = np.zeros(w.shape, dtype=bool)
        if series is not None:
            t = np.broadcast_to(plan["numpy"][2](w), w.shape) - 1.0  # s - 1
            near = np.abs(t) < SERIES_RADIUS
            if near.any():
                tn = t[near]
                total = np.zeros_like(tn)
                magnitude = np.zeros_like(tn)
                for c in series:  # Horner, highest power first
                    total = total * tn + c
                    magnitude = magnitude * np.abs(tn) + abs(c)
                tail = np.max(np.abs(series[:4])) * np.abs(tn) ** len(series) / (1 - np.abs(tn))
                value[near] = total
                error[near] = 2 * len(series) * _U * magnitude + tail
                condition[near] = magnitude / np.abs(total)
        if extended and _EXTENDED:
            redo = condition > REFINE_ABOVE  # False where condition is nan (value nan or inf)
            if series is not None:
                redo &= ~near
            if redo.any():
                al, bll = _sum(plan["longdouble"], w[redo].astype(np.longdouble))
                vl = al + bll
                value[redo] = vl.astype(float)
                error[redo] = (_UL * (cost_a * np.abs(al) + cost_b * np.abs(bll))).astype(float) + _U * np.abs(value[redo])
        bad = ~np.isfinite(value + error)  # one pass; a finite but huge sum only costs an arb call
        for i in np.nonzero(bad)[0]:
            value[i], error[i] = _arb_entry(ef, float(w[i]))
    kind = ef.basis.kind
    value, error, condition = (np.asarray(x).reshape(shape) for x in (value, error, condition))
    return DoubleEstimate(w.reshape(shape), value, error, f"closed form ({kind}), numpy double", condition)


def _arb_entry(ef: ElementaryForm, x: float) -> tuple[float, float]:
    """One entry in arb, where double over- or underflows: the double nearest and its error."""
    f = _compiled(ef.expr, (ef.param,), "arb")
    for prec in (128, 512, 2048):
        with ctx.workprec(prec):
            v = f(to_arb(Fraction(x)))
            if v.is_finite() and v.rel_accuracy_bits() >= 60:
                near = float(v.mid())
                return near, float((v - arb(near)).abs_upper())
    return float("nan"), float("nan")
