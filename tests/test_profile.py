"""The profile's constants against independent mpmath quadrature of Eq. 8's pieces."""

import mpmath
import pytest
import sympy as sp

from sphsym.model.profile import PROFILES, monaghan_lattanzio, q


def _quad(expr, n, prof=None):
    prof = prof or monaghan_lattanzio()
    with mpmath.workdps(30):
        total = mpmath.mpf(0)
        lower = 0
        for poly, upper in prof.pieces:
            f = sp.lambdify(q, q**n * expr(poly), "mpmath")
            total += mpmath.quad(f, [lower, mpmath.mpf(sp.Rational(upper))])
            lower = mpmath.mpf(sp.Rational(upper))
        return total


@pytest.mark.parametrize("n", [0, 1, 2, 3, 4])
def test_moments_match_quadrature(n):
    prof = monaghan_lattanzio()
    with mpmath.workdps(30):
        assert abs(_quad(lambda p: p, n) - mpmath.mpf(sp.Rational(prof.moment(n)))) < 1e-25
        assert abs(_quad(lambda p: sp.diff(p, q), n) - mpmath.mpf(sp.Rational(prof.derivative_moment(n)))) < 1e-25


@pytest.mark.parametrize("name", sorted(PROFILES))
def test_every_profiles_moments_match_quadrature(name):
    """The exact moments (antiderivatives of the polynomial pieces; integrate for the Gaussian)
    against mpmath's quadrature of each piece, for every registered profile."""
    prof = PROFILES[name]()
    with mpmath.workdps(30):
        for n in (0, 2, 5):
            for expr, exact in ((lambda p: p, prof.moment(n)), (lambda p: sp.diff(p, q), prof.derivative_moment(n))):
                assert abs(_quad(expr, n, prof) - mpmath.mpf(str(sp.N(exact, 40)))) < 1e-25, (name, n, exact)


def test_normalisation_is_one_over_pi():
    # The paper's 1/(pi h^3) must come out of the derivation.
    assert monaghan_lattanzio().normalisation == 1 / sp.pi


def test_radial_constants_of_eqs_11_and_32():
    prof = monaghan_lattanzio()
    assert prof.normalisation * prof.derivative_moment(3) == -sp.Rational(3, 4) / sp.pi
    assert prof.normalisation * prof.derivative_moment(2) == -sp.Rational(7, 10) / sp.pi


def test_continuity():
    assert monaghan_lattanzio().is_continuous()


@pytest.mark.parametrize("name", ["quintic-spline", "wendland-c2", "wendland-c4", "wendland-c6", "gaussian-truncated"])
def test_every_registered_profile_is_normalised_continuous_and_gives_eq11(name):
    """Each profile of the registry: kappa f integrates to one over space (mpmath quadrature,
    independent of SymPy's moments), f is continuous and vanishes at its edge, and kappa m'_3 =
    -3/(4 pi), the Eq. 11 radial factor, for every one of them."""
    from sphsym.model.profile import PROFILES

    prof = PROFILES[name]()
    assert prof.is_continuous()
    with mpmath.workdps(30):
        kappa = mpmath.mpf(sp.N(prof.normalisation, 40))
        total, lower = mpmath.mpf(0), 0
        for piece, upper in prof.pieces:
            f = sp.lambdify(q, piece, "mpmath")
            total += mpmath.quad(lambda x: 4 * mpmath.pi * x**2 * f(x), [lower, int(upper)])
            lower = int(upper)
        assert abs(kappa * total - 1) < mpmath.mpf(10) ** -25
    assert sp.simplify(prof.normalisation * prof.derivative_moment(3) + sp.Rational(3, 4) / sp.pi) == 0


def test_the_eq32_coefficient_depends_on_the_profile():
    from sphsym.model.profile import wendland_c2
    from sphsym.symbolic.twobody import coefficient

    assert coefficient("direction-ratio-delta-xhat").value == sp.Rational(56, 15)
    assert coefficient("direction-ratio-delta-xhat", wendland_c2()).value == 4
    assert coefficient("position-full", wendland_c2()).value == 0  # exact calculus: zero for every profile


def test_registry_names_are_the_profiles_own_names():
    from sphsym.model.profile import PROFILES

    assert all(make().name == name for name, make in PROFILES.items())


def test_the_normalisation_needs_no_simplify_for_a_rational_moment():
    """kappa = 1/(4 pi m_2) is built without sp.simplify where m_2 is rational (simplify's first call
    imports sympy.physics.units, 0.2-0.4 s of a start); it is the expression simplify gives, for
    every profile."""
    import sympy as sp

    from sphsym.model.profile import PROFILES

    for make in PROFILES.values():
        p = make()
        assert sp.srepr(p.normalisation) == sp.srepr(sp.simplify(1 / (4 * sp.pi * p.moment(2))))
