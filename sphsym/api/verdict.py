"""Does the kernel work?  One verdict type for every kernel: a built-in setting or the user's code.

A kernel W with gradient G = dW/dx (the convention's, or the user's function) *works* for SPH
when

* it is **normalised**: N = int W d^3x = 1;
* its gradient is the gradient of W: int G d^3x = 0 and F = -N I, where
  F^kl = int x^k G_l d^3x (the divergence theorem gives F = -N I for the true gradient of any
  kernel; anything else is a **gradient** defect);
* it is **first-order consistent**: F = -I (exact SPH momentum for a linear pressure);
* its pair forces conserve **linear momentum**: G(-d) = -G(d);
* it is not **truncated**: W = 0 and G = 0 beyond the reach the sums use;
* its gradient is not **zero**.

**Angular momentum** is measured too (max |d x G| / (|d| |G|)): pair forces along G conserve
it only when G is parallel to d, which no anisotropic kernel's gradient is; it is a note, not a
failure (ASPH codes accept it knowingly).

A built-in setting is judged on certified values (:mod:`sphsym.api.consistency`: arb balls,
or estimates where the shape needs a 2-D rule), each test allowing the value's bound; the
user's code on double-precision quadratures at two kernel scales h_0 (so a wrong power of h_0
fails) whose error is estimated by halving every grid.  Both are also summed over particle
lattices, with the correction matrix L = -(F^T)^-1 of Bonet & Lok (1999) / Randles & Libersky
(1996) that makes the corrected gradient L G first-order consistent on each lattice.

F^kl is ``first.kl``: position component k, gradient component l.
"""

from __future__ import annotations

import html
from dataclasses import asdict, dataclass, field
from fractions import Fraction

import numpy as np
from scipy.spatial import cKDTree

from sphsym.api.consistency import verdict
from sphsym.api.engine import Point
from sphsym.api.lattices import points
from sphsym.api.particles import centre_for, kernel_for, neighbours
from sphsym.api.user_kernel import UserKernel, continuum_moments
from sphsym.errors import NotCertified, Unsupported
from sphsym.evaluation.estimate import Estimate, render
from sphsym.model.setting import Setting
from sphsym.model.shape import AXES

#: Every defect a verdict can name, in the order a fix should take them.
DEFECTS = ("zero gradient", "truncated", "normalisation", "gradient", "first-order consistency", "linear momentum")
#: Measured and reported; not a failure (see the module docstring).
NOTES = ("angular momentum",)
#: The user code's quadrature: a difference below this (relative to the moment's scale) passes
#: even when the halving estimate is smaller (double precision and the kernel's piece edges).
USER_TOLERANCE = 1e-6
#: Two kernel scales for the user's code: a gradient with a wrong power of h_0 passes at h_0 = 1 only.
USER_SCALES = (1.0, 1.7)
#: Lattices and h0/dx of the particle rows, unless a scene's [particles] says otherwise.
DEFAULT_LATTICES, DEFAULT_RATIOS = ("sc", "bcc", "fcc"), (4.0, 8.0)


@dataclass(frozen=True)
class Defect:
    """One test that failed: what was measured, its bound, the tolerance it was judged by, where."""

    name: str
    measured: str
    bound: str
    tolerance: str
    where: str
    detail: str = ""


@dataclass(frozen=True)
class LatticeRow:
    """The particle sums of one lattice and h0/dx, before and after the correction matrix."""

    lattice: str
    h0_dx: float
    neighbours: int
    normalisation: float | None
    zeroth: tuple[float, float, float]
    first: tuple[tuple[float, ...], ...]  # F^kl = sum d^k G_l
    corrected_error: float  # max |F~ + delta| with L of this lattice's own sums

    @property
    def error(self) -> float:
        return float(max(abs(self.first[k][l] + (k == l)) for k in range(3) for l in range(3)))


