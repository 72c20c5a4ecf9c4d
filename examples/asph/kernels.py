"""Three ASPH kernels as an adaptive SPH code writes them, W = det G f(|G d|) with G the inverse
smoothing tensor per unit h0 (Spheral, SPHinXsys), in plain numpy: one right and two with the
mistakes sphsym is for. Nothing here comes from sphsym.

``d`` is the offset x_j - x_i (N, 3) and ``h0`` the kernel scale in particle spacings; the
gradient is dW/dd. f is the M4 cubic spline with sigma = 1/pi (support q < 2).
"""

from __future__ import annotations

import numpy as np

# A rotated, anisotropic tensor: R diag(1, 1, 1/2) R^T with a rotation about y by 30 degrees.
_C, _S = np.cos(np.pi / 6), np.sin(np.pi / 6)
_R = np.array([[_C, 0.0, _S], [0.0, 1.0, 0.0], [-_S, 0.0, _C]])
G = _R @ np.diag([1.0, 1.0, 0.5]) @ _R.T


def _f(q: np.ndarray) -> np.ndarray:
    return np.where(q < 1, 1 - 1.5 * q**2 + 0.75 * q**3, np.where(q < 2, 0.25 * (2 - q) ** 3, 0.0)) / np.pi


def _df(q: np.ndarray) -> np.ndarray:
    return np.where(q < 1, -3 * q + 2.25 * q**2, np.where(q < 2, -0.75 * (2 - q) ** 2, 0.0)) / np.pi


def _q(d: np.ndarray, h0: float) -> tuple[np.ndarray, np.ndarray]:
    s = d @ G.T / h0  # G d / h0 for every row
    return s, np.sqrt(np.einsum("ij,ij->i", s, s))


def w(d: np.ndarray, h0: float) -> np.ndarray:
    """W = det G f(|G d| / h0) / h0^3: normalised for every G."""
    _, q = _q(d, h0)
    return np.linalg.det(G) * _f(q) / h0**3


def grad_w(d: np.ndarray, h0: float) -> np.ndarray:
    """dW/dd = det G f'(q) G^T G d / (q h0^5) = det G f'(q) G^T s / (q h0^4), s = G d / h0: the
    chain rule through q = |G d| / h0."""
    s, q = _q(d, h0)
    with np.errstate(invalid="ignore", divide="ignore"):
        factor = np.where(q > 0, _df(q) / q, 0.0) * np.linalg.det(G) / h0**4
    return factor[:, None] * (s @ G)  # (G^T s)_l = sum_k s_k G_kl


def w_no_det(d: np.ndarray, h0: float) -> np.ndarray:
    """Broken: the det G of the normalisation dropped (N = 1/det G = 2)."""
    _, q = _q(d, h0)
    return _f(q) / h0**3


def grad_w_no_det(d: np.ndarray, h0: float) -> np.ndarray:
    """Broken: the same gradient without det G."""
    return grad_w(d, h0) / np.linalg.det(G)


def grad_w_one_g(d: np.ndarray, h0: float) -> np.ndarray:
    """Broken: one G missing from the chain rule (f'(q) G d / q instead of f'(q) G^T G d / q)."""
    s, q = _q(d, h0)
    with np.errstate(invalid="ignore", divide="ignore"):
        factor = np.where(q > 0, _df(q) / q, 0.0) * np.linalg.det(G) / h0**4
    return factor[:, None] * s


def grad_w_h0_power(d: np.ndarray, h0: float) -> np.ndarray:
    """Broken: one power of h0 lost (right at h0 = 1 only)."""
    return grad_w(d, h0) * h0
