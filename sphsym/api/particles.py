"""The paper's continuum results tested by actual SPH sums over particles.

Setting (the paper's Section 2): uniform density, u = u_0 + C.x, p = (gamma - 1) u rho,
and the SPH momentum equation dv_i/dt = -sum_j m (p_i/rho^2 + p_j/rho^2) grad_i W_ij.
With unit number density (m/rho = 1) and an even kernel this is

    dv_i^k/dt = (gamma - 1) sum_j (u_i + u_j) d_W^k(d_j),   d_j = x_j - x_i,

and with u_i = 0 at the particle (the 2 u_i sum_j grad W term measures only the
lattice's asymmetry, not the kernel) and C^k = 1 it is
(gamma - 1) sum_j d_j^k dW/dx^k(d_j): the discrete form of the continuum
(gamma - 1) int x^k dW/dx^k d^3x that :func:`sphsym.value` certifies.

The kernel gradient is the Cartesian one of :mod:`sphsym.symbolic.cartesian`,
differentiated by SymPy from the same profile and shape objects as the continuum
analysis (nothing of Eq. 8 or Eq. 17 is typed again), compiled once per shape and
convention.  Only the chain-rule Jacobian gives a gradient that is a vector field; the
reciprocal-Jacobian conventions (the printed equations') are reported as not
applicable.  Neighbours come from ``scipy.spatial.cKDTree``.
"""

from __future__ import annotations

import math
import os
import stat
import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from fractions import Fraction
from functools import cached_property, lru_cache

import numpy as np
import sympy as sp
from numpy.lib import format as npy
from scipy.spatial import cKDTree

import sphsym.deadline as deadline
from sphsym.api.compiled_kernel import gradients, moment_sums, with_profile
from sphsym.api.lattices import LATTICES, points
from sphsym.api.values import value
from sphsym.errors import InputError, SphsymError
from sphsym.executor import distributed, pool
from sphsym.model import inputs
from sphsym.model.conventions import ALL, Convention, parse
from sphsym.model.profile import monaghan_lattanzio, q
from sphsym.model.setting import DEFAULT_GAMMA, FAMILIES, Setting, make_setting, profile_of, shape_of
from sphsym.model.shape import AXIS_INDEX, h0, paper_ellipsoid
from sphsym.model.symbols import X, phi, theta
from sphsym.symbolic.cartesian import gradient, h_cartesian

APPLICABLE = tuple(c for c in ALL if c.is_vector_field)
NOT_APPLICABLE = tuple(c for c in ALL if not c.is_vector_field)
H_RATIOS = (1.0, 1.5, 2.0, 3.0, 4.0, 6.0, 8.0, 11.0, 16.0)
TABLE_AXES = ("x", "z")
CHUNK = 1 << 15
#: Offsets from which a gradient goes through the compiled loop (below, numpy is quicker than a compilation).
COMPILED_FROM = 200_000


@dataclass(frozen=True)
class Kernel:
    """dW/dx^k of one setting with a fixed shape: numpy functions of the neighbour vectors.

    ``setting`` holds the profile, the shape (no free parameters left: a family is given
    its omega by :func:`kernel_for`), the convention and gamma; ``omega`` is kept for the
    paper's family (the tables' column), else "-".
    """

    setting: Setting
    omega: str = "-"
    largest_h: float | None = None  # max h/h_0 over directions when known exactly (the paper's family)

    @property
    def convention(self) -> Convention:
        return self.setting.convention

    @property
    def support(self) -> float:
        """Largest q of the profile (2 for the cubic spline)."""
        return float(self.setting.profile.support)

    @cached_property
    def reach(self) -> float:
        """Largest |d| with W != 0, per unit h_0: the support times the largest h/h_0 over
        directions (sampled on a 181 x 360 grid and widened by 1 %: the neighbour search
        must not miss the support's edge)."""
        return self.support * (self.largest_h if self.largest_h is not None else _largest_h(self.setting.shape))

    def grad(self, d: np.ndarray, k: int, h: float) -> np.ndarray:
        """dW/dx^k at the offsets ``d`` (N, 3).  Large sets go through the compiled loop
        (:mod:`sphsym.api.compiled_kernel`, numba: about 10x the numpy path); small ones
        through numpy, where a compilation (about half a second) would not pay."""
        if len(d) >= COMPILED_FROM:
            out = gradients(self.setting, d, h)
            if out is not None:
                return out[:, k]
        return _compiled(self.setting, k)(d, h)

    def grads(self, d: np.ndarray, h: float) -> np.ndarray:
        """All three components at once, (N, 3): one pass of the compiled loop."""
        out = gradients(self.setting, d, h)
        return out if out is not None else np.stack([_compiled(self.setting, k)(d, h) for k in range(3)], axis=1)


