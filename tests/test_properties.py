"""Property-based tests of the derivation engine (issue 2, item 9)."""

from fractions import Fraction

import mpmath
import sympy as sp
from hypothesis import given, settings
from hypothesis import strategies as st
from strategies import examples

from sphsym.api.values import value
from sphsym.evaluation.compare import equal
from sphsym.model.conventions import ALL, parse
from sphsym.model.profile import monaghan_lattanzio, q
from sphsym.model.shape import (
    custom,
    h0,
    paper_ellipsoid,
    phi,
    pythagorean_rotation,
    rotated,
    theta,
    triaxial,
)
from sphsym.symbolic import cartesian
from sphsym.symbolic.integrand import Integrand, r

ratios = st.fractions(min_value=Fraction(1, 3), max_value=3, max_denominator=7)
PIECE = monaghan_lattanzio().pieces[0][0]


def _concrete(expr):
    return expr.replace(sp.Function("f"), sp.Lambda(q, PIECE)).doit()


def _odd(shape, conv, k):
    g = Integrand(shape, conv).gradient(k)
    flipped = g.subs({theta: sp.pi - theta, phi: phi + sp.pi}, simultaneous=True)
    return equal(_concrete(flipped), -_concrete(g), symbolic=False, samples=6,
                 ranges={"r": (0.02, 0.3)}).equal


@settings(max_examples=examples(6))
@given(a=ratios, b=ratios, k=st.sampled_from([0, 1, 2]), rotate=st.booleans(),
       conv=st.sampled_from(["chain-angular-ratio", "consistent", "chain-volume-full"]))
def test_gradient_is_odd_for_even_shapes(a, b, k, rotate, conv):
    chi = (sp.Rational(a), sp.Rational(b), 1 / (sp.Rational(a) * sp.Rational(b)))
    shape = rotated(chi, pythagorean_rotation()) if rotate else triaxial(*chi)
    assert shape.is_even()
    assert _odd(shape, parse(conv), k)


@settings(max_examples=examples(4))
@given(eps=st.fractions(min_value=Fraction(1, 10), max_value=Fraction(1, 2), max_denominator=10))
def test_gradient_is_not_odd_for_an_egg(eps):
    egg = custom("egg", h0 * (1 + sp.Rational(eps) * sp.cos(theta)))
    assert not egg.is_even()
    assert not _odd(egg, parse("chain-angular-ratio"), 2)


@settings(max_examples=examples(10))
@given(conv=st.sampled_from(ALL), quantity=st.sampled_from(["dvx", "dvz"]),
       gamma=st.fractions(min_value=Fraction(11, 10), max_value=3, max_denominator=20),
       digits=st.integers(min_value=10, max_value=60))
def test_omega_one_recovers_spherical(conv, quantity, gamma, digits):
    v = value(quantity, 1, convention=conv, gamma=gamma, digits=digits)
    assert abs(Fraction(v.value) + (gamma - 1)) <= Fraction(v.error_bound)


def _kernel_mass(shape, normalisation):
    """int w d^3x = int dOmega N(h) h^3 m_2: Gauss-Legendre in cos(theta) x trapezoid in phi."""
    import numpy as np

    m2 = float(sp.Rational(monaghan_lattanzio().moment(2)))
    h = sp.lambdify((theta, phi), shape.h.subs(h0, 1), "numpy")
    u, wu = np.polynomial.legendre.leggauss(400)
    p = (np.arange(400) + 0.5) * 2 * np.pi / 400
    T, P = np.meshgrid(np.arccos(u), p, indexing="ij")
    hv = h(T, P) * np.ones_like(T)
    n = 1 / (np.pi * hv**3) if normalisation == "angular" else np.full_like(hv, 1 / np.pi)
    return float(np.sum(wu[:, None] * (2 * np.pi / 400) * n * hv**3 * m2))


moderate = st.fractions(min_value=Fraction(1, 2), max_value=2, max_denominator=7)


@settings(max_examples=examples(5))
@given(a=moderate, b=moderate)
def test_normalisation_of_w(a, b):
    chi = (sp.Rational(a), sp.Rational(b), 1 / (sp.Rational(a) * sp.Rational(b)))
    shape = rotated(chi, pythagorean_rotation())
    assert abs(_kernel_mass(shape, "angular") - 1) < 1e-12
    assert abs(_kernel_mass(shape, "volume") - 1) < 1e-9  # volume kept: chi_x chi_y chi_z = 1
    stretched = triaxial(sp.Rational(a), sp.Rational(b), sp.Integer(1))
    mass = _kernel_mass(stretched, "volume")
    assert abs(mass - float(a * b)) < 1e-9  # volume not kept: mass = chi_x chi_y chi_z


@settings(max_examples=examples(6))
@given(k=st.integers(min_value=6, max_value=12))
def test_asymptotes_of_the_printed_equations(k):
    big, small = f"1e{k}", f"1e-{k}"
    g = Fraction(2, 3)
    dvx_inf = Fraction(value("dvx", big, digits=12).value)
    dvz_0 = Fraction(value("dvz", small, digits=12).value)
    assert abs(dvx_inf + 4 * g) < 10 ** (-k + 3)  # -4(gamma-1) = -2.67, the paper's asymptote
    assert abs(dvz_0 + 4 * g) < 10 ** (-k + 3)
    # Divergences: leading terms (3 pi (gamma-1)/2) omega^-3/2 and (3(gamma-1)/2) ln(4 omega^3).
    dvx_0 = float(value("dvx", small, digits=12).value)
    dvz_inf = float(value("dvz", big, digits=12).value)
    assert abs(dvx_0 / (1.5 * mpmath.pi * float(g) * 10 ** (1.5 * k)) - 1) < 1e-6
    assert abs(dvz_inf - (1.5 * float(g) * float(mpmath.log(4 * mpmath.mpf(10) ** (3 * k))) - 4 * float(g))) < 1e-6


def test_spherical_algebra_against_cartesian_quadrature():
    """The spherical-coordinate closed forms against a Cartesian-gradient product rule."""
    for w in ("0.5", "2"):
        shape = paper_ellipsoid(sp.Rational(w))
        for name in ("chain-angular-ratio", "consistent", "chain-volume-ratio"):
            for k, quantity in ((0, "dvx"), (2, "dvz")):
                cart = cartesian.moment(shape, parse(name), k, k)
                closed = float(value(quantity, w, convention=name, gamma=2, digits=15).value)
                assert abs(cart - closed) < 1e-9, (w, name, quantity, cart, closed)


def test_trace_identity_of_the_chain_rule():
    """With the chain rule the angular gradient is tangential: 2 A_xx + A_zz = -3 pointwise-integrated."""
    for w in ("0.3", "1.7", "40"):
        x = Fraction(value("dvx", w, convention="chain-angular-ratio", gamma=2, digits=30).value)
        z = Fraction(value("dvz", w, convention="chain-angular-ratio", gamma=2, digits=30).value)
        assert abs(2 * x + z + 3) < Fraction(1, 10**28)


del r
