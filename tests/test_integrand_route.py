"""The u-integrand is built from the phi integral as integrated, without ``simplify`` (issue 28:
SymPy's simplify in ``Integrand.reduced`` was over half of every derivation), and is the very
expression the simplified route gives: same tree, not only the same value."""

from __future__ import annotations

import pytest
import sympy as sp

from sphsym.derivation import integrand
from sphsym.derivation.integrand import Integrand
from sphsym.model.conventions import parse
from sphsym.model.profile import monaghan_lattanzio, wendland_c2
from sphsym.model.shape import custom, paper_ellipsoid, sphere, theta
from sphsym.model.symbols import h0, u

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
