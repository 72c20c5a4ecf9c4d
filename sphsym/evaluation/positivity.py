"""A proof that a shape h(theta, phi) is positive and finite in every direction.

A kernel with h <= 0 in some direction is no kernel, and a sampled check misses zeros that
fall between its samples (``h0*abs(cos(theta))`` vanishes on the equator, ``sin(theta)**2``
at the poles: both passed a 24 x 12 grid).  Here the angles are covered by boxes and h is
evaluated on each box in interval arithmetic (arb): a box whose enclosure lies above 0 is
proved; a box whose centre gives h <= 0, or no real value, is a counterexample; any other box
is split.  Every direction, the poles and the seams included, is in some box, so ``proved``
is a proof, not a sample.

The search is bounded (boxes and the smallest box width), so a shape that only touches 0, or
comes closer to it than the bound resolves, is reported as not proved with where it is
closest: refused, with the reason, rather than accepted on faith.
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction

import sympy as sp
from flint import arb, ctx

from sphsym.model.symbols import phi, theta

#: Boxes examined before giving up, and the narrowest box (radians): enough to prove
#: h0*(1.0001 + cos(theta)) (minimum 1e-4 at the pole) in a few hundred boxes.
MAX_BOXES = 4000
MIN_WIDTH = 1e-9
PREC = 64

_UNARY = {sp.sin: arb.sin, sp.cos: arb.cos, sp.tan: arb.tan, sp.exp: arb.exp, sp.log: arb.log,
          sp.asin: arb.asin, sp.acos: arb.acos, sp.atan: arb.atan, sp.sinh: arb.sinh,
          sp.cosh: arb.cosh, sp.tanh: arb.tanh, sp.Abs: abs}


@dataclass(frozen=True)
class Positivity:
    """The outcome: ``proved``, else ``where`` (theta, phi) and ``why`` h fails or was not proved."""

    proved: bool
    boxes: int
    where: tuple[float, float] | None = None
    why: str = ""


class _NoEnclosure(Exception):
    """The expression has a part interval arithmetic cannot take (a function not listed)."""


def _ball(e: sp.Expr, env: dict[sp.Symbol, arb]) -> arb:
    if e.is_Symbol:
        return env[e]
    if e.is_Rational:
        return arb(int(e.p)) / int(e.q)
    if e is sp.pi:
        return arb.pi()
    if e is sp.E:
        return arb.const_e()
    if e.is_Float:
        return arb(Fraction(str(e)).numerator) / Fraction(str(e)).denominator
    if e.is_Add:
        total = arb(0)
        for a in e.args:
            total += _ball(a, env)
        return total
    if e.is_Mul:
        product = arb(1)
        for a in e.args:
            product *= _ball(a, env)
        return product
    if e.is_Pow:
        base, exponent = e.args
        b = _ball(base, env)
        if exponent.is_Integer:
            n = int(exponent)
            power = b**abs(n) if n else arb(1)
            return power if n >= 0 else 1 / power
        if exponent.is_Rational and exponent.q == 2:
            root = b.sqrt()
            n = int(exponent.p)
            return root ** n if n >= 0 else 1 / root ** (-n)
        return (_ball(exponent, env) * b.log()).exp()
    fn = _UNARY.get(e.func)
    if fn is not None and len(e.args) == 1:
        return fn(_ball(e.args[0], env))
    raise _NoEnclosure(type(e).__name__)


def _interval(lo: float, hi: float) -> arb:
    mid = (Fraction(lo) + Fraction(hi)) / 2
    rad = (Fraction(hi) - Fraction(lo)) / 2
    return arb(mid.numerator) / mid.denominator + arb(0, rad.numerator / rad.denominator * (1 + 2**-40))


def _point(x: float) -> arb:
    q = Fraction(x)
    return arb(q.numerator) / q.denominator


def _positive(ball: arb) -> bool:
    return ball.is_finite() and ball > 0


def prove_positive(h: sp.Expr) -> Positivity:
    """Prove h(theta, phi) > 0 and finite for every theta in [0, pi] and phi in [0, 2 pi].

    ``h`` must have no symbol but theta and phi (substitute h0 and the parameters first).
    A function interval arithmetic cannot enclose gives ``proved = False`` with the reason.

    Examples
    --------
    >>> import sympy as sp
    >>> from sphsym.model.symbols import theta
    >>> prove_positive(1 + sp.cos(theta) ** 2).proved
    True
    >>> prove_positive(sp.Abs(sp.cos(theta))).proved
    False
    """
    stray = h.free_symbols - {theta, phi}
    if stray:
        raise ValueError(f"h still depends on {', '.join(sorted(map(str, stray)))}")
    two_d = phi in h.free_symbols
    pi = 3.141592653589793
    # The boxes close over the true interval: pi in double is below pi, so widen the last box.
    top, right = pi * (1 + 2**-50), (2 * pi if two_d else 0.0) * (1 + 2**-50)
    queue = [(0.0, top, 0.0, right)]
    boxes = 0
    closest: tuple[float, tuple[float, float]] | None = None
    with ctx.workprec(PREC):
        while queue:
            boxes += 1
            if boxes > MAX_BOXES:
                break
            t0, t1, p0, p1 = queue.pop()
            env = {theta: _interval(t0, t1), phi: _interval(p0, p1)}
            try:
                enclosure = _ball(h, env)
            except _NoEnclosure as exc:
                return Positivity(False, boxes, None, f"interval arithmetic cannot enclose {exc.args[0]}")
            except (ZeroDivisionError, ValueError):
                enclosure = arb.nan()
            if _positive(enclosure):
                continue
            tc, pc = (t0 + t1) / 2, (p0 + p1) / 2
            try:
                centre = _ball(h, {theta: _point(tc), phi: _point(pc)})
            except (ZeroDivisionError, ValueError):
                centre = arb.nan()
            if not centre.is_finite():
                return Positivity(False, boxes, (tc, pc), "h has no finite real value there")
            if centre.upper() <= 0:
                return Positivity(False, boxes, (tc, pc), f"h = {float(centre.mid()):.3g} <= 0 there")
            low = float(centre.mid())
            if closest is None or low < closest[0]:
                closest = (low, (tc, pc))
            if max(t1 - t0, p1 - p0) < MIN_WIDTH:
                return Positivity(False, boxes, (tc, pc), "h may reach 0 or grow without bound there (no "
                                  f"proof down to boxes {MIN_WIDTH:g} rad wide)")
            if two_d and (p1 - p0) > (t1 - t0):
                queue += [(t0, t1, p0, pc), (t0, t1, pc, p1)]
            else:
                queue += [(t0, tc, p0, p1), (tc, t1, p0, p1)]
    where = closest[1] if closest else None
    if queue or boxes > MAX_BOXES:
        return Positivity(False, boxes, where, f"not proved within {MAX_BOXES} boxes (h comes close to 0)")
    return Positivity(True, boxes)


#: Sample points of a seam or a pole (k pi / SEAM_SAMPLES, k = 1 .. SEAM_SAMPLES - 1, and the ends)
#: and the working precision there: one point where the two sides' balls are disjoint proves a jump.
SEAM_SAMPLES, SEAM_PREC = 13, 128


def single_valued_problem(h: sp.Expr) -> str | None:
    """Why h(theta, phi) is not one function on the sphere, or None when it is.

    The angles cover the sphere with two seams: phi = 0 and phi = 2 pi name the same
    meridian, so h(theta, 2 pi) must equal h(theta, 0) for every theta (``h0*(1 + phi)``
    jumps by 2 pi h0 there); and theta = 0, theta = pi are single points, so h there must not
    depend on phi (``h0*(2 + cos(phi))`` takes every value from 1 to 3 at the pole).  Each
    difference is first reduced by SymPy (exact: ``cos(phi)`` at 2 pi is 1); one that is not
    0 is evaluated in interval arithmetic at sample points, and a ball that excludes 0 proves
    the jump; a difference neither reduced to 0 by ``simplify`` nor shown non-zero is
    reported as not proved (refused rather than taken on faith).

    >>> single_valued_problem(1 + sp.sin(theta) * sp.cos(phi)) is None
    True
    >>> print(single_valued_problem(1 + phi))  # doctest: +ELLIPSIS
    h(theta, phi = 2 pi) differs from h(theta, phi = 0)...
    """
    if phi not in h.free_symbols:
        return None
    seams = [(h.subs(phi, 2 * sp.pi) - h.subs(phi, 0), theta, sp.pi,
              "h(theta, phi = 2 pi) differs from h(theta, phi = 0) (phi = 0 and 2 pi are one meridian)"),
             (h.subs(theta, 0) - h.subs({theta: 0, phi: 0}), phi, 2 * sp.pi,
              "h at the pole theta = 0 depends on phi (the pole is one direction)"),
             (h.subs(theta, sp.pi) - h.subs({theta: sp.pi, phi: 0}), phi, 2 * sp.pi,
              "h at the pole theta = pi depends on phi (the pole is one direction)")]
    for difference, variable, top, what in seams:
        if difference == 0:
            continue
        with ctx.workprec(SEAM_PREC):
            for k in range(SEAM_SAMPLES + 1):
                at = arb.pi() * (2 if top != sp.pi else 1) * k / SEAM_SAMPLES
                try:
                    ball = _ball(difference, {variable: at})
                except (_NoEnclosure, ZeroDivisionError, ValueError):
                    continue
                if ball.is_finite() and (ball > 0 or ball < 0):
                    size = float(abs(ball).mid())
                    return f"{what}: at {variable} = {float(at.mid()):.4g} they differ by {size:.3g} h0"
        if sp.simplify(difference) != 0:
            return f"{what}: not proved equal (SymPy does not reduce their difference to 0)"
    return None


__all__ = ["MAX_BOXES", "Positivity", "prove_positive", "single_valued_problem"]
