"""Hypothesis strategies for omega, biased towards the places where evaluation breaks.

Each bias is its own flag, so a failing example says which kind of point it was:
the wide log range, omega = 1 +- tiny (where t = omega^-3 - 1 cancels), points near
a sign change (relative error is meaningless there), and the ends 1e-12, 1e12.
"""

from fractions import Fraction

from hypothesis import settings
from hypothesis import strategies as st

# Test points only (where to look), not expected values: the roots are located
# by the code under test and the tests check values near them, not the roots.
NEAR = (Fraction("0.8641983782503758"), Fraction("1.358824960636194"))


def _decimal(mantissa: int, exponent: int) -> Fraction:
    return Fraction(mantissa) * Fraction(10) ** exponent


def omegas(*, low: int = -12, high: int = 12, near_one: bool = True, near_roots: bool = True,
           ends: bool = True) -> st.SearchStrategy[Fraction]:
    """Exact decimals in [10**low, 10**high] with the biases switched on."""
    options = [st.builds(_decimal, st.integers(100_000, 999_999), st.integers(low - 5, high - 6))
               .filter(lambda w: Fraction(10) ** low <= w <= Fraction(10) ** high)]
    if near_one:
        options.append(st.builds(lambda sign, k, m: 1 + sign * Fraction(m, 10**k),
                                 st.sampled_from((-1, 1)), st.integers(2, 40), st.integers(1, 9)))
    if near_roots:
        options.append(st.builds(lambda r, sign, k: r + sign * Fraction(1, 10**k),
                                 st.sampled_from(NEAR), st.sampled_from((-1, 1)), st.integers(3, 15)))
    if ends:
        options.append(st.builds(lambda e, m: Fraction(10) ** e * (1 + Fraction(m, 1000)),
                                 st.sampled_from((low, low + 1, high - 1, high)), st.integers(-9, 0)))
    return st.one_of(options)


def thorough() -> bool:
    """True under the hypothesis profile "thorough" (tests/conftest.py): sweeps take every point."""
    return settings.get_current_profile_name() == "thorough"


def examples(ci: int) -> int:
    """A test's own example count: ``ci`` in the suite, ten times as many under "thorough"."""
    return ci * 10 if thorough() else ci
