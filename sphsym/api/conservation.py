"""Conservation, measured: particles with kernels of their own, summed as codes symmetrise them.

Consistency (F = -I) says a kernel gets the pressure gradient right; conservation says the
pair forces cancel.  Here every particle carries its own smoothing tensor from a smooth,
seeded field G(x) (axis ratio and orientation varying in space, volume kept: det G = 1),
and the pair force is

    F_ij = -(p_i + p_j) grad_i phi_ij,   p = (gamma - 1) u,  u = 1 + C . x,  m = rho = 1,

for each way codes symmetrise the kernel phi_ij (:data:`FORMS`): the paper's Eq. 33 (one
kernel of r / (h_i + h_j), h in the pair's direction), the mean of the two tensors, the mean
of the two kernels, and the gather and scatter forms.  Each is differentiated with the
field frozen (``field = False``) and with it (``True``: the dh/dx terms a position-dependent
h brings).  grad_i is a central difference of phi_ij in x_i (step 1e-6), the same for every
form, so a form that is antisymmetric stays so to rounding.

Measured per form: the total linear momentum |sum_i dv_i| relative to sum_i |dv_i|, the
total angular momentum |sum_i x_i x dv_i| relative to sum_i |x_i x dv_i|, and the largest
pair defect |F_ij + F_ji| / max(|F_ij|, |F_ji|) (at most 2).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from scipy.spatial import cKDTree

from sphsym.api.lattices import points
from sphsym.model.setting import DEFAULT_GAMMA

GAMMA = float(DEFAULT_GAMMA)
C = np.array([0.1, 0.2, 0.3])
STEP = 1e-6


def _spline(q: np.ndarray) -> np.ndarray:
    """The Monaghan-Lattanzio spline with its 1/pi (Eq. 8)."""
    return np.where(q < 1, 1 - 1.5 * q**2 + 0.75 * q**3, np.where(q < 2, 0.25 * (2 - q) ** 3, 0.0)) / np.pi


#: The default anisotropy: the field's axis ratio w = 1 + A (0.15 + sin) stays in [0.7, 1.4] at A = 0.35.
ANISOTROPY = 0.35


def tensor_field(x: np.ndarray, seed: int, amplitude: float = ANISOTROPY) -> np.ndarray:
    """G(x) (N, 3, 3): diag(sqrt(w), sqrt(w), 1/w) turned about y by beta, with w and beta smooth
    seeded fields (w = 1 + A (0.15 + sin(...)), |beta| <= 0.6 A / 0.35); det G = 1.  A = 0 is the sphere."""
    rng = np.random.default_rng(seed)
    k1, k2 = rng.normal(size=3) * 0.4, rng.normal(size=3) * 0.4
    p1, p2 = rng.uniform(0, 2 * np.pi, 2)
    w = 1 + amplitude * (1 / 7 + np.sin(x @ k1 + p1))
    beta = (0.6 / ANISOTROPY) * amplitude * np.sin(x @ k2 + p2)
    c, s = np.cos(beta), np.sin(beta)
    rot = np.zeros((len(x), 3, 3))
    rot[:, 0, 0], rot[:, 0, 2], rot[:, 1, 1], rot[:, 2, 0], rot[:, 2, 2] = c, s, 1, -s, c
    diag = np.zeros((len(x), 3, 3))
    diag[:, 0, 0] = diag[:, 1, 1] = np.sqrt(w)
    diag[:, 2, 2] = 1 / w
    return rot @ diag @ np.transpose(rot, (0, 2, 1))


def _w(d: np.ndarray, g: np.ndarray, h0: float) -> np.ndarray:
    """W(d; G) = det(G) / h0^3 f(|G d| / h0) (the ASPH kernel, normalised for any G)."""
    v = np.einsum("pij,pj->pi", g, d)
    return np.linalg.det(g) / h0**3 * _spline(np.sqrt(np.einsum("pi,pi->p", v, v)) / h0)


def _h_along(d: np.ndarray, g: np.ndarray, h0: float) -> np.ndarray:
    """h(x_hat) = h0 / |G x_hat| in the pair's direction."""
    r = np.sqrt(np.einsum("pi,pi->p", d, d))
    v = np.einsum("pij,pj->pi", g, d / r[:, None])
    return h0 / np.sqrt(np.einsum("pi,pi->p", v, v))


def _eq33(d, gi, gj, h0):
    """One kernel of r / (h_i + h_j), each h in the pair's direction (Eqs. 30-33), normalised by H/2."""
    big = _h_along(d, gi, h0) + _h_along(d, gj, h0)
    r = np.sqrt(np.einsum("pi,pi->p", d, d))
    return (2 / big) ** 3 * _spline(2 * r / big)


