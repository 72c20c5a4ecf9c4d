"""One spine (issue 26): every public function takes ``setting=``, gives what the loose-argument call
gives, and carries the setting in its result; both at once is refused."""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest
import sympy as sp
from hypothesis import given, settings
from hypothesis import strategies as st

import sphsym
from sphsym.model.conventions import ALL
from sphsym.model.profile import PROFILES
from sphsym.model.setting import make_setting
from sphsym.model.shape import from_tensor, sphere

SHAPE_KINDS = {"family": "paper-ellipsoid", "sphere": sphere(),
          "tensor": from_tensor(sp.diag(sp.Rational(3, 2), sp.Rational(3, 2), sp.Rational(1, 2)))}
OFFSETS = np.array([[0.3, -0.2, 0.5], [1.1, 0.4, -0.3], [-0.6, 0.9, 0.2]])


@settings(max_examples=12, deadline=None)
@given(profile=st.sampled_from(sorted(PROFILES)), kind=st.sampled_from(sorted(SHAPE_KINDS)),
       conv=st.sampled_from(ALL), gamma=st.sampled_from(["5/3", "7/5"]))
def test_every_public_function_takes_the_setting(profile, kind, conv, gamma):
    shape = SHAPE_KINDS[kind]
    s = make_setting(profile=profile, shape=shape, convention=conv, gamma=gamma)
    loose = {"profile": profile, "shape": shape, "convention": conv, "gamma": gamma}
    omega = "2" if kind == "family" else None
    try:
        by_setting = sphsym.value("dvz", omega, setting=s, digits=8)
    except sphsym.Unsupported as exc:  # e.g. no finite value; the loose call must say the same
        with pytest.raises(type(exc)):
            sphsym.value("dvz", omega, digits=8, **loose)
        return
    assert by_setting == sphsym.value("dvz", omega, digits=8, **loose)
    assert by_setting.setting == s and by_setting.profile == profile and by_setting.convention == conv.name
    if kind == "family":
        batch = sphsym.values("dvz", ["1/2", "2"], setting=s, digits=8)
        assert batch == sphsym.values("dvz", ["1/2", "2"], digits=8, profile=profile, convention=conv, gamma=gamma)
        assert all(r.setting == s for r in batch)
        found = sphsym.roots("dvz", setting=s, digits=6)
        assert found == sphsym.roots("dvz", conv, digits=6, profile=profile)
        assert all(r.convention == conv.name for r in found)
        assert sphsym.limits("dvz", setting=s) == sphsym.limits("dvz", conv)
    if conv.is_vector_field:
        values = {"omega": "2"} if kind == "family" else {}
        g = sphsym.kernel_gradient(setting=s, **values)(OFFSETS)
        assert np.array_equal(g, sphsym.kernel_gradient(profile=profile, shape=shape, convention=conv, **values)(OFFSETS))
    with pytest.raises(sphsym.InputError):
        sphsym.kernel_gradient(setting=s, profile=profile)


def test_roots_of_the_consistent_setting_are_none():
    assert sphsym.roots("dvx", setting=make_setting(convention="consistent")) == []
    assert sphsym.roots("dvz", setting=make_setting(convention="consistent")) == []


def test_check_kernel_carries_the_setting():
    s = make_setting(profile="wendland-c2", convention="chain-det-full")
    v = sphsym.check_kernel(s, {"omega": Fraction(2)}, lattices=())
    assert v.ok and s.describe() in v.kernel


def test_both_at_once_is_refused():
    s = make_setting(convention="consistent")
    for call in (lambda: sphsym.roots("dvx", "paper", setting=s), lambda: sphsym.limits("dvx", "paper", setting=s),
                 lambda: sphsym.values("dvx", [2.0], setting=s, convention="paper")):
        with pytest.raises(sphsym.InputError):
            call()


@pytest.mark.parametrize("name", sorted(sphsym.SHAPES))
def test_a_setting_holds_a_shape_always(name):
    """Every shape name ``sphsym.SHAPES`` lists builds a Setting whose ``shape`` is a Shape (names
    are parsed at the door, once); only the family's own Shape is a family, however it was
    reached; a name handed to Setting itself is refused, not stored."""
    from sphsym.model.setting import FAMILIES, Setting
    from sphsym.model.shape import SHAPES, SIGNED_PARAMETERS, Shape, paper_ellipsoid

    preset = SHAPES[name]
    parameters = {p: ("30" if p in SIGNED_PARAMETERS else "3/2") for p in preset.parameters}
    by_name = make_setting(shape=name) if preset.family else None
    fixed = sphsym.model.setting.shape_of(name, parameters) if not preset.family else None
    s = by_name or make_setting(shape=fixed)
    assert isinstance(s.shape, Shape) and (s.shape_name == name or not preset.family)
    assert s.family == (name if name in FAMILIES else None)
    if preset.family:
        assert make_setting(shape=paper_ellipsoid()).family == name  # the same ellipsoid built by hand
        assert make_setting(shape=paper_ellipsoid(sp.Rational(3, 2))).family is None  # one member is not the family
        assert s.parameters == ("omega",)
    with pytest.raises(sphsym.InputError, match="must be a Shape"):
        Setting(s.profile, name, s.convention)
