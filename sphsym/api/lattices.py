"""Particle distributions at unit number density: sc, bcc, fcc and a relaxed glass.

Every lattice has mean spacing dx = n^(-1/3) = 1, so h_0/dx is h_0.  Points are made in
a cube around the origin large enough for a kernel of support radius ``reach``; the
memory they need is estimated first, and a request beyond :data:`MAX_BYTES` is an
:class:`~sphsym.errors.InputError`, not an allocation.

The glass: ``GLASS_POINTS`` uniform random points (seeded) in a periodic unit-density
box, relaxed by ``GLASS_STEPS`` steps that move each point away from its neighbours
within distance 1 (a soft repulsion, 1 - r, step 0.1, neighbours by a periodic
``scipy.spatial.cKDTree``), then tiled periodically to fill the cube.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np
from scipy.spatial import cKDTree

from sphsym.errors import InputError

#: Atoms per cubic cell, and the basis in cell units.
BASES = {
    "sc": np.array([[0.0, 0.0, 0.0]]),
    "bcc": np.array([[0.0, 0.0, 0.0], [0.5, 0.5, 0.5]]),
    "fcc": np.array([[0.0, 0.0, 0.0], [0.5, 0.5, 0.0], [0.5, 0.0, 0.5], [0.0, 0.5, 0.5]]),
}
LATTICES = (*BASES, "glass")
MAX_BYTES = 6 * 2**30
GLASS_POINTS, GLASS_STEPS = 4096, 40


def estimate_bytes(reach: float) -> int:
    """Memory for the points of a cube that covers a sphere of radius ``reach`` (and the
    per-neighbour work arrays, about 20 doubles each)."""
    side = 2 * reach + 4
    return int(side**3 * 8 * 3 + (4 / 3) * np.pi * reach**3 * 8 * 20)


def check_memory(reach: float) -> None:
    need = estimate_bytes(reach)
    if need > MAX_BYTES:
        raise InputError(f"a support radius of {reach:.3g} spacings needs about {need / 2**30:.3g} GiB "
                         f"(limit {MAX_BYTES / 2**30:.0f} GiB); give a smaller h0/dx or an omega nearer 1")


def points(lattice: str, reach: float, *, seed: int = 0) -> np.ndarray:
    """Points of ``lattice`` (unit number density) covering the ball of radius ``reach``
    about the origin; the origin is a lattice point for sc, bcc and fcc."""
    if lattice not in LATTICES:
        raise InputError(f"unknown lattice {lattice!r}; accepted: {', '.join(LATTICES)}")
    if not reach > 0:
        raise InputError(f"reach = {reach} must be > 0")
    check_memory(reach)
    if lattice == "glass":
        return _tiled(glass(seed), reach)
    basis = BASES[lattice]
    a = len(basis) ** (1 / 3)  # cell side for unit number density
    n = int(np.ceil(reach / a)) + 1
    ticks = np.arange(-n, n + 1, dtype=float)
    cells = np.stack(np.meshgrid(ticks, ticks, ticks, indexing="ij"), axis=-1).reshape(-1, 3)
    pts = (cells[:, None, :] + basis[None, :, :]).reshape(-1, 3) * a
    return pts[np.max(np.abs(pts), axis=1) <= reach + a]


@lru_cache(maxsize=8)
def glass(seed: int = 0) -> np.ndarray:
    """A relaxed periodic glass of GLASS_POINTS points in a box of side GLASS_POINTS^(1/3)."""
    rng = np.random.default_rng(seed)
    side = GLASS_POINTS ** (1 / 3)
    x = rng.uniform(0, side, size=(GLASS_POINTS, 3))
    for _ in range(GLASS_STEPS):
        tree = cKDTree(x, boxsize=side)
        pairs = tree.query_pairs(1.0, output_type="ndarray")
        d = x[pairs[:, 0]] - x[pairs[:, 1]]
        d -= side * np.round(d / side)
        r = np.linalg.norm(d, axis=1)
        push = ((1 - r) / np.maximum(r, 1e-12))[:, None] * d
        move = np.zeros_like(x)
        np.add.at(move, pairs[:, 0], push)
        np.add.at(move, pairs[:, 1], -push)
        x = (x + 0.1 * move) % side
    return x


def _tiled(cell: np.ndarray, reach: float) -> np.ndarray:
    side = len(cell) ** (1 / 3)
    n = int(np.ceil((reach + 1) / side))
    shifts = np.arange(-n, n) * side
    grid = np.stack(np.meshgrid(shifts, shifts, shifts, indexing="ij"), axis=-1).reshape(-1, 3)
    pts = (grid[:, None, :] + cell[None, :, :]).reshape(-1, 3)
    return pts[np.max(np.abs(pts), axis=1) <= reach + 1]


__all__ = ["LATTICES", "MAX_BYTES", "check_memory", "estimate_bytes", "glass", "points"]
