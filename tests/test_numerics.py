"""Closed form (arb), acb.integral and mpmath quadrature agree within their bounds."""

from fractions import Fraction

import mpmath
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from strategies import examples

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


@settings(max_examples=examples(20))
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


@settings(max_examples=examples(20))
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


def test_mpmath_quadrature_gives_the_digits_asked_far_out_in_omega():
    """At omega = 1e8 the u-integrand's peak sits 1e-24 from u = 1, where 1 - u^2 cancels 24 digits:
    without them in the working precision mpmath gave 9 of 15 digits (its estimate said so)."""
    d = integral("dvz", parse("paper"))
    w = Fraction(10**8)
    closed = closed_form_arb(d.closed_form, w, 40)
    quad = quad_mpmath(d.integrand, omega, w, 15)
    assert quad.radius <= abs(closed.mid) * Fraction(1, 10**15), float(quad.radius)
    assert abs(quad.mid - closed.mid) <= quad.radius + closed.radius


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


def _reference_render(mid: Fraction, rad: Fraction, status: str, digits: int) -> tuple[str, str, str]:
    """The rendering rule written the slow, obvious way (Fraction arithmetic, floats only for a
    first guess of log10, Decimal strings): an independent reference for estimate.render."""
    import math
    from decimal import Decimal

    def flog10(x: Fraction) -> int:
        k = math.floor(math.log10(x.numerator) - math.log10(x.denominator))
        while Fraction(10) ** (k + 1) <= x:
            k += 1
        while Fraction(10) ** k > x:
            k -= 1
        return k

    def half_even(x: Fraction) -> int:
        n = math.floor(x)
        r = x - n
        return n + 1 if r > Fraction(1, 2) or (r == Fraction(1, 2) and n % 2) else n

    def up2(x: Fraction) -> str:
        if x == 0:
            return "0"
        e = flog10(x)
        n = math.ceil(x / Fraction(10) ** (e - 1))
        if n >= 100:
            e += 1
            n = math.ceil(x / Fraction(10) ** (e - 1))
        t = str(n)
        return f"{t[0]}.{t[1:]}E{'+' if e >= 0 else '-'}{abs(e):02d}"

    if status == "exact" and mid == 0:
        return "0", "0", "exact"
    if status != "absolute" and mid != 0:
        if rad > 0:
            digits = max(1, min(digits, flog10(abs(mid) / (2 * rad)) + 1))
        e = flog10(abs(mid))
        n = half_even(mid / Fraction(10) ** (e - digits + 1))
        if abs(n) >= 10**digits:
            e += 1
            n = half_even(mid / Fraction(10) ** (e - digits + 1))
        printed = Decimal(f"{n}E{e - digits + 1}")
        text = format(printed, "f") if -6 <= printed.adjusted() < digits else format(printed, "E")
    else:
        n = half_even(mid * 10**digits)
        printed = Decimal(f"{n}E{-digits}")
        text = format(printed, "f")
        status = "absolute" if status != "exact" or mid != 0 else status
    return text, up2(rad + abs(Fraction(printed) - mid)), status


_dyadic = st.builds(lambda m, e: Fraction(m) * Fraction(2) ** e, st.integers(-(2**200), 2**200),
                    st.integers(-900, 300))
_decimalish = st.builds(lambda m, e: Fraction(m) * Fraction(10) ** e, st.integers(-(10**30), 10**30),
                        st.integers(-40, 40))  # ties and carries: 9.995, 0.5 ulp exactly, ...


@settings(max_examples=examples(400), deadline=None)
@given(mid=st.one_of(_dyadic, _decimalish, st.fractions()), rad=st.one_of(st.just(Fraction(0)), _dyadic.map(abs),
       _decimalish.map(abs)), status=st.sampled_from(["relative", "absolute", "exact"]),
       digits=st.integers(1, 60))
def test_render_matches_the_obvious_fraction_arithmetic(mid, rad, status, digits):
    from sphsym.evaluation.estimate import Estimate, render

    if status == "exact":
        rad = Fraction(0)
    assert render(Estimate(mid, rad, "m", True, status), digits) == _reference_render(mid, rad, status, digits)


def test_an_exception_inside_acb_integral_comes_out_as_itself():
    """python-flint's acb.integral does not pass on what its callback raises (a Ctrl-C, the budget's
    timer): evaluation.program.acb_integral keeps the first, calls the function no more, and raises it."""
    from flint import acb

    from sphsym.evaluation.program import acb_integral

    calls = []

    def g(x, analytic):
        calls.append(1)
        if len(calls) == 5:
            raise KeyboardInterrupt
        return x * x

    with pytest.raises(KeyboardInterrupt):
        acb_integral(g, acb(0), acb(1))
    assert len(calls) == 5
    assert abs(float(acb_integral(lambda x, analytic: x * x, acb(0), acb(1)).real) - 1 / 3) < 1e-15
