"""Scenes: a small TOML file that says what to compute, and only that is computed.

The api's half of ``sphsym run SCENE``: :func:`load` (the file, checked at the door in one
pass into a :class:`Scene`, by :mod:`sphsym.api.scene_file`), :func:`plan` (what would be done,
without computing) and :func:`run` (the budget held, then every row the scene asks for);
:mod:`sphsym.apps.scenes` only writes the rows.

A scene names a kernel profile, a shape (a preset or an expression h(theta, phi) in
declared parameters, parsed by :mod:`sphsym.model.expressions`, never evaluated), the
conventions, gamma, the components wanted and the digits; a parameter given as a list
makes a grid.  For every point, convention and component it computes

    dv^k/dt = (gamma - 1) C^k int x^k dW/dx^k d^3x      (C^k = 1),

which is -(gamma - 1) exactly when the kernel satisfies the momentum equation.

Only what is asked is done: the requested components only; an axisymmetric shape gets
its phi integral symbolically and a certified 1-D integral (the arb closed form where
the engine finds one, else ``acb.integral``) at the requested digits; a shape that
depends on phi gets a 2-D product rule in double precision whose error is estimated
by halving the grid.  Derivations go through the engine's cache, so a second run
reads them back.  ``--explain`` prints the plan without computing.

Example::

    name = "wendland-triaxial"
    profile = "wendland-c2"
    conventions = ["chain-volume-full", "consistent"]
    components = ["x", "z"]
    digits = 12
    [shape]
    preset = "triaxial"
    parameters = { chi_x = "0.5", chi_y = "1", chi_z = "2" }
"""

from __future__ import annotations

import os
from collections.abc import Iterable
from dataclasses import dataclass, field
from fractions import Fraction
from pathlib import Path

import sphsym.deadline as deadline
from sphsym.api import consistency, cost
from sphsym.api.engine import GUARD_DIGITS, NotApplicable, Point
from sphsym.api.particles import read_positions, setting_sums
from sphsym.api.quantities import BY_FAMILY, QUANTITIES
from sphsym.api.scene_file import SCENE_QUANTITIES, Particles, Scene, UserCode, load, load_data
from sphsym.api.verdict import KernelVerdict, check_setting
from sphsym.errors import InputError, NotCertified, Unsupported
from sphsym.evaluation import estimate
from sphsym.evaluation.estimate import Estimate
from sphsym.evaluation.quadrature import PRODUCT_GRIDS
from sphsym.executor import distributed, pool
from sphsym.model import inputs
from sphsym.model.setting import Setting
from sphsym.symbolic.twobody import cartesian_check


@dataclass(frozen=True)
class Row:
    """One row of a scene: a (point, convention, component, quantity) with its value rendered to
    the digits its bound certifies and its momentum judged, here, once: every writer (the table,
    the report, the figure, the notebook) only reads it.

    Attributes
    ----------
    point : dict
        The shape's parameters at this row (``{"omega": "2"}``), as the scene gave them ("" for
        the profile-only Eq. 32 rows).
    value, error_bound : str
        The certified decimal and the bound on |value - true value| ("" when there is none, and
        then ``method`` says why).
    rigorous : bool
        False when ``error_bound`` is the method's own estimate, not a bound.
    momentum : str
        "satisfied" / "violated" (the consistent kernel's value within the bound?), "not
        applicable" or "".
    extra : dict
        A particle row's further columns: lattice, h0_dx and the continuum value it converges to.
    estimate : Estimate or None
        The unrounded estimate behind ``value``.
    """

    point: dict[str, str]
    convention: str
    component: str
    quantity: str
    value: str
    error_bound: str
    method: str
    rigorous: bool
    momentum: str = ""
    extra: dict[str, str] = field(default_factory=dict)
    estimate: Estimate | None = field(default=None, repr=False, compare=False)

    @property
    def missing(self) -> bool:
        """A requested value that is blank (not certified, or no method for it), not one that is
        not applicable at this row."""
        return self.value == "" and self.estimate is None and not self.method.startswith("not applicable")

    @property
    def columns(self) -> dict[str, object]:
        """The row as the table's columns by name (a header picks and orders them)."""
        return {**self.point, "convention": self.convention, "component": self.component, "quantity": self.quantity,
                "value": self.value, "error_bound": self.error_bound, "method": self.method,
                "rigorous": self.rigorous, "momentum": self.momentum, **self.extra}

    @property
    def value_float(self) -> float:
        """``value`` as a float (NaN when there is none)."""
        return _float(self.value)

    @property
    def error_float(self) -> float:
        """``error_bound`` as a float (NaN when there is none)."""
        return _float(self.error_bound)

    def as_dict(self) -> dict[str, object]:
        """The flat record of a DataFrame: the point's parameters, then the row's columns with the
        floats beside the certified strings (no estimate)."""
        out: dict[str, object] = {}
        for name, cell in self.columns.items():
            out[name] = cell
            if name == "error_bound":
                out["value_float"], out["error_float"] = self.value_float, self.error_float
        return out


