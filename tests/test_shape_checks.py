"""Shape.is_axisymmetric and Shape.is_even share one seeded refutation by samples
(model/shape.py ``_refuted``): a "no" needs no simplify, a "yes" is proved or survives the samples."""

from __future__ import annotations

import pytest
import sympy as sp

from sphsym.model import shape as shapes
from sphsym.model.shape import custom, from_tensor, paper_ellipsoid, pythagorean_rotation
from sphsym.model.symbols import h0, phi, theta


def _rotated():
    r = pythagorean_rotation()
    return from_tensor(r * sp.diag(1, sp.Rational(3, 2), sp.Rational(2, 3)) * r.T, "rotated")


def test_a_no_is_found_by_samples_without_simplify(monkeypatch):
    rotated = _rotated()
    egg = custom("egg", h0 * (1 + sp.cos(theta) / 5) * (1 + sp.sin(theta) * sp.cos(phi) / 7))
    shapes._axisymmetric.cache_clear()
    monkeypatch.setattr(sp, "simplify", lambda *a, **k: pytest.fail("simplify asked for a refutable identity"))
    assert not rotated.is_axisymmetric
    assert not egg.is_axisymmetric


@pytest.mark.parametrize("make, axisymmetric, even", [
    (lambda: paper_ellipsoid(2), True, True),
    (lambda: custom("egg", h0 * (1 + sp.cos(theta) / 5)), True, False),
    (lambda: custom("turned", h0 * (1 + sp.sin(theta) ** 2 * sp.cos(2 * phi) / 5)), False, True),
    (_rotated, False, True),
])
def test_each_answer(make, axisymmetric, even):
    shapes._axisymmetric.cache_clear()
    s = make()
    assert (s.is_axisymmetric, s.is_even()) == (axisymmetric, even)


def test_the_samples_are_the_same_in_every_process():
    """The parameters are drawn in name order (a set's order changes with the hash seed)."""
    a, b = sp.symbols("a b", positive=True)
    lhs = h0 * (1 + a * sp.cos(theta) ** 2 + b * sp.sin(theta) * sp.cos(phi))
    assert shapes._refuted(lhs, lhs.subs(b, 0), lhs, samples=3, seed=1)
    assert not shapes._refuted(lhs, lhs, lhs, samples=3, seed=1)
