"""A phi-dependent integrand is decided zero or not as before, with SymPy asked only when needed
(issue 28: engine.Point ran sp.simplify at every point)."""

from __future__ import annotations

import sympy as sp

from sphsym.api import engine
from sphsym.model.conventions import parse
from sphsym.model.shape import h0, phi, theta, triaxial
from sphsym.symbolic.integrand import Integrand


def test_a_value_away_from_zero_proves_nonzero_and_a_disguised_zero_goes_to_simplify():
    shape = triaxial(sp.Rational(1, 2), sp.Integer(2), sp.Integer(1))
    for conv in ("chain-angular-ratio", "consistent"):
        for k, l in ((0, 0), (2, 2), (0, 1)):
            angular = Integrand(shape, parse(conv)).angular(k, l).subs(h0, 1)
            assert engine._nonzero_somewhere(angular) and sp.simplify(angular) != 0
    disguised = sp.sin(theta + phi) - sp.sin(theta) * sp.cos(phi) - sp.cos(theta) * sp.sin(phi)
    assert not engine._nonzero_somewhere(disguised) and sp.simplify(disguised) == 0
    assert engine._nonzero_somewhere(disguised + sp.Rational(1, 10**15) * sp.cos(phi))


def test_simplify_is_not_asked_where_a_probe_decides(monkeypatch):
    """A triaxial shape's F^xx: the probe decides, SymPy's simplify is not asked about it, and the
    2-D rule gives the same value as with the probe switched off."""
    from sphsym.api.engine import Point
    from sphsym.model.setting import make_setting

    shape = triaxial(sp.Rational(1, 2), sp.Integer(2), sp.Integer(1))
    setting = make_setting(shape=shape, convention="consistent")
    angular = Integrand(shape, parse("consistent")).angular(0, 0).subs(h0, 1)
    calls = []
    real = sp.simplify
    monkeypatch.setattr(sp, "simplify", lambda e, *a, **kw: calls.append(e) or real(e, *a, **kw))
    probed = Point(setting, {}, 8).integral(0)
    assert angular not in calls  # (simplify's other users, whether h depends on phi, may ask it)
    monkeypatch.setattr(engine, "_nonzero_somewhere", lambda e: False)
    plain = Point(setting, {}, 8).integral(0)
    assert angular in calls and (probed.mid, probed.radius) == (plain.mid, plain.radius)
