"""The profile's constants against independent mpmath quadrature of Eq. 8's pieces."""

import mpmath
import pytest
import sympy as sp

from sphsym.model.profile import monaghan_lattanzio, q


def _quad(expr, n):
    prof = monaghan_lattanzio()
    with mpmath.workdps(30):
        total = mpmath.mpf(0)
        lower = 0
        for poly, upper in prof.pieces:
            f = sp.lambdify(q, q**n * expr(poly), "mpmath")
            total += mpmath.quad(f, [lower, int(upper)])
            lower = int(upper)
        return total


@pytest.mark.parametrize("n", [0, 1, 2, 3, 4])
def test_moments_match_quadrature(n):
    prof = monaghan_lattanzio()
    with mpmath.workdps(30):
        assert abs(_quad(lambda p: p, n) - mpmath.mpf(sp.Rational(prof.moment(n)))) < 1e-25
        assert abs(_quad(lambda p: sp.diff(p, q), n) - mpmath.mpf(sp.Rational(prof.derivative_moment(n)))) < 1e-25


def test_normalisation_is_one_over_pi():
    # The paper's 1/(pi h^3) must come out of the derivation.
    assert monaghan_lattanzio().normalisation == 1 / sp.pi


def test_radial_constants_of_eqs_11_and_32():
    prof = monaghan_lattanzio()
    assert prof.normalisation * prof.derivative_moment(3) == -sp.Rational(3, 4) / sp.pi
    assert prof.normalisation * prof.derivative_moment(2) == -sp.Rational(7, 10) / sp.pi


def test_continuity():
    assert monaghan_lattanzio().is_continuous()