def _float(text: str) -> float:
    try:
        return float(Fraction(text))
    except (ValueError, ZeroDivisionError):
        return float("nan")


def plan(scene: Scene) -> list[str]:
    """What ``run`` would do, one line per step, without computing anything."""
    axisym = scene.axisymmetric
    gridded = [q for q in scene.quantities if SCENE_QUANTITIES[q].per_point]
    lines = [f"scene {scene.name}: profile {scene.profile.name} (kappa = {scene.profile.normalisation}), "
             f"shape {scene.shape_text}, {len(scene.grid)} parameter point(s)",
             f"quantities: {', '.join(scene.quantities)}; components: {', '.join(scene.components)} "
             "(only these are derived; the off-diagonal and the others are not)"]
    needs = []
    if {"dv", "S", "Ezcorr"} & set(gridded):
        comps = scene.components if {"dv", "S"} & set(gridded) else ("z",)
        needs.append("F^kk = int x^k dW/dx^k d^3x for k in " + ", ".join(c for c in comps if c in scene.components))
    if {"S", "Ezcorr"} & set(gridded):
        needs.append("the same for the sphere (once per convention)")
    if {"Ez", "Ezcorr"} & set(gridded):
        needs.append("J = int_0^pi I_z^2 dtheta (Eq. 25), here and for the sphere" if axisym
                     else "E_z: not applicable (h depends on phi)")
    if needs:
        lines.append("integrals: " + "; ".join(needs))
        lines.append("phi integral: " + ("done symbolically (h does not depend on phi), then a 1-D integral in "
                                         "u = cos(theta)" if axisym else "kept: a 2-D product rule (h depends on phi)"))
        for conv in scene.conventions:
            if not conv.is_vector_field and not axisym:
                lines.append(f"  {conv.name}: not applicable (the reciprocal Jacobian needs an axisymmetric shape)")
                continue
            guarded = scene.digits + GUARD_DIGITS
            how = (f"certified: arb closed form where the engine finds one, else acb.integral, at {scene.digits} "
                   f"digits + {GUARD_DIGITS} guard (working precision from about {int(guarded * 3.33) + 30} bits, "
                   "raised until certified)"
                   if axisym else f"double precision, Gauss-Legendre x midpoint grids from {PRODUCT_GRIDS[0][0]} x "
                                  f"{PRODUCT_GRIDS[0][1]}, doubled until the estimated error is 10x below the last "
                                  f"digit (at most {PRODUCT_GRIDS[-1][0]} x {PRODUCT_GRIDS[-1][1]}; refused beyond)")
            lines.append(f"  {conv.name}: {how}")
    if "eq32" in scene.quantities:
        lines.append("eq32: the profile's radial moments by SymPy (exact), once for the scene; each calculus "
                     "reading cross-checked by a 3-D Cartesian quadrature (about 2 s each)")
    n = _values(scene)
    lines.append(f"{n} values; estimated time about {estimated_seconds(scene):.0f} s "
                 "cold (derivations cached after the first run; an estimate)")
    if scene.outputs:
        lines.append("outputs (in the --out folder): " + ", ".join(f"{k} {v}" for k, v in scene.outputs.items()))
    return lines


def _values(scene: Scene) -> int:
    gridded = [q for q in scene.quantities if SCENE_QUANTITIES[q].per_point]
    return sum(len(scene.grid) * len(scene.conventions) * len([c for c in scene.components if (q, c) in BY_FAMILY])
               for q in gridded)


def estimated_seconds(scene: Scene) -> float:
    """CPU seconds the scene is estimated to take cold (an estimate from measured per-value
    costs: about 0.3 s per value for an axisymmetric shape, 0.5 s otherwise, growing with
    the digits like a quadrature; the particle study by its sums)."""
    per = (0.3 if scene.axisymmetric else 0.5) * max(1.0, cost.value_seconds(scene.digits, "quad-arb")
                                                     / cost.value_seconds(15, "quad-arb"))
    seconds = _values(scene) * per + 2 + (8 if "eq32" in scene.quantities else 0)
    return seconds + particle_seconds(scene) if scene.particles is not None else seconds


