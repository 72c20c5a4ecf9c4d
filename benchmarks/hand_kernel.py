"""The kernel gradient as an SPH code author writes it by hand: the baseline of ``sphsym bench``.

Two profiles, each with its f, f'(q) and kappa derived on paper, as an author does: the cubic
spline (Monaghan-Lattanzio, f = 1 - 3q^2/2 + 3q^3/4 on [0, 1), (2 - q)^3/4 on [1, 2),
f' = -3q + 9q^2/4 and -3(2 - q)^2/4, kappa = 1/pi) and Wendland's C2 (f = (1 - q/2)^4 (1 + 2q),
f' = -5 q (1 - q/2)^3, kappa = 21/(16 pi)).  The shape is the paper's ellipsoid of Eqs. 14-15:
G = diag(sqrt(omega), sqrt(omega), 1/omega), h(x_hat) = h0/|G x_hat|, so the profile's argument
is q = r/h = |G d|/h0 and its gradient dq/dx^k = (G^2 d)^k/(h0 |G d|).  Note det G = 1.

The vector-field conventions (jacobian ``chain``; the chain rule is the Cartesian derivative)
give three distinct fields on this shape, one loop each per profile:

* ``chain-volume-full`` = ``chain-volume-ratio`` = ``chain-det-full`` = ``chain-det-ratio``:
  W = kappa f(q)/h0^3 (volume: h0^3; det: <h^3> = h0^3/det G = h0^3 since det G = 1).  The
  normalisation is a constant, so differentiating it (``full``) adds nothing to ``ratio``:
  dW/dx^k = kappa/h0^4 f'(q) (G^2 d)^k/|G d|, the ASPH form.
* ``chain-angular-ratio``: W = kappa f(q)/h(x_hat)^3 = kappa |G x_hat|^3 f(q)/h0^3, and
  ``ratio`` differentiates q alone: dW/dx^k = kappa |G x_hat|^3/h0^3 f'(q) dq/dx^k
  = kappa |G d|^2/(h0^4 r^3) f'(q) (G^2 d)^k   (|G x_hat| = |G d|/r).
* ``chain-angular-full`` (``consistent``): the same W, the normalisation differentiated too:
  d|G x_hat|^3/dx^k = d(|G d|^3/r^3)/dx^k = 3|G d|/r^3 ((G^2 d)^k - |G d|^2 d^k/r^2), so
  dW/dx^k = kappa/(h0^3 r^3) (A (G^2 d)^k - B d^k) with A = |G d|^2 f'(q)/h0 + 3|G d| f(q),
  B = 3 |G d|^3 f(q)/r^2.

One numba loop per field, three components per offset, no temporaries: what a careful author
would compile.  Beyond the support (q >= 2, or q NaN at d = 0) every loop writes 0.
"""

from __future__ import annotations

import math

import numba
import numpy as np


@numba.njit(nogil=True, error_model="numpy")
def cubic_spline_gradient(d: np.ndarray, omega: float, h0: float, out: np.ndarray) -> None:
    """``chain-volume-*`` / ``chain-det-*``: kappa/h0^4 f'(q) (G^2 d)^k/|G d|."""
    g1, g3 = math.sqrt(omega), 1.0 / omega
    g1s, g3s = g1 * g1, g3 * g3
    kappa = 1.0 / math.pi
    for i in range(d.shape[0]):
        x, y, z = d[i, 0], d[i, 1], d[i, 2]
        gd = math.sqrt(g1s * (x * x + y * y) + g3s * z * z)
        qq = gd / h0
        if qq < 1.0:
            df = -3.0 * qq + 2.25 * qq * qq
        elif qq < 2.0:
            df = -0.75 * (2.0 - qq) * (2.0 - qq)
        else:
            out[i, 0] = out[i, 1] = out[i, 2] = 0.0
            continue
        c = kappa / (h0 ** 4) * df / gd
        out[i, 0] = c * g1s * x
        out[i, 1] = c * g1s * y
        out[i, 2] = c * g3s * z


