"""A kernel as an SPH code writes it: the M4 cubic spline with an ellipsoidal smoothing tensor,
in plain numpy, for ``sphsym check-kernel scenes/user-kernel.toml --allow-code``.

W(d) = sigma / det(H) f(|H^-1 d|) with H = h0 diag(omega^-1/2, omega^-1/2, omega) (the paper's
ellipsoid, Eqs. 13-15; det H = h0^3), sigma = 1/pi and f the Monaghan-Lattanzio spline (Eq. 8):
the volume-normalised kernel of adaptive SPH codes.  Its gradient is the full one (the chain
rule through |H^-1 d|), so the kernel should be normalised and first-order consistent.
Nothing here comes from sphsym: it is the independent implementation the check is for.
"""

from __future__ import annotations

import numpy as np

OMEGA = 2.0
AXES = np.array([OMEGA**-0.5, OMEGA**-0.5, OMEGA])  # semi-axes per unit h0


def _f(q: np.ndarray) -> np.ndarray:
    return np.where(q < 1, 1 - 1.5 * q**2 + 0.75 * q**3, np.where(q < 2, 0.25 * (2 - q) ** 3, 0.0))


def _df(q: np.ndarray) -> np.ndarray:
    return np.where(q < 1, -3 * q + 2.25 * q**2, np.where(q < 2, -0.75 * (2 - q) ** 2, 0.0))


def w(d: np.ndarray, h0: float) -> np.ndarray:
    """W at offsets d (N, 3) from the particle, kernel scale h0 (in particle spacings)."""
    s = d / (h0 * AXES)
    q = np.sqrt(np.einsum("ij,ij->i", s, s))
    return _f(q) / (np.pi * h0**3)


def grad_w(d: np.ndarray, h0: float) -> np.ndarray:
    """dW/dd (N, 3): f'(q) H^-T H^-1 d / q over (pi det H)."""
    scale = h0 * AXES
    s = d / scale
    q = np.sqrt(np.einsum("ij,ij->i", s, s))
    with np.errstate(invalid="ignore", divide="ignore"):
        factor = np.where(q > 0, _df(q) / q, 0.0) / (np.pi * h0**3)
    return factor[:, None] * s / scale