#: phi_ij(d = x_i - x_j, G_i, G_j, h0) of each symmetrisation; adding one is one entry.
FORMS: dict[str, Callable] = {
    "eq33 (r/(h_i+h_j))": _eq33,
    "tensor mean": lambda d, gi, gj, h0: _w(d, 0.5 * (gi + gj), h0),
    "kernel mean": lambda d, gi, gj, h0: 0.5 * (_w(d, gi, h0) + _w(d, gj, h0)),
    "gather (W_i)": lambda d, gi, gj, h0: _w(d, gi, h0),
    "scatter (W_j)": lambda d, gi, gj, h0: _w(d, gj, h0),
}


def _grad_i(form: Callable, d, xi, gi, gj, h0, field: bool, seed: int, amplitude: float) -> np.ndarray:
    """Central difference of phi_ij in x_i (through d = x_i - x_j); with ``field`` G_i moves with x_i.

    The reversed pair gets d_ji = -d_ij exactly (negation is exact), and fl(e - d) = -fl(d - e)
    under round-to-nearest, so a form that is even in d gives F_ji = -F_ij bit for bit."""
    out = np.empty_like(d)
    for k in range(3):
        e = np.zeros(3)
        e[k] = STEP
        if field:
            up = form(d + e, tensor_field(xi + e, seed, amplitude), gj, h0)
            down = form(d - e, tensor_field(xi - e, seed, amplitude), gj, h0)
        else:
            up, down = form(d + e, gi, gj, h0), form(d - e, gi, gj, h0)
        out[:, k] = (up - down) / (2 * STEP)
    return out


def measure(*, lattice: str = "glass", radius: float = 4.0, h0: float = 1.3, seed: int = 0,
            amplitude: float = ANISOTROPY) -> list[dict]:
    """One row per (form, field): linear and angular momentum (relative) and the worst pair defect."""
    pts = points(lattice, radius + 1, seed=seed)
    x = pts[np.einsum("ij,ij->i", pts, pts) <= radius**2]
    g = tensor_field(x, seed, amplitude)
    reach = 2 * h0 * 1.5  # the support 2 h0 times the largest axis the field allows (1 / sqrt(0.7) < 1.5)
    pairs = cKDTree(x).query_pairs(reach, output_type="ndarray")
    i, j = np.concatenate([pairs[:, 0], pairs[:, 1]]), np.concatenate([pairs[:, 1], pairs[:, 0]])  # both orders
    half_d = x[pairs[:, 0]] - x[pairs[:, 1]]
    d = np.concatenate([half_d, -half_d])
    p = (GAMMA - 1) * (1 + x @ C)
    rows = []
    for name, form in FORMS.items():
        for field in (False, True):
            grad = _grad_i(form, d, x[i], g[i], g[j], h0, field, seed, amplitude)
            force = -(p[i] + p[j])[:, None] * grad  # on i from j
            dv = np.zeros_like(x)
            np.add.at(dv, i, force)
            torque = np.cross(x, dv)
            half = len(pairs)
            pair_sum = np.linalg.norm(force[:half] + force[half:], axis=1)
            size = np.maximum(np.linalg.norm(force[:half], axis=1), np.linalg.norm(force[half:], axis=1))
            mask = size > 1e-8 * size.max()
            rows.append({"form": name, "dh/dx terms": "with" if field else "without", "h0": h0, "anisotropy": amplitude,
                         "particles": len(x),
                         "pairs": half, "linear": float(np.linalg.norm(dv.sum(0)) / np.sum(np.linalg.norm(dv, axis=1))),
                         "angular": float(np.linalg.norm(torque.sum(0)) / np.sum(np.linalg.norm(torque, axis=1))),
                         "pair_defect": float(np.max(pair_sum[mask] / size[mask]))})
    return rows


def sweeps(*, lattice: str = "glass", seed: int = 0) -> dict[str, list[dict]]:
    """The measurement against h0/dx (at the default anisotropy) and against the anisotropy (at h0 = 1.3)."""
    return {"h0": [r for h in (1.0, 1.3, 1.8, 2.4) for r in measure(lattice=lattice, seed=seed, h0=h)],
            "anisotropy": [r for a in (0.05, 0.15, 0.35) for r in measure(lattice=lattice, seed=seed, amplitude=a)]}


def conserves(value: float) -> str:
    """'yes' at rounding level (1e-12), else 'no'."""
    return "yes" if value <= 1e-12 else "no"


__all__ = ["ANISOTROPY", "FORMS", "conserves", "measure", "sweeps", "tensor_field"]
