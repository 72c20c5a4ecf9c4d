"""An integrand with |x| or sign(x) cut into smooth pieces, each with the branch that holds there.

A user's shape may hold ``abs`` (h = h0 (1 + a |cos theta|)); its gradient then holds sign(cos
theta), and the u-integrand Abs(u) and sign(u).  Neither is holomorphic at its argument's zeros,
so ``acb.integral`` (which needs an analytic integrand on each segment) has no translation for
them, and a Gauss rule over the kink converges only algebraically.  Cut at every zero of every
argument inside the interval, the integrand is on each piece one smooth expression: Abs(x) is
s x and sign(x) is s, with s = +-1 the sign of x at the piece's midpoint (an exact point, strictly
between two zeros, where x is proved nonzero in arb).  The pieces are what the quadratures
integrate; their sum is the integral.

Only exactly located zeros are accepted (SymPy's ``solveset`` gives them as a finite set of real
numbers that evaluate in arb): a cut placed near, not at, a zero would integrate the wrong branch
between the two, by an amount no bound would carry.
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp
from flint import arb, ctx

from sphsym.errors import Unsupported
from sphsym.evaluation.backends import compile_expr
from sphsym.model.symbols import phi, theta, u

#: The functions whose argument's sign decides a branch (what SymPy makes of |x| and its derivative).
KINKED = (sp.Abs, sp.sign)

#: Bits at which a zero is located and a midpoint's sign is proved (raised until decided, to this cap).
_START_BITS, _CAP_BITS = 128, 4096


@dataclass(frozen=True)
class Piece:
    """[lo, hi] (exact SymPy numbers) and the integrand there without Abs or sign of the variable."""

    lo: sp.Expr
    hi: sp.Expr
    expr: sp.Expr


def kinked(expr: sp.Expr, var: sp.Symbol) -> bool:
    """True when ``expr`` holds an Abs or sign whose argument depends on ``var``."""
    return any(f.args[0].has(var) for f in expr.atoms(*KINKED))


def _ball(x: sp.Expr, what: str) -> arb:
    """x (a real constant expression) as an arb ball, its sign decided: raised precision until the
    ball excludes 0, else refused (x is then 0, or too close to it to tell)."""
    f = compile_expr(x, (), "arb")
    prec = _START_BITS
    while prec <= _CAP_BITS:
        with ctx.workprec(prec):
            ball = f()
        if ball > 0 or ball < 0:
            return ball
        prec *= 2
    raise Unsupported(f"the sign of {what} could not be decided in arb; accepted: abs() of an argument whose "
                      "zeros in the interval are isolated")


def _zeros(arg: sp.Expr, var: sp.Symbol, lo: sp.Expr, hi: sp.Expr) -> list[sp.Expr]:
    """The zeros of ``arg`` strictly inside (lo, hi), exactly; refused where SymPy cannot list them."""
    found = sp.solveset(arg, var, sp.Interval.open(lo, hi))
    if found is sp.S.EmptySet:  # no zero inside: the sign is one on the whole interval
        return []
    # Real radicals only: a CRootOf (a quintic's zero) has no arb translation to cut at.
    if not isinstance(found, sp.FiniteSet) or any(z.has(sp.I) or z.has(sp.CRootOf) or not z.is_real
                                                  for z in found.args):
        raise Unsupported(f"the zeros of {arg} (inside abs() or its derivative sign()) in {var} on ({lo}, {hi}) "
                          "could not be found exactly; accepted: abs() of an expression whose zeros SymPy solves "
                          "in closed form (abs(cos(theta)), abs(cos(theta) - a), abs(cos(2*theta)) ...)")
    return list(found.args)


def _branch(expr: sp.Expr, var: sp.Symbol, mid: sp.Expr) -> sp.Expr:
    """``expr`` with every Abs(x) and sign(x) of ``var`` replaced by the branch that holds at ``mid``
    (innermost first: an outer argument is then free of the inner kink)."""
    signs: dict[sp.Expr, int] = {}  # one proof per argument (|x| and sign(x) share theirs)

    def chosen(f: sp.Expr) -> sp.Expr:
        x = f.args[0]
        if x not in signs:
            signs[x] = 1 if _ball(x.subs(var, mid), f"{x} at {var} = {mid}") > 0 else -1
        return signs[x] * x if isinstance(f, sp.Abs) else sp.Integer(signs[x])

    return expr.replace(lambda f: isinstance(f, KINKED) and f.args[0].has(var), chosen)


def smooth_pieces(expr: sp.Expr, var: sp.Symbol, interval: tuple) -> list[Piece]:
    """``expr`` on ``interval`` as smooth pieces: one piece, ``expr`` itself, where it has no kink
    in ``var``; else cut at every zero of every kinked argument.  A nested kink (an Abs inside an
    Abs's argument) is refused by :func:`_zeros` when SymPy cannot solve the outer argument."""
    lo, hi = (sp.sympify(x, strict=True) for x in interval)  # numbers and SymPy objects from the caller; never text
    if not kinked(expr, var):
        return [Piece(lo, hi, expr)]
    if expr.has(sp.Piecewise):
        raise Unsupported("an integrand with both abs() and a Piecewise cannot be cut into smooth pieces; "
                          "accepted: abs() of expressions in theta")
    cuts: dict[sp.Expr, float] = {}
    for f in expr.atoms(*KINKED):
        if f.args[0].has(var):
            for z in _zeros(f.args[0], var, lo, hi):
                cuts[z] = float(_ball(z - lo, f"the zero {z}").mid())  # z > lo: the open interval
    ordered = [lo, *sorted(cuts, key=cuts.__getitem__), hi]
    pieces = []
    for a, b in zip(ordered, ordered[1:]):
        if not _ball(b - a, f"the length of [{a}, {b}]") > 0:  # the order proved, no zero listed twice
            raise Unsupported(f"the zeros {a} and {b} of an abs() argument could not be ordered; accepted: abs() "
                              "of an argument with isolated zeros")
        # cancel: the branch is a sum of many terms over a common denominator once the kinks are
        # gone (|cos 8 theta|: 257 operations to 39, acb.integral 5.4 s to 0.02 s at 160 bits).
        pieces.append(Piece(a, b, sp.cancel(_branch(expr, var, (a + b) / 2))))
    return pieces


def kink_problem(h: sp.Expr) -> str | None:
    """Why an axisymmetric h (its parameters given values) with abs() of theta cannot be cut into
    smooth pieces, or None: checked at a scene's door, before any work, on h's own abs()
    arguments in u = cos(theta) (the gradient's sign() has the same arguments).  A shape that
    depends on phi goes to the 2-D product rule, which needs no cut."""
    if h.has(phi) or not kinked(h, theta):
        return None
    in_u = sp.expand_trig(h).subs(sp.sin(theta), sp.sqrt(1 - u**2)).subs(sp.cos(theta), u)
    if in_u.has(theta):
        in_u = in_u.subs(theta, sp.acos(u))
    try:
        for f in in_u.atoms(*KINKED):
            if f.args[0].has(u):
                for z in _zeros(f.args[0], u, sp.Integer(-1), sp.Integer(1)):
                    _ball(z + 1, f"the zero {z}")
    except Unsupported as exc:
        return str(exc)
    return None


__all__ = ["KINKED", "Piece", "kink_problem", "kinked", "smooth_pieces"]
