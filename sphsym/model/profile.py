"""Radial kernel profiles f(q), q = r/h, and the constants derived from them.

A kernel is w(x) = N f(r/h) with N chosen so that w integrates to one.  Everything
the engine needs from a profile -- its normalisation and its radial moments -- is
derived here by SymPy from the piecewise definition; nothing is typed in.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property, lru_cache

import flint
import numpy as np
import sympy as sp
from sympy.polys.polyerrors import BasePolynomialError, CoercionFailed

from sphsym.errors import InputError
from sphsym.model.expressions import parse
from sphsym.model.symbols import q


@dataclass(frozen=True)
class KernelProfile:
    """A compactly supported radial profile f(q) on 0 <= q <= ``support``.

    ``pieces`` are (expression in ``q``, upper end of its interval), in order; the
    profile is zero beyond the last end.  Polynomials keep every moment rational; other
    elementary pieces (the truncated Gaussian) give moments in closed form by SymPy.
    """

    name: str
    pieces: tuple[tuple[sp.Expr, sp.Rational], ...]

    @property
    def support(self) -> sp.Rational:
        return self.pieces[-1][1]

    @cached_property
    def expr(self) -> sp.Piecewise:
        """f(q) as a SymPy Piecewise."""
        args = [(p, q <= b) for p, b in self.pieces]
        return sp.Piecewise(*args, (0, True))

    def _integrate(self, integrand_of) -> sp.Rational:
        exact = _polynomial_integral(self.pieces, integrand_of)
        if exact is not None:
            return exact
        total = sp.Integer(0)
        lower = sp.Integer(0)
        for poly, upper in self.pieces:
            total += sp.integrate(integrand_of(poly), (q, lower, upper))
            lower = upper
        return sp.nsimplify(sp.simplify(total))

    @cached_property
    def _moments(self) -> dict[tuple[str, int], sp.Rational]:
        """Moments already integrated: a cold check asks for the same few hundreds of times."""
        return {}

    def moment(self, n: int) -> sp.Rational:
        """m_n = integral of q**n f(q) dq over the support."""
        key = ("m", n)
        if key not in self._moments:
            self._moments[key] = self._integrate(lambda p: q**n * p)
        return self._moments[key]

    def derivative_moment(self, n: int) -> sp.Rational:
        """m'_n = integral of q**n f'(q) dq (integrated piece by piece, no parts)."""
        key = ("dm", n)
        if key not in self._moments:
            self._moments[key] = self._integrate(lambda p: q**n * sp.diff(p, q))
        return self._moments[key]

    @cached_property
    def evaluation_pieces(self) -> tuple[tuple[sp.Expr, sp.Expr, sp.Rational], ...]:
        """(f, f', upper end) of each piece in the form numbers are computed from
        (:func:`stable_form`): (1 - q/2)^k is evaluated as a power of (2 - q), exact near the
        support's edge, never as the expanded polynomial whose terms cancel there (Wendland C4 gave
        +1.5e-14 at q = 1.999 where f' is -1.1e-15).  The symbolic work keeps :attr:`pieces`."""
        out, lower = [], sp.Integer(0)
        for p, end in self.pieces:
            if p.is_polynomial(q):
                out.append((stable_form(p, lower, end), stable_form(sp.diff(p, q), lower, end), end))
            else:
                out.append((p, sp.diff(p, q), end))
            lower = end
        return tuple(out)

    @cached_property
    def normalisation(self) -> sp.Expr:
        """kappa with w = kappa f(r/h) / h**3 normalised for a sphere: 1/(4 pi m_2).

        A rational m_2 (every polynomial profile) gives the canonical c/pi without ``simplify``,
        whose first call imports sympy.physics.units (0.2-0.4 s of every process's start)."""
        m2 = self.moment(2)
        if m2.is_Rational:
            return 1 / (4 * sp.pi * m2)
        return sp.simplify(1 / (4 * sp.pi * m2))

    def is_continuous(self) -> bool:
        """True when f is continuous and vanishes at the edge of its support.

        The radial moments of f' equal -n m_{n-1} only then; the engine relies on it.
        """
        for (left, end), (right, _) in zip(self.pieces, self.pieces[1:]):
            if sp.simplify(left.subs(q, end) - right.subs(q, end)) != 0:
                return False
        return sp.simplify(self.pieces[-1][0].subs(q, self.support)) == 0


def _polynomial_integral(pieces, integrand_of) -> sp.Rational | None:
    """The moment as an exact rational when every piece's integrand is a polynomial in q with
    rational coefficients (every profile but the truncated Gaussian), by the antiderivative of
    each piece; None otherwise.  The value ``sp.integrate`` and ``simplify`` give, at a hundredth
    of their cost (measured: the suite spent 19 s CPU in ``_integrate``)."""
    total, lower = sp.Integer(0), sp.Integer(0)
    for poly, upper in pieces:
        integrand = integrand_of(poly)
        if not (upper.is_Rational and lower.is_Rational and integrand.is_polynomial(q)):
            return None
        try:
            antiderivative = sp.Poly(integrand, q, domain="QQ").integrate()
        except (sp.PolynomialError, CoercionFailed):  # a coefficient that is not rational (pi, a symbol)
            return None
        total += antiderivative.eval(upper) - antiderivative.eval(lower)
        lower = upper
    return total


@lru_cache(maxsize=256)
def stable_form(poly: sp.Expr, lower: sp.Rational, upper: sp.Rational) -> sp.Expr:
    """``poly`` on [lower, upper] as its constant times its irreducible factors, each in Horner form
    in the variable (q, upper - q or q - lower) where its terms cancel least: the smallest largest,
    over 257 points, of sum |c_k t^k| / |sum c_k t^k| (the relative condition of evaluating it).
    The shifted variable is kept unevaluated, so no printer distributes a coefficient over it:
    the Wendland functions are then a power of (2 - q) times a well-conditioned factor, the quintic
    spline's middle piece (an irreducible quartic) a Horner form in 2 - q."""
    poly = sp.expand(poly)
    if poly.is_number:
        return poly
    coeff, factors = sp.factor_list(poly, q)
    grid = np.linspace(float(lower), float(upper), 257)
    t = sp.Symbol("t")
    result = sp.sympify(coeff, strict=True)  # a SymPy number from factor_list; never text
    for factor, multiplicity in factors:
        candidates = []
        for origin, sign in ((None, 1), (upper, -1), (lower, 1)):  # t = q, upper - q, q - lower
            in_t = sp.Poly(factor.subs(q, t) if origin is None else sp.expand(factor.subs(q, origin + sign * t)), t)
            cs = [float(c) for c in in_t.all_coeffs()[::-1]]
            x = grid if origin is None else sign * (grid - float(origin))
            terms = np.array([c * x**k for k, c in enumerate(cs)])
            with np.errstate(all="ignore"):
                cond = np.abs(terms).sum(0) / np.abs(terms.sum(0))
            cond = np.where(np.isfinite(cond), cond, 1.0)  # at a zero of the factor: a power of t there
            candidates.append((float(cond.max()), len(candidates), in_t, origin, sign))
        _, _, in_t, origin, sign = min(candidates)
        variable = q if origin is None else sp.UnevaluatedExpr(sign * (q - origin))
        result *= sp.horner(in_t.as_expr(), wrt=t).subs(t, variable) ** multiplicity
    return result


@lru_cache(maxsize=1)  # one instance, so its derived moments (cached properties) are computed once
def monaghan_lattanzio() -> KernelProfile:
    """The cubic B-spline of Monaghan & Lattanzio (1985), the paper's Eq. 8."""
    return KernelProfile(
        name="monaghan-lattanzio",
        pieces=(
            (1 - sp.Rational(3, 2) * q**2 + sp.Rational(3, 4) * q**3, sp.Integer(1)),
            (sp.Rational(1, 4) * (2 - q) ** 3, sp.Integer(2)),
        ),
    )


def _profile(name: str, *pieces: tuple[sp.Expr, int]) -> KernelProfile:
    return KernelProfile(name, tuple((sp.expand(p) if p.is_polynomial(q) else p, sp.Integer(end)) for p, end in pieces))


@lru_cache(maxsize=1)
def quintic_spline() -> KernelProfile:
    """The quintic B-spline (Morris 1996), support q <= 3."""
    return _profile("quintic-spline", ((3 - q) ** 5 - 6 * (2 - q) ** 5 + 15 * (1 - q) ** 5, 1),
                    ((3 - q) ** 5 - 6 * (2 - q) ** 5, 2), ((3 - q) ** 5, 3))


@lru_cache(maxsize=1)
def wendland_c2() -> KernelProfile:
    """Wendland's C2 function in 3D, (1 - q/2)^4 (1 + 2q), support q <= 2."""
    return _profile("wendland-c2", ((1 - q / 2) ** 4 * (1 + 2 * q), 2))


@lru_cache(maxsize=1)
def wendland_c4() -> KernelProfile:
    """Wendland's C4 function in 3D, (1 - q/2)^6 (1 + 3q + 35 q^2/12), support q <= 2."""
    return _profile("wendland-c4", ((1 - q / 2) ** 6 * (1 + 3 * q + sp.Rational(35, 12) * q**2), 2))


@lru_cache(maxsize=1)
def wendland_c6() -> KernelProfile:
    """Wendland's C6 function in 3D, (1 - q/2)^8 (1 + 4q + 25 q^2/4 + 4 q^3), support q <= 2."""
    return _profile("wendland-c6", ((1 - q / 2) ** 8 * (1 + 4 * q + sp.Rational(25, 4) * q**2 + 4 * q**3), 2))


@lru_cache(maxsize=1)
def gaussian_truncated() -> KernelProfile:
    """exp(-q^2) - exp(-9), cut at q = 3 (shifted so that it is continuous there)."""
    return _profile("gaussian-truncated", (sp.exp(-q**2) - sp.exp(-9), 3))


#: Functions analytic on the whole real line: smooth wherever their argument is.
_ENTIRE = (sp.exp, sp.sin, sp.cos, sp.sinh, sp.cosh, sp.tanh, sp.atan)
#: Functions with a jump or a kink (or defined by cases): never smooth across the point where they switch.
_KINKED = (sp.Abs, sp.sign, sp.floor, sp.ceiling, sp.Max, sp.Min, sp.Heaviside, sp.Piecewise, sp.frac)
SMOOTH_ACCEPTED = ("accepted: polynomials in q, exp, sin, cos, sinh, cosh, tanh, atan of such expressions, and "
                   "division, sqrt, log, tan, asin, acos, non-integer powers only of expressions that do not "
                   "vanish (or stay > 0) on the piece's interval")
_ARB_STEPS = 512  # interval evaluations allowed per proof (bisection of the piece's interval)


def smoothness_problem(expr: sp.Expr, lower: sp.Rational, upper: sp.Rational) -> str | None:
    """Why ``expr`` is not shown analytic on the closed interval [lower, upper] of q, or None.

    The engine differentiates each piece on its own and integrates q^n f'(q) piece by
    piece, so a jump or kink inside a piece (abs, sign, floor, a pole) loses its delta term
    and gives a wrong certified number.  Continuity between pieces is checked elsewhere;
    here each piece must be built from a whitelist of analytic operations, and every
    division, log, sqrt or non-integer power must have an argument proven non-zero
    (positive) on the whole closed interval: a polynomial argument by exact real-root
    counting (SymPy), any other by interval arithmetic (python-flint arb) on bisected
    subintervals.  What cannot be proven is refused."""
    done: set[sp.Basic] = set()

    def walk(e: sp.Basic) -> str | None:
        if e in done:
            return None
        done.add(e)
        if isinstance(e, _KINKED):
            return (f"{_show(e)} is not smooth on [{lower}, {upper}] (abs, sign, floor, ceiling, max/min, "
                    "Heaviside, Piecewise are refused)")
        if not e.free_symbols and e.is_extended_real is False:
            return f"{_show(e)} is not a real number"
        if e.is_Symbol:
            return None if e == q else f"{_show(e)} is not the variable q"
        if e.is_Number:
            return None if e.is_Rational or e.is_Float else f"{_show(e)} is not a finite real number"
        if e.is_NumberSymbol:  # pi, E
            return None
        if e.is_Add or e.is_Mul:
            return next((w for a in e.args if (w := walk(a))), None)
        if e.is_Pow:
            base, exponent = e.args
            why = walk(base) or walk(exponent)
            if why:
                return why
            if exponent.is_Integer and exponent >= 0:
                return None
            need = "nonzero" if exponent.is_Integer else "positive"
            return _needs(e, base, need, lower, upper)
        if isinstance(e, _ENTIRE):
            return walk(e.args[0])
        if isinstance(e, sp.log):
            return walk(e.args[0]) or _needs(e, e.args[0], "positive", lower, upper)
        if isinstance(e, sp.tan):
            return walk(e.args[0]) or _needs(e, sp.cos(e.args[0]), "nonzero", lower, upper)
        if isinstance(e, (sp.asin, sp.acos)):
            return walk(e.args[0]) or _needs(e, 1 - e.args[0] ** 2, "positive", lower, upper)
        return f"{_show(e)} is not on the list of functions analytic on [{lower}, {upper}]"

    return walk(expr)


def _needs(e: sp.Expr, arg: sp.Expr, need: str, lower: sp.Rational, upper: sp.Rational) -> str | None:
    """None when ``arg`` is proven ``need`` ("nonzero" or "positive") on [lower, upper],
    else the reason naming ``e``, the operation that requires it."""
    where = _proof_failure(arg, need, lower, upper)
    if where is None:
        return None
    return (f"{_show(e)} is not smooth on [{lower}, {upper}]: {_show(arg)} {where} "
            f"({'a divisor must not vanish' if need == 'nonzero' else 'sqrt, log and non-integer powers need > 0'})")


def _proof_failure(arg: sp.Expr, need: str, lower: sp.Rational, upper: sp.Rational) -> str | None:
    """None if ``arg`` is proven nonzero (positive) on [lower, upper]; else where it fails."""
    try:
        poly = sp.Poly(arg, q, domain="QQ")
    except BasePolynomialError:  # not a polynomial with rational coefficients: interval arithmetic
        poly = None
    if poly is not None:  # exact: count the real roots in the closed interval
        if poly.is_zero:
            return "is identically 0"
        if poly.count_roots(lower, upper) > 0:
            (a, b), _ = poly.intervals(inf=lower, sup=upper, eps=sp.Rational(1, 10**6))[0]
            return f"vanishes at q = {_show(a) if a == b else sp.Float((a + b) / 2, 6)}"
        if need == "positive" and poly.eval(lower) < 0:
            return f"is negative (at q = {lower})"
        return None
    return _arb_failure(arg, need, lower, upper)


def _arb_failure(arg: sp.Expr, need: str, lower: sp.Rational, upper: sp.Rational) -> str | None:
    """Interval arithmetic (arb balls) over bisected subintervals of [lower, upper]: None when
    every subinterval's enclosure of ``arg`` excludes 0 (lies above 0 for "positive")."""
    todo = [(flint.fmpq(int(lower.p), int(lower.q)), flint.fmpq(int(upper.p), int(upper.q)))]
    steps, smallest = 0, (todo[0][1] - todo[0][0]) / 2**12
    while todo:
        a, b = todo.pop()
        steps += 1
        ball = flint.arb((flint.arb(a) + flint.arb(b)) / 2, (flint.arb(b) - flint.arb(a)) / 2)
        value = _arb_eval(arg, ball)
        if value is not None and value.is_finite() and (value > 0 or (need == "nonzero" and value < 0)):
            continue
        if value is not None and need == "positive" and value.is_finite() and value < 0:
            return f"is negative near q = {_show(sp.Rational(int(a.p), int(a.q)))}"
        if steps >= _ARB_STEPS or b - a <= smallest:
            return f"cannot be shown {'> 0' if need == 'positive' else 'nonzero'} near q = " \
                   f"{_show(sp.Rational(int(a.p), int(a.q)))}"
        mid = (a + b) / 2
        todo += [(mid, b), (a, mid)]
    return None


_ARB_FUNCTIONS = {sp.exp: "exp", sp.log: "log", sp.sin: "sin", sp.cos: "cos", sp.tan: "tan", sp.sinh: "sinh",
                  sp.cosh: "cosh", sp.tanh: "tanh", sp.atan: "atan", sp.asin: "asin", sp.acos: "acos"}


def _arb_eval(e: sp.Expr, ball):  # noqa: ANN001, ANN202 -- flint.arb in and out (flint ships no type hints)
    """An arb enclosure of ``e`` for q in ``ball``, or None for an operation it does not know."""
    if e == q:
        return ball
    if e.is_Rational:
        return flint.arb(flint.fmpq(int(e.p), int(e.q)))
    if e is sp.pi:
        return flint.arb.pi()
    if e is sp.E:
        return flint.arb(1).exp()
    args = [_arb_eval(a, ball) for a in e.args]
    if any(a is None for a in args):
        return None
    if e.is_Add:
        return sum(args[1:], args[0])
    if e.is_Mul:
        out = args[0]
        for a in args[1:]:
            out = out * a
        return out
    if e.is_Pow:
        if e.args[1].is_Integer:
            n = int(e.args[1])
            return args[0] ** n if n >= 0 else 1 / args[0] ** (-n)
        return (args[1] * args[0].log()).exp()
    name = _ARB_FUNCTIONS.get(type(e))
    return getattr(args[0], name)() if name else None


def _show(e: sp.Basic) -> str:
    """``e`` as the user would type it (abs, not Abs)."""
    return sp.sstr(e).replace("Abs(", "abs(")


def from_pieces(name: str, pieces: list[tuple[str, str]]) -> KernelProfile:
    """A user's piecewise profile: (expression in q, upper end) pairs, ends increasing.

    The expressions come from scene files and are parsed by
    :func:`sphsym.model.expressions.parse` (never evaluated).  The profile is refused,
    with the reason, unless every piece is analytic on its closed interval
    (:func:`smoothness_problem`: a jump inside a piece would drop a delta term from f'),
    it is continuous, vanishes at the edge of its support
    (compact support) and has a positive normalisation integral.
    """
    if not isinstance(pieces, (list, tuple)) or not pieces or len(pieces) > 16:
        raise InputError(f"profile {name}: give 1..16 pieces as [expression in q, upper end]")
    out, last = [], sp.Integer(0)
    for i, piece in enumerate(pieces, 1):
        if not (isinstance(piece, (list, tuple)) and len(piece) == 2 and all(isinstance(x, str) for x in piece)):
            raise InputError(f"profile {name}: piece {i} must be [\"expression in q\", \"upper end\"]")
        expr = parse(piece[0], parameters={"q": q}, what=f"profile {name} piece {i}")
        if expr.free_symbols - {q}:
            raise InputError(f"profile {name} piece {i}: only q may appear (found "
                             f"{', '.join(sorted(map(str, expr.free_symbols - {q})))})")
        end = parse(piece[1], what=f"profile {name} end {i}")
        if not (end.is_Rational and end > last):
            raise InputError(f"profile {name}: end {i} = {piece[1]} must be a number above {last}")
        why = smoothness_problem(expr, last, end)
        if why:
            raise InputError(f"profile {name} piece {i}: {why}; {SMOOTH_ACCEPTED}")
        out.append((expr, end))
        last = end
    prof = KernelProfile(name, tuple(out))
    for (left, e), (right, _) in zip(out, out[1:]):
        if sp.simplify(left.subs(q, e) - right.subs(q, e)) != 0:
            raise InputError(f"profile {name} is not continuous at q = {e}: {left.subs(q, e)} against "
                             f"{right.subs(q, e)}")
    if sp.simplify(out[-1][0].subs(q, last)) != 0:
        raise InputError(f"profile {name} does not vanish at the edge of its support q = {last} "
                         f"(f = {out[-1][0].subs(q, last)}); compact support needs f = 0 there")
    m2 = prof.moment(2)
    if not (m2.is_real and m2 > 0):
        raise InputError(f"profile {name} is not normalisable: int q^2 f dq = {m2} must be > 0")
    return prof


#: Every profile by name (the factory's name with - for _; tested equal to the profile's own
#: name); adding one is one entry.  Built lazily: constructing all six costs 0.1 s of import.
PROFILES = {f.__name__.replace("_", "-"): f for f in (monaghan_lattanzio, quintic_spline, wendland_c2, wendland_c4,
                                                       wendland_c6, gaussian_truncated)}