@lru_cache(maxsize=64)
def _largest_h(shape) -> float:
    f = sp.lambdify((theta, phi), shape.h.subs(h0, 1), "numpy")
    T, P = np.meshgrid(np.linspace(0, np.pi, 181), np.linspace(0, 2 * np.pi, 360, endpoint=False))
    with np.errstate(all="ignore"):
        values = np.asarray(f(T, P), dtype=float) * np.ones_like(T)
    return 1.01 * float(np.nanmax(values))


def _chain_only(c: Convention) -> Convention:
    if not c.is_vector_field:
        raise InputError(f"{c.name}: the reciprocal-Jacobian gradient is not a vector field (singular on a plane); "
                         f"accepted: {', '.join(x.code for x in APPLICABLE)}")
    return c


def kernel(omega: str, conv: str | Convention, profile: object = None) -> Kernel:
    """The paper's ellipsoid at ``omega`` with ``profile`` (default the cubic spline) under ``conv``."""
    c = _chain_only(parse(conv) if isinstance(conv, str) else conv)
    shape = paper_ellipsoid(sp.Rational(omega))
    w = float(sp.Rational(omega))
    # The ellipsoid's largest semi-axis is h_0 max(omega, omega^(-1/2)) (Eqs. 14-15).
    return Kernel(Setting(profile_of(profile), shape, c, DEFAULT_GAMMA), omega, max(w, w**-0.5))


def kernel_for(setting: Setting, values: dict[str, Fraction] | None = None) -> Kernel:
    """The kernel of any setting at a point of its shape's parameters (a family: its omega)."""
    _chain_only(setting.convention)
    values = dict(values or {})
    missing = sorted(set(setting.parameters) - set(values))
    if missing:
        raise InputError(f"shape {setting.shape_name} needs {', '.join(missing)}; give "
                         + ", ".join(f"{m}=VALUE" for m in missing))
    if setting.family is not None:
        w = values["omega"]
        return kernel(str(sp.Rational(w.numerator, w.denominator)), setting.convention, setting.profile)
    shape = setting.shape
    if shape.params:
        shape = shape.substitute({s: sp.Rational(values[s.name].numerator, values[s.name].denominator)
                                  for s in shape.params})
    return Kernel(replace(setting, shape=shape), "-")


@lru_cache(maxsize=64)
def _compiled(setting: Setting, k: int):
    """The piecewise gradient as one vectorised function (CSE'd lambdas per piece)."""
    profile, shape, conv = setting.profile, setting.shape, setting.convention
    grad = gradient(shape, conv, k, profile)
    f = sp.Function("f")

    pieces = [sp.lambdify((*X, h0), with_profile(grad, f, poly, dpoly), "numpy", cse=True)
              for poly, dpoly, _ in profile.evaluation_pieces]
    bounds = [float(upper) for _, upper in profile.pieces]
    hfun = sp.lambdify((*X, h0), h_cartesian(shape), "numpy", cse=True)

    def evaluate(d: np.ndarray, h: float) -> np.ndarray:
        if len(d) > CHUNK:  # blocks that keep the CSE temporaries in cache: 2-3x faster on large sets
            return np.concatenate([block(d[i:i + CHUNK], h) for i in range(0, len(d), CHUNK)])
        return block(d, h)

    def block(d: np.ndarray, h: float) -> np.ndarray:
        x, y, z = d[:, 0], d[:, 1], d[:, 2]
        with np.errstate(all="ignore"):
            qv = np.sqrt(x * x + y * y + z * z) / (hfun(x, y, z, h) * np.ones_like(x))
        out = np.zeros(len(d))
        lower = 0.0
        for piece, upper in zip(pieces, bounds):
            m = (qv >= lower) & (qv < upper)
            if m.any():
                with np.errstate(all="ignore"):
                    out[m] = piece(x[m], y[m], z[m], h) * np.ones(int(m.sum()))
            lower = upper
        return out

    return evaluate


