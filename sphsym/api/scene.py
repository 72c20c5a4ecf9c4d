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
from fractions import Fraction
from pathlib import Path

import sphsym.deadline as deadline
from sphsym.api import cost
from sphsym.api.consistency import within
from sphsym.api.engine import GUARD_DIGITS, NotApplicable, Point
from sphsym.api.particles import read_positions, setting_sums
from sphsym.api.quantities import BY_FAMILY, QUANTITIES
from sphsym.api.scene_file import SCENE_QUANTITIES, Particles, Scene, UserCode, load, load_data
from sphsym.api.verdict import KernelVerdict, check_setting
from sphsym.derivation.twobody import cartesian_check
from sphsym.errors import InputError, NotCertified, Unsupported
from sphsym.evaluation import estimate
from sphsym.evaluation.quadrature import PRODUCT_GRIDS
from sphsym.executor import distributed, pool
from sphsym.model import inputs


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


def run(scene: Scene, budget: float, *, workers: int | None = None) -> list[dict]:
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


def compute(scene: Scene, *, workers: int | None = None) -> list[dict]:
    """Every row the scene asks for, in a tidy layout: one row per (point, convention,
    component, quantity), then the profile-only Eq. 32 rows.

    A grid of PARALLEL_FROM points or more is spread over ``workers`` processes (default:
    every core); the rows come back in the grid's order.
    """
    n = workers if workers is not None else (os.cpu_count() or 1)
    gridded = [q for q in scene.quantities if SCENE_QUANTITIES[q].per_point]
    rows: list[dict] = []
    if gridded:
        total = len(scene.grid)

        def collect(parts: Iterable[list[dict]]) -> None:
            for k, part in enumerate(parts, 1):
                rows.extend(part)
                deadline.done(f"{k} of {total} grid point{'s' * (total > 1)} ({len(rows)} rows)")

        if distributed() or (n > 1 and len(scene.grid) >= PARALLEL_FROM):
            with pool(n) as executor:
                collect(executor.map(_point_rows, [(scene, i) for i in range(total)]))
        else:
            collect(_point_rows((scene, i)) for i in range(total))
    if "eq32" in scene.quantities:
        rows += _pair_rows(scene)
    if scene.particles is not None:
        rows += _particle_rows(scene, rows)
    return rows


def _particle_rows(scene: Scene, continuum_rows: list[dict]) -> list[dict]:
    """SPH sums of the scene's own kernel (profile, shape, chain-rule conventions) at every grid
    point, beside the continuum dv rows they converge to (their ``continuum`` column)."""
    spec = scene.particles
    positions = {Path(p).name: read_positions(p) for p in spec.positions}
    reference = {(*(r[k] for k in scene.grid[0]), r["convention"], r["component"]): r["value"]
                 for r in continuum_rows if r["quantity"] == "dv"}
    rows = []
    for point in scene.grid:
        for conv in scene.conventions:
            if not conv.is_vector_field:
                continue  # the reciprocal Jacobian's gradient is no vector field: no particle sum
            setting, values = scene.setting(conv, point)
            sums = setting_sums(setting, values, components=scene.components, lattices=spec.lattices,
                                ratios=spec.h_ratios, offset=spec.offset, positions=positions)
            for s in sums:
                key = (*(inputs.text(v) for v in point.values()), conv.name, s["component"])
                rows.append({**{k: inputs.text(v) for k, v in point.items()}, "convention": conv.name,
                             "component": s["component"], "quantity": "dv", "lattice": s["lattice"],
                             "h0_dx": format(s["h0_dx"], "g"), "value": repr(s["sum"]),
                             "error_bound": format(s["rounding"], ".2E"),
                             "method": f"SPH sum over {s['neighbours']} neighbours, double (rounding estimate)",
                             "rigorous": False, "momentum": "", "continuum": reference.get(key, ""), "estimate": None})
    return rows


def _pair_rows(scene: Scene) -> list[dict]:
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
        rows.append({**{k: "" for k in scene.grid[0]}, "convention": variant, "component": "z",
                     "quantity": "eq32", "value": text, "error_bound": bound, "method": method,
                     "rigorous": True, "momentum": "", "estimate": est})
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


def _point_rows(task: tuple[Scene, int]) -> list[dict]:
    """Every row of one grid point: the requested (quantity, component) pairs listed once with what a
    consistent kernel gives; for each convention one engine Point (each integral once) computes them."""
    scene, index = task
    point = scene.grid[index]
    where = {k: inputs.text(v) for k, v in point.items()}
    g1 = scene.gamma - 1
    wanted = [(family, comp, _consistent_value(family, comp, g1)) for family in scene.quantities
              if SCENE_QUANTITIES[family].per_point for comp in _components(family, scene.components)]
    rows = []
    for conv in scene.conventions:
        setting, values = scene.setting(conv, point)
        at = Point(setting, values, scene.digits)
        for family, comp, target in wanted:
            q = BY_FAMILY[(family, comp)]
            row = {**where, "convention": conv.name, "component": comp or "", "quantity": family}
            try:
                if q.axisymmetric_only and not at.axisymmetric:
                    raise NotApplicable(f"not applicable: {family} is defined for an axisymmetric shape")
                est = q.compute(at)
                momentum = "" if target is None else "satisfied" if within(est, target) else "violated"
                text, bound, _ = estimate.render(est, scene.digits)
                row.update(value=text, error_bound=bound, method=est.method, rigorous=est.rigorous, estimate=est,
                           momentum=momentum)
            except (Unsupported, NotCertified) as exc:
                row.update(value="", error_bound="", method=str(exc).split(";")[0][:100], rigorous=False,
                           momentum="not applicable" if target is not None else "", estimate=None)
            rows.append(row)
    order = {f: i for i, f in enumerate(scene.quantities)}
    return sorted(rows, key=lambda r: order[r["quantity"]])  # stable: quantity, then convention, component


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


__all__ = ["PARALLEL_FROM", "SCENE_QUANTITIES", "Particles", "Scene", "UserCode", "compute", "estimated_seconds",
           "kernel_check", "load", "load_data", "plan", "run"]