@numba.njit(nogil=True, error_model="numpy")
def wendland_c2_gradient(d: np.ndarray, omega: float, h0: float, out: np.ndarray) -> None:
    """``chain-volume-*`` / ``chain-det-*`` for Wendland C2."""
    g1, g3 = math.sqrt(omega), 1.0 / omega
    g1s, g3s = g1 * g1, g3 * g3
    kappa = 21.0 / (16.0 * math.pi)
    for i in range(d.shape[0]):
        x, y, z = d[i, 0], d[i, 1], d[i, 2]
        gd = math.sqrt(g1s * (x * x + y * y) + g3s * z * z)
        qq = gd / h0
        if qq < 2.0:
            t = 1.0 - 0.5 * qq
            df = -5.0 * qq * t * t * t
        else:
            out[i, 0] = out[i, 1] = out[i, 2] = 0.0
            continue
        c = kappa / (h0 ** 4) * df / gd
        out[i, 0] = c * g1s * x
        out[i, 1] = c * g1s * y
        out[i, 2] = c * g3s * z


@numba.njit(nogil=True, error_model="numpy")
def cubic_spline_angular_ratio(d: np.ndarray, omega: float, h0: float, out: np.ndarray) -> None:
    """``chain-angular-ratio``: kappa |G d|^2/(h0^4 r^3) f'(q) (G^2 d)^k."""
    g1, g3 = math.sqrt(omega), 1.0 / omega
    g1s, g3s = g1 * g1, g3 * g3
    c0 = 1.0 / (math.pi * h0 ** 4)
    for i in range(d.shape[0]):
        x, y, z = d[i, 0], d[i, 1], d[i, 2]
        gd2 = g1s * (x * x + y * y) + g3s * z * z
        qq = math.sqrt(gd2) / h0
        if qq < 1.0:
            df = -3.0 * qq + 2.25 * qq * qq
        elif qq < 2.0:
            df = -0.75 * (2.0 - qq) * (2.0 - qq)
        else:
            out[i, 0] = out[i, 1] = out[i, 2] = 0.0
            continue
        r2 = x * x + y * y + z * z
        c = c0 * df * gd2 / (r2 * math.sqrt(r2))
        out[i, 0] = c * g1s * x
        out[i, 1] = c * g1s * y
        out[i, 2] = c * g3s * z


@numba.njit(nogil=True, error_model="numpy")
def wendland_c2_angular_ratio(d: np.ndarray, omega: float, h0: float, out: np.ndarray) -> None:
    """``chain-angular-ratio`` for Wendland C2."""
    g1, g3 = math.sqrt(omega), 1.0 / omega
    g1s, g3s = g1 * g1, g3 * g3
    c0 = 21.0 / (16.0 * math.pi * h0 ** 4)
    for i in range(d.shape[0]):
        x, y, z = d[i, 0], d[i, 1], d[i, 2]
        gd2 = g1s * (x * x + y * y) + g3s * z * z
        qq = math.sqrt(gd2) / h0
        if qq < 2.0:
            t = 1.0 - 0.5 * qq
            df = -5.0 * qq * t * t * t
        else:
            out[i, 0] = out[i, 1] = out[i, 2] = 0.0
            continue
        r2 = x * x + y * y + z * z
        c = c0 * df * gd2 / (r2 * math.sqrt(r2))
        out[i, 0] = c * g1s * x
        out[i, 1] = c * g1s * y
        out[i, 2] = c * g3s * z