def _support_mask(d: np.ndarray, ker: Kernel, h: float) -> np.ndarray:
    """Which offsets lie inside the kernel's support: |d| < support * h(d_hat) * h0."""
    f = _h_function(ker.setting.shape)
    r = np.sqrt(np.einsum("ij,ij->i", d, d))
    with np.errstate(all="ignore"):
        hh = np.asarray(f(d[:, 0], d[:, 1], d[:, 2]), dtype=float) * np.ones(len(d))
    return r < ker.support * h * hh


@lru_cache(maxsize=64)
def _h_function(shape):
    return sp.lambdify(X, h_cartesian(shape).subs(h0, 1), "numpy")


def neighbours(pts: np.ndarray, centre: np.ndarray, radius: float, *, tree: cKDTree | None = None) -> np.ndarray:
    """Vectors d = x_j - centre to every point within ``radius`` (the centre itself excluded)."""
    tree = tree or cKDTree(pts)
    idx = np.asarray(tree.query_ball_point(centre, radius), dtype=np.int64)
    d = pts[idx] - centre
    return d[np.einsum("ij,ij->i", d, d) > 1e-24]


def momentum_sum(d: np.ndarray, ker: Kernel, axis: str, h: float) -> float:
    """(gamma - 1) sum_j d^k dW/dx^k(d_j) with C^k = 1, u_i = 0, unit volume per particle."""
    k = AXIS_INDEX[axis]
    if len(d) >= COMPILED_FROM:  # the fused loop: sum d^k dW/dx^k in one pass, no gradient array

        m = moment_sums(ker.setting, d, h)
        if m is not None:
            return float(float(ker.setting.gamma - 1) * m[k, k])
    return float(float(ker.setting.gamma - 1) * np.sum(d[:, k] * ker.grad(d, k, h)))


def brute_force_sum(pts: np.ndarray, centre: np.ndarray, ker: Kernel, axis: str, h: float) -> float:
    """The same sum over every point, without the tree (for tests)."""
    d = pts - centre
    d = d[np.einsum("ij,ij->i", d, d) > 1e-24]
    return momentum_sum(d, ker, axis, h)


def continuum(axis: str, omega: str, conv: Convention, digits: int = 20, profile: object = None) -> float:
    return float(value("dv" + axis, omega, convention=conv, digits=digits, profile=profile).value)


def centre_for(offset: str, seed: int) -> np.ndarray:
    if offset == "origin":
        return np.zeros(3)
    if offset == "random":
        return np.random.default_rng(1000 + seed).uniform(-0.5, 0.5, 3)
    raise InputError(f"unknown offset {offset!r}; accepted: origin, random")


