"""Closed form (arb), acb.integral and mpmath quadrature agree within their bounds."""

from fractions import Fraction

import mpmath
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sphsym.api.quantities import integral
from sphsym.evaluation.closed import closed_form_arb
from sphsym.evaluation.quadrature import quad_arb, quad_mpmath
from sphsym.model.conventions import parse
from sphsym.model.shape import omega

CONVENTIONS = ["paper", "consistent", "chain-angular-ratio", "reciprocal-volume-ratio", "chain-volume-ratio"]


def _omega(exponent: float) -> Fraction:
    # A short decimal, so the point is exact for every method.
    return Fraction(mpmath.nstr(mpmath.mpf(10) ** exponent, 6, strip_zeros=True)) if abs(exponent) < 7.9 else (
        Fraction(10**8) if exponent > 0 else Fraction(1, 10**8))


@settings(max_examples=20)
@given(
    exponent=st.floats(min_value=-8, max_value=8),
    digits=st.integers(min_value=15, max_value=100),
    quantity=st.sampled_from(["dvx", "dvz"]),
    convention=st.sampled_from(CONVENTIONS),
)
def test_closed_form_against_arb_quadrature(exponent, digits, quantity, convention):
    d = integral(quantity, parse(convention))
    w = _omega(exponent)
    with mpmath.workdps(digits + 20):
        closed = closed_form_arb(d.closed_form, w, digits)
        assert closed.radius <= abs(closed.mid) * Fraction(1, 10 ** (digits + 1)) or closed.mid == 0
        enclosure = quad_arb(d.integrand, omega, w, min(digits, 40))
        # Two rigorous enclosures of the same number must overlap (quad_arb raises
        # NotCertified rather than return a wide ball, which fails this test).
        assert abs(closed.mid - enclosure.mid) <= closed.radius + enclosure.radius


@settings(max_examples=20)
@given(
    exponent=st.floats(min_value=-8, max_value=8),
    digits=st.integers(min_value=15, max_value=60),
    quantity=st.sampled_from(["dvx", "dvz"]),
    convention=st.sampled_from(["paper", "chain-angular-ratio"]),
)
def test_mpmath_quadrature_within_its_stated_error(exponent, digits, quantity, convention):
    d = integral(quantity, parse(convention))
    w = _omega(exponent)
    with mpmath.workdps(digits + 20):
        closed = closed_form_arb(d.closed_form, w, digits + 5)
        quad = quad_mpmath(d.integrand, omega, w, digits)
        tolerance = max(quad.radius, abs(closed.mid) * Fraction(1, 10**digits)) + closed.radius
        assert abs(quad.mid - closed.mid) <= tolerance, (float(quad.mid), float(closed.mid), float(quad.radius))


@pytest.mark.parametrize("w", ["0.999999999999", "1.000000000001", "1"])
@pytest.mark.parametrize("convention", ["paper", "chain-angular-ratio"])
def test_no_cancellation_near_omega_one(w, convention):
    d = integral("dvx", parse(convention))
    x = Fraction(w)
    with mpmath.workdps(60):
        closed = closed_form_arb(d.closed_form, x, 40)
        quad = quad_arb(d.integrand, omega, x, 40)
        assert abs(closed.mid - quad.mid) <= closed.radius + quad.radius
        assert closed.radius < Fraction(1, 10**40)


def test_the_largest_digit_count_accepted_renders():
    """5000 digits (the documented maximum) is beyond Python's 4300-digit int-to-str limit
    (it used to raise ValueError); the value is rendered in full, and its leading digits
    are those of the 50-digit value."""
    from sphsym import value

    big = value("dvz", "2", digits=5000)
    assert len(big.value.replace("-", "").replace(".", "").lstrip("0")) == 5000
    assert big.value.startswith(value("dvz", "2", digits=50).value[:50])
