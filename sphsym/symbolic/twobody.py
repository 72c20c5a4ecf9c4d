"""Eq. 32: the acceleration from a smoothing length that varies, to first order.

With all other quantities constant, dv^k/dt = (gamma - 1) u * integral of dw/dx^k.
The paper expands h = h_0 + (dh/dx_hat^l) x_hat^l inside Eq. 9's gradient and prints a
coefficient (transcribed in derivations/section5.py) of (gamma - 1) u (dh/dx_hat^k)/h_0^2.
The coefficient K of
(gamma - 1) u G_k / h_0^2, G = dh/dx_hat, depends on the reading:

* ``direction``: h = h_0 + G . x_hat varies with direction only (the paper's radial
  integral treats h as constant along a ray);
* ``position``: h = h_0 + g . x with G = h_0 g (the text's Eq. 31);
* ``ratio`` / ``full``: gradient through r/h only (Eq. 9), or of the normalisation too;
* ``delta-xhat`` / ``true-xhat``: d x_hat^n / d x_hat^k = delta (the paper's line 5, the x_hat as free variables)
  or the true tangential projection delta_nk - x_hat^n x_hat^k.

Variant names: ``direction-ratio-delta-xhat`` (the printed coefficient), ``direction-ratio-true-xhat`` (Eq. 9's own definition),
``direction-full-delta-xhat``, ``direction-full-true-xhat``, ``position-ratio``, ``position-full``.
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction
from functools import lru_cache

import numpy as np
import sympy as sp

from sphsym.errors import InputError, Unsupported
from sphsym.model.profile import KernelProfile, monaghan_lattanzio
from sphsym.model.symbols import h0
from sphsym.model.symbols import q as qsym
from sphsym.symbolic.cartesian import gauss_legendre

G = sp.symbols("G_x G_y G_z", real=True)
X = sp.symbols("X_x X_y X_z", real=True)  # the unit vector x_hat as three Cartesian numbers
eps = sp.Symbol("epsilon")

VARIANTS = (
    "direction-ratio-delta-xhat", "direction-ratio-true-xhat",
    "direction-full-delta-xhat", "direction-full-true-xhat",
    "position-ratio", "position-full",
)


@dataclass(frozen=True)
class Coefficient:
    variant: str
    value: sp.Rational
    derivation: str


def _sphere_average(poly: sp.Expr) -> sp.Expr:
    """int over the unit sphere of a polynomial in X, by the isotropic moment identities.

    int X^a X^b X^c dOmega = 4 pi (a-1)!!(b-1)!!(c-1)!!/(a+b+c+1)!! for even a, b, c, zero
    otherwise; no spherical coordinates are used.
    """
    poly = sp.Poly(sp.expand(poly), *X)
    total = sp.Integer(0)
    for (a, b, c), coeff in poly.terms():
        if a % 2 or b % 2 or c % 2:
            continue
        total += coeff * 4 * sp.pi * sp.factorial2(a - 1) * sp.factorial2(b - 1) * sp.factorial2(c - 1) \
            / sp.factorial2(a + b + c + 1)
    return total


@lru_cache(maxsize=16)
def coefficient(variant: str, profile: KernelProfile | None = None) -> Coefficient:
    """K in dv^k/dt = K (gamma - 1) u G_k / h_0^2 + O(G^2), for axis k = z (isotropic)."""
    if variant not in VARIANTS:
        raise InputError(f"unknown Eq. 32 variant {variant!r}; accepted: {', '.join(VARIANTS)}")
    profile = profile or monaghan_lattanzio()
    kappa = profile.normalisation
    k = 2
    if variant.startswith("position"):
        # Divergence theorem: the full gradient integrates to zero, so the r/h-only
        # gradient integrates to -int f dN/dx^k = 3 kappa g_k int f(r/h)/h^4 d^3x;
        # to first order h = h_0 inside: 3 kappa g_k 4 pi h_0^3 m_2 / h_0^4 with g = G/h_0.
        if variant == "position-full":
            return Coefficient(variant, sp.Integer(0), "divergence theorem: int grad w = 0")
        k_value = sp.simplify(3 * kappa * 4 * sp.pi * profile.moment(2))
        return Coefficient(variant, sp.nsimplify(k_value),
                           f"3 kappa 4 pi m_2 = {k_value} (g = G/h_0)")
    h = h0 + sum(G[i] * X[i] for i in range(3))
    if variant.endswith("delta-xhat"):
        dh = G[k]  # d h / d x_hat^n * d x_hat^n / d x_hat^k with the latter = delta
    else:
        dh = G[k] - sum(G[i] * X[i] for i in range(3)) * X[k]  # tangential projection
    # Radial integrals with h constant along a ray (direction-only h):
    # int r^2 N f'(r/h)/h dr (x_hat^k - dh/h) ... = kappa m'_2 (x_hat^k/h - dh/h^2)
    ratio = kappa * profile.derivative_moment(2) * (X[k] / h - dh / h**2)
    total = ratio
    steps = f"kappa m'_2 = {kappa * profile.derivative_moment(2)}"
    if "-full-" in variant:
        # f dN/dx^k, N = kappa/h^3, dh/dx^k = dh/dx_hat^k / r: int r^2 f(r/h)/r dr = h^2 m_1.
        total += -3 * kappa / h**4 * dh * h**2 * profile.moment(1)
        steps += f"; normalisation term -3 kappa m_1 dh/h^2, m_1 = {profile.moment(1)}"
    first = sp.diff(total.subs({g: eps * g for g in G}), eps).subs(eps, 0)
    value = sp.simplify(_sphere_average(first) * h0**2 / G[k]).subs({G[0]: 0, G[1]: 0})
    value = sp.nsimplify(sp.simplify(value))
    return Coefficient(variant, value, steps + "; first order in G, isotropic sphere moments")


def _profile_numpy(profile: KernelProfile):
    """f(q) and f'(q) as numpy functions, from the profile's own pieces (not retyped)."""
    pieces = [(sp.lambdify(qsym, p, "numpy"), sp.lambdify(qsym, sp.diff(p, qsym), "numpy"), float(end))
              for p, end in profile.pieces]

    def evaluate(qv: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        f, fp = np.zeros_like(qv), np.zeros_like(qv)
        lower = 0.0
        for g, gp, upper in pieces:
            inside = (qv >= lower) & (qv < upper)
            f = np.where(inside, g(qv) * np.ones_like(qv), f)
            fp = np.where(inside, gp(qv) * np.ones_like(qv), fp)
            lower = upper
        return f, fp

    return evaluate, float(profile.support)


def cartesian_check(variant: str, *, step: float = 1e-3, n: int = 16,
                    profile: KernelProfile | None = None) -> float:
    """K by double-precision Cartesian quadrature of int dw/dz d^3x (no spherical algebra).

    Only the readings that are calculus can be checked this way: the ``true-xhat``
    and ``position`` variants.  Central difference in the size of the variation.
    """
    if variant.endswith("delta-xhat"):
        raise Unsupported("the paper's d x_hat^n/d x_hat^k = delta is not a derivative; "
                         "it has no Cartesian counterpart")
    profile = profile or monaghan_lattanzio()
    plus, minus = (_integrals(variant.startswith("position"), profile, e, n) for e in (step, -step))
    full = "-full" in variant
    # dv = K G/h_0^2 with G = e h_0 (h_0 = 1): K = d integral / d e.
    return (plus[full] - minus[full]) / (2 * step)


@lru_cache(maxsize=64)
def _integrals(position: bool, profile: KernelProfile, e: float, n: int) -> tuple[float, float]:
    """(int dw/dz d^3x with the r/h-only gradient, with the full gradient) for a variation of size
    ``e``: one pass over the grid for both gradients (the full one is the ratio one minus the
    normalisation's term, the same operations in the same order as computed alone), kept per
    process, as a scene's or the ledger's Eq. 32 rows ask for both readings of each variation."""
    shape_fn, support = _profile_numpy(profile)
    kappa = float(profile.normalisation)
    # Box [-L, L]^3 with a Gauss-Legendre product rule on sub-boxes.
    L = support / (1 - support * abs(e)) + 0.01
    nodes, weights = gauss_legendre(n)
    edges = np.linspace(-L, L, 9)
    pts, wts = [], []
    for a, b in zip(edges, edges[1:]):
        pts.append(0.5 * (b - a) * nodes + 0.5 * (a + b))
        wts.append(0.5 * (b - a) * weights)
    x1 = np.concatenate(pts)
    w1 = np.concatenate(wts)
    x, y, z = np.meshgrid(x1, x1, x1, indexing="ij", sparse=True)
    r = np.sqrt(x * x + y * y + z * z) + 1e-300
    if position:
        h, dh_dz = 1 + e * z, e  # h = h_0 + g z, h_0 = 1
        dh = dh_dz * np.ones_like(r)
    else:
        h = 1 + e * z / r  # h = h_0 + G z_hat
        dh = e * (1 / r - z * z / r**3)  # dh/dz of G z/r
    qv = r / h
    f, fp = shape_fn(qv)
    dq_dz = z / (r * h) - r * dh / h**2
    grad = kappa * fp * dq_dz / h**3
    W = w1[:, None, None] * w1[None, :, None] * w1[None, None, :]
    ratio = float(np.sum(W * grad))
    return ratio, float(np.sum(W * (grad - 3 * kappa * f * dh / h**4)))


def as_fraction(c: Coefficient) -> Fraction:
    return Fraction(int(c.value.p), int(c.value.q))
