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
from functools import cached_property

import sympy as sp

from .integrand import u


class NoClosedForm(ValueError):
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
    return ClosedForm(param=param, t=sp.simplify(beta / alpha), terms=tuple(terms))


# --- Reduction to one transcendental -------------------------------------------------
#
# For integer n >= 1 every G(m, n, t) is a rational function of t plus a rational
# function times G(0, 1, t), by two exact recurrences (the second is integration by
# parts of u^(2m+1) (1 + t u^2)^(-n)):
#
#     G(m, 1, t)   = (1/(2m - 1) - G(m - 1, 1, t)) / t,
#     G(m, n+1, t) = ((1 + t)^(-n) - (2m + 1 - 2n) G(m, n, t)) / (2n).
#
# So a closed form is A + B L(s) with s = 1 + t and L(s) = G(0, 1, s - 1).  This is
# faster than 2F1 in every backend, and it stays fast where arb's 2F1 does not
# (t -> -1, omega -> oo).  When A and B have a pole at t = 0 they cancel there; the
# numeric backends then switch to the Taylor series in t, derived here as well.


class NoElementaryForm(ValueError):
    """The closed form has a half-integer or mixed n; only the 2F1 form is available."""


class AtanRatio(sp.Function):
    """L(s) = int_0^1 du / (1 + (s - 1) u^2), for s > 0.

    L(s) = atan(x)/x with x = sqrt(s - 1) for s > 1, atanh(x)/x with x = sqrt(1 - s) for
    s < 1, and L(1) = 1.  Its argument is s rather than t = s - 1 because s (omega^-3
    for the paper's ellipsoid) is what the backends can compute without cancellation.
    """

    nargs = 1

    @classmethod
    def eval(cls, s):
        if s == 1:
            return sp.Integer(1)
        return None

    def _eval_rewrite_as_atan(self, s, **kwargs):
        return sp.atan(sp.sqrt(s - 1)) / sp.sqrt(s - 1)

    def _eval_evalf(self, prec):
        return Moment(sp.Integer(0), sp.Integer(1), self.args[0] - 1)._eval_evalf(prec)

    def _latex(self, printer):
        return rf"L\left({printer._print(self.args[0])}\right)"


_s = sp.Dummy("s", positive=True)
_L = AtanRatio(_s)


def _moment_in_basis(m: int, n: int) -> sp.Expr:
    """G(m, n, s - 1) as A(s) + B(s) L(s), by the recurrences above."""
    t = _s - 1
    if n == 0:
        return Moment(sp.Integer(m), sp.Integer(0), t)
    if n == 1:
        if m == 0:
            return _L
        return (sp.Rational(1, 2 * m - 1) - _moment_in_basis(m - 1, 1)) / t
    k = n - 1
    return (_s ** (-k) - (2 * m + 1 - 2 * k) * _moment_in_basis(m, k)) / (2 * k)


@dataclass(frozen=True)
class ElementaryForm:
    """The closed form as ``a + b * L(s)``, all three expressions of ``param``.

    ``pole`` is True when a and b have a pole at s = 1 that cancels in the sum; then
    ``series`` holds the Taylor coefficients in t = s - 1 (exact) of the whole form,
    for use where |t| is small.  ``param_of_t`` gives param as a function of t.
    """

    param: sp.Symbol
    s: sp.Expr
    a: sp.Expr
    b: sp.Expr
    pole: bool
    series: tuple[sp.Expr, ...]

    @cached_property
    def expr(self) -> sp.Expr:
        return self.a + self.b * AtanRatio(self.s)


#: Taylor terms kept when the form has a pole at t = 0 (enough for 64 bits at |t| <= 0.4).
SERIES_TERMS = 64


def elementary_form(cf: ClosedForm) -> ElementaryForm:
    """A + B L(s) for a closed form whose n are integers >= 0 (see the recurrences)."""
    if any(not term.n.is_integer or term.n < 0 for term in cf.terms):
        raise NoElementaryForm("half-integer powers of the quadratic: no A + B L form")
    s_expr = sp.simplify(1 + cf.t)
    total = sp.Integer(0)
    for term in cf.terms:
        total += term.coefficient * _moment_in_basis(term.m, int(term.n)).subs(_s, s_expr)
    total = sp.expand(total.doit())
    L = AtanRatio(s_expr)
    b = sp.factor(sp.cancel(total.coeff(L, 1)))
    a = sp.factor(sp.cancel(sp.expand(total - b * L)))
    if s_expr.is_number:  # t is constant: no transcendental at all
        return ElementaryForm(cf.param, s_expr, sp.simplify(a + b * AtanRatio(s_expr)), sp.Integer(0), False, ())
    at_one = sp.solve(sp.Eq(s_expr, 1), cf.param)
    pole = any(sp.simplify(sp.denom(sp.together(e)).subs(cf.param, p)) == 0 for e in (a, b) for p in at_one)
    series: tuple[sp.Expr, ...] = ()
    if pole:
        series = _taylor_in_t(cf, SERIES_TERMS)
    return ElementaryForm(cf.param, s_expr, a, b, pole, series)


def _taylor_in_t(cf: ClosedForm, terms: int) -> tuple[sp.Expr, ...]:
    """Taylor coefficients in t of the closed form about t = 0 (needs param as a function of t)."""
    tau = sp.Symbol("tau")
    roots = [r for r in sp.solve(sp.Eq(cf.t, tau), cf.param) if sp.limit(r, tau, 0).is_positive]
    if len(roots) != 1:
        raise NoElementaryForm(f"cannot invert t = {cf.t} for {cf.param} about t = 0")
    param_of_t = roots[0]
    coeffs = [sp.Integer(0)] * terms
    for term in cf.terms:
        c = sp.series(term.coefficient.subs(cf.param, param_of_t), tau, 0, terms).removeO()
        c_poly = sp.Poly(c, tau)
        n = term.n
        g = [sp.binomial(-n, k) / (2 * term.m + 2 * k + 1) for k in range(terms)]
        for (i,), ci in c_poly.terms():
            for k in range(terms - i):
                coeffs[i + k] += ci * g[k]
    return tuple(sp.nsimplify(sp.simplify(c)) for c in coeffs)