def check_reaches(ker: Kernel, ratios, *, lattices=(), positions: dict[str, np.ndarray] | None = None,
                  offset: str = "origin", seed: int = 0) -> None:
    """Refuse, before any sum, an h0/dx at which the kernel's support holds no neighbour (the sum
    is then 0: ``--h-ratios 1e-300`` gave order nan, exit 0).  The support grows with h0/dx, so
    the smallest decides; the bound said is the nearest neighbour over the widest extent."""
    h, centre = min(ratios), centre_for(offset, seed)
    sets: dict[str, np.ndarray | None] = {lat: None for lat in lattices} | (positions or {})
    for name, given in sets.items():
        pts = points(name, h * ker.reach + 1, seed=seed) if given is None else given
        d = neighbours(pts, centre, h * ker.reach)
        if len(d) and np.any(_support_mask(d, ker, h)):
            continue
        others = pts - centre
        r = np.sqrt(np.einsum("ij,ij->i", others, others))
        nearest = float(np.min(r[r > 1e-12])) if np.any(r > 1e-12) else float("inf")
        raise InputError(f"h0/dx = {h:.3g}: the kernel's support ({ker.reach:.3g} h0 at its widest) holds no "
                         f"neighbour of the particle on {name}, so its sum is 0 and measures nothing; accepted: "
                         f"h0/dx at which the support holds a neighbour, up to 64 (here at least "
                         f"{nearest / ker.reach:.3g}: the nearest neighbour is {nearest:.3g} dx away)")


# --- Convergence -----------------------------------------------------------------------

def convergence(*, lattices=LATTICES, conventions=APPLICABLE, omega: str = "2", ratios=H_RATIOS,
                offset: str = "origin", seed: int = 0, profile: object = None) -> list[dict]:
    """Rows (lattice, convention, axis, h0/dx, sum, continuum, error) for every combination."""
    for h in ratios:
        if not h > 0:
            raise InputError(f"h0/dx = {h} must be > 0")
    kers = [kernel(omega, c, profile) for c in conventions]
    cont = {(c.code, a): continuum(a, omega, c, profile=profile) for c in conventions for a in TABLE_AXES}
    rows = []
    for lat in lattices:
        reach = max(ratios) * kers[0].reach
        pts = points(lat, reach + 1, seed=seed)
        tree = cKDTree(pts)
        centre = centre_for(offset, seed)
        for h in ratios:
            d = neighbours(pts, centre, h * kers[0].reach, tree=tree)
            # Neighbours inside the kernel's support (q < its end), not the search sphere around it.
            inside = int(np.count_nonzero(_support_mask(d, kers[0], h)))
            for ker in kers:
                for axis in TABLE_AXES:
                    s = momentum_sum(d, ker, axis, h)
                    ref = cont[(ker.convention.code, axis)]
                    rows.append({"lattice": lat, "offset": offset, "convention": ker.convention.code, "axis": axis,
                                 "omega": omega, "h0_dx": h, "neighbours": inside, "sum": s, "continuum": ref,
                                 "error": abs(s - ref)})
    return rows


def fitted_order(rows: list[dict], *, from_ratio: float = 2.0) -> float:
    """Least-squares slope p of log(error) against log(h0/dx), error ~ (h0/dx)^-p, over h0/dx >= from_ratio."""
    return order_fit(rows, from_ratio=from_ratio)["order"]


#: A fitted order is reported as meaningful only from this many points, positive, and with an
#: rms residual in log(error) below this (a factor of about 1.6): else the error does not follow a power.
MIN_FIT_POINTS, MAX_FIT_RESIDUAL = 3, 0.5
#: Decimals of a fitted order and its residual as written (lattice.json, the README's table).
FIT_DECIMALS = 2


