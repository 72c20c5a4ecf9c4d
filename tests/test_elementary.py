"""A + B L(s) (derived by recurrences) against 2F1 (arb's hypergeometric) and acb.integral."""

from fractions import Fraction

import mpmath
import numpy as np
import pytest
from flint import arb, ctx
from hypothesis import given, settings
from hypothesis import strategies as st
from strategies import examples, omegas

from sphsym.api.quantities import integral
from sphsym.evaluation.backends import TABLES
from sphsym.evaluation.closed import closed_form_arb
from sphsym.evaluation.quadrature import quad_arb
from sphsym.model.conventions import ALL, parse
from sphsym.model.shape import omega
from sphsym.symbolic.closedform import NoElementaryForm, elementary_form

WITH_FORM = ["paper", "chain-angular-ratio", "consistent", "reciprocal-volume-ratio", "chain-volume-ratio"]


def test_every_convention_has_the_form():
    bases = {}
    for conv in ALL:
        for q in ("dvx", "dvz"):
            d = integral(q, conv)
            try:
                bases[conv.name, q] = elementary_form(d.closed_form).basis.__name__
            except NoElementaryForm:  # only a mix of integer and half-integer n is refused
                ns = {t.n for t in d.closed_form.terms}
                assert any(n.is_integer for n in ns) and any(not n.is_integer for n in ns)
    assert bases["paper", "dvx"] == "AtanRatio" and bases["reciprocal-volume-ratio", "dvz"] == "AsinhRatio"
    assert len(bases) == 2 * len(ALL)


@given(w=omegas(low=-6, high=6), quantity=st.sampled_from(["dvx", "dvz"]),
       convention=st.sampled_from(WITH_FORM), digits=st.sampled_from([15, 50, 200]))
def test_elementary_against_hypergeometric(w, quantity, convention, digits):
    d = integral(quantity, parse(convention))
    with mpmath.workdps(digits + 30):
        fast = closed_form_arb(d.closed_form, w, digits, elementary=d.elementary)
        slow = closed_form_arb(d.closed_form, w, digits, max_bits=60_000)
        assert abs(fast.mid - slow.mid) <= fast.radius + slow.radius
        assert fast.radius <= abs(fast.mid) * Fraction(1, 10 ** (digits + 1))


@settings(max_examples=examples(8))
@given(w=omegas(near_one=False, near_roots=False), quantity=st.sampled_from(["dvx", "dvz"]))
def test_elementary_at_the_ends_against_acb_integral(w, quantity):
    d = integral(quantity, parse("paper"))
    with mpmath.workdps(60):
        fast = closed_form_arb(d.closed_form, w, 30, elementary=d.elementary)
        quad = quad_arb(d.integrand, omega, w, 30)
        assert abs(fast.mid - quad.mid) <= fast.radius + quad.radius


def _reference(s: Fraction, n: float = 1) -> mpmath.mpf:
    # 2F1 at z = 1 - s loses the digits of s near s = 0: 200 digits leave enough.
    with mpmath.workdps(200):
        t = mpmath.mpf(s.numerator) / s.denominator - 1
        value = mpmath.hyp2f1(n, 0.5, 1.5, -t) if t else mpmath.mpf(1)
    return +value


@given(s=st.one_of(omegas(low=-30, high=30),
                   st.builds(lambda k, sign: 1 + sign * Fraction(1, 2**k), st.integers(1, 300), st.sampled_from((-1, 1)))),
       basis=st.sampled_from([("atan_ratio", 1), ("asinh_ratio", 0.5)]))
def test_basis_backends(s, basis):
    name, n = basis
    with mpmath.workdps(80):
        ref = _reference(s, n)
        with ctx.workprec(200):
            ball = TABLES["arb"][name](arb(s.numerator) / s.denominator)
        assert ball.rad() < 1e-50 * abs(ref)
        assert abs(mpmath.mpf(ball.mid()) - ref) <= mpmath.mpf(ball.rad())
        with mpmath.workdps(40):
            mp_value = TABLES["mpmath"][name](mpmath.mpf(s.numerator) / s.denominator)
        assert abs(mp_value - ref) <= 1e-37 * abs(ref)
        x = float(s)
        if 1e-300 < x < 1e300:
            v = TABLES["numpy"][name](np.array([x]))[0]
            # Against the basis at the double x itself, not at s: the rounding of s is the input's.
            exact = float(_reference(Fraction(x), n))
            assert abs(v - exact) <= 4 * np.spacing(abs(exact))


@pytest.mark.parametrize("name", ["atan_ratio", "asinh_ratio"])
def test_basis_ball_straddling_one(name):
    with ctx.workprec(100):
        s = arb(1, 1e-40)
        ball = TABLES["arb"][name](s)
    assert ball.is_finite() and ball.contains(1) and ball.rad() < 1e-39


@pytest.mark.parametrize("convention", ["paper", "chain-angular-ratio", "reciprocal-volume-ratio"])
def test_pole_needs_series(convention):
    ef = integral("dvx", parse(convention)).elementary
    assert ef.pole == (convention != "paper")
    if ef.pole:
        # The constant term is the sphere's value: -(gamma - 1) C by the divergence theorem.
        assert ef.series[0] == -1


@pytest.mark.parametrize("convention, w", [("chain-angular-ratio", "1e-108"), ("reciprocal-volume-ratio", "1e103"),
                                           ("paper", "1e-400")])
def test_far_out_omega_is_not_a_float(convention, w):
    from sphsym import value

    r = value("dvx", w, convention=convention, digits=15)
    assert r.rigorous and len(r.value.lstrip("-0.").split("E")[0].replace(".", "")) == 15
