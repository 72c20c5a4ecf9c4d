"""S, E_z and the Eq. 32 coefficients against methods that share no code with them."""

from fractions import Fraction

import mpmath
import pytest

from sphsym import value
from sphsym.symbolic.twobody import VARIANTS, cartesian_check, coefficient


def _printed_dv(axis, w):
    # The printed ends of Eqs. 20-21 (gamma - 1 factored out), by mpmath quadrature.
    a = mpmath.mpf(w) ** 3
    if axis == "x":
        f = lambda t: -0.75 * mpmath.sin(t) ** 3 * (1 + 2 * (a - 1) / (a * mpmath.sin(t) ** 2 + mpmath.cos(t) ** 2))
    else:
        f = lambda t: -1.5 * mpmath.sin(t) * mpmath.cos(t) ** 2 * (1 - (a - 1) / (a * mpmath.sin(t) ** 2 + mpmath.cos(t) ** 2))
    return mpmath.quad(f, [0, mpmath.pi / 2, mpmath.pi])


@pytest.mark.parametrize("w", ["0.5", "0.9", "1.7", "3"])
def test_naive_scaling_against_printed_quadrature(w):
    with mpmath.workdps(30):
        for axis in "xz":
            expected = -1 / _printed_dv(axis, w)
            got = value(f"S{axis}{axis}", w, digits=20)
            assert abs(mpmath.mpf(got.value) - expected) < 1e-18 * max(1, abs(expected))


@pytest.mark.parametrize("w", ["0.5", "0.8", "2"])
def test_noise_against_quadrature_of_printed_eq26(w):
    a = mpmath.mpf(w) ** 3

    def iz(t):  # Eq. 26, second line
        e = a * mpmath.sin(t) ** 2 + mpmath.cos(t) ** 2
        return 3 * mpmath.cos(t) ** 2 * e**1.5 / (2 * mpmath.pi * a) * (1 - (a - 1) / e)

    with mpmath.workdps(30):
        num = mpmath.quad(lambda t: iz(t) ** 2, [0, mpmath.pi / 2, mpmath.pi])
        den = mpmath.quad(lambda t: (3 * mpmath.cos(t) ** 2 / (2 * mpmath.pi)) ** 2, [0, mpmath.pi])
        ez = mpmath.sqrt(num / den)
        got = value("Ez", w, digits=20)
        assert abs(mpmath.mpf(got.value) - ez) < 1e-15 * ez
        corr = value("Ezcorr", w, digits=20)
        expected = abs(-1 / _printed_dv("z", w)) * ez
        assert abs(mpmath.mpf(corr.value) - expected) < 1e-15 * expected


def test_ezcorr_is_a_magnitude_even_above_the_root():
    assert float(value("Ezcorr", "2").value) > 0
    assert float(value("Szz", "2").value) < 0


@pytest.mark.parametrize("variant", [v for v in VARIANTS if not v.endswith("delta-xhat")])
def test_eq32_variants_against_cartesian_quadrature(variant):
    exact = coefficient(variant).value
    assert abs(cartesian_check(variant) - float(exact)) < 1e-4


def test_eq32_paper_reading_reproduces_the_print_and_api_names_variants():
    r = value("eq32.direction-ratio-delta-xhat", digits=10)
    assert Fraction(r.value) == Fraction("3.733333333")
    with pytest.raises(ValueError):
        value("eq32.nonsense")


def test_eq32_readings_share_one_pass_per_variation_and_keep_their_own_values():
    """cartesian_check computes both gradients of a variation in one pass (kept per process): asked
    in either order, for a profile other than the default, each reading still gives its own K,
    the exact coefficient of that reading and profile to 1e-4."""
    from sphsym.model.profile import wendland_c2
    from sphsym.symbolic import twobody

    profile = wendland_c2()
    twobody._integrals.cache_clear()
    for variant in ("position-full", "position-ratio", "direction-ratio-true-xhat", "direction-full-true-xhat"):
        exact = float(coefficient(variant, profile=profile).value)
        assert abs(cartesian_check(variant, profile=profile) - exact) < 1e-4, variant
    assert twobody._integrals.cache_info().misses == 4  # two variations (+- step) x two families
