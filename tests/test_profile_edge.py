"""Every profile's gradient exact near the edge of its support (issue 25, item 5): the double path and
the compiled kernel against mpmath at 120 digits, 2000 points over [0, support) and 10^4 in the last
0.5 %, relative error <= 4 ulp where |f'| > 1e-300 (the truncated Gaussian: 4 + q^2 ulp, the
rounding of its argument q^2 amplified by d ln f / d ln q^2 = q^2, which no form removes)."""

from __future__ import annotations

import mpmath
import numpy as np
import pytest
import sympy as sp

from sphsym.api import compiled_kernel
from sphsym.api.particles import kernel_for
from sphsym.model.profile import PROFILES, q
from sphsym.model.setting import make_setting

EPS = np.finfo(float).eps


def _truth(profile, qs: np.ndarray) -> np.ndarray:
    """kappa f'(q) from the expanded exact pieces at 120 digits (no cancellation survives that)."""
    kappa = profile.normalisation
    pieces = [(sp.lambdify(q, sp.diff(p, q) * kappa, "mpmath"), float(end)) for p, end in profile.pieces]
    out = []
    with mpmath.workdps(120):
        for x in qs:
            fn = next(fn for fn, end in pieces if x < end)
            out.append(float(fn(mpmath.mpf(x))))
    return np.array(out)


@pytest.mark.parametrize("name", sorted(PROFILES))
def test_gradient_is_a_few_ulp_up_to_the_edge(name):
    setting = make_setting(shape="sphere", convention="consistent", profile=name)
    support = float(setting.profile.support)
    rng = np.random.default_rng(11)
    qs = np.concatenate([rng.uniform(0, support, 2000), support * (1 - 0.005 * rng.uniform(0, 1, 10_000))])
    qs = qs[qs < support]
    d = np.zeros((len(qs), 3))
    d[:, 0] = qs  # along x on the sphere: |d| = q exactly, grad W = kappa f'(q) x_hat at h0 = 1
    truth = _truth(setting.profile, qs)
    ok = np.abs(truth) > 1e-300
    allowed = 4 + (qs[ok] ** 2 if name == "gaussian-truncated" else 0)
    ker = kernel_for(setting, {})
    for label, got in (("numpy", ker.grad(d, 0, 1.0)), ("compiled", compiled_kernel.gradients(setting, d, 1.0)[:, 0])):
        ulps = np.abs(got[ok] - truth[ok]) / np.abs(truth[ok]) / EPS
        worst = int(np.argmax(ulps - allowed))
        assert np.all(ulps <= allowed), (label, float(ulps[worst]), float(qs[ok][worst]))
    assert np.count_nonzero(qs > support * 0.995) >= 9000  # the edge is where it was wrong