def order_fit(rows: list[dict], *, from_ratio: float = 2.0) -> dict:
    """The fitted order with what it rests on: points, rms residual of log(error), and whether it
    is meaningful (enough points, p > 0, a power law within the residual bound).

    The least-squares line is solved exactly (Fractions of the float logs: no summation order, no
    BLAS thread count can move a digit, so lattice.json is the same bytes on every run), and the
    order and residual are rounded to the 2 decimals they mean (a residual up to 0.5 in log|error|
    leaves the order uncertain in its first decimal already); the verdict is taken on what is shown."""
    pts = [(Fraction(math.log(r["h0_dx"])), Fraction(math.log(r["error"]))) for r in rows
           if r["h0_dx"] >= from_ratio and r["error"] > 0]
    if len(pts) < 2:
        return {"order": float("nan"), "points": len(pts), "residual": float("nan"), "meaningful": False}
    n = len(pts)
    sx, sy = sum(x for x, _ in pts), sum(y for _, y in pts)
    sxx, sxy = sum(x * x for x, _ in pts), sum(x * y for x, y in pts)
    slope = (n * sxy - sx * sy) / (n * sxx - sx * sx)
    intercept = (sy - slope * sx) / n
    mean_square = sum((y - (slope * x + intercept)) ** 2 for x, y in pts) / n
    order = float(round(-slope, FIT_DECIMALS))
    residual = float(round(Fraction(math.sqrt(mean_square)), FIT_DECIMALS))
    return {"order": order, "points": n, "residual": residual,
            "meaningful": n >= MIN_FIT_POINTS and order > 0 and residual <= MAX_FIT_RESIDUAL}


# --- Noise -----------------------------------------------------------------------------

NOISE_OMEGAS = ("0.5", "0.6", "0.7", "0.85", "1", "1.2", "1.4", "1.7", "2")
SIGMAS = (0.02, 0.05, 0.1)


def _realisation(task: tuple) -> dict[tuple[str, str], float]:
    lat, sigma, seed, h, conv_code, omegas = task
    reach = h * max(kernel(w, conv_code).reach for w in omegas)
    pts = points(lat, reach + 1, seed=0)
    rng = np.random.default_rng(seed)
    moved = pts + sigma * rng.standard_normal(pts.shape)
    moved[np.argmin(np.einsum("ij,ij->i", pts, pts))] = 0.0  # the particle itself stays at the origin
    tree = cKDTree(moved)
    d_all = neighbours(moved, np.zeros(3), reach, tree=tree)
    out = {}
    for w in omegas:
        ker = kernel(w, conv_code)
        r2 = np.einsum("ij,ij->i", d_all, d_all)
        d = d_all[r2 <= (h * ker.reach) ** 2]
        out[(w, "z")] = momentum_sum(d, ker, "z", h)
    return out


def noise(*, lattice: str = "sc", conventions=("consistent", "chain-angular-ratio"), sigmas=SIGMAS,
          omegas=NOISE_OMEGAS, h: float = 2.0, realisations: int = 32, workers: int | None = None) -> list[dict]:
    """Spread of dv_z/dt over perturbed lattices, for the ellipsoid relative to the sphere."""
    if any(s < 0 for s in sigmas):
        raise InputError("sigma must be >= 0 (the displacement's standard deviation, in spacings)")
    if realisations < 2:
        raise InputError("realisations must be >= 2 to measure a spread")
    if "1" not in omegas:
        omegas = (*omegas, "1")
    rows = []
    n = workers if workers is not None else (os.cpu_count() or 1)
    for conv in conventions:
        for sigma in sigmas:
            tasks = [(lattice, sigma, seed, h, conv, tuple(omegas)) for seed in range(realisations)]
            if n > 1 or distributed():
                with pool(n) as executor:
                    results = list(executor.map(_realisation, tasks))
            else:
                results = [_realisation(t) for t in tasks]
            deadline.done(f"the noise realisations of {conv} up to sigma = {sigma}")
            std = {w: float(np.std([r[(w, "z")] for r in results], ddof=1)) for w in omegas}
            for w in omegas:
                rows.append({"lattice": lattice, "convention": parse(conv).code, "sigma": sigma, "h0_dx": h,
                             "omega": w, "realisations": realisations, "std_dvz": std[w],
                             "ratio": std[w] / std["1"],
                             "Ez_paper": float(value("Ez", w, convention="paper", digits=10).value),
                             "Ez_consistent": float(value("Ez", w, convention="consistent", digits=10).value),
                             "Ezcorr_paper": _ezcorr(w)})
    return rows


def _ezcorr(w: str) -> float:
    try:
        return float(value("Ezcorr", w, convention="paper", digits=10).value)
    except SphsymError:  # the pole at the root of the printed dv_z
        return float("nan")


