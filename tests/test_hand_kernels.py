"""The hand-written kernel-gradient loops of benchmarks/hand_kernel.py (the bench's baseline for
every vector-field convention): each agrees with sphsym's compiled gradient, and each is, on its
own, the derivative its docstring says (a central difference of a kernel W written out here)."""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from sphsym.benchmarks import hand_kernel
from strategies import examples

from sphsym.api.compiled_kernel import gradients
from sphsym.api.particles import kernel
from sphsym.model.conventions import ALL

VECTOR_FIELDS = [c.code for c in ALL if c.is_vector_field]
PROFILES = ["monaghan-lattanzio", "wendland-c2"]


def _offsets(n: int, omega: float, h0: float, seed: int) -> np.ndarray:
    """Uniform in the box 1.1 times the support's (semi-axes 2 h0/g_k): about 40 % inside."""
    half = 2.2 * h0 / np.array([math.sqrt(omega), math.sqrt(omega), 1 / omega])
    return np.random.default_rng(seed).uniform(-half, half, size=(n, 3))


def _relative(a: np.ndarray, b: np.ndarray, d: np.ndarray, omega: float, h0: float) -> float:
    """The larger of max |a - b| / max |b| over all offsets and, offset by offset, |a - b| / |b|
    (max norms of the three components) where q < 1.9: nearer the support's end (2 - q)^n
    amplifies a rounding of q, which the two loops compute in different orders.  Offsets where
    b is 0 (beyond the support) must give a = 0 exactly."""
    scale = np.max(np.abs(b), axis=1)
    inside = scale > 0
    assert np.all(a[~inside] == 0)
    err = np.max(np.abs(a - b), axis=1)
    inner = inside & (_stretched(d, omega) / h0 < 1.9)
    return float(max(np.max(err) / np.max(scale), np.max(err[inner] / scale[inner])))


def test_every_vector_field_convention_has_a_hand_loop():
    assert {(p, c) for p in PROFILES for c in VECTOR_FIELDS} == set(hand_kernel.CONVENTION_LOOPS)


@pytest.mark.parametrize("profile", PROFILES)
@pytest.mark.parametrize("convention", VECTOR_FIELDS)
def test_hand_loop_equals_sphsym(convention, profile):
    ker = kernel("2", convention, profile)
    for h0, seed in ((1.0, 0), (1.7, 1)):
        d = _offsets(3000, 2.0, h0, seed)
        ours, hand = gradients(ker.setting, d, h0), hand_kernel.gradients(d, 2.0, h0, profile, convention)
        assert np.count_nonzero(np.any(hand != 0, axis=1)) > 1000  # enough offsets inside the support
        assert _relative(hand, ours, d, 2.0, h0) < 1e-12


@settings(max_examples=examples(20), deadline=None)
@given(st.sampled_from(VECTOR_FIELDS), st.sampled_from(PROFILES), st.sampled_from(["1/2", "2"]),
       st.floats(0.5, 2.0), st.integers(0, 2**32 - 1))
def test_hand_loop_equals_sphsym_across_omega_and_h0(convention, profile, omega, h0, seed):
    """omega < 1 (an oblate support) as well as the bench's 2, any h0, any offsets."""
    ker = kernel(omega, convention, profile)
    d = _offsets(500, float(Fraction(omega)), h0, seed)
    assert _relative(hand_kernel.gradients(d, float(Fraction(omega)), h0, profile, convention),
                     gradients(ker.setting, d, h0), d, float(Fraction(omega)), h0) < 1e-12


# The kernel W of each normalisation on the paper's ellipsoid, written out (docstring of
# benchmarks/hand_kernel.py), for the finite-difference check of the loops themselves.
def _profile(profile: str, q: np.ndarray) -> np.ndarray:
    if profile == "monaghan-lattanzio":
        f = np.where(q < 1, 1 - 1.5 * q**2 + 0.75 * q**3, 0.25 * np.clip(2 - q, 0, None) ** 3)
        return f / math.pi
    return 21 / (16 * math.pi) * np.clip(1 - q / 2, 0, None) ** 4 * (1 + 2 * q)


def _stretched(d: np.ndarray, omega: float) -> np.ndarray:
    g = np.array([math.sqrt(omega), math.sqrt(omega), 1 / omega])
    return np.linalg.norm(d * g, axis=-1)


def _w(d: np.ndarray, omega: float, h0: float, profile: str, convention: str,
       frozen: np.ndarray | None = None) -> np.ndarray:
    """W(d); ``frozen``: the normalisation's direction held at those offsets (the ``ratio``
    gradient differentiates q alone)."""
    q = _stretched(d, omega) / h0
    if "angular" not in convention:
        return _profile(profile, q) / h0**3
    at = d if frozen is None else frozen
    cube = (_stretched(at, omega) / np.linalg.norm(at, axis=-1)) ** 3 / h0**3  # 1/h(x_hat)^3
    return _profile(profile, q) * cube


@pytest.mark.parametrize("profile", PROFILES)
@pytest.mark.parametrize("convention", VECTOR_FIELDS)
def test_hand_loop_is_the_derivative_of_its_kernel(convention, profile):
    """Independent of sphsym: a central difference (step 1e-6, error ~1e-10 relative) of W."""
    omega, h0, step = 2.0, 1.3, 1e-6
    d = _offsets(400, omega, h0, 7)
    q = _stretched(d, omega) / h0
    d = d[(q < 1.95) & (np.abs(q - 1) > 1e-3) & (np.linalg.norm(d, axis=1) > 0.1)]  # off the kinks
    hand = hand_kernel.gradients(d, omega, h0, profile, convention)
    frozen = d if convention.endswith("ratio") else None
    fd = np.stack([(_w(d + step * e, omega, h0, profile, convention, frozen)
                    - _w(d - step * e, omega, h0, profile, convention, frozen)) / (2 * step) for e in np.eye(3)], axis=1)
    assert len(d) > 100 and _relative(fd, hand, d, omega, h0) < 1e-7