def particle_seconds(scene: Scene) -> float:
    """The [particles] study: a few milliseconds per lattice sum (an estimate)."""
    p = scene.particles
    sums = len(getattr(p, "h_ratios", ()) or ()) * max(1, len(getattr(p, "lattices", ()) or ()))
    return 0.05 * sums * len(scene.conventions) * len(scene.grid)


#: Grids of at least this many points are spread over every core.
PARALLEL_FROM = 8


def run(scene: Scene, budget: float, *, workers: int | None = None) -> list[Row]:
    """Every row the scene asks for (:func:`compute`), held to ``budget`` seconds: refused before any
    work when the estimate (:func:`estimated_seconds`) exceeds it, and stopped when the work runs
    past it (:mod:`sphsym.deadline`, exit status 4, with what was finished)."""
    if scene.user_kernel is not None:
        raise InputError(f"scene {scene.name} names user code ([kernel]); check it with sphsym check-kernel SCENE "
                         "--allow-code")
    seconds = estimated_seconds(scene)
    cost.within(seconds, budget, f"scene {scene.name}",
                "ask for fewer grid points, conventions or digits (sphsym run SCENE --explain shows the plan)")
    deadline.start(budget)
    return compute(scene, workers=workers)


def compute(scene: Scene, *, workers: int | None = None) -> list[Row]:
    """Every row the scene asks for, in a tidy layout: one :class:`Row` per (point, convention,
    component, quantity), then the profile-only Eq. 32 rows, then the particle sums.

    One pass over the grid (:func:`_point_rows`) gives each point's rows and its particle sums;
    a grid of PARALLEL_FROM points or more is spread over ``workers`` processes (default: every
    core); the rows come back in the grid's order.
    """
    n = workers if workers is not None else (os.cpu_count() or 1)
    rows: list[Row] = []
    sums: list[Row] = []
    if any(SCENE_QUANTITIES[q].per_point for q in scene.quantities) or scene.particles is not None:
        total = len(scene.grid)
        positions = {} if scene.particles is None else {Path(p).name: read_positions(p)
                                                         for p in scene.particles.positions}

        def collect(parts: Iterable[tuple[list[Row], list[Row]]]) -> None:
            for k, (point_rows, point_sums) in enumerate(parts, 1):
                rows.extend(point_rows)
                sums.extend(point_sums)
                deadline.done(f"{k} of {total} grid point{'s' * (total > 1)} ({len(rows) + len(sums)} rows)")

        if distributed() or (n > 1 and total >= PARALLEL_FROM):
            with pool(n) as executor:
                collect(executor.map(_point_rows, [(scene, i, positions) for i in range(total)]))
        else:
            collect(_point_rows((scene, i, positions)) for i in range(total))
    if "eq32" in scene.quantities:
        rows += _pair_rows(scene)
    return rows + sums


def _particle_rows(scene: Scene, setting: Setting, values: dict[str, Fraction], where: dict[str, str], conv: str,
                   continuum: dict[str, str], positions: dict) -> list[Row]:
    """SPH sums of the scene's own kernel (its profile, shape and a chain-rule convention) at one
    grid point, beside the continuum dv values they converge to (their ``continuum`` column)."""
    spec = scene.particles
    sums = setting_sums(setting, values, components=scene.components, lattices=spec.lattices, ratios=spec.h_ratios,
                        offset=spec.offset, positions=positions)
    return [Row(where, conv, s["component"], "dv", repr(s["sum"]), format(s["rounding"], ".2E"),
                f"SPH sum over {s['neighbours']} neighbours, double (rounding estimate)", False,
                extra={"lattice": s["lattice"], "h0_dx": format(s["h0_dx"], "g"),
                       "continuum": continuum.get(s["component"], "")})
            for s in sums]


