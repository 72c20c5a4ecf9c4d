from decimal import Decimal
from fractions import Fraction

import mpmath
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from sphsym.model import inputs


@pytest.mark.parametrize("given", ["0.7", Decimal("0.7"), "7/10", Fraction(7, 10)])
def test_decimal_seven_tenths_is_exact(given):
    assert inputs.positive(given, "omega") == Fraction(7, 10)


@pytest.mark.parametrize("given", [0.7, np.float64(0.7), np.float32(0.7), np.longdouble("0.7"), 1e-300])
def test_a_float_is_its_binary_value(given):
    """A float is the number the double paths compute with (issue 26), not its shortest repr:
    0.7 is 3152519739159347 / 2**52, an np.float32 its own 24-bit value, a longdouble its 64-bit one."""
    x = inputs.positive(given, "omega")
    assert x == Fraction(*given.as_integer_ratio())
    assert x.denominator & (x.denominator - 1) == 0  # a dyadic rational: what a binary float is
    assert x != Fraction(str(given))  # not the decimal it prints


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


@given(num=st.integers(-10**30, 10**30).filter(bool), twos=st.integers(0, 60), fives=st.integers(0, 60),
       odd=st.sampled_from((1, 3, 7, 21)))
def test_text_spells_the_rational_exactly(num, twos, fives, odd):
    """inputs.text is a decimal with no trailing zero where the reduced denominator is 2^a 5^b, else p/q;
    either way it reads back as the same rational."""
    x = Fraction(num, 2**twos * 5**fives * odd)
    spelled = inputs.text(x)
    assert inputs.exact(spelled, "x") == x
    terminating = (x.denominator & -x.denominator) * 5 ** _fives(x.denominator) == x.denominator
    assert ("/" in spelled) == (not terminating)
    if terminating and "." in spelled:
        assert not spelled.endswith("0")


def _fives(d: int) -> int:
    count = 0
    while d % 5 == 0:
        d, count = d // 5, count + 1
    return count
