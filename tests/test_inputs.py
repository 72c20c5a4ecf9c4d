from decimal import Decimal
from fractions import Fraction

import mpmath
import pytest

from sphsym.model import inputs


@pytest.mark.parametrize("given", ["0.7", 0.7, Decimal("0.7"), "7/10", Fraction(7, 10)])
def test_decimal_seven_tenths_is_exact(given):
    assert inputs.positive(given, "omega") == Fraction(7, 10)


def test_mpmath_number_is_exact_including_sign():
    assert inputs.exact(mpmath.mpf(-2.5), "x") == Fraction(-5, 2)


@pytest.mark.parametrize("bad", ["0", "-1", "nan", "inf", "abc", float("nan"), float("inf"), "1/0", True])
def test_bad_omega_is_rejected(bad):
    with pytest.raises(inputs.InputError):
        inputs.positive(bad, "omega")


@pytest.mark.parametrize("bad", [0, 5001, "x", -3])
def test_digits_range(bad):
    with pytest.raises(inputs.InputError):
        inputs.digits_value(bad)


def test_text_is_exact():
    assert inputs.text(Fraction(5, 3)) == "5/3"
    assert inputs.text(Fraction(7, 10)) == "0.7"
