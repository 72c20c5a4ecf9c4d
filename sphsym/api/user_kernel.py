"""The user's own kernel code through the same consistency checks as sphsym's kernels.

A user kernel is a gradient ``grad_w(d, h0) -> (N, 3)`` for offset vectors d (N, 3) from the
particle to its neighbours and the kernel scale h0 in particle spacings (optionally
``w(d, h0) -> (N,)``), and its reach: the largest |d| / h0 where W != 0.  The callables are
given by the application (which alone decides whether user code may run); here they are
only called, and what they return is checked like any input (shape, finiteness).

Two routes, as everywhere in sphsym:

* **particle sums** over lattices at unit number density (volume 1 per particle):
  N = sum_j W(d_j) (the particle itself included), int grad W ~ sum_j grad W(d_j) and
  F^kl ~ sum_j d_j^l dW/dx^k(d_j);
* **a double-precision quadrature** of N and F in spherical coordinates (Gauss-Legendre in
  r, in u = cos(theta), midpoints in phi) at h0 = 1, its error estimated by halving every
  grid (an estimate: the kernel's pieces make it converge algebraically).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from sphsym.api.lattices import points
from sphsym.api.particles import centre_for, neighbours
from sphsym.errors import InputError
from sphsym.model import inputs
from sphsym.model.shape import AXES
from sphsym.symbolic.cartesian import gauss_legendre


class UserCodeError(InputError):
    """The user's kernel function raised or returned something that is not a kernel (exit 2)."""


@dataclass(frozen=True)
class UserKernel:
    """A kernel from the user's code: its gradient, optionally its value, and its reach."""

    name: str
    grad_w: Callable[[np.ndarray, float], np.ndarray]
    w: Callable[[np.ndarray, float], np.ndarray] | None
    reach: float

    def _call(self, function: Callable, what: str, d: np.ndarray, h0: float) -> np.ndarray:
        """The user's function on a copy of d: its exception (SystemExit too) is the input's fault, named."""
        try:
            return np.asarray(function(d.copy(), h0), dtype=float)
        except (Exception, SystemExit) as exc:  # noqa: BLE001 - the user's code: any failure is reported, not ours
            raise UserCodeError(f"{self.name}: {what}(d, h0) raised {type(exc).__name__}: "
                                f"{inputs.short_input(str(exc))} (called with d of shape {d.shape}, h0 = {h0:g}); "
                                "accepted: a function of offsets d (N, 3) and h0 returning (N, 3)"
                                + (" " if what == "grad_w" else " (N,)")) from None

    def gradient(self, d: np.ndarray, h0: float) -> np.ndarray:
        g = self._call(self.grad_w, "grad_w", d, h0)
        if g.shape != d.shape:
            raise InputError(f"{self.name}: grad_w returned shape {g.shape} for {d.shape} offsets; accepted: (N, 3)")
        if not np.all(np.isfinite(g)):
            raise InputError(f"{self.name}: grad_w returned a non-finite value (at |d| = "
                             f"{float(np.linalg.norm(d[~np.all(np.isfinite(g), axis=1)][0])):.3g})")
        return g

    def value(self, d: np.ndarray, h0: float) -> np.ndarray:
        v = self._call(self.w, "w", d, h0)  # type: ignore[arg-type]
        if v.shape != (len(d),) or not np.all(np.isfinite(v)):
            raise InputError(f"{self.name}: w returned shape {v.shape} or a non-finite value; accepted: (N,) finite")
        return v


def lattice_moments(kernel: UserKernel, *, lattices: tuple[str, ...], ratios: tuple[float, ...],
                    offset: str = "origin") -> list[dict]:
    """N, sum grad W and F^kl of the kernel's particle sums, per lattice and h0/dx."""
    rows = []
    for lattice in lattices:
        reach = max(ratios) * kernel.reach
        pts = points(lattice, reach + 1, seed=0)
        tree = cKDTree(pts)
        centre = centre_for(offset, 0)
        for h in ratios:
            d = neighbours(pts, centre, h * kernel.reach, tree=tree)
            g = kernel.gradient(d, h)
            entry = {"lattice": lattice, "h0_dx": h, "neighbours": len(d)}
            if kernel.w is not None:
                own = np.zeros((1, 3)) if offset == "origin" else np.empty((0, 3))
                entry["normalisation"] = float(np.sum(kernel.value(d, h)) + np.sum(kernel.value(own, h)))
            for k, a in enumerate(AXES):
                entry[f"zeroth.{a}"] = float(np.sum(g[:, k]))
                for l, b in enumerate(AXES):
                    entry[f"first.{a}{b}"] = float(np.sum(d[:, k] * g[:, l]))  # F^kl = sum d^k dW/dx^l
            rows.append(entry)
    return rows