def kernel_gradient(*, profile: object = None, shape: object = None, convention: str | None = None,
                    omega: str | Fraction | None = None, parameters: dict | None = None,
                    h0: float = 1.0, setting: Setting | None = None) -> Callable[[np.ndarray], np.ndarray]:
    """The gradient of one kernel as a compiled callable: offsets d (N, 3) -> grad W (N, 3).

    Parameters
    ----------
    profile : str or KernelProfile, optional
        The radial profile (default the paper's cubic spline).
    shape : str or Shape, optional
        ``"paper-ellipsoid"`` (give ``omega``) or a Shape (:func:`sphsym.model.shape.from_tensor`
        for a smoothing tensor); its parameters go in ``parameters``.
    convention : str
        A chain-rule convention (``consistent`` by default); the reciprocal ones are not vector
        fields and are refused.
    omega, parameters
        The shape's parameter values.
    h0 : float
        The smoothing length's scale.
    setting : Setting, optional
        Profile, shape and convention at once (:func:`sphsym.make_setting`); not with them.

    Returns
    -------
    callable
        ``grad(d)`` with d of shape (N, 3), returning (N, 3) in float64; compiled by numba
        when it is installed (else the numpy path, about 5x slower).

    Examples
    --------
    >>> import numpy as np
    >>> grad = kernel_gradient(omega="1", convention="consistent")
    >>> g = grad(np.array([[0.5, 0.0, 0.0]]))
    >>> bool(g[0, 0] < 0 and g[0, 1] == 0.0)
    True
    """
    if setting is not None:
        if profile is not None or shape is not None or convention is not None:
            raise InputError("give setting= or profile/shape/convention, not both (the setting carries them)")
    else:
        shape = "paper-ellipsoid" if shape is None else shape
        if isinstance(shape, str) and shape not in FAMILIES:  # a preset: its parameters build the fixed shape
            shape, parameters = shape_of(shape, parameters), None
        setting = make_setting(profile=profile, shape=shape, convention=convention or "consistent")
    values = {k: inputs.exact(v, f"parameter {k}") for k, v in (parameters or {}).items()}  # as omega is read
    if omega is not None:
        values["omega"] = inputs.positive(omega, "omega")
    ker = kernel_for(setting, values)
    h = float(h0)

    def grad(d: np.ndarray) -> np.ndarray:
        d = np.asarray(d, dtype=np.float64)
        if d.ndim != 2 or d.shape[1] != 3:
            raise ValueError(f"offsets must have shape (N, 3), not {d.shape}")
        out = gradients(ker.setting, d, h)
        if out is None:
            out = np.stack([ker.grad(d, k, h) for k in range(3)], axis=1)
        return out

    return grad


# --- Speed -----------------------------------------------------------------------------

def best_cpu(fn: Callable[[], object], repeats: int = 3) -> float:
    """The least CPU time (this process) of ``repeats`` calls of ``fn``: CPU, not wall, so a
    loaded machine does not inflate it; the least, because noise only ever adds."""
    best = float("inf")
    for _ in range(repeats):
        t = time.process_time()
        fn()
        best = min(best, time.process_time() - t)
    return best


def throughput(*, n: int = 2_000_000, omega: str = "2", conv: str = "consistent", h: float = 4.0,
               repeats: int = 3) -> dict:
    """Kernel-gradient evaluations per CPU second (one component), ours against the obvious
    baseline: SymPy's whole Piecewise gradient lambdified to numpy, evaluated everywhere."""
    ker = kernel(omega, conv)
    rng = np.random.default_rng(0)
    d = rng.uniform(-h * ker.reach, h * ker.reach, size=(n, 3))
    ker.grad(d[:10], 2, h)  # compile outside the timing
    profile = monaghan_lattanzio()
    shape = paper_ellipsoid(sp.Rational(omega))
    f = sp.Function("f")
    pw = sp.Piecewise(*[(poly, q < upper) for poly, upper in profile.pieces], (0, True))
    whole = gradient(shape, ker.convention, 2, profile).replace(f, sp.Lambda(q, pw)).doit()
    baseline = sp.lambdify((*X, h0), whole, "numpy")

    ours = best_cpu(lambda: ker.grad(d, 2, h), repeats)
    with np.errstate(all="ignore"):
        base = best_cpu(lambda: baseline(d[:, 0], d[:, 1], d[:, 2], h), repeats)
        a, b = ker.grad(d, 2, h), np.nan_to_num(np.asarray(baseline(d[:, 0], d[:, 1], d[:, 2], h), dtype=float))
    agree = float(np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1e-300))
    return {"evaluations": n, "ours_per_s": n / ours, "baseline_per_s": n / base, "max_rel_diff": agree,
            "omega": omega, "convention": parse(conv).code}


