"""The u-integrand is built from the phi integral as integrated, without ``simplify`` (issue 28:
SymPy's simplify in ``Integrand.reduced`` was over half of every derivation), and is the very
expression the simplified route gives: same tree, not only the same value."""

from __future__ import annotations

import pytest
import sympy as sp

from sphsym.model.conventions import parse
from sphsym.model.profile import monaghan_lattanzio, wendland_c2
from sphsym.model.shape import custom, paper_ellipsoid, sphere, theta
from sphsym.model.symbols import h0, u
from sphsym.symbolic import integrand
from sphsym.symbolic.integrand import Integrand

_EPS = sp.Symbol("eps", real=True)
CASES = [
    ("paper-ellipsoid", "paper", "ml", 2, 2),
    ("paper-ellipsoid", "reciprocal-volume-full", "ml", 0, 0),
    ("paper-ellipsoid", "chain-angular-ratio", "wendland", 0, 0),
    ("legendre-p4", "consistent", "ml", 2, 2),
    ("sphere", "chain-volume-ratio", "wendland", 0, 2),
]


def _shape(name: str):
    if name == "sphere":
        return sphere()
    if name == "legendre-p4":
        return custom("p4", h0 * sp.exp(_EPS * sp.legendre(4, sp.cos(theta))), {_EPS: "0.2"})
    return paper_ellipsoid()


def _simplified_route(integ: Integrand, k: int, l: int) -> sp.Expr:
    """What ``in_u`` computed before: the same steps from ``reduced`` (which simplifies)."""
    g = sp.expand(sp.cancel(sp.expand_trig(integ.reduced(k, l)) / sp.sin(theta)))
    g = g.subs(sp.sin(theta), sp.sqrt(1 - u**2)).subs(sp.cos(theta), u)
    if g.has(theta):
        g = sp.expand_trig(g.subs(theta, sp.acos(u)))
    return sp.factor(sp.cancel(sp.radsimp(g)))


@pytest.mark.parametrize("shape, convention, profile, k, l", CASES)
def test_in_u_without_simplify_is_the_simplified_route(shape, convention, profile, k, l, monkeypatch):
    integ = Integrand(_shape(shape), parse(convention), monaghan_lattanzio() if profile == "ml" else wendland_c2())
    integrand.clear()  # derived here, not read from another test's memo
    calls = []
    real = sp.simplify
    monkeypatch.setattr(sp, "simplify", lambda e, *a, **kw: calls.append(e) or real(e, *a, **kw))
    fast = integ.in_u(k, l)
    # The angular integrand, its phi integral and the u-form ask SymPy's simplify nothing (the
    # profile's constants, its normalisation and moments, may ask it).
    assert not [e for e in calls if isinstance(e, sp.Basic) and e.has(theta, u)]
    assert fast == _simplified_route(integ, k, l)
    assert not fast.has(theta) and (fast == 0) == (k != l)  # an off-diagonal moment of an even shape is 0


_PHI_SHAPES = ("paper-ellipsoid", "sphere", "legendre-p4")


@pytest.mark.parametrize("shape", _PHI_SHAPES)
def test_phi_integral_term_by_term_is_sympys_integrate(shape):
    """``phi_integral`` (each phi-dependent factor integrated once) gives the very tree of
    ``sp.integrate`` over phi, for every convention that applies to the shape and every pair
    (k, l) (diagonal; off-diagonal where the convention is a vector field; a phi-free sum such as
    k = l = z)."""
    from sphsym.model.conventions import ALL, ConventionError
    from sphsym.model.shape import phi

    compared = 0
    for convention in ALL:
        integ = Integrand(_shape(shape), convention)
        pairs = ((0, 0), (1, 1), (2, 2), (0, 2), (2, 0)) if convention.is_vector_field else ((0, 0), (1, 1), (2, 2))
        for k, l in pairs:  # the reciprocal reading is singular off the diagonal
            try:
                a = sp.expand(sp.cancel(sp.expand_trig(integ.angular(k, l))))
            except ConventionError:  # the det normalisation of a shape without <h^3> in closed form
                continue
            assert integrand.phi_integral(a) == sp.integrate(a, (phi, 0, 2 * sp.pi)), (convention.code, k, l)
            compared += 1
    assert compared >= 8 * 3  # the det normalisation refuses legendre-p4
    x = sp.Symbol("x")
    mixed = sp.expand((1 + x * sp.cos(phi)) ** 2 * (2 + sp.sin(phi) ** 2))  # phi-free and phi terms together
    assert integrand.phi_integral(mixed) == sp.integrate(mixed, (phi, 0, 2 * sp.pi))
    # |cos theta| in a shape (tests/test_hostile_round3's slow scene): phi-free, it is a coefficient
    # and stays an Abs (cut at u = 0 by sphsym.evaluation.kinks).  SymPy's integrate turned it into a
    # Piecewise in theta that no quadrature read (the value was written blank); the two agree in value.
    from sphsym.model.symbols import theta

    kinked = sp.Abs(sp.cos(theta)) * sp.cos(phi) ** 2 / (1 + sp.Abs(sp.cos(theta)))
    kept = integrand.phi_integral(kinked)
    assert kept == sp.pi * sp.Abs(sp.cos(theta)) / (1 + sp.Abs(sp.cos(theta))) and not kept.has(sp.Piecewise)
    assert sp.integrate(kinked, (phi, 0, 2 * sp.pi)).has(sp.Piecewise)  # what SymPy's integrate makes of it
    for t in (sp.Rational(1, 3), sp.Rational(2, 1), sp.Rational(3, 1)):
        assert sp.simplify((kept - sp.integrate(kinked, (phi, 0, 2 * sp.pi))).subs(theta, t)) == 0


