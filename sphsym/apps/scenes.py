"""Scenes: a small TOML file that says what to compute, and only that is computed.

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
import tomllib
from dataclasses import dataclass, field
from fractions import Fraction
from functools import cached_property

import numpy as np
import sympy as sp

from sphsym.errors import InputError, SphsymError
from sphsym.evaluation.quadrature import sphere_product_rule
from sphsym.model import inputs
from sphsym.model.conventions import Convention, parse
from sphsym.model.expressions import parse as parse_expression
from sphsym.model.profile import PROFILES, KernelProfile, from_pieces
from sphsym.model.shape import Shape, custom, paper_ellipsoid, phi, sphere, theta, triaxial
from sphsym.version import __version__

PRESETS = {"sphere": (), "paper-ellipsoid": ("omega",), "triaxial": ("chi_x", "chi_y", "chi_z")}
KEYS = {"name", "description", "profile", "conventions", "gamma", "components", "digits", "shape"}
AXES = {"x": 0, "y": 1, "z": 2}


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

    def shape_at(self, point: dict[str, Fraction]) -> Shape:
        values = {k: sp.Rational(v.numerator, v.denominator) for k, v in point.items()}
        if self.preset == "sphere":
            return sphere()
        if self.preset == "paper-ellipsoid":
            return paper_ellipsoid(values["omega"])
        if self.preset == "triaxial":
            return triaxial(values["chi_x"], values["chi_y"], values["chi_z"])
        return self.symbolic_shape.substitute({self.symbols[k]: v for k, v in values.items()})

    @cached_property
    def symbolic_shape(self) -> Shape:
        """An expression shape with its parameters kept as symbols (SymPy cancels r/h only then);
        parsed once per scene."""
        h = parse_expression(self.expression, parameters=self.symbols, what="shape.h")  # type: ignore[arg-type]
        return custom(self.name, h, {s: "scene parameter" for s in self.symbols.values()})


def read_toml(path: str) -> dict:
    """A scene file's TOML as plain data; an unreadable or malformed file is one InputError."""
    try:
        with open(path, "rb") as fh:
            return tomllib.load(fh)
    except OSError as exc:
        raise InputError(f"cannot read scene {path}: {exc.strerror}") from None
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"scene {path} is not valid TOML: {exc}") from None


def load(path: str) -> Scene:
    """Read and check a scene file; every problem is one InputError naming the key."""
    data = read_toml(path)
    unknown = set(data) - KEYS
    if unknown:
        raise InputError(f"scene {path}: unknown keys {', '.join(sorted(unknown))}; accepted: {', '.join(sorted(KEYS))}")

    def text(key: str, default: str) -> str:
        v = data.get(key, default)
        if not isinstance(v, str):
            raise InputError(f"scene {path}: {key} must be a string")
        return v

    given = data.get("profile", "monaghan-lattanzio")
    if isinstance(given, dict):  # a user's piecewise profile: [profile] name = ..., pieces = [[f, end], ...]
        if set(given) - {"name", "pieces"}:
            raise InputError(f"scene {path}: [profile] takes name and pieces")
        profile = from_pieces(str(given.get("name", "user-profile")), given.get("pieces", []))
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
    digits = data.get("digits", 15)
    if isinstance(digits, bool) or not isinstance(digits, int) or not 1 <= digits <= 100:
        raise InputError(f"scene {path}: digits must be an integer in 1..100")
    shape = data.get("shape", {"preset": "paper-ellipsoid", "parameters": {"omega": "2"}})
    if not isinstance(shape, dict) or set(shape) - {"preset", "h", "parameters"}:
        raise InputError(f"scene {path}: [shape] takes preset or h, and parameters")
    preset, expression = shape.get("preset"), shape.get("h")
    if (preset is None) == (expression is None):
        raise InputError(f"scene {path}: [shape] needs exactly one of preset = NAME or h = \"EXPRESSION\"")
    if preset is not None and preset not in PRESETS:
        raise InputError(f"scene {path}: unknown shape preset {preset!r}; accepted: {', '.join(PRESETS)}")
    params = shape.get("parameters", {})
    if not isinstance(params, dict):
        raise InputError(f"scene {path}: shape.parameters must be a table")
    if preset is not None and set(params) != set(PRESETS[preset]):
        raise InputError(f"scene {path}: preset {preset} takes parameters {', '.join(PRESETS[preset]) or 'none'}")
    axes = {}
    for name, given in params.items():
        values = given if isinstance(given, list) else [given]
        if not values or not all(isinstance(v, (str, int)) and not isinstance(v, bool) for v in values):
            raise InputError(f"scene {path}: parameter {name} must be a decimal string, an integer or a list of them")
        axes[name] = [inputs.exact(str(v), f"parameter {name}") for v in values]
    grid = tuple(dict(zip(axes, combo)) for combo in itertools.product(*axes.values())) or ({},)
    if len(grid) > 10_000:
        raise InputError(f"scene {path}: the parameter grid has {len(grid)} points; accepted: at most 10000")
    symbols = {n: sp.Symbol(n, real=True) for n in params} if expression is not None else {}
    scene = Scene(text("name", "scene"), profile, tuple(parse(c) for c in convs),
                  inputs.gamma_value(data.get("gamma", "5/3") if isinstance(data.get("gamma", "5/3"), str)
                                     else str(data["gamma"])),
                  tuple(components), digits, preset, expression, grid, symbols)
    if expression is not None:
        scene.shape_at(grid[0])  # parse now: a bad expression fails before any work
    return scene