# --- A whole run ------------------------------------------------------------------------

def summary(conv_rows: list[dict], noise_rows: list[dict]) -> dict:
    """Per lattice and convention: continuum value, sum at the largest h0/dx, fitted order (dv_x, dv_z);
    per omega: the measured noise ratio against E_z."""
    out: dict = {"convergence": [], "noise": [], "not_applicable": [c.code for c in NOT_APPLICABLE]}
    keys = dict.fromkeys((r["lattice"], r["convention"]) for r in conv_rows)
    for lat, conv in keys:
        entry = {"lattice": lat, "convention": conv}
        for axis in TABLE_AXES:
            sel = [r for r in conv_rows if (r["lattice"], r["convention"], r["axis"]) == (lat, conv, axis)]
            last = max(sel, key=lambda r: r["h0_dx"])
            fit = order_fit(sel)
            entry[axis] = {"continuum": last["continuum"], "sum": last["sum"], "h0_dx": last["h0_dx"],
                           "error": last["error"], "order": fit["order"], "fit_points": fit["points"],
                           "fit_residual": fit["residual"], "order_meaningful": fit["meaningful"]}
        out["convergence"].append(entry)
    for r in noise_rows:
        out["noise"].append({k: r[k] for k in ("lattice", "convention", "sigma", "omega", "ratio", "Ez_paper",
                                                "Ez_consistent", "Ezcorr_paper")})
    return out


__all__ = ["APPLICABLE", "H_RATIOS", "NOISE_OMEGAS", "NOT_APPLICABLE", "Kernel", "brute_force_sum", "continuum", "convergence",
           "fitted_order", "kernel", "order_fit", "kernel_for", "momentum_sum", "neighbours", "noise", "summary", "throughput"]


# --- Sums for any setting (scenes' [particles]) ---------------------------------------------

#: Largest user position file read (bytes) and rows kept: a file is data, checked like input.
MAX_POSITION_BYTES = 64 * 2**20
MAX_POSITIONS = 2_000_000


def _check_npy_header(path: str, size: int) -> None:
    """Refuse a .npy by its header, before numpy allocates what the header claims (a forged
    shape (2**40, 3) asked for 24 TiB): N x 3 numbers, 1 <= N <= MAX_POSITIONS, and no more
    data claimed than the file holds."""
    with open(path, "rb") as fh:
        version = npy.read_magic(fh)
        if version == (1, 0):
            shape, _, dtype = npy.read_array_header_1_0(fh)
        elif version == (2, 0):
            shape, _, dtype = npy.read_array_header_2_0(fh)
        else:
            raise ValueError(f"a .npy format version {version[0]}.{version[1]} (accepted: 1.0, 2.0)")
        data = size - fh.tell()
    if len(shape) != 2 or shape[1] != 3 or not 1 <= shape[0] <= MAX_POSITIONS or dtype.kind not in "fiu" \
            or shape[0] * 3 * dtype.itemsize > data:
        raise InputError(f"positions {path}: its header claims shape {shape} of {dtype} ({data} bytes of data); "
                         f"accepted: N x 3 numbers, 1 <= N <= {MAX_POSITIONS}, as many as the file holds")