@numba.njit(nogil=True, error_model="numpy")
def cubic_spline_angular_full(d: np.ndarray, omega: float, h0: float, out: np.ndarray) -> None:
    """``chain-angular-full``: kappa/(h0^3 r^3) (A (G^2 d)^k - B d^k)."""
    g1, g3 = math.sqrt(omega), 1.0 / omega
    g1s, g3s = g1 * g1, g3 * g3
    c0 = 1.0 / (math.pi * h0 ** 3)
    for i in range(d.shape[0]):
        x, y, z = d[i, 0], d[i, 1], d[i, 2]
        gd2 = g1s * (x * x + y * y) + g3s * z * z
        gd = math.sqrt(gd2)
        qq = gd / h0
        if qq < 1.0:
            f = 1.0 - 1.5 * qq * qq + 0.75 * qq * qq * qq
            df = -3.0 * qq + 2.25 * qq * qq
        elif qq < 2.0:
            t = 2.0 - qq
            f = 0.25 * t * t * t
            df = -0.75 * t * t
        else:
            out[i, 0] = out[i, 1] = out[i, 2] = 0.0
            continue
        r2 = x * x + y * y + z * z
        c = c0 / (r2 * math.sqrt(r2))
        a = c * (gd2 * df / h0 + 3.0 * gd * f)
        b = c * 3.0 * gd * gd2 * f / r2
        out[i, 0] = (a * g1s - b) * x
        out[i, 1] = (a * g1s - b) * y
        out[i, 2] = (a * g3s - b) * z


@numba.njit(nogil=True, error_model="numpy")
def wendland_c2_angular_full(d: np.ndarray, omega: float, h0: float, out: np.ndarray) -> None:
    """``chain-angular-full`` for Wendland C2."""
    g1, g3 = math.sqrt(omega), 1.0 / omega
    g1s, g3s = g1 * g1, g3 * g3
    c0 = 21.0 / (16.0 * math.pi * h0 ** 3)
    for i in range(d.shape[0]):
        x, y, z = d[i, 0], d[i, 1], d[i, 2]
        gd2 = g1s * (x * x + y * y) + g3s * z * z
        gd = math.sqrt(gd2)
        qq = gd / h0
        if qq < 2.0:
            t = 1.0 - 0.5 * qq
            t3 = t * t * t
            f = t3 * t * (1.0 + 2.0 * qq)
            df = -5.0 * qq * t3
        else:
            out[i, 0] = out[i, 1] = out[i, 2] = 0.0
            continue
        r2 = x * x + y * y + z * z
        c = c0 / (r2 * math.sqrt(r2))
        a = c * (gd2 * df / h0 + 3.0 * gd * f)
        b = c * 3.0 * gd * gd2 * f / r2
        out[i, 0] = (a * g1s - b) * x
        out[i, 1] = (a * g1s - b) * y
        out[i, 2] = (a * g3s - b) * z


#: The chain-volume-full loops by sphsym profile name (the exported C kernel's baseline).
LOOPS = {"monaghan-lattanzio": cubic_spline_gradient, "wendland-c2": wendland_c2_gradient}

#: The loop of each vector-field convention (sphsym's code) and profile on the paper's ellipsoid:
#: volume and det, ratio and full, are one field here (see the module's docstring).
CONVENTION_LOOPS = {
    (profile, f"chain-{norm}-{grad}"): loop
    for profile, volume, ratio, full in (
        ("monaghan-lattanzio", cubic_spline_gradient, cubic_spline_angular_ratio, cubic_spline_angular_full),
        ("wendland-c2", wendland_c2_gradient, wendland_c2_angular_ratio, wendland_c2_angular_full),
    )
    for norm, grad, loop in (("volume", "full", volume), ("volume", "ratio", volume), ("det", "full", volume),
                             ("det", "ratio", volume), ("angular", "ratio", ratio), ("angular", "full", full))
}


def gradients(d: np.ndarray, omega: float, h0: float, profile: str = "monaghan-lattanzio",
              convention: str = "chain-volume-full") -> np.ndarray:
    """grad W (N, 3) at the offsets ``d`` (N, 3) by the hand loop of ``convention`` (sphsym's
    ``chain-NORMALISATION-GRADIENT`` code)."""
    out = np.empty((len(d), 3))
    CONVENTION_LOOPS[profile, convention](np.ascontiguousarray(d, dtype=np.float64), omega, h0, out)
    return out
