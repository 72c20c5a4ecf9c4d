"""The kernel gradient as an SPH code author writes it by hand: the baseline of ``sphsym bench``.

Two profiles, each written out with its f'(q) and kappa derived on paper, as an author
does: the cubic spline (Monaghan-Lattanzio, kappa = 1/pi) and Wendland's C2
((1 - q/2)^4 (1 + 2q), f'(q) = -5 q (1 - q/2)^3, kappa = 21/(16 pi)), each on an
ellipsoidal support with the
volume normalisation (ASPH): W(d) = kappa/h0^3 f(|G d|/h0) with G = diag(sqrt(omega),
sqrt(omega), 1/omega), the paper's ellipsoid of Eqs. 14-15, and the full gradient
dW/dx^k = kappa/h0^4 f'(q) (G^2 d)^k / |G d|.  In sphsym's vocabulary this is
``chain-volume-full`` on ``paper-ellipsoid``.  One numba loop, three components per offset,
no temporaries: what a careful author would compile.
"""

from __future__ import annotations

import math

import numba
import numpy as np


@numba.njit(nogil=True, error_model="numpy")
def cubic_spline_gradient(d: np.ndarray, omega: float, h0: float, out: np.ndarray) -> None:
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


#: The hand-written loops by sphsym profile name.
LOOPS = {"monaghan-lattanzio": cubic_spline_gradient, "wendland-c2": wendland_c2_gradient}


def gradients(d: np.ndarray, omega: float, h0: float, profile: str = "monaghan-lattanzio") -> np.ndarray:
    out = np.empty((len(d), 3))
    LOOPS[profile](np.ascontiguousarray(d, dtype=np.float64), omega, h0, out)
    return out