def read_positions(path: str) -> np.ndarray:
    """An N x 3 array of particle positions at unit number density from ``.npy`` (no pickles)
    or ``.csv`` (three numbers per line, ``#`` comments); refused unless a regular file of at most
    :data:`MAX_POSITION_BYTES` bytes holding finite numbers."""
    try:
        st = os.stat(path)
    except OSError as exc:
        raise InputError(f"cannot read positions {path}: {exc.strerror}") from None
    if not stat.S_ISREG(st.st_mode):
        raise InputError(f"positions {path} is not a regular file; accepted: a .npy or .csv file of N x 3 numbers")
    if st.st_size > MAX_POSITION_BYTES:
        raise InputError(f"positions {path} is {st.st_size} bytes; accepted: at most {MAX_POSITION_BYTES}")
    try:
        if path.endswith(".npy"):
            _check_npy_header(path, st.st_size)
            pts = np.load(path, allow_pickle=False)
        elif path.endswith(".csv"):
            pts = np.loadtxt(path, delimiter=",", comments="#", ndmin=2)
        else:
            raise InputError(f"positions {path}: accepted suffixes .npy and .csv")
    except InputError:
        raise
    except (ValueError, OSError, EOFError) as exc:
        raise InputError(f"positions {path} is not an N x 3 array of numbers ({str(exc)[:80]})") from None
    if pts.ndim != 2 or pts.shape[1] != 3 or not 1 <= len(pts) <= MAX_POSITIONS or pts.dtype.kind not in "fiu":
        raise InputError(f"positions {path} has shape {pts.shape}; accepted: N x 3 numbers, 1 <= N <= {MAX_POSITIONS}")
    pts = pts.astype(float)
    if not np.all(np.isfinite(pts)):
        raise InputError(f"positions {path} holds a non-finite number")
    return pts


def setting_sums(setting: Setting, values: dict[str, Fraction], *, components: tuple[str, ...],
                 lattices: tuple[str, ...] = ("sc",), ratios: tuple[float, ...] = (4.0, 8.0),
                 offset: str = "origin", positions: dict[str, np.ndarray] | None = None) -> list[dict]:
    """(gamma - 1) sum_j d^k dW/dx^k for one setting at one parameter point, per lattice (or user
    position set, by name), h0/dx and component: rows with the sum, its rounding estimate
    (n eps sum |terms|: a double sum, not a bound) and the neighbour count inside the support."""
    ker = kernel_for(setting, values)
    sets = {lat: None for lat in lattices}
    sets.update(positions or {})
    rows = []
    for name, given in sets.items():
        reach = max(ratios) * ker.reach
        pts = points(name, reach + 1, seed=0) if given is None else given
        centre = centre_for(offset, 0)
        if given is not None:  # a user's set must cover the kernel's support, or the sum is silently cut
            covered = float(min(np.min(np.max(pts, axis=0) - centre), np.min(centre - np.min(pts, axis=0))))
            if covered < reach:
                raise InputError(f"positions {name} reach {covered:.3g} spacings from the particle; the kernel at "
                                 f"h0/dx = {max(ratios):g} reaches {reach:.3g}: give positions covering that radius "
                                 "or smaller h_ratios")
        tree = cKDTree(pts)
        for h in ratios:
            d = neighbours(pts, centre, h * ker.reach, tree=tree)
            grads = {axis: ker.grad(d, AXIS_INDEX[axis], h) for axis in components}
            inside = int(np.count_nonzero(np.any([g != 0 for g in grads.values()], axis=0))) if len(d) else 0
            for axis, g in grads.items():
                terms = float(setting.gamma - 1) * d[:, AXIS_INDEX[axis]] * g
                rows.append({"lattice": name, "h0_dx": h, "component": axis, "sum": float(np.sum(terms)),
                             "rounding": float(len(d) * 2.0**-53 * np.sum(np.abs(terms))), "neighbours": inside})
    return rows


__all__ += ["check_reaches", "kernel_gradient", "read_positions", "setting_sums"]