def _pair_rows(scene: Scene) -> list[Row]:
    """Eq. 32's coefficient for the scene's profile under every reading (the registry's eq32.*
    entries), each calculus reading cross-checked by the Cartesian quadrature of int dw/dz."""
    rows = []
    setting = scene.setting(scene.conventions[0], scene.grid[0])[0]
    for q in (e for e in QUANTITIES.values() if e.family == "eq32"):
        variant = q.component
        est = q.compute(Point(setting, {}, scene.digits))
        text, bound, _ = estimate.render(est, scene.digits)
        method = est.method
        if not variant.endswith("delta-xhat"):
            cart = cartesian_check(variant, profile=scene.profile)
            method += f"; Cartesian quadrature {cart:.6f}"
        rows.append(Row({k: "" for k in scene.grid[0]}, variant, "z", "eq32", text, bound, method, True, estimate=est))
    return rows


def _components(family: str, components: tuple[str, ...]) -> list[str | None]:
    """The registry's components of ``family`` that the scene's components ask for: single axes
    (dv, S), pairs of them (first: F^kl), or none (normalisation)."""
    candidates = [*components, *(a + b for a in components for b in components), None]
    return [c for c in candidates if (family, c) in BY_FAMILY]


def _consistent_value(family: str, comp: str | None, g1: Fraction) -> Fraction | None:
    """What a consistent kernel gives: dv = -(gamma - 1), N = 1, int grad W = 0, F = -I."""
    if family == "dv":
        return -g1
    if family == "normalisation":
        return Fraction(1)
    if family == "zeroth":
        return Fraction(0)
    if family == "first":
        return Fraction(-1 if comp[0] == comp[1] else 0)
    return None


def _point_rows(task: tuple[Scene, int, dict]) -> tuple[list[Row], list[Row]]:
    """Every row of one grid point, and its particle sums: the requested (quantity, component) pairs
    listed once with what a consistent kernel gives; for each convention one Setting and one engine
    Point (each integral once) compute them, each value judged against that
    (:func:`sphsym.api.consistency.within`) and rendered to the digits its bound certifies, or blank
    with the reason; then the same Setting's particle sums (:func:`_particle_rows`, a vector field only)."""
    scene, index, positions = task
    point = scene.grid[index]
    where = {k: inputs.text(v) for k, v in point.items()}
    g1 = scene.gamma - 1
    wanted = [(family, comp, _consistent_value(family, comp, g1)) for family in scene.quantities
              if SCENE_QUANTITIES[family].per_point for comp in _components(family, scene.components)]
    rows, sums = [], []
    for conv in scene.conventions:
        setting, values = scene.setting(conv, point)
        at = Point(setting, values, scene.digits)
        here = []
        for family, comp, target in wanted:
            q = BY_FAMILY[(family, comp)]
            try:
                if q.axisymmetric_only and not at.axisymmetric:
                    raise NotApplicable(f"not applicable: {family} is defined for an axisymmetric shape")
                est = q.compute(at)
                momentum = "" if target is None else "satisfied" if consistency.within(est, target) else "violated"
                text, bound, _ = estimate.render(est, scene.digits)
            except (Unsupported, NotCertified) as exc:
                here.append(Row(where, conv.name, comp or "", family, "", "", str(exc).split(";")[0][:100], False,
                                "not applicable" if target is not None else ""))
            else:
                here.append(Row(where, conv.name, comp or "", family, text, bound, est.method, est.rigorous,
                                momentum, estimate=est))
        rows += here
        if scene.particles is not None and conv.is_vector_field:  # the reciprocal Jacobian's is none: no sum
            continuum = {r.component: r.value for r in here if r.quantity == "dv"}
            sums += _particle_rows(scene, setting, values, where, conv.name, continuum, positions)
    order = {f: i for i, f in enumerate(scene.quantities)}
    return sorted(rows, key=lambda r: order[r.quantity]), sums  # stable: quantity, then convention, component


def kernel_check(scene: Scene) -> list[tuple[dict[str, str], str, KernelVerdict]]:
    """(point, convention name, verdict) for every grid point and convention of the scene:
    :func:`sphsym.api.verdict.check_setting` decides, this only iterates the scene."""
    spec = scene.particles
    options = {} if spec is None else {"lattices": spec.lattices, "ratios": spec.h_ratios, "offset": spec.offset}
    out = []
    for point in scene.grid:
        for conv in scene.conventions:
            setting, values = scene.setting(conv, point)
            out.append(({k: inputs.text(v) for k, v in point.items()}, conv.name,
                        check_setting(setting, values, digits=scene.digits, components="".join(scene.components),
                                      **options)))
    return out


__all__ = ["PARALLEL_FROM", "SCENE_QUANTITIES", "Particles", "Row", "Scene", "UserCode", "compute", "estimated_seconds",
           "kernel_check", "load", "load_data", "plan", "run"]
