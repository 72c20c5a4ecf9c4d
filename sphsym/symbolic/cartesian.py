"""An independent route: the kernel gradient taken in Cartesian coordinates.

No spherical Jacobian is used here: h is written as a function of x, y, z through
x_hat = x / |x|, w = N f(|x| / h(x)) is differentiated by SymPy in x, y, z, and the
integral of x^l dw/dx^k is done numerically on a product grid (Gauss-Legendre in r
on each polynomial piece of the profile, in u = cos(theta), trapezoid in phi).  It
checks the spherical-coordinate algebra of :mod:`sphsym.integrand`; it knows only
the exact calculus, so it reproduces conventions with the chain-rule Jacobian.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np
import sympy as sp

from sphsym.model.conventions import Convention
from sphsym.model.profile import KernelProfile, monaghan_lattanzio, q
from sphsym.model.shape import Shape, h0, phi, theta
from sphsym.model.symbols import X


def h_cartesian(shape: Shape) -> sp.Expr:
    """h(theta, phi) rewritten in x, y, z (theta, phi from atan2, kept symbolic via x_hat)."""
    return to_cartesian(shape.h)


def to_cartesian(expr: sp.Expr) -> sp.Expr:
    """A function of (theta, phi) rewritten in x, y, z."""
    rr = sp.sqrt(X[0] ** 2 + X[1] ** 2 + X[2] ** 2)
    # Substitute the trigonometric functions of theta and phi by Cartesian ratios.
    rho = sp.sqrt(X[0] ** 2 + X[1] ** 2)
    subs = {
        sp.cos(theta): X[2] / rr, sp.sin(theta): rho / rr,
        sp.cos(phi): X[0] / rho, sp.sin(phi): X[1] / rho,
    }
    h = sp.expand_trig(expr).subs(subs)
    if h.has(theta) or h.has(phi):
        h = h.subs({theta: sp.acos(X[2] / rr), phi: sp.atan2(X[1], X[0])})
    return h


def _normalisation(shape: Shape, conv: Convention, profile: KernelProfile | None) -> sp.Expr:
    """The convention's N in x, y, z: kappa over h(x_hat)^3 (angular), h_0^3 (volume) or <h^3> (det)."""
    kappa = (profile or monaghan_lattanzio()).normalisation
    return kappa / to_cartesian(conv.normalisation_cube(shape))


def value(shape: Shape, conv: Convention, profile: KernelProfile | None = None) -> sp.Expr:
    """w = N f(|x| / h(x_hat)) in x, y, z with f abstract: the kernel whose gradient :func:`gradient` takes."""
    rr = sp.sqrt(X[0] ** 2 + X[1] ** 2 + X[2] ** 2)
    return _normalisation(shape, conv, profile) * sp.Function("f")(rr / h_cartesian(shape))


def gradient(shape: Shape, conv: Convention, k: int, profile: KernelProfile | None = None) -> sp.Expr:
    """dw/dx^k in x, y, z with the profile's piece polynomials kept abstract as f."""
    f = sp.Function("f")
    h = h_cartesian(shape)
    rr = sp.sqrt(X[0] ** 2 + X[1] ** 2 + X[2] ** 2)
    norm = _normalisation(shape, conv, profile)
    if not conv.differentiates_normalisation:
        n = sp.Symbol("N")
        return sp.diff(n * f(rr / h), X[k]).subs(n, norm)
    return sp.diff(norm * f(rr / h), X[k])


@lru_cache(maxsize=64)
def _compiled(shape: Shape, conv: Convention, k: int, profile: KernelProfile):
    f = sp.Function("f")
    grad = gradient(shape, conv, k, profile)
    pieces = []
    for poly, _ in profile.pieces:  # the independent route keeps the expanded pieces
        g = grad.replace(f, sp.Lambda(q, poly)).doit()
        pieces.append(sp.lambdify((*X, h0), g, "numpy"))
    hfun = sp.lambdify((*X, h0), h_cartesian(shape), "numpy")
    return pieces, hfun


@lru_cache(maxsize=16)
def gauss_legendre(n: int) -> tuple[np.ndarray, np.ndarray]:
    """numpy's Gauss-Legendre nodes and weights of degree ``n`` on [-1, 1], once per process and
    read-only: ``leggauss(n)`` is an eigenvalue problem (0.2 s at n = 400, 0.07 s at 256), and the
    ledger, a kernel scene's integrals and a user kernel's verdict (six product rules) ask the same
    few degrees again and again.  The one copy for every stage above this one."""
    nodes, weights = np.polynomial.legendre.leggauss(n)
    nodes.flags.writeable = weights.flags.writeable = False
    return nodes, weights


def moment(shape: Shape, conv: Convention, k: int, l: int, *,
           profile: KernelProfile | None = None, n_r: int = 8, n_u: int = 400,
           n_phi: int = 64) -> float:
    """integral of x^l dw/dx^k d^3x by a product rule in (r, u, phi), double precision.

    Exact in r (the integrand is polynomial in r on each piece along a ray);
    spectrally convergent in u and phi for smooth shapes.  For far-from-spherical
    shapes (omega far from 1) raise ``n_u``.
    """
    profile = profile or monaghan_lattanzio()
    pieces, hfun = _compiled(shape, conv, k, profile)
    gu, wu = gauss_legendre(n_u)
    ph = (np.arange(n_phi) + 0.5) * 2 * np.pi / n_phi
    wph = np.full(n_phi, 2 * np.pi / n_phi)
    gr, wr = gauss_legendre(n_r)
    U, P = np.meshgrid(gu, ph, indexing="ij")
    WU = np.outer(wu, wph)
    S = np.sqrt(1 - U**2)
    xhat = (S * np.cos(P), S * np.sin(P), U)
    with np.errstate(all="ignore"):
        H = hfun(*xhat, 1.0) * np.ones_like(U)
    total = 0.0
    lower = 0.0
    for piece, (_, upper) in zip(pieces, profile.pieces):
        a, b = lower * H, float(upper) * H
        for node, weight in zip(gr, wr):
            radius = 0.5 * (b - a) * node + 0.5 * (b + a)
            jac = 0.5 * (b - a) * weight
            pts = [radius * c for c in xhat]
            with np.errstate(all="ignore"):
                g = piece(*pts, 1.0) * np.ones_like(U)
            total += np.sum(WU * jac * radius**2 * pts[l] * g)
        lower = float(upper)
    return float(total)
