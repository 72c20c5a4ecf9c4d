"""Double precision over arrays: A + B L(s) in numpy, with an a-priori rounding estimate.

The estimate comes from counting roundings (2**-53 per operation, with the
cancellation in A + B L priced by |A| + |B L| rather than |A + B L|), so it is an
estimate, not an enclosure; the tests check it against arb at hypothesis-chosen
points.  Where the value is near a zero the bound is absolute by nature.
"""

from __future__ import annotations

from fractions import Fraction
from functools import lru_cache

import numpy as np
import sympy as sp
from flint import arb, ctx

from sphsym.errors import NotCertified
from sphsym.evaluation.backends import compile_expr
from sphsym.evaluation.closed import compiled
from sphsym.evaluation.estimate import Estimate, to_arb
from sphsym.evaluation.precision import certify
from sphsym.model.symbols import sigma as _sigma
from sphsym.symbolic.closedform import ElementaryForm, solutions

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
    for root in solutions(sp.Eq(ef.s, sigma), ef.param):  # the family's inversion, solved once per process
        candidate = sp.simplify(expr.subs(ef.param, root))
        points = (sp.Rational(1, 3), sp.Rational(7, 5), sp.Integer(4))
        if all(abs(sp.N(candidate.subs(sigma, ef.s.subs(ef.param, w)) - expr.subs(ef.param, w), 30)) < 1e-25
               for w in points):
            return candidate
    return None


@lru_cache(maxsize=64)
def _double_plan(ef: ElementaryForm) -> tuple:
    x = sp.Dummy("s")
    sigma = _sigma
    a_s, b_s = _in_s(ef, ef.a, sigma), _in_s(ef, ef.b, sigma)
    plan = {}
    for backend in ("numpy", "longdouble"):
        if a_s is not None and b_s is not None:
            fa, fb = compiled(a_s, (sigma,), backend), compiled(b_s, (sigma,), backend)
            a_fn, b_fn = (lambda f: lambda w, s: f(s))(fa), (lambda f: lambda w, s: f(s))(fb)
        else:
            fa, fb = compiled(ef.a, (ef.param,), backend), compiled(ef.b, (ef.param,), backend)
            a_fn, b_fn = (lambda f: lambda w, s: f(w))(fa), (lambda f: lambda w, s: f(w))(fb)
        plan[backend] = (a_fn, b_fn, compiled(ef.s, (ef.param,), backend), compile_expr(ef.basis(x), (x,), backend))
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


def closed_form_double(ef: ElementaryForm, omega: np.ndarray, *, extended: bool = True) -> Estimate:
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
    return Estimate(value, error, f"closed form ({kind}), numpy double", False, omega=w.reshape(shape),
                    condition=condition)


def _arb_entry(ef: ElementaryForm, x: float) -> tuple[float, float]:
    """One entry in arb, where double over- or underflows: the double nearest and its error."""
    f = compiled(ef.expr, (ef.param,), "arb")

    def at(prec: int):
        with ctx.workprec(prec):
            return f(to_arb(Fraction(x)))

    try:
        v, _ = certify(at, digits=17, absolute=False, start_bits=128, cap_bits=2048, what="double path overflow entry")
    except NotCertified:
        return float("nan"), float("nan")
    with ctx.workprec(v.rel_accuracy_bits() + 64):
        near = float(v.mid())
        return near, float((v - arb(near)).abs_upper())


__all__ = ["REFINE_ABOVE", "SERIES_RADIUS", "closed_form_double"]