def plan(scene: Scene) -> list[str]:
    """What ``run`` would do, one line per step, without computing anything."""
    shape = scene.shape_at(scene.grid[0])
    axisym = shape.is_axisymmetric
    lines = [f"scene {scene.name}: profile {scene.profile.name} (kappa = {scene.profile.normalisation}), "
             f"shape {scene.preset or 'h = ' + str(scene.expression)}, {len(scene.grid)} parameter point(s)",
             f"components: {', '.join(scene.components)} (only these are derived; the off-diagonal and the others are not)",
             "phi integral: " + ("done symbolically (h does not depend on phi), then a 1-D integral in u = cos(theta)"
                                 if axisym else "kept: a 2-D product rule (h depends on phi)")]
    for conv in scene.conventions:
        if conv.jacobian == "reciprocal" and not axisym:
            lines.append(f"  {conv.name}: not applicable (the reciprocal Jacobian needs an axisymmetric shape)")
            continue
        how = (f"certified: arb closed form where the engine finds one, else acb.integral, at {scene.digits} digits "
               f"(working precision from about {int(scene.digits * 3.33) + 30} bits, raised until certified)"
               if axisym else "double precision, 96 x 64 and 48 x 32 Gauss-Legendre x midpoint grids, error estimated")
        lines.append(f"  {conv.name}: {how}")
    per = 0.3 if axisym else 0.5
    n = len(scene.grid) * len(scene.conventions) * len(scene.components)
    lines.append(f"{n} values; estimated time about {n * per + 2:.0f} s cold (derivations cached after the first run)")
    return lines


def _two_d(shape: Shape, conv: Convention, profile: KernelProfile, k: int,
           values: dict | None = None) -> tuple[float, float]:
    from sphsym.derivation.integrand import Integrand
    from sphsym.model.shape import h0

    angular = Integrand(shape, conv, profile).angular(k, k).subs({**(values or {}), h0: 1})
    f = sp.lambdify((theta, phi), angular, "numpy")
    values = []
    for n_u, n_phi in ((48, 32), (96, 64)):
        T, P, W = sphere_product_rule(n_u, n_phi)
        with np.errstate(all="ignore"):
            values.append(float(np.sum(W * f(T, P) * np.ones_like(T))))
    return values[1], abs(values[1] - values[0]) + 1e-15 * abs(values[1])


#: Grids of at least this many points are spread over every core.
PARALLEL_FROM = 8