@dataclass(frozen=True)
class KernelVerdict:
    """Does one kernel work?  ``ok`` with the defects that fail it, the notes, the moments and the fix.

    ``continuum`` maps each moment (``normalisation``, ``zeroth.k``, ``first.kl``) to
    (value text, bound text, method, rigorous); ``correction`` is L = -(F^T)^-1 from the
    continuum F (None when F = -I already); ``renormalise`` the factor 1/N that fixes a
    normalisation defect.
    """

    kernel: str
    ok: bool
    defects: tuple[Defect, ...]
    notes: tuple[Defect, ...] = ()
    continuum: dict[str, tuple[str, str, str, bool]] = field(default_factory=dict)
    lattices: tuple[LatticeRow, ...] = ()
    correction: tuple[tuple[float, ...], ...] | None = None
    renormalise: float | None = None

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(d.name for d in self.defects)

    @property
    def exit_status(self) -> int:
        """0 when the kernel works, 1 when it does not (``sphsym check-kernel``'s status)."""
        return 0 if self.ok else 1

    @property
    def summary(self) -> str:
        """One line: works, or fails with the defects."""
        return "works" if self.ok else "fails: " + ", ".join(self.names)

    def to_dict(self) -> dict:
        out = asdict(self)
        out["summary"] = self.summary
        return out

    def _repr_html_(self) -> str:
        e = html.escape
        rows = "".join(f"<tr><td>{e(d.name)}</td><td>{e(d.measured)}</td><td>{e(d.bound)}</td><td>{e(d.tolerance)}</td>"
                       f"<td>{e(d.where)}</td><td>{e(d.detail)}</td></tr>" for d in (*self.defects, *self.notes))
        table = ("<table><tr><th>defect</th><th>measured</th><th>bound</th><th>tolerance</th><th>where</th>"
                 f"<th></th></tr>{rows}</table>") if rows else ""
        return f"<p><b>{e(self.kernel)}</b>: {e(self.summary)}</p>{table}"


# -- judging ---------------------------------------------------------------------------------

def _target(key: str) -> float:
    if key == "normalisation":
        return 1.0
    if key.startswith("zeroth"):
        return 0.0
    comp = key.split(".")[1]
    return -1.0 if comp[0] == comp[1] else 0.0


def _moment_defects(values: dict[str, float], errors: dict[str, float], tolerance: dict[str, float],
                    where: str, fmt) -> tuple[list[Defect], float | None]:
    """normalisation / gradient / first-order consistency from N, int G, F (one source, one place)."""
    def off(key: str, target: float) -> bool:
        return abs(values[key] - target) > tolerance[key]

    def defect(name: str, key: str, target: float, detail: str) -> Defect:
        return Defect(name, f"{key} = {fmt(key)}", format(errors[key], ".2E"), format(tolerance[key], ".2E"), where,
                      detail + f" (target {target:g})")

    out: list[Defect] = []
    firsts = [k for k in values if k.startswith("first.")]
    n = values.get("normalisation")
    if n is not None and off("normalisation", 1.0):
        out.append(defect("normalisation", "normalisation", 1.0, f"renormalise: multiply W and its gradient by 1/N = "
                                                                f"{1 / n:.15g}" if n else "N = 0"))
    scale = n if n is not None else 1.0
    bad_zeroth = [k for k in values if k.startswith("zeroth.") and off(k, 0.0)]
    bad_scaled = [k for k in firsts if abs(values[k] - scale * _target(k)) > tolerance[k]
                  + (tolerance["normalisation"] if n is not None else 0.0)]
    if bad_zeroth or bad_scaled:
        key = (bad_zeroth or bad_scaled)[0]
        out.append(defect("gradient", key, 0.0 if key in bad_zeroth else scale * _target(key),
                          "the gradient is not that of W: " + ("int G != 0" if bad_zeroth else "F != -N I")))
    bad_first = [k for k in firsts if off(k, _target(k))]
    if bad_first and (bad_scaled or n is None):
        out.append(defect("first-order consistency", bad_first[0], _target(bad_first[0]),
                          "F != -I: apply the correction matrix L (see correction)"))
    elif bad_first:  # explained by N alone: the normalisation defect is the one to fix
        pass
    return out, (1 / n if n and any(d.name == "normalisation" for d in out) else None)


def _correction(first: dict[str, float]) -> tuple[tuple[float, ...], ...] | None:
    """L = -(F^T)^-1 so that the corrected gradient L G has sum d^k (L G)_l = -delta_kl."""
    f = np.array([[first.get(f"first.{a}{b}", 0.0) for b in AXES] for a in AXES])
    if np.allclose(f, -np.eye(3), rtol=0, atol=1e-12):
        return None
    try:
        return tuple(tuple(float(x) for x in row) for row in -np.linalg.inv(f.T))
    except np.linalg.LinAlgError:
        return None


def _corrected_error(first: np.ndarray) -> float:
    """max |F L^T + delta| with L from this F itself (rounding when F is invertible)."""
    try:
        lmat = -np.linalg.inv(first.T)
    except np.linalg.LinAlgError:
        return float("inf")
    return float(np.max(np.abs(first @ lmat.T + np.eye(3))))


