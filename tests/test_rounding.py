"""value() is correctly rounded at near-ties, as table is (one rounding routine; issue 19, item 3)."""

from __future__ import annotations

from fractions import Fraction

import pytest

import sphsym
from sphsym.evaluation.estimate import Estimate, render, rounds_uniquely


@pytest.mark.parametrize("quantity, omega, digits, convention, ending", [
    # truth 1.000...00103125000000000000000001675: rounds up at the 50th digit
    ("Ez", "0.99999999999999999999999", 50, "paper", "0010313"),
    ("Ez", "0.99999999999999999999999999", 80, "paper", "168"),
    # truth ...985874999...: rounds down
    ("Sxx", "1.09e-12", 50, "reciprocal-volume-ratio", "98587E-37"),
])
def test_near_ties_are_rounded_correctly(quantity, omega, digits, convention, ending):
    r = sphsym.value(quantity, omega, digits=digits, convention=convention)
    assert r.value.endswith(ending), r.value
    assert rounds_uniquely(r.estimate, digits)


def test_a_ball_across_a_rounding_boundary_is_not_unique():
    tie = Fraction(125, 1000)  # 0.125: the boundary between 0.12 and 0.13 at 2 digits
    straddles = Estimate(tie, Fraction(1, 10**9), "test", True)
    clear = Estimate(tie + Fraction(1, 10**6), Fraction(1, 10**9), "test", True)
    assert not rounds_uniquely(straddles, 2) and rounds_uniquely(clear, 2)
    assert render(clear, 2)[0] == "0.13"
    assert not rounds_uniquely(Estimate(Fraction(0), Fraction(1, 10**9), "test", True), 3)  # zero inside
    assert rounds_uniquely(Estimate(tie, Fraction(1), "estimate", False), 2)  # an estimate is not refined


def test_value_and_table_print_the_same_digits():
    from sphsym.apps.tables import certified_cell

    for w in ("0.99999999999999999999999", "0.7", "2"):
        r = sphsym.value("Ez", w, digits=30)
        cell = certified_cell("Ez", w, "paper", None, 30)
        assert cell[0] == r.value and cell[2] == "correct"
