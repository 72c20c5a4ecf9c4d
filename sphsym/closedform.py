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