def _lattice_rows(kernel: UserKernel, lattices: tuple[str, ...], ratios: tuple[float, ...],
                  offset: str = "origin") -> tuple[LatticeRow, ...]:
    rows = []
    for lattice in lattices:
        pts = points(lattice, max(ratios) * kernel.reach + 1, seed=0)
        tree = cKDTree(pts)  # one per lattice, not per h0/dx: its construction was most of a check's sums
        centre = centre_for(offset, 0)
        for h in ratios:
            d = neighbours(pts, centre, h * kernel.reach, tree=tree)
            g = kernel.gradient(d, h)
            n = None
            if kernel.w is not None:
                own = np.zeros((1, 3)) if offset == "origin" else np.empty((0, 3))
                n = float(np.sum(kernel.value(d, h)) + np.sum(kernel.value(own, h)))
            first = d.T @ g  # F^kl = sum d^k G_l
            rows.append(LatticeRow(lattice, h, len(d), n, tuple(float(x) for x in g.sum(0)),
                                   tuple(tuple(float(x) for x in row) for row in first), _corrected_error(first)))
    return tuple(rows)


def _samples(reach: float, h: float, n: int = 4000, seed: int = 7) -> np.ndarray:
    rng = np.random.default_rng(seed)
    d = rng.standard_normal((n, 3))
    d /= np.linalg.norm(d, axis=1)[:, None]
    return d * (reach * h * rng.uniform(0.02, 0.98, n) ** (1 / 3))[:, None]


def _field_checks(kernel: UserKernel, h: float) -> tuple[list[Defect], list[Defect]]:
    """zero gradient, truncated and linear momentum (defects); angular momentum (a note)."""
    d = _samples(kernel.reach, h)
    g = kernel.gradient(d, h)
    size = float(np.max(np.linalg.norm(g, axis=1)))
    where = f"{len(d)} random offsets, h0 = {h:g}"
    if size == 0:
        return [Defect("zero gradient", "max |G| = 0", "0", "0", where, "grad_w returns zeros")], []
    defects, notes = [], []
    beyond = _samples(1.0, 1.0, 2000, seed=8)
    beyond = beyond / np.linalg.norm(beyond, axis=1)[:, None] * kernel.reach * h * 1.02
    outside = float(np.max(np.linalg.norm(kernel.gradient(beyond, h), axis=1)))
    if kernel.w is not None:
        outside = max(outside, float(np.max(np.abs(kernel.value(beyond, h)))) / max(1e-300, size))
    if outside > 1e-12 * size:
        defects.append(Defect("truncated", f"max |G| at 1.02 reach = {outside:.3e}", "-", "1e-12 max |G|", where,
                              "reach truncates the kernel: it is nonzero beyond the reach the sums use"))
    odd = float(np.max(np.linalg.norm(g + kernel.gradient(-d, h), axis=1))) / size
    if odd > 1e-12:
        defects.append(Defect("linear momentum", f"max |G(d) + G(-d)| / max |G| = {odd:.3e}", "-", "1e-12", where,
                              "G is not odd: pair forces along G do not cancel (the kernel is not even)"))
    norms = np.linalg.norm(d, axis=1) * np.linalg.norm(g, axis=1)
    mask = norms > 1e-9 * float(np.max(norms))
    torque = float(np.max(np.linalg.norm(np.cross(d[mask], g[mask]), axis=1) / norms[mask])) if mask.any() else 0.0
    if torque > 1e-12:
        notes.append(Defect("angular momentum", f"max |d x G| / (|d| |G|) = {torque:.3e}", "-", "1e-12", where,
                            "G is not parallel to d: pair forces along G carry a torque (every anisotropic kernel)"))
    return defects, notes


# -- the two kinds of kernel -------------------------------------------------------------

def check_user_kernel(kernel: UserKernel, *, lattices: tuple[str, ...] = DEFAULT_LATTICES,
                      ratios: tuple[float, ...] = DEFAULT_RATIOS, offset: str = "origin") -> KernelVerdict:
    """The verdict on the user's code: quadratures at two scales h_0, field checks, lattice sums.

    Examples
    --------
    >>> import numpy as np
    >>> from sphsym.api.user_kernel import UserKernel
    >>> zero = UserKernel("zero", lambda d, h: np.zeros_like(d), None, 2.0)
    >>> check_user_kernel(zero, lattices=("sc",), ratios=(2.0,)).summary
    'fails: zero gradient'
    """
    defects, notes = _field_checks(kernel, USER_SCALES[0])
    continuum: dict[str, tuple[str, str, str, bool]] = {}
    firsts: dict[str, float] = {}
    if not any(d.name == "zero gradient" for d in defects):
        for h in USER_SCALES:
            moments = continuum_moments(kernel, h0=h)
            values = {k: v for k, (v, _) in moments.items()}
            errors = {k: e for k, (_, e) in moments.items()}
            tolerance = {k: max(10 * errors[k], USER_TOLERANCE) for k in values}
            tolerance.setdefault("normalisation", 0.0)
            found, _ = _moment_defects(values, errors, tolerance, f"continuum, h0 = {h:g}",
                                       lambda k, values=values: f"{values[k]:.10g}")
            defects += [d for d in found if d.name not in {x.name for x in defects}]
            for k, (v, e) in moments.items():
                continuum.setdefault(k if h == USER_SCALES[0] else f"{k} (h0 = {h:g})",
                                     (repr(v), format(e, ".2E"), f"quadrature at h0 = {h:g}, double (estimate)", False))
            if h == USER_SCALES[0]:
                firsts = {k: v for k, v in values.items() if k.startswith("first.")}
    rows = _lattice_rows(kernel, lattices, ratios, offset) if "zero gradient" not in {d.name for d in defects} else ()
    defects.sort(key=lambda d: DEFECTS.index(d.name))
    n = float(continuum["normalisation"][0]) if "normalisation" in continuum else None
    renorm = 1 / n if n and any(d.name == "normalisation" for d in defects) else None
    return KernelVerdict(f"user kernel {kernel.name}", not defects, tuple(defects), tuple(notes), continuum, rows,
                         _correction(firsts) if firsts and defects else None, renorm)


