"""The report's check text: SymPy's string forms typeset, prose left as prose (issue 20)."""

from __future__ import annotations

import sympy as sp
from hypothesis import given, settings
from hypothesis import strategies as st

from sphsym.apps.document import tex
from sphsym.apps.prose import expression, latex

x, y, omega, theta = sp.symbols("x y omega theta")
ATOMS = st.sampled_from([x, y, omega, theta, sp.pi, sp.Integer(2), sp.Rational(3, 2), sp.sin(theta), sp.cos(theta)])
EXPRESSIONS = st.recursive(ATOMS, lambda e: st.one_of(
    st.tuples(e, e).map(lambda p: p[0] + p[1]), st.tuples(e, e).map(lambda p: p[0] * p[1]),
    st.tuples(e, st.integers(-3, 4)).map(lambda p: p[0] ** p[1]), e.map(sp.sqrt)), max_leaves=8)


@settings(max_examples=80, deadline=None)
@given(EXPRESSIONS, st.sampled_from(["limit integrand ", "paper: ", "", "Eq. 20, omega -> 0: "]))
def test_sympy_text_is_typeset_and_reads_back(expr, lead):
    """Whatever SymPy prints comes out as mathematics: no '**', the same expression parsed back."""
    text = lead + str(expr)
    out = latex(text, tex)
    assert "**" not in out
    if any(op in str(expr) for op in "*/+-("):  # a lone symbol in prose stays a word
        parsed = expression(str(expr))
        assert parsed is not None and sp.simplify(parsed - expr) == 0, (expr, parsed)
        assert "$" in out


def test_prose_and_truth_values():
    assert latex("profile continuous: True", tex) == "profile continuous: yes"
    assert latex("paper-ellipsoid (chain-angular-ratio): h even False", tex) == \
        "paper-ellipsoid (chain-angular-ratio): h even no"
    assert latex("oo ~ -14/3 + pi/omega**(3/2)", tex).startswith(r"$\infty$ $\sim$ $")
    assert r"\frac{\partial}{\partial z}" in latex("d = Derivative(h(x, y, z), z)", tex)


def test_nothing_but_sympy_names_reaches_the_parser():
    for hostile in ("__import__('os').system('x')", "x.__class__", "open('f')", "eval(1)"):
        got = expression(hostile)
        assert got is None or isinstance(got, sp.Basic) and "os" not in str(got)