def product_grid(extent: float, nr: int, nu: int, nphi: int) -> tuple[np.ndarray, np.ndarray]:
    """The nodes d (N, 3) and weights (N,) of the product rule on the ball of radius ``extent``:
    Gauss-Legendre in r and u = cos(theta), midpoints in phi, the nodes in (r, u, phi) order.

    Every factor depends on one or two of the three indices, so each is computed on its own axis
    and broadcast (sqrt(1 - u^2) on nu numbers, cos and sin on nphi, not on every node): the same
    elementwise operations in the same order as on full (r, u, phi) meshgrids, so the same bits,
    at a fraction of the cost (the grid was a fifth of a user-kernel verdict)."""
    gr, wr = gauss_legendre(nr)
    gu, wu = gauss_legendre(nu)
    r = 0.5 * extent * (gr + 1)
    wr = 0.5 * extent * wr
    ph = (np.arange(nphi) + 0.5) * 2 * np.pi / nphi
    # weight = wr_i wu_j (2 pi / nphi) r_i^2, the same for every phi
    weight = np.einsum("i,j->ij", wr, wu) * (2 * np.pi / nphi) * (r**2)[:, None]
    rs = r[:, None] * np.sqrt(1 - gu**2)[None, :]
    d = np.empty((nr, nu, nphi, 3))
    d[..., 0] = rs[:, :, None] * np.cos(ph)[None, None, :]
    d[..., 1] = rs[:, :, None] * np.sin(ph)[None, None, :]
    d[..., 2] = (r[:, None] * gu[None, :])[:, :, None]
    return d.reshape(-1, 3), np.broadcast_to(weight[:, :, None], (nr, nu, nphi)).reshape(-1)


def continuum_moments(kernel: UserKernel, *, h0: float = 1.0, n_r: int = 256, n_u: int = 64,
                      n_phi: int = 64) -> dict[str, tuple]:
    """(value, estimated error) of N (when w is given), int grad W and F^kl = int x^k dW/dx^l at
    kernel scale ``h0`` (the moments of a correct kernel do not depend on it), by a product rule."""
    extent = kernel.reach * h0

    def rule(nr: int, nu: int, nphi: int) -> dict[str, float]:
        d, weight = product_grid(extent, nr, nu, nphi)
        g = kernel.gradient(d, h0)
        out = {}
        if kernel.w is not None:
            out["normalisation"] = float(np.sum(weight * kernel.value(d, h0)))
        for k, a in enumerate(AXES):
            out[f"zeroth.{a}"] = float(np.sum(weight * g[:, k]))
            weighted = weight * d[:, k]  # (weight * d^k) * G_l: the product's own order, once per k
            for l, b in enumerate(AXES):
                out[f"first.{a}{b}"] = float(np.sum(weighted * g[:, l]))
        return out

    # The error is estimated against two coarser rules, not one: where the integrand has a kink (a
    # profile's piece edge or truncation on an ellipsoidal support) the error oscillates with the
    # node count, and one coarser rule can agree with the fine one by chance (a truncated Gaussian
    # on a turned G: |fine - half| = 7e-8 while the error is 3.5e-6; with the 3/4 rule beside it
    # the estimate covers it).
    fine = rule(n_r, n_u, n_phi)
    others = [rule(n_r * 3 // 4, n_u * 3 // 4, n_phi * 3 // 4), rule(n_r // 2, n_u // 2, n_phi // 2)]
    return {k: (fine[k], max(abs(fine[k] - o[k]) for o in others) + 1e-15 * max(1.0, abs(fine[k]))) for k in fine}


def first_order_digits(entry: dict) -> float:
    """-log10 max |F^kl + delta_kl|: how many digits of F = -I the sums give."""
    worst = max(abs(entry[f"first.{a}{b}"] + (1.0 if a == b else 0.0)) for a in AXES for b in AXES)
    return float("inf") if worst == 0 else float(-np.log10(worst))


__all__ = ["UserCodeError", "UserKernel", "continuum_moments", "first_order_digits", "lattice_moments", "product_grid"]