def check_setting(setting: Setting, values: dict[str, Fraction] | None = None, *, digits: int = 10,
                  components: tuple[str, ...] | str = AXES, lattices: tuple[str, ...] = DEFAULT_LATTICES,
                  ratios: tuple[float, ...] = DEFAULT_RATIOS, offset: str = "origin") -> KernelVerdict:
    """The verdict on a built-in setting at one point of its shape's parameters.

    N, int G and F^kl are certified (arb, or labelled estimates); each test allows the value's
    bound. Chain-rule conventions are also summed over lattices; the reciprocal Jacobian's
    'gradient' is not a vector field, so it is judged on the diagonal F^kk alone.

    Examples
    --------
    >>> from sphsym.model.setting import make_setting
    >>> check_setting(make_setting(convention="chain-det-full"), {"omega": Fraction(2)}, lattices=()).summary
    'works'
    """
    values = dict(values or {})
    where = ", ".join(f"{k} = {v}" for k, v in values.items()) or "fixed shape"
    label = f"{setting.describe()} ({where})"
    try:
        v = verdict(Point(setting, values, digits), components)
    except (Unsupported, NotCertified) as exc:
        return KernelVerdict(label, False, (Defect("not computed", "", "", "", where, str(exc).split(";")[0][:160]),))
    moments: dict[str, Estimate] = {"normalisation": v.normalisation, **{f"zeroth.{a}": e for a, e in v.zeroth.items()},
                                    **{f"first.{c}": e for c, e in v.first.items()}}
    mids = {k: float(Fraction(e.mid)) for k, e in moments.items()}
    errors = {k: float(e.radius) for k, e in moments.items()}
    tolerance = {k: (1 if e.rigorous else 10) * float(e.radius) for k, e in moments.items()}
    rendered = {k: render(e, digits) for k, e in moments.items()}
    defects, renorm = _moment_defects(mids, errors, tolerance, f"continuum, {where}", lambda k: rendered[k][0])
    notes: list[Defect] = []
    rows: tuple[LatticeRow, ...] = ()
    if setting.convention.is_vector_field:
        ker = kernel_for(setting, values)
        grads = ker.grads
        user = UserKernel(setting.convention.code, lambda d, h: grads(np.ascontiguousarray(d, dtype=float), h), None,
                          ker.reach)
        field_defects, notes = _field_checks(user, 1.0)
        defects += [d for d in field_defects if d.name != "truncated"]  # the reach is the shape's own
        rows = _lattice_rows(user, lattices, ratios, offset) if lattices else ()
    defects.sort(key=lambda d: DEFECTS.index(d.name))
    continuum = {k: (rendered[k][0], rendered[k][1], e.method, e.rigorous) for k, e in moments.items()}
    return KernelVerdict(label, not defects, tuple(defects), tuple(notes), continuum, rows,
                         _correction(mids) if defects else None, renorm)


def check_kernel(target: Setting | UserKernel, values: dict[str, Fraction] | None = None, **options) -> KernelVerdict:
    """Does this kernel work?  A :class:`Setting` (at ``values``) or a :class:`UserKernel`.

    Keyword options are those of :func:`check_setting` / :func:`check_user_kernel`."""
    if isinstance(target, UserKernel):
        if values:
            raise TypeError("a user kernel takes no parameter values")
        return check_user_kernel(target, **options)
    return check_setting(target, values, **options)


__all__ = ["DEFECTS", "Defect", "KernelVerdict", "LatticeRow", "check_kernel", "check_setting", "check_user_kernel"]