@pytest.mark.parametrize("convention", ["chain-angular-ratio", "consistent", "reciprocal-volume-full"])
def test_the_first_moment_weight_times_x_hat_is_the_angular_integrand(convention):
    """claim.iff's moment matrices take A_kl as x_hat^l B_k (one radial integral per k): at points
    off every symmetry plane, for a shape that depends on phi (a triaxial one) and one that does not,
    x_hat^l B_k is A_kl to 30 digits for every pair the convention defines."""
    from sphsym.model.conventions import ConventionError
    from sphsym.model.shape import UNIT, phi, triaxial

    shapes = [triaxial(sp.Rational(1, 2), sp.Integer(1), sp.Integer(2)), paper_ellipsoid(sp.Integer(2))]
    points = [{theta: sp.Rational(7, 10), phi: sp.Rational(13, 10), h0: 1},
              {theta: sp.Rational(23, 10), phi: sp.Rational(41, 10), h0: sp.Rational(3, 2)}]
    compared = 0
    for shape in shapes:
        integ = Integrand(shape, parse(convention))
        for k in range(3):
            try:
                weight = integ.first_moment_weight(k)
            except ConventionError:  # the reciprocal Jacobian of a phi-dependent h, axis z
                assert not parse(convention).is_vector_field and shape.h.has(phi) and k == 2
                continue
            for l in range(3):
                for at in points:
                    a = integ.angular(k, l).evalf(30, subs=at)
                    b = (UNIT[l] * weight).evalf(30, subs=at)
                    assert abs(a - b) <= 1e-25 * max(1, abs(a)), (shape.name, convention, k, l, a, b)
                    compared += 1
    assert compared >= 30  # 36 for a vector field; the reciprocal reading refuses the triaxial z axis


def test_a_phi_integral_sympy_cannot_do_is_a_refusal_not_a_traceback(monkeypatch):
    """SymPy's heurisch can divide by a zero polynomial (seen with SymPy 1.14 on flint's ground
    types: the reciprocal Jacobian's off-diagonal x-z moment of the paper's ellipsoid, which the
    engine refuses before); the symbolic stage then refuses in one line naming the case.  The
    failure is planted, so the test does not depend on that SymPy version's bug."""
    from sphsym.errors import Unsupported

    def failing(factor):
        raise ZeroDivisionError("fmpq_poly division by 0")

    monkeypatch.setattr(integrand, "_phi_integral_of_factor", failing)
    integrand.clear()
    integ = Integrand(paper_ellipsoid(), parse("chain-angular-ratio"), monaghan_lattanzio())
    with pytest.raises(Unsupported, match=r"could not integrate over phi the \(x, z\) moment of shape "
                                          r"'paper-ellipsoid' under chain-angular-ratio"):
        integ.in_u(0, 2)
    with pytest.raises(Unsupported, match=r"over phi the zeroth x moment"):  # l = None: the zeroth moment
        integ._phi_integrated(0, None)
    integrand.clear()


def test_profiles_that_reach_one_tree_share_its_derivation():
    """The heavy steps are remembered by their input tree: the registry's profiles reach one
    u-integrand of the paper's ellipsoid, derived once for all six, and each profile's result is
    the tree that profile gives alone (derived after everything is forgotten: here the second
    profile, whose steps the first one's tree answers; each of 6 profiles x 12 conventions x 3
    shapes when the change was made)."""
    from sphsym.model.profile import PROFILES
    from sphsym.symbolic import noise, store

    conv, shape = parse("consistent"), paper_ellipsoid()
    alone = {}
    for name, make in list(PROFILES.items())[1:2]:
        integrand.clear()
        store._forms.cache_clear()
        noise.contribution.cache_clear()
        i = Integrand(shape, conv, make())
        alone[name] = (sp.srepr(i.in_u(0, 0)), sp.srepr(noise.contribution(shape, conv, make())),
                       repr(store._build(0, 0, conv, None, make())[1:]))
    integrand.clear()
    store._forms.cache_clear()
    noise.contribution.cache_clear()
    together = {}
    for name, make in PROFILES.items():
        i = Integrand(shape, conv, make())
        together[name] = (sp.srepr(i.in_u(0, 0)), sp.srepr(noise.contribution(shape, conv, make())),
                          repr(store._build(0, 0, conv, None, make())[1:]))
    assert {name: together[name] for name in alone} == alone
    assert len({v[0] for v in together.values()}) == 1  # one u-integrand for every profile ...
    assert integrand._u_step.cache_info().misses <= 2  # ... made from at most two phi integrals
    assert store._forms.cache_info().misses == 1  # and reduced to its closed form once
