"""The backends' compiled functions (sphsym.evaluation.backends): each backend's value of a random
expression agrees with SymPy's own evaluation (the arb balls contain it), a subexpression shared
in the tree is computed once, and no text of the expression reaches the generated source."""

from __future__ import annotations

from fractions import Fraction

import mpmath
import numpy as np
import sympy as sp
from flint import acb, arb, ctx, fmpq
from hypothesis import given, settings
from hypothesis import strategies as st
from strategies import examples

from sphsym.evaluation.backends import compile_expr

U, W = sp.Symbol("u"), sp.Symbol("omega", positive=True)
LEAVES = {"u": U, "w": W, "3": sp.Integer(3), "-2/7": sp.Rational(-2, 7), "1/3": sp.Rational(1, 3), "pi": sp.pi,
          "1+w^2": 1 + W**2}
# Trees of plain tuples, made into SymPy expressions in the test: SymPy's constructors may use the
# random module (hypothesis warns when a strategy does).
TREES = st.recursive(
    st.sampled_from(sorted(LEAVES)),
    lambda children: st.one_of(st.tuples(st.sampled_from(["+", "*"]), children, children),
                               st.tuples(st.just("**"), children, st.integers(-3, 4)),
                               st.tuples(st.sampled_from(["sqrt", "atan"]), children)),
    max_leaves=12)


def _expr(tree) -> sp.Expr:
    if isinstance(tree, str):
        return LEAVES[tree]
    head, *rest = tree
    if head == "**":
        return _expr(rest[0]) ** rest[1]
    if head in ("+", "*"):
        a, b = (_expr(t) for t in rest)
        return a + b if head == "+" else a * b
    a = _expr(rest[0])
    return sp.sqrt(1 + a**2) if head == "sqrt" else sp.atan(a)


@settings(max_examples=examples(40), deadline=None)
@given(TREES, st.fractions(Fraction(-9, 10), Fraction(9, 10), max_denominator=50),
       st.fractions(Fraction(1, 5), Fraction(5), max_denominator=50))
def test_every_backend_gives_sympys_value(tree, uu, ww):
    expr = _expr(tree)
    exact = expr.subs({U: sp.Rational(uu.numerator, uu.denominator), W: sp.Rational(ww.numerator, ww.denominator)})
    if not exact.is_finite or exact.has(sp.zoo, sp.nan):
        return
    reference = sp.N(exact, 60)
    if not reference.is_real:
        return
    with ctx.workprec(200):
        ball = compile_expr(expr, (U, W), "arb")(arb(fmpq(uu.numerator, uu.denominator)),
                                                 arb(fmpq(ww.numerator, ww.denominator)))
        # The ball holds the exact value; the 60-digit reference is within 1e-55 of it.
        assert (ball - arb(str(reference))).abs_lower() <= arb(10) ** -55 * max(1, abs(float(reference)))
        assert ball.rad() <= arb(10) ** -40 * max(1, abs(float(reference)))
        cball = compile_expr(expr, (U, W), "acb")(acb(arb(fmpq(uu.numerator, uu.denominator))),
                                                  acb(arb(fmpq(ww.numerator, ww.denominator))))
        assert cball.real.overlaps(ball)
    with mpmath.workdps(40):
        value = compile_expr(expr, (U, W), "mpmath")(mpmath.mpf(uu.numerator) / uu.denominator,
                                                     mpmath.mpf(ww.numerator) / ww.denominator)
        assert abs(value - mpmath.mpf(str(reference))) <= mpmath.mpf(10) ** -30 * max(1, abs(value))
    double = compile_expr(expr, (U, W), "numpy")(np.array([float(uu)]), np.array([float(ww)]))
    assert np.isclose(double[0] if np.ndim(double) else double, float(reference), rtol=1e-9, atol=1e-12)


def test_a_shared_subexpression_is_computed_once_and_names_stay_out_of_the_source():
    """The tree omega**5 appears twice; it is one assignment.  A symbol whose name is Python
    code is an argument like any other: the source holds only the backend's own names."""
    hostile = sp.Symbol("__import__('os').system('false')")
    expr = (W**5 * U + 1) / (W**5 - U) + hostile
    f = compile_expr(expr, (U, W, hostile), "mpmath")
    assert f(mpmath.mpf(1) / 2, mpmath.mpf(2), mpmath.mpf(0)) == (32 * mpmath.mpf(0.5) + 1) / (32 - mpmath.mpf(0.5))
    calls = []

    class Counting(float):
        def __pow__(self, n):
            calls.append(n)
            return Counting(float(self) ** n)

    compile_expr(expr, (U, W, hostile), "mpmath")(0.5, Counting(2.0), 0.0)
    assert calls == [5]
