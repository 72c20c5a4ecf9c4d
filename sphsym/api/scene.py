"""Scenes: a small TOML file that says what to compute, and only that is computed.

The api's half of ``sphsym run SCENE``: :func:`load` (the file, checked at the door, into a
:class:`Scene`), :func:`plan` (what would be done, without computing) and :func:`run` (the budget
held, then every row the scene asks for); :mod:`sphsym.apps.scenes` only writes the rows.  The
file's parts are read by :mod:`sphsym.api.scene_file`.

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

import itertools
import os
from collections.abc import Iterable
from dataclasses import dataclass, field
from fractions import Fraction
from functools import cached_property
from pathlib import Path

import sympy as sp

import sphsym.deadline as deadline
from sphsym.api import cost
from sphsym.api.consistency import within
from sphsym.api.engine import GUARD_DIGITS, NotApplicable, Point
from sphsym.api.particles import check_reaches, kernel_for, read_positions, setting_sums
from sphsym.api.quantities import BY_FAMILY, QUANTITIES, Quantity
from sphsym.api.scene_file import (
    Particles,
    UserCode,
    number_text,
    read_outputs,
    read_particles,
    read_toml,
    read_user_code,
)
from sphsym.api.verdict import KernelVerdict, check_setting
from sphsym.derivation.twobody import cartesian_check
from sphsym.errors import InputError, NotCertified, Unsupported
from sphsym.evaluation import estimate
from sphsym.evaluation.kinks import kink_problem
from sphsym.evaluation.positivity import prove_positive, single_valued_problem
from sphsym.evaluation.quadrature import PRODUCT_GRIDS
from sphsym.executor import distributed, pool
from sphsym.model import inputs
from sphsym.model.conventions import Convention, parse
from sphsym.model.expressions import parse as parse_expression
from sphsym.model.profile import PROFILES, KernelProfile, from_pieces
from sphsym.model.setting import DEFAULT_GAMMA, Setting, shape_of
from sphsym.model.shape import AXES, SHAPES, SIGNED_PARAMETERS, Shape, custom, from_tensor, h0

KEYS = {"name", "description", "profile", "conventions", "gamma", "components", "quantities", "digits", "shape",
        "outputs", "particles", "kernel"}


@dataclass(frozen=True)
class Scene:
    name: str
    profile: KernelProfile
    conventions: tuple[Convention, ...]
    gamma: Fraction
    components: tuple[str, ...]
    digits: int
    preset: str | None
    expression: str | None
    grid: tuple[dict[str, Fraction], ...]  # one parameter point per entry
    symbols: dict[str, sp.Symbol] = field(default_factory=dict)
    quantities: tuple[str, ...] = ("dv",)
    outputs: dict[str, str] = field(default_factory=dict)  # table/figure/report -> file name in the output folder
    description: str = ""
    tensor: tuple[tuple[str, ...], ...] | None = None  # [shape] tensor = G, the entries as given
    particles: Particles | None = None
    user_kernel: UserCode | None = None

    def shape_at(self, point: dict[str, Fraction]) -> Shape:
        values = {k: sp.Rational(v.numerator, v.denominator) for k, v in point.items()}
        if self.preset is not None:
            return SHAPES[self.preset].build(values)
        if self.tensor is not None:
            return self.tensor_shape
        return self.symbolic_shape.substitute({self.symbols[k]: v for k, v in values.items()})

    @property
    def shape_text(self) -> str:
        """How the scene gave its shape, for tables and reports."""
        if self.preset is not None:
            return self.preset
        if self.tensor is not None:
            return "tensor G = [" + "; ".join(", ".join(row) for row in self.tensor) + "]"
        return f"h = {self.expression}"

    def setting(self, conv: Convention, point: dict[str, Fraction]) -> tuple[Setting, dict[str, Fraction]]:
        """The Setting of one convention and the values of its shape's parameters at ``point``:
        a preset with a family keeps its parameter symbolic (the closed form in omega), an
        expression keeps its parameters symbolic (SymPy cancels r/h only then), anything else
        is the fixed shape at the point."""
        if self.preset is not None and SHAPES[self.preset].family is not None:
            return Setting(self.profile, shape_of(SHAPES[self.preset].family), conv, self.gamma), dict(point)
        if self.expression is not None:
            return Setting(self.profile, self.symbolic_shape, conv, self.gamma), dict(point)
        return Setting(self.profile, self.shape_at(point), conv, self.gamma), {}

    @cached_property
    def symbolic_shape(self) -> Shape:
        """An expression shape with its parameters kept as symbols (SymPy cancels r/h only then);
        parsed once per scene."""
        h = parse_expression(self.expression, parameters=self.symbols, what="shape.h")  # type: ignore[arg-type]
        return custom(self.name, h, {s: "scene parameter" for s in self.symbols.values()})

    @cached_property
    def tensor_shape(self) -> Shape:
        entries = [[parse_expression(e, what=f"shape.tensor[{i}][{j}]") for j, e in enumerate(row)]
                   for i, row in enumerate(self.tensor or ())]
        for i, row in enumerate(entries):
            for j, e in enumerate(row):
                if e.free_symbols:
                    raise InputError(f"shape.tensor[{i}][{j}] = {self.tensor[i][j]} must be a number (sqrt, pi, sin, "
                                     "cos of numbers allowed), not an expression in "
                                     + ", ".join(sorted(map(str, e.free_symbols))))
        try:
            return from_tensor(sp.Matrix(entries), name="tensor")
        except InputError as exc:
            raise InputError(f"shape.tensor: {exc}") from None


#: Most points a scene's grid may have, and the range of a preset's axis ratios in a scene (far
#: beyond it the shape's SymPy forms grow without bound: omega = 1e200 took 39 s to plan).
MAX_GRID = 10_000
PRESET_RANGE = (Fraction(1, 10**6), Fraction(10**6))


def load(path: str) -> Scene:
    """Read and check a scene file; every problem is one InputError naming the key."""
    return load_data(read_toml(path), str(path), Path(path).resolve().parent)


def load_data(data: dict, source: str, base: Path) -> Scene:
    """Check a scene given as plain data (a TOML file's tables, or a dict); every problem is one
    InputError naming the key.

    Parameters
    ----------
    data : dict
        The scene's keys, as :func:`read_toml` returns them.
    source : str
        What messages name the scene by (a file's path, or ``<dict>``).
    base : Path
        The folder that relative paths ([particles] positions, [kernel] modules) resolve against.

    Returns
    -------
    Scene

    Example
    -------
    >>> from pathlib import Path
    >>> load_data({"profile": "wendland-c2"}, "<dict>", Path(".")).profile.name
    'wendland-c2'
    """
    path = source
    unknown = set(data) - KEYS
    if unknown:
        raise InputError(f"scene {path}: unknown keys {', '.join(sorted(unknown))}; accepted: {', '.join(sorted(KEYS))}")

    def text(key: str, default: str) -> str:
        v = data.get(key, default)
        if not isinstance(v, str):
            raise InputError(f"scene {path}: {key} must be a string")
        # One printable line: a description reaches CSV comments, LaTeX and figure titles.
        return inputs.label(v, f"scene {path}: {key}", max_length=2000)

    # Every name the scene gives is checked here, at the door, before anything echoes it: it
    # becomes a file name, a CSV column or cell, a LaTeX heading and a word of error lines.
    scene_name = inputs.name(data.get("name", "scene"), f"scene {path}: name")
    given = data.get("profile", "monaghan-lattanzio")
    if isinstance(given, dict):  # a user's piecewise profile: [profile] name = ..., pieces = [[f, end], ...]
        if set(given) - {"name", "pieces"}:
            raise InputError(f"scene {path}: [profile] takes name and pieces")
        profile = from_pieces(inputs.name(given.get("name", "user-profile"), f"scene {path}: profile name"),
                              given.get("pieces", []))
    elif isinstance(given, str) and given in PROFILES:
        profile = PROFILES[given]()
    else:
        raise InputError(f"scene {path}: unknown profile {given!r}; accepted: {', '.join(PROFILES)}, or a "
                         "[profile] table with pieces")
    convs = data.get("conventions", ["paper", "consistent"])
    if not isinstance(convs, list) or not all(isinstance(c, str) for c in convs) or not convs:
        raise InputError(f"scene {path}: conventions must be a list of names")
    components = data.get("components", ["x", "z"])
    if not isinstance(components, list) or not set(components) <= set(AXES) or not components:
        raise InputError(f"scene {path}: components must be a list from x, y, z")
    quantities = data.get("quantities", ["dv"])
    if (not isinstance(quantities, list) or not quantities or not all(isinstance(x, str) for x in quantities)
            or not set(quantities) <= set(SCENE_QUANTITIES)):
        raise InputError(f"scene {path}: quantities must be a list from {', '.join(SCENE_QUANTITIES)}")
    outputs = read_outputs(path, data.get("outputs", {}))
    digits = data.get("digits", 15)
    if isinstance(digits, bool) or not isinstance(digits, int) or not 1 <= digits <= 100:
        raise InputError(f"scene {path}: digits must be an integer in 1..100")
    shape = data.get("shape", {"preset": "paper-ellipsoid", "parameters": {"omega": "2"}})
    if not isinstance(shape, dict) or set(shape) - {"preset", "h", "tensor", "parameters"}:
        raise InputError(f"scene {path}: [shape] takes preset, h or tensor, and parameters")
    preset, expression, tensor = shape.get("preset"), shape.get("h"), shape.get("tensor")
    if [preset, expression, tensor].count(None) != 2:
        raise InputError(f"scene {path}: [shape] needs exactly one of preset = NAME, h = \"EXPRESSION\" or "
                         "tensor = [[G11, G12, G13], [G21, G22, G23], [G31, G32, G33]]")
    if tensor is not None:
        if not (isinstance(tensor, list) and len(tensor) == 3 and all(isinstance(r, list) and len(r) == 3 for r in tensor)
                and all(isinstance(e, (str, int, float)) and not isinstance(e, bool) for r in tensor for e in r)):
            raise InputError(f"scene {path}: shape.tensor must be 3 rows of 3 entries, each a number or a string "
                             "such as \"sqrt(2)\" or \"1/2\"")
        if shape.get("parameters"):
            raise InputError(f"scene {path}: shape.tensor takes no parameters (give its entries as numbers)")
        tensor = tuple(tuple(number_text(e, f"shape.tensor entry {e!r}", path) for e in r) for r in tensor)
    if preset is not None and preset not in SHAPES:
        raise InputError(f"scene {path}: unknown shape preset {preset!r}; accepted: {', '.join(SHAPES)}")
    params = shape.get("parameters", {})
    if not isinstance(params, dict):
        raise InputError(f"scene {path}: shape.parameters must be a table")
    if preset is not None and set(params) != set(SHAPES[preset].parameters):
        raise InputError(f"scene {path}: preset {preset} takes parameters "
                         f"{', '.join(SHAPES[preset].parameters) or 'none'}")
    axes = {}
    count = 1
    for pname in params:
        inputs.name(pname, f"scene {path}: parameter name", parameter=True)
    for name, given in params.items():
        values = given if isinstance(given, list) else [given]
        if not values or not all(isinstance(v, (str, int, float)) and not isinstance(v, bool) for v in values):
            raise InputError(f"scene {path}: parameter {name} must be a decimal string, a number or a list of them")
        values = [number_text(v, f"parameter {name}", path) for v in values]
        count *= len(values)
        if count > MAX_GRID:  # counted before anything is parsed or built
            raise InputError(f"scene {path}: the parameter grid has at least {count} points; accepted: at most "
                             f"{MAX_GRID}")
        axes[name] = [inputs.exact(str(v), f"parameter {name}") for v in values]
        if preset is not None and name not in SIGNED_PARAMETERS:
            far = [v for v in axes[name] if v > 0 and not PRESET_RANGE[0] <= v <= PRESET_RANGE[1]]
            if far:
                raise InputError(f"scene {path}: parameter {name} = {inputs.short(far[0])} of preset {preset}; "
                                 f"accepted: {inputs.text(PRESET_RANGE[0])}..{inputs.text(PRESET_RANGE[1])} in a scene "
                                 "(sphsym value takes any omega of the paper's family)")
    grid = tuple(dict(zip(axes, combo)) for combo in itertools.product(*axes.values())) or ({},)
    symbols = {n: sp.Symbol(n, real=True) for n in params} if expression is not None else {}
    scene = Scene(scene_name, profile, tuple(parse(c) for c in convs),
                  inputs.gamma_value(str(data.get("gamma", DEFAULT_GAMMA))),
                  tuple(components), digits, preset, expression, grid, symbols,
                  tuple(dict.fromkeys(quantities)), outputs, text("description", ""), tensor,
                  read_particles(path, data.get("particles"), base), read_user_code(path, data.get("kernel"), base))
    if preset is not None:
        for name, values in axes.items():
            bad = [v for v in values if v <= 0 and name not in SIGNED_PARAMETERS]
            if bad:
                raise InputError(f"scene {path}: parameter {name} = {inputs.text(bad[0])} of preset {preset}; "
                                 "accepted: numbers > 0 (axis ratios)")
    if "figure" in outputs and figure_axis(scene) is None:
        raise InputError(f"scene {path}: outputs.figure needs a parameter given as a list (the figure's x axis)")
    if expression is not None:
        scene.shape_at(grid[0])  # parse now: a bad expression fails before any work
        _check_positive(path, scene)
    if tensor is not None:
        scene.tensor_shape  # parse and check G now (symmetric, positive definite), before any work
    if scene.particles is not None and scene.user_kernel is None:  # a user's kernel is summed as it is
        _check_reaches(path, scene)
    return scene


def _check_reaches(path: str, scene: Scene) -> None:
    """[particles] h_ratios must let every kernel of the scene reach a neighbour (else its sum is
    0 and measures nothing): checked at every point and convention now, before any work."""
    spec = scene.particles
    positions = {Path(p).name: read_positions(p) for p in spec.positions}
    for point in scene.grid:
        for conv in scene.conventions:
            if conv.is_vector_field:  # the others get no particle sum
                setting, values = scene.setting(conv, point)
                try:
                    check_reaches(kernel_for(setting, values), spec.h_ratios, lattices=spec.lattices,
                                  positions=positions, offset=spec.offset)
                except InputError as exc:
                    raise InputError(f"scene {path}: particles.h_ratios: {exc}") from None


def _check_positive(path: str, scene: Scene) -> None:
    """h(theta, phi) one function on the sphere
    (:func:`~sphsym.evaluation.positivity.single_valued_problem`), and > 0 and finite in every
    direction at every grid point (h0 = 1), proved by
    interval arithmetic (:func:`~sphsym.evaluation.positivity.prove_positive`): a kernel with
    h <= 0 somewhere is no kernel, and a sampled check misses zeros between its samples."""
    h = scene.symbolic_shape.h.subs(h0, 1)
    for point in scene.grid:
        values = {scene.symbols[k]: sp.Rational(v.numerator, v.denominator) for k, v in point.items()}
        result = prove_positive(h.subs(values))
        if not result.proved:
            at = ", ".join(f"{k} = {inputs.text(v)}" for k, v in point.items())
            direction = (f" near theta = {result.where[0]:.6g}, phi = {result.where[1]:.6g}"
                         if result.where else "")
            raise InputError(f"scene {path}: h is not proved positive and finite in every direction"
                             f"{' at ' + at if at else ''}{direction}: {result.why}; accepted: a shape with "
                             "h > 0 everywhere")
        # And one function on the sphere: phi = 0 and 2 pi are one meridian, each pole one direction.
        problem = single_valued_problem(h.subs(values))
        if problem is not None:
            at = ", ".join(f"{k} = {inputs.text(v)}" for k, v in point.items())
            raise InputError(f"scene {path}: h is not continuous on the sphere{' at ' + at if at else ''}: {problem}; "
                             "accepted: h 2 pi-periodic in phi and independent of phi at theta = 0 and pi")
        # abs() of theta: the integrals are cut at its argument's zeros, which must be found exactly.
        problem = kink_problem(h.subs(values))
        if problem is not None:
            at = ", ".join(f"{k} = {inputs.text(v)}" for k, v in point.items())
            raise InputError(f"scene {path}: h{' at ' + at if at else ''}: {problem}")


def plan(scene: Scene) -> list[str]:
    """What ``run`` would do, one line per step, without computing anything."""
    shape = scene.shape_at(scene.grid[0])
    axisym = shape.is_axisymmetric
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
    axisym = scene.shape_at(scene.grid[0]).is_axisymmetric
    per = (0.3 if axisym else 0.5) * max(1.0, cost.value_seconds(scene.digits, "quad-arb") / cost.value_seconds(15, "quad-arb"))
    seconds = _values(scene) * per + 2 + (8 if "eq32" in scene.quantities else 0)
    if scene.particles is not None:
        seconds += particle_seconds(scene)
    return seconds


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
    cost.within(estimated_seconds(scene), budget, f"scene {scene.name}",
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


#: The quantity families a scene may ask for (``dv`` with component ``x`` is the API's ``dvx``):
#: the API's registry, read here, not kept here.
SCENE_QUANTITIES: dict[str, Quantity] = {}
for _q in QUANTITIES.values():
    SCENE_QUANTITIES.setdefault(_q.family, _q)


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
    """Every row of one grid point: for each convention one engine Point (each integral once),
    then each requested (quantity, component) from the registry."""
    scene, index = task
    point = scene.grid[index]
    g1 = scene.gamma - 1
    rows = []
    for conv in scene.conventions:
        setting, values = scene.setting(conv, point)
        at = Point(setting, values, scene.digits)
        for family in scene.quantities:
            if not SCENE_QUANTITIES[family].per_point:
                continue
            for comp in _components(family, scene.components):
                q = BY_FAMILY[(family, comp)]
                row = {**{k: inputs.text(v) for k, v in point.items()}, "convention": conv.name,
                       "component": comp or "", "quantity": family}
                try:
                    if q.axisymmetric_only and not at.axisymmetric:
                        raise NotApplicable(f"not applicable: {family} is defined for an axisymmetric shape")
                    est = q.compute(at)
                    text, bound, _ = estimate.render(est, scene.digits)
                    row.update(value=text, error_bound=bound, method=est.method, rigorous=est.rigorous, estimate=est)
                    target = _consistent_value(family, comp, g1)
                    if target is not None:
                        row["momentum"] = "satisfied" if within(est, target) else "violated"  # the verdicts' rule
                    else:
                        row["momentum"] = ""
                except (Unsupported, NotCertified) as exc:
                    row.update(value="", error_bound="", method=str(exc).split(";")[0][:100], rigorous=False,
                               momentum="not applicable" if _consistent_value(family, comp, g1) is not None else "",
                               estimate=None)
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


def figure_axis(scene: Scene) -> str | None:
    """The parameter a scene's figure is drawn against: the first one given as a list."""
    for k in scene.grid[0]:
        if len({p[k] for p in scene.grid}) > 1:
            return k
    return None


__all__ = ["PARALLEL_FROM", "SCENE_QUANTITIES", "Particles", "Scene", "UserCode", "compute", "estimated_seconds",
           "figure_axis", "kernel_check", "load", "load_data", "plan", "run"]
