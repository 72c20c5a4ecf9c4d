"""Closed forms of the theta integrals for axisymmetric ellipsoidal shapes.

After phi is integrated out and u = cos(theta), every integrand the conventions
produce for an ellipsoid is P(u) Q(u)**(-n) with Q = alpha + beta u**2 and n an
integer or half-integer.  Each even power of u then integrates to a Gauss
hypergeometric function,

    int_{-1}^{1} u^{2m} Q^{-n} du = 2 alpha^{-n} G(m, n, t),   t = beta/alpha,
    G(m, n, t) = 2F1(n, m + 1/2; m + 3/2; -t) / (2m + 1),

which is analytic at t = 0 (omega = 1), so the closed form has no 0/0 there and
stays valid on both sides of omega = 1.  ``elementary()`` rewrites it in atan/atanh.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property, lru_cache

import sympy as sp

from sphsym.errors import Unsupported
from sphsym.symbolic.integrand import u


class NoClosedForm(Unsupported):
    """The integrand is not of the form P(u) (alpha + beta u^2)^(-n)."""


@dataclass(frozen=True)
class Term:
    coefficient: sp.Expr  # of the parameter; already includes 2 alpha**(-n)
    m: int
    n: sp.Rational


@dataclass(frozen=True)
class ClosedForm:
    """sum of coefficient * G(m, n, t) over ``terms``; ``t`` an expression of ``param``."""

    param: sp.Symbol
    t: sp.Expr
    terms: tuple[Term, ...]

    @cached_property
    def expr(self) -> sp.Expr:
        """The closed form with 2F1 kept as ``hyper``."""
        return sp.Add(*[term.coefficient * moment(term.m, term.n, self.t) for term in self.terms])

    def elementary(self) -> sp.Expr:
        """The closed form in elementary functions (slow; for display and LaTeX)."""
        return sp.simplify(sp.hyperexpand(self.expr.rewrite(sp.hyper)))

    def at(self, value: sp.Expr) -> sp.Expr:
        return self.expr.subs(self.param, value)


class Moment(sp.Function):
    """G(m, n, t) = int_0^1 u^(2m) (1 + t u^2)^(-n) du = 2F1(n, m+1/2; m+3/2; -t)/(2m+1).

    Kept as its own function so SymPy does not cancel hypergeometric parameters
    (2F1(5/2, 3/2; 5/2; z) would silently become 1F0) before a backend sees it.
    """

    nargs = 3

    @classmethod
    def eval(cls, m, n, t):
        if n.is_integer and n <= 0:  # a polynomial in t
            k = int(-n)
            return sp.Add(*[sp.binomial(k, j) * t**j / (2 * m + 2 * j + 1) for j in range(k + 1)])
        if t.is_zero:
            return 1 / (2 * m + 1)
        return None

    def _eval_rewrite_as_hyper(self, m, n, t, **kwargs):
        return sp.hyper([n, m + sp.Rational(1, 2)], [m + sp.Rational(3, 2)], -t) / (2 * m + 1)

    def _eval_evalf(self, prec):
        return self.rewrite(sp.hyper)._eval_evalf(prec)

    def _latex(self, printer):
        m, n, t = (printer._print(a) for a in self.args)
        return rf"G_{{{m},{n}}}\left({t}\right)"


def moment(m: int, n: sp.Rational, t: sp.Expr) -> sp.Expr:
    return Moment(sp.Integer(m), sp.Rational(n), t)


# Remembered: every convention and profile of a shape has the same quadratic (the paper's
# ellipsoid: omega^3 u^2 - omega^3 - u^2), and its sign is decided by two simplify calls.
@lru_cache(maxsize=256)
def _canonical_quadratic(base: sp.Expr) -> tuple[sp.Expr, sp.Expr, int] | None:
    """(alpha, beta, sign) with base = sign (alpha + beta u^2), or None if not of that form."""
    poly = sp.Poly(sp.expand(base), u)
    if poly.degree() != 2 or poly.coeff_monomial(u) != 0:
        return None
    alpha, beta = poly.coeff_monomial(1), poly.coeff_monomial(u**2)
    # alpha > 0 for every parameter value decides the sign; test on the expression.
    if sp.simplify(alpha).is_positive:
        return alpha, beta, 1
    if sp.simplify(-alpha).is_positive:
        return -alpha, -beta, -1
    return None


def reduce(integrand: sp.Expr, param: sp.Symbol) -> ClosedForm:
    """The closed form of int_{-1}^{1} integrand du.

    Fails with :class:`NoClosedForm` unless all u-dependent factors are polynomials
    and powers of a single even quadratic alpha + beta u^2 in u.
    """
    expr = sp.factor(sp.cancel(sp.together(integrand)))
    constant = sp.Integer(1)
    poly = sp.Integer(1)
    quadratic: tuple[sp.Expr, sp.Expr] | None = None
    exponent = sp.Integer(0)
    for factor in sp.Mul.make_args(expr):
        base, power = factor.as_base_exp()
        if u not in factor.free_symbols:
            constant *= factor
            continue
        if u in power.free_symbols or u not in base.free_symbols:  # exp(P(u)) is (E, P(u)): no closed form here
            raise NoClosedForm(f"factor {factor} is not a power of a polynomial in u")
        if base.is_polynomial(u) and power.is_Integer and power > 0:
            canon = _canonical_quadratic(base) if sp.Poly(base, u).degree() == 2 else None
            if canon is None or quadratic is None or sp.simplify(canon[0] * quadratic[1] - canon[1] * quadratic[0]) != 0:
                poly *= factor
                continue
        canon = _canonical_quadratic(base) if base.is_polynomial(u) else None
        if canon is None:
            raise NoClosedForm(f"factor {factor} is not a power of an even quadratic in u")
        alpha, beta, sign = canon
        if quadratic is None:
            quadratic = (alpha, beta)
        elif sp.simplify(alpha * quadratic[1] - beta * quadratic[0]) != 0:
            raise NoClosedForm("two different quadratics in u")
        else:
            scale = sp.simplify(alpha / quadratic[0])
            constant *= scale**power
        if sign < 0:
            if not power.is_Integer:
                raise NoClosedForm(f"factor {factor} is not real on [-1, 1]")
            constant *= (-1) ** power
        exponent += power
    if quadratic is None:
        quadratic = (sp.Integer(1), sp.Integer(0))
    alpha, beta = quadratic
    n = -exponent
    coeffs = sp.Poly(sp.expand(poly), u).all_coeffs()[::-1]
    terms = []
    for j, c in enumerate(coeffs):
        if j % 2 or c == 0:
            continue  # odd powers integrate to zero on [-1, 1]
        coefficient = sp.simplify(2 * constant * c * alpha ** (-n))
        terms.append(Term(coefficient, j // 2, sp.Rational(n)))
    return ClosedForm(param=param, t=_ratio(beta, alpha), terms=tuple(terms))


@lru_cache(maxsize=256)
def _ratio(beta: sp.Expr, alpha: sp.Expr) -> sp.Expr:
    """t = beta / alpha simplified, once per quadratic."""
    return sp.simplify(beta / alpha)


# --- Reduction to one transcendental -------------------------------------------------
#
# Every G(m, n, t) with n an integer >= 1, or n a half-integer, is a rational (for
# half-integer n: algebraic) function of t plus such a function times one basis
# function, by exact recurrences.  The first two are integration by parts of
# u^(2m+1) (1 + t u^2)^(-n) and the identity t u^(2m) + u^(2m-2) = u^(2m-2)(1 + t u^2):
#
#     G(m, n+1, t) = ((1 + t)^(-n) - (2m + 1 - 2n) G(m, n, t)) / (2n),
#     G(m, n, t)   = (G(m-1, n-1, t) - G(m-1, n, t)) / t,
#
# with G(m, 0, t) = 1/(2m + 1).  The basis is L(s) = G(0, 1, s - 1) (atan) for
# integer n and K(s) = G(0, 1/2, s - 1) (asinh) for half-integer n, s = 1 + t.  So a
# closed form is A + B L(s) or A + B K(s).  This is faster than 2F1 in every backend,
# and it stays fast where arb's 2F1 does not (t -> -1, omega -> oo).  When A and B
# have a pole at t = 0 they cancel there; the numeric backends then switch to the
# Taylor series in t, derived here as well.


class NoElementaryForm(Unsupported):
    """The closed form mixes integer and half-integer n: no single basis function."""


class _Basis(sp.Function):
    nargs = 1

    @classmethod
    def eval(cls, s):
        if s == 1:
            return sp.Integer(1)
        return None

    def _eval_evalf(self, prec):
        return Moment(sp.Integer(0), self.n, self.args[0] - 1)._eval_evalf(prec)


class AtanRatio(_Basis):
    """L(s) = int_0^1 du / (1 + (s - 1) u^2), for s > 0.

    L(s) = atan(x)/x with x = sqrt(s - 1) for s > 1, atanh(x)/x with x = sqrt(1 - s) for
    s < 1, and L(1) = 1.  Its argument is s rather than t = s - 1 because s (omega^-3
    for the paper's ellipsoid) is what the backends can compute without cancellation.
    """

    n = sp.Integer(1)
    kind = "atan"

    @staticmethod
    def real_form(s: sp.Expr, above: bool) -> sp.Expr:
        """L in real elementary functions on the side s > 1 (``above``) or s < 1."""
        x = sp.sqrt(s - 1) if above else sp.sqrt(1 - s)
        return (sp.atan(x) if above else sp.atanh(x)) / x

    def _eval_rewrite_as_atan(self, s, **kwargs):
        return sp.atan(sp.sqrt(s - 1)) / sp.sqrt(s - 1)

    def _latex(self, printer):
        return rf"L\left({printer._print(self.args[0])}\right)"


class AsinhRatio(_Basis):
    """K(s) = int_0^1 du / sqrt(1 + (s - 1) u^2), for s > 0.

    K(s) = asinh(x)/x with x = sqrt(s - 1) for s > 1, asin(x)/x = atan2(x, sqrt(s))/x
    with x = sqrt(1 - s) for s < 1, and K(1) = 1.
    """

    n = sp.Rational(1, 2)
    kind = "asinh"

    @staticmethod
    def real_form(s: sp.Expr, above: bool) -> sp.Expr:
        """K in real elementary functions on the side s > 1 (``above``) or s < 1."""
        x = sp.sqrt(s - 1) if above else sp.sqrt(1 - s)
        return (sp.asinh(x) if above else sp.asin(x)) / x

    def _eval_rewrite_as_asinh(self, s, **kwargs):
        return sp.asinh(sp.sqrt(s - 1)) / sp.sqrt(s - 1)

    def _latex(self, printer):
        return rf"K\left({printer._print(self.args[0])}\right)"


_s = sp.Dummy("s", positive=True)


def _moment_in_basis(m: int, n: sp.Rational) -> sp.Expr:
    """G(m, n, s - 1) in the basis of n's family, by the recurrences above."""
    t = _s - 1
    if n.is_integer and n <= 0:
        return Moment(sp.Integer(m), n, t)
    if m > 0:
        return (_moment_in_basis(m - 1, n - 1) - _moment_in_basis(m - 1, n)) / t
    if n == 1:
        return AtanRatio(_s)
    if n == sp.Rational(1, 2):
        return AsinhRatio(_s)
    if n > 1 or (n > 0 and not n.is_integer):  # up from the basis
        k = n - 1
        return (_s ** (-k) - (1 - 2 * k) * _moment_in_basis(0, k)) / (2 * k)
    # half-integer n < 1/2: down from n + 1
    return (_s ** (-n) - 2 * n * _moment_in_basis(0, n + 1)) / (1 - 2 * n)


@dataclass(frozen=True)
class ElementaryForm:
    """The closed form as ``a + b * basis(s)``, all three expressions of ``param``.

    ``basis`` is :class:`AtanRatio` or :class:`AsinhRatio`.  ``pole`` is True when a
    and b have a pole at s = 1 that cancels in the sum; then ``series`` holds the
    Taylor coefficients in t = s - 1 (exact) of the whole form, for use where |t| is
    small.
    """

    param: sp.Symbol
    s: sp.Expr
    a: sp.Expr
    b: sp.Expr
    pole: bool
    series: tuple[sp.Expr, ...]
    basis: type = AtanRatio

    @cached_property
    def expr(self) -> sp.Expr:
        return self.a + self.b * self.basis(self.s)


#: Taylor terms kept when the form has a pole at t = 0 (enough for 64 bits at |t| <= 0.4).
SERIES_TERMS = 64


def elementary_form(cf: ClosedForm) -> ElementaryForm:
    """A + B L(s) (integer n) or A + B K(s) (half-integer n); see the recurrences."""
    powers = {term.n for term in cf.terms}
    if all(n.is_integer for n in powers):
        basis: type = AtanRatio
    elif all((2 * n).is_integer and not n.is_integer for n in powers):
        basis = AsinhRatio
    else:
        raise NoElementaryForm(f"powers {sorted(powers)} mix integer and half-integer n: no single basis")
    s_expr = sp.simplify(1 + cf.t)
    total = sp.Integer(0)
    for term in cf.terms:
        total += term.coefficient * _moment_in_basis(term.m, sp.Rational(term.n)).subs(_s, s_expr)
    total = sp.expand(total.doit())
    f = basis(s_expr)
    b = sp.factor(sp.cancel(total.coeff(f, 1)))
    a = sp.factor(sp.cancel(sp.expand(total - b * f)))
    if s_expr.is_number:  # t is constant: no transcendental at all
        return ElementaryForm(cf.param, s_expr, sp.simplify(a + b * f), sp.Integer(0), False, (), basis)
    at_one = solutions(sp.Eq(s_expr, 1), cf.param)
    pole = any(sp.simplify(sp.denom(sp.together(e)).subs(cf.param, p)) == 0 for e in (a, b) for p in at_one)
    series: tuple[sp.Expr, ...] = ()
    if pole:
        series = _taylor_in_t(cf, SERIES_TERMS)
    return ElementaryForm(cf.param, s_expr, a, b, pole, series, basis)


# Every derivation of a family asks the same equations of its t and s (the paper's ellipsoid:
# t = omega^-3 - 1; the double path inverts s too): solved once per process.  Measured: sp.solve
# (its checksol above all) was 40% of elementary_form, about 0.1 s per derivation.
@lru_cache(maxsize=64)
def solutions(equation: sp.Eq, param: sp.Symbol) -> tuple[sp.Expr, ...]:
    """``sp.solve(equation, param)``, remembered."""
    return tuple(sp.solve(equation, param))


@lru_cache(maxsize=64)
def _positive_inverses(t: sp.Expr, param: sp.Symbol, tau: sp.Symbol) -> tuple[sp.Expr, ...]:
    """The solutions param(tau) of t = tau that are positive as tau -> 0, remembered."""
    return tuple(r for r in solutions(sp.Eq(t, tau), param) if sp.limit(r, tau, 0).is_positive)


def _taylor_in_t(cf: ClosedForm, terms: int) -> tuple[sp.Expr, ...]:
    """Taylor coefficients in t of the closed form about t = 0 (needs param as a function of t)."""
    tau = sp.Symbol("tau")
    roots = _positive_inverses(cf.t, cf.param, tau)
    if len(roots) != 1:
        raise NoElementaryForm(f"cannot invert t = {cf.t} for {cf.param} about t = 0")
    param_of_t = roots[0]
    coeffs = [sp.Integer(0)] * terms
    for term in cf.terms:
        c = _series_of_coefficient(term.coefficient, cf.param, param_of_t, tau, terms)
        n = term.n
        g = [sp.binomial(-n, k) / (2 * term.m + 2 * k + 1) for k in range(terms)]
        for i, ci in enumerate(c):
            if ci == 0:
                continue
            for k in range(terms - i):
                coeffs[i + k] += ci * g[k]
    return tuple(sp.expand(c) for c in coeffs)  # exact rationals (nsimplify would round them)


def _series_of_coefficient(coefficient: sp.Expr, param: sp.Symbol, param_of_t: sp.Expr, tau: sp.Symbol,
                           terms: int) -> list[sp.Expr]:
    """Taylor coefficients in tau of coefficient(param_of_t(tau)).

    When param = (1 + tau)^q (the ellipsoid: q = -1/3) and the coefficient is a sum of
    powers of param, each power is a binomial series, summed exactly; ``sp.series``
    would take seconds for the 64 terms.  Otherwise ``sp.series`` does it.
    """
    q = sp.simplify(sp.diff(param_of_t, tau) * (1 + tau) / param_of_t)  # the exponent, if a power of 1 + tau
    monomials = [m.as_coeff_exponent(param) for m in sp.Add.make_args(sp.expand(coefficient))]
    same = q.is_Rational and all(  # numerically at a few tau in (-1, oo): SymPy will not equate the radicals
        abs(sp.N((param_of_t - (1 + tau) ** q).subs(tau, x), 30)) < 1e-25
        for x in (sp.Rational(-1, 5), sp.Rational(1, 3), sp.Integer(2)))
    if same and all(not c.has(param) for c, _ in monomials):
        out = [sp.Integer(0)] * terms
        for c, p in monomials:
            for k in range(terms):
                out[k] += c * sp.binomial(p * q, k)
        return out
    series = sp.series(coefficient.subs(param, param_of_t), tau, 0, terms).removeO()
    poly = sp.Poly(series, tau)
    return [poly.coeff_monomial(tau**k) for k in range(terms)]