def compute(scene: Scene, *, workers: int | None = None) -> list[dict]:
    """Every (point, convention, component) of the scene: dv^k/dt and whether it is -(gamma - 1).

    A grid of PARALLEL_FROM points or more is spread over ``workers`` processes (default:
    every core); the rows come back in the grid's order.
    """
    import os
    from concurrent.futures import ProcessPoolExecutor

    n = workers if workers is not None else (os.cpu_count() or 1)
    if n > 1 and len(scene.grid) >= PARALLEL_FROM:
        with ProcessPoolExecutor(n) as pool:
            parts = pool.map(_point_rows, [(scene, i) for i in range(len(scene.grid))])
            return [row for part in parts for row in part]
    return [row for i in range(len(scene.grid)) for row in _point_rows((scene, i))]


def _point_rows(task: tuple[Scene, int]) -> list[dict]:
    scene, index = task
    from sphsym.derivation.store import derive
    from sphsym.evaluation.estimate import render
    from sphsym.evaluation.methods import METHODS
    from sphsym.evaluation.quadrature import quad_arb
    from sphsym.model.symbols import omega

    g1 = scene.gamma - 1
    rows = []
    for point in scene.grid[index:index + 1]:
        shape = scene.shape_at(point)
        axisym = shape.is_axisymmetric
        for conv in scene.conventions:
            for comp in scene.components:
                row = {**{k: inputs.text(v) for k, v in point.items()}, "convention": conv.name, "component": comp}
                try:
                    if conv.jacobian == "reciprocal" and not axisym:
                        raise InputError("not applicable: the reciprocal Jacobian needs an axisymmetric shape")
                    if axisym and scene.expression is not None:
                        # Derived once with the parameters symbolic, then evaluated at this point.
                        d = derive(AXES[comp], AXES[comp], conv, scene.symbolic_shape, scene.profile)
                        values = {scene.symbols[k]: sp.Rational(v.numerator, v.denominator) for k, v in point.items()}
                        est = quad_arb(d.integrand.subs(values), omega, Fraction(1), scene.digits).scaled(g1)
                    elif axisym:
                        d = derive(AXES[comp], AXES[comp], conv, shape, scene.profile)
                        est = METHODS["auto"](d, Fraction(1), scene.digits).scaled(g1)
                    if axisym:
                        text, bound, _ = render(est, scene.digits)
                        row.update(dv=text, error_bound=bound, method=est.method, rigorous=True)
                        deviation = abs(Fraction(est.mid) + g1)
                        row["momentum"] = "satisfied" if deviation <= Fraction(est.radius) else "violated"
                    else:
                        if scene.expression is not None:
                            values = {scene.symbols[k]: sp.Rational(v.numerator, v.denominator)
                                      for k, v in point.items()}
                            m, err = _two_d(scene.symbolic_shape, conv, scene.profile, AXES[comp], values)
                        else:
                            m, err = _two_d(shape, conv, scene.profile, AXES[comp])
                        dv, err = float(g1) * m, float(g1) * err
                        row.update(dv=f"{dv:.{max(1, min(15, int(-np.log10(err / max(abs(dv), 1e-300)))))}g}",
                                   error_bound=f"{err:.1e}", method="product rule, double (estimate)", rigorous=False)
                        row["momentum"] = "satisfied" if abs(dv + float(g1)) <= 10 * err else "violated"
                except SphsymError as exc:
                    row.update(dv="", error_bound="", method=str(exc).split(";")[0][:100], rigorous=False,
                               momentum="not applicable")
                rows.append(row)
    return rows


def csv_text(scene: Scene, rows: list[dict], command: str) -> str:
    from sphsym.apps.tables import commented_csv

    meta = {"generator": f"sphsym {__version__}", "command": command, "scene": scene.name,
            "profile": scene.profile.name, "shape": scene.preset or f"h = {scene.expression}",
            "gamma": inputs.text(scene.gamma), "digits": str(scene.digits),
            "quantity": "dv^k/dt = (gamma-1) C^k int x^k dW/dx^k d^3x with C^k = 1; -(gamma-1) when the momentum "
                        "equation holds"}
    return commented_csv(meta, list(rows[0]), [list(r.values()) for r in rows])


__all__ = ["Scene", "compute", "csv_text", "load", "plan"]
