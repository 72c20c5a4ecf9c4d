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
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from fractions import Fraction
from functools import cached_property, lru_cache
from pathlib import Path

import numpy as np
import sympy as sp

from sphsym.derivation import noise
from sphsym.errors import InputError, SphsymError
from sphsym.evaluation.estimate import Estimate
from sphsym.evaluation.quadrature import sphere_product_rule
from sphsym.model import inputs
from sphsym.model.conventions import Convention, parse
from sphsym.model.expressions import parse as parse_expression
from sphsym.model.profile import PROFILES, KernelProfile, from_pieces
from sphsym.model.shape import Shape, custom, paper_ellipsoid, phi, sphere, theta, triaxial
from sphsym.version import __version__


def _triaxial_ratios(v: dict[str, sp.Expr]) -> Shape:
    """Axis ratios chi_y/chi_x and chi_z/chi_x at the sphere's volume (chi_x chi_y chi_z = 1)."""
    chi_x = (v["ratio_y"] * v["ratio_z"]) ** sp.Rational(-1, 3)
    return triaxial(chi_x, chi_x * v["ratio_y"], chi_x * v["ratio_z"])


@dataclass(frozen=True)
class Preset:
    """A named shape family: its parameters and how to build the shape at one point."""

    parameters: tuple[str, ...]
    build: Callable[[dict[str, sp.Expr]], Shape]
    description: str


#: Shape presets a scene may name; adding one is one entry.
PRESETS: dict[str, Preset] = {
    "sphere": Preset((), lambda v: sphere(), "the sphere h = h0"),
    "paper-ellipsoid": Preset(("omega",), lambda v: paper_ellipsoid(v["omega"]),
                              "the paper's ellipsoid (Eqs. 13-15): chi_x = chi_y = omega^(-1/2), chi_z = omega"),
    "triaxial": Preset(("chi_x", "chi_y", "chi_z"), lambda v: triaxial(v["chi_x"], v["chi_y"], v["chi_z"]),
                       "semi-axes h0 chi_i"),
    "triaxial-ratios": Preset(("ratio_y", "ratio_z"), _triaxial_ratios,
                              "semi-axes in the ratios 1 : ratio_y : ratio_z at the sphere's volume"),
}
KEYS = {"name", "description", "profile", "conventions", "gamma", "components", "quantities", "digits", "shape",
        "outputs"}
OUTPUT_KEYS = {"table", "figure", "report"}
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
    quantities: tuple[str, ...] = ("dv",)
    outputs: dict[str, str] = field(default_factory=dict)  # table/figure/report -> file name in the output folder
    description: str = ""

    def shape_at(self, point: dict[str, Fraction]) -> Shape:
        values = {k: sp.Rational(v.numerator, v.denominator) for k, v in point.items()}
        if self.preset is not None:
            return PRESETS[self.preset].build(values)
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
    quantities = data.get("quantities", ["dv"])
    if (not isinstance(quantities, list) or not quantities or not all(isinstance(x, str) for x in quantities)
            or not set(quantities) <= set(SCENE_QUANTITIES)):
        raise InputError(f"scene {path}: quantities must be a list from {', '.join(SCENE_QUANTITIES)}")
    outputs = _outputs(path, data.get("outputs", {}))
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
    if preset is not None and set(params) != set(PRESETS[preset].parameters):
        raise InputError(f"scene {path}: preset {preset} takes parameters "
                         f"{', '.join(PRESETS[preset].parameters) or 'none'}")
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
                  tuple(components), digits, preset, expression, grid, symbols,
                  tuple(dict.fromkeys(quantities)), outputs, text("description", ""))
    if preset is not None:
        for name, values in axes.items():
            bad = [v for v in values if v <= 0]
            if bad:
                raise InputError(f"scene {path}: parameter {name} = {inputs.text(bad[0])} of preset {preset}; "
                                 "accepted: numbers > 0 (axis ratios)")
    if "figure" in outputs and figure_axis(scene) is None:
        raise InputError(f"scene {path}: outputs.figure needs a parameter given as a list (the figure's x axis)")
    if expression is not None:
        scene.shape_at(grid[0])  # parse now: a bad expression fails before any work
        _check_positive(path, scene)
    return scene


def _check_positive(path: str, scene: Scene) -> None:
    """h(theta, phi) > 0 and finite at 24 x 12 directions of every grid point (h0 = 1), in double:
    a kernel with h <= 0 somewhere is no kernel; refused before any derivation."""
    from sphsym.model.shape import h0

    syms = list(scene.symbols.values())
    f = sp.lambdify((theta, phi, *syms), scene.symbolic_shape.h.subs(h0, 1), "numpy")
    T, P = np.meshgrid(np.linspace(0.01, np.pi - 0.01, 24), np.linspace(0, 2 * np.pi, 12, endpoint=False))
    for point in scene.grid:
        with np.errstate(all="ignore"):
            h = np.asarray(f(T, P, *(float(point[k]) for k in scene.symbols)), dtype=complex) * np.ones_like(T)
        if not (np.all(np.isfinite(h)) and np.all(np.abs(h.imag) <= 1e-12 * np.abs(h.real))
                and np.all(h.real > 0)):
            where = ", ".join(f"{k} = {inputs.text(v)}" for k, v in point.items()) or "the only point"
            raise InputError(f"scene {path}: h is not positive and finite in every direction at {where}; "
                             "accepted: a shape with h > 0 everywhere")


_SUFFIXES = {"table": (".csv",), "figure": (".png", ".pdf"), "report": (".tex",)}


def _outputs(path: str, given: object) -> dict[str, str]:
    """[outputs]: plain file names inside the output folder; a path that could leave it is refused."""
    if not isinstance(given, dict) or set(given) - OUTPUT_KEYS:
        raise InputError(f"scene {path}: [outputs] takes {', '.join(sorted(OUTPUT_KEYS))} = \"FILE\"")
    out = {}
    for key, name in given.items():
        if not isinstance(name, str) or not name:
            raise InputError(f"scene {path}: outputs.{key} must be a file name (a string)")
        if "/" in name or "\\" in name or name.startswith(".") or "\0" in name or not name.isprintable():
            raise InputError(f"scene {path}: outputs.{key} = {name!r} is not a plain file name; outputs are written "
                             "only inside the folder given by --out (no folders, no ../, no absolute paths)")
        if not name.endswith(_SUFFIXES[key]):
            raise InputError(f"scene {path}: outputs.{key} = {name!r} must end in {' or '.join(_SUFFIXES[key])}")
        out[key] = name
    if len(set(out.values())) != len(out):
        raise InputError(f"scene {path}: two outputs name the same file")
    return out


def plan(scene: Scene) -> list[str]:
    """What ``run`` would do, one line per step, without computing anything."""
    shape = scene.shape_at(scene.grid[0])
    axisym = shape.is_axisymmetric
    gridded = [q for q in scene.quantities if SCENE_QUANTITIES[q].per_point]
    lines = [f"scene {scene.name}: profile {scene.profile.name} (kappa = {scene.profile.normalisation}), "
             f"shape {scene.preset or 'h = ' + str(scene.expression)}, {len(scene.grid)} parameter point(s)",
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
            if conv.jacobian == "reciprocal" and not axisym:
                lines.append(f"  {conv.name}: not applicable (the reciprocal Jacobian needs an axisymmetric shape)")
                continue
            how = (f"certified: arb closed form where the engine finds one, else acb.integral, at {scene.digits} "
                   f"digits + 3 guard (working precision from about {int((scene.digits + 3) * 3.33) + 30} bits, "
                   "raised until certified)"
                   if axisym else "double precision, 96 x 64 and 48 x 32 Gauss-Legendre x midpoint grids, "
                                  "error estimated")
            lines.append(f"  {conv.name}: {how}")
    if "eq32" in scene.quantities:
        lines.append("eq32: the profile's radial moments by SymPy (exact), once for the scene; each calculus "
                     "reading cross-checked by a 3-D Cartesian quadrature (about 2 s each)")
    per = 0.3 if axisym else 0.5
    n = 0
    for q in gridded:
        comps = SCENE_QUANTITIES[q].components
        n += len(scene.grid) * len(scene.conventions) * len([c for c in scene.components if comps is None or c in comps])
    lines.append(f"{n} values; estimated time about {n * per + 2 + (8 if 'eq32' in scene.quantities else 0):.0f} s "
                 "cold (derivations cached after the first run)")
    if scene.outputs:
        lines.append("outputs (in the --out folder): " + ", ".join(f"{k} {v}" for k, v in scene.outputs.items()))
    return lines


def _two_d(shape: Shape, conv: Convention, profile: KernelProfile, k: int,
           values: dict | None = None) -> Estimate:
    """int x^k dW/dx^k d^3x by the sphere product rule in double; the error is estimated by
    halving the grid (an estimate, not a bound)."""
    from sphsym.derivation.integrand import Integrand
    from sphsym.model.shape import h0

    angular = Integrand(shape, conv, profile).angular(k, k).subs({**(values or {}), h0: 1})
    f = sp.lambdify((theta, phi), angular, "numpy")
    results = []
    for n_u, n_phi in ((48, 32), (96, 64)):
        T, P, W = sphere_product_rule(n_u, n_phi)
        with np.errstate(all="ignore"):
            results.append(float(np.sum(W * f(T, P) * np.ones_like(T))))
    err = abs(results[1] - results[0]) + 1e-15 * abs(results[1])
    return Estimate(Fraction(results[1]), Fraction(err), "product rule, double (estimate)", False)


#: Grids of at least this many points are spread over every core.
PARALLEL_FROM = 8


def compute(scene: Scene, *, workers: int | None = None) -> list[dict]:
    """Every row the scene asks for, in a tidy layout: one row per (point, convention,
    component, quantity), then the profile-only Eq. 32 rows.

    A grid of PARALLEL_FROM points or more is spread over ``workers`` processes (default:
    every core); the rows come back in the grid's order.
    """
    import os
    from concurrent.futures import ProcessPoolExecutor

    n = workers if workers is not None else (os.cpu_count() or 1)
    gridded = [q for q in scene.quantities if SCENE_QUANTITIES[q].per_point]
    rows: list[dict] = []
    if gridded:
        if n > 1 and len(scene.grid) >= PARALLEL_FROM:
            with ProcessPoolExecutor(n) as pool:
                parts = pool.map(_point_rows, [(scene, i) for i in range(len(scene.grid))])
                rows = [row for part in parts for row in part]
        else:
            rows = [row for i in range(len(scene.grid)) for row in _point_rows((scene, i))]
    if "eq32" in scene.quantities:
        rows += _pair_rows(scene)
    return rows


@dataclass(frozen=True)
class SceneQuantity:
    """A quantity a scene may ask for.  ``components``: which of the scene's components it
    has (``None``: all requested; ``("z",)``: E_z is defined for z only); ``per_point``:
    whether it depends on the shape's parameters (Eq. 32 depends on the profile only)."""

    name: str
    description: str
    components: tuple[str, ...] | None
    per_point: bool = True
    axisymmetric_only: bool = False


SCENE_QUANTITIES: dict[str, SceneQuantity] = {q.name: q for q in (
    SceneQuantity("dv", "dv^k/dt = (gamma-1) C^k int x^k dW/dx^k d^3x with C^k = 1 (Eqs. 20-21); "
                  "-(gamma-1) when the momentum equation holds", None),
    SceneQuantity("S", "naive scaling S^kk = dv^k|sphere / dv^k (Eq. 22), same profile and convention", None),
    SceneQuantity("Ez", "noise E_z relative to a sphere (Eq. 29) from the per-volume I_z of Eq. 25", ("z",),
                  axisymmetric_only=True),
    SceneQuantity("Ezcorr", "corrected noise |S_zz| E_z (Eq. 28), a magnitude", ("z",), axisymmetric_only=True),
    SceneQuantity("eq32", "Eq. 32 coefficient K of (gamma-1) u G_k/h_0^2 for the scene's profile, each reading",
                  ("z",), per_point=False),
)}


class Point:
    """The integrals one parameter point needs, each computed once and shared by the quantities."""

    def __init__(self, scene: Scene, point: dict[str, Fraction]) -> None:
        self.scene, self.point = scene, point
        self.shape = scene.shape_at(point)
        self.axisymmetric = self.shape.is_axisymmetric
        self.digits = scene.digits + 3  # guard digits: S and E_z are ratios of these
        self._memo: dict = {}

    def _once(self, key: tuple, build):
        if key not in self._memo:
            self._memo[key] = build()
        return self._memo[key]

    def _values(self) -> dict:
        return {self.scene.symbols[k]: sp.Rational(v.numerator, v.denominator) for k, v in self.point.items()}

    def integral(self, conv: Convention, k: int) -> Estimate:
        """F = int x^k dW/dx^k d^3x (gamma - 1 left out) at this point."""
        return self._once(("F", conv, k), lambda: self._integral(conv, k))

    def _integral(self, conv: Convention, k: int) -> Estimate:
        from sphsym.derivation.store import derive
        from sphsym.evaluation.methods import METHODS
        from sphsym.evaluation.quadrature import quad_arb
        from sphsym.model.symbols import omega

        scene = self.scene
        if conv.jacobian == "reciprocal" and not self.axisymmetric:
            raise InputError("not applicable: the reciprocal Jacobian needs an axisymmetric shape")
        if not self.axisymmetric:
            if scene.expression is not None:
                return _two_d(scene.symbolic_shape, conv, scene.profile, k, self._values())
            return _two_d(self.shape, conv, scene.profile, k)
        if scene.expression is not None:  # derived once with the parameters symbolic
            d = derive(k, k, conv, scene.symbolic_shape, scene.profile)
            return quad_arb(d.integrand.subs(self._values()), omega, Fraction(1), self.digits)
        if scene.preset == "paper-ellipsoid":  # the engine's own derivation, omega symbolic
            d = derive(k, k, conv, None, scene.profile)
            return METHODS["auto"](d, self.point["omega"], self.digits)
        return METHODS["auto"](derive(k, k, conv, self.shape, scene.profile), Fraction(1), self.digits)

    def sphere_integral(self, conv: Convention, k: int) -> Estimate:
        return _sphere_integral(self.scene.profile, conv, k, self.digits)

    def noise_moment(self, conv: Convention) -> Estimate:
        """J = int_0^pi I_z^2 dtheta at this point (certified, acb.integral)."""
        if not self.axisymmetric:
            raise InputError("not applicable: E_z (Eq. 25) is defined for an axisymmetric shape")
        return self._once(("J", conv), lambda: self._noise_moment(conv))

    def _noise_moment(self, conv: Convention) -> Estimate:
        from sphsym.model.shape import paper_ellipsoid

        scene = self.scene
        if scene.expression is not None:
            iz = noise.contribution(scene.symbolic_shape, conv, scene.profile).subs(self._values())
            return _theta_integral(iz**2, Fraction(1), self.digits)
        if scene.preset == "paper-ellipsoid":
            iz = noise.contribution(paper_ellipsoid(), conv, scene.profile)
            return _theta_integral(iz**2, self.point["omega"], self.digits)
        return _theta_integral(noise.contribution(self.shape, conv, scene.profile) ** 2, Fraction(1), self.digits)

    # -- the quantities ------------------------------------------------------------
    def dv(self, conv: Convention, k: int) -> Estimate:
        return self.integral(conv, k).scaled(self.scene.gamma - 1)

    def S(self, conv: Convention, k: int) -> Estimate:
        f = self.integral(conv, k)
        if abs(f.mid) <= f.radius:
            raise InputError("not applicable: dv = 0 here, S is singular")
        method = f"{self.sphere_integral(conv, k).method} / {f.method}"
        return self.sphere_integral(conv, k).times(f.reciprocal(f.method), method)

    def Ez(self, conv: Convention, k: int) -> Estimate:
        return _sqrt_ratio(self.noise_moment(conv), _sphere_noise_moment(self.scene.profile, conv, self.digits))

    def Ezcorr(self, conv: Convention, k: int) -> Estimate:
        return self.S(conv, k).absolute().times(self.Ez(conv, k), "|S_zz| E_z: " + self.Ez(conv, k).method)


@lru_cache(maxsize=64)
def _sphere_integral(profile: KernelProfile, conv: Convention, k: int, digits: int) -> Estimate:
    from sphsym.derivation.store import derive
    from sphsym.evaluation.methods import METHODS

    return METHODS["auto"](derive(k, k, conv, sphere(), profile), Fraction(1), digits)


@lru_cache(maxsize=64)
def _sphere_noise_moment(profile: KernelProfile, conv: Convention, digits: int) -> Estimate:
    return _theta_integral(noise.contribution(sphere(), conv, profile) ** 2, Fraction(1), digits)


def _theta_integral(expr: sp.Expr, w: Fraction, digits: int) -> Estimate:
    from sphsym.evaluation.quadrature import quad_arb
    from sphsym.model.shape import h0
    from sphsym.model.symbols import omega

    return quad_arb(expr.subs(h0, 1), omega, w, digits, var=theta, interval=(sp.Integer(0), sp.pi))


def _sqrt_ratio(a: Estimate, b: Estimate) -> Estimate:
    """sqrt(a/b) as an arb ball from the two balls (rigorous when both are)."""
    from flint import arb, ctx

    from sphsym.evaluation.estimate import from_arb, to_arb

    def ball(e: Estimate) -> arb:
        return to_arb(Fraction(e.mid)) + arb(0, to_arb(Fraction(e.radius)))

    with ctx.workprec(max(128, int((a.mid.denominator.bit_length() + b.mid.denominator.bit_length()) // 2) + 64)):
        result = from_arb((ball(a) / ball(b)).sqrt(), f"sqrt(J/J_sphere), J by {a.method}")
    return replace(result, rigorous=a.rigorous and b.rigorous)


def _pair_rows(scene: Scene) -> list[dict]:
    """Eq. 32's coefficient for the scene's profile under every reading: exact rationals by
    SymPy, each calculus reading cross-checked by the Cartesian quadrature of int dw/dz."""
    from sphsym.derivation.twobody import VARIANTS, cartesian_check, coefficient
    from sphsym.evaluation.estimate import render

    rows = []
    for variant in VARIANTS:
        c = coefficient(variant, scene.profile)
        if c.value.is_Rational:
            est = Estimate(Fraction(int(c.value.p), int(c.value.q)), Fraction(0), "exact rational (SymPy)", True,
                           "exact")
        else:  # a profile with transcendental moments (the truncated Gaussian): its closed form in arb
            from flint import ctx

            from sphsym.evaluation.backends import compile_expr
            from sphsym.evaluation.estimate import from_arb

            with ctx.workdps(scene.digits + 20):
                est = from_arb(compile_expr(c.value, (), "arb")(), "closed form (SymPy), arb")
        text, bound, _ = render(est, scene.digits)
        method = est.method
        if not variant.endswith("paper-xhat"):
            cart = cartesian_check(variant, profile=scene.profile)
            method += f"; Cartesian quadrature {cart:.6f}"
        rows.append({**{k: "" for k in scene.grid[0]}, "convention": variant, "component": "z",
                     "quantity": "eq32", "value": text, "error_bound": bound, "method": method,
                     "rigorous": True, "momentum": ""})
    return rows


def _point_rows(task: tuple[Scene, int]) -> list[dict]:
    from sphsym.evaluation.estimate import render

    scene, index = task
    point = scene.grid[index]
    at = Point(scene, point)
    g1 = scene.gamma - 1
    rows = []
    for name in scene.quantities:
        q = SCENE_QUANTITIES[name]
        if not q.per_point:
            continue
        for conv in scene.conventions:
            for comp in scene.components:
                if q.components is not None and comp not in q.components:
                    continue
                row = {**{k: inputs.text(v) for k, v in point.items()}, "convention": conv.name,
                       "component": comp, "quantity": name}
                try:
                    if q.axisymmetric_only and not at.axisymmetric:
                        raise InputError(f"not applicable: {name} is defined for an axisymmetric shape")
                    est = getattr(at, name)(conv, AXES[comp])
                    text, bound, _ = render(est, scene.digits)
                    row.update(value=text, error_bound=bound, method=est.method, rigorous=est.rigorous)
                    if name == "dv":
                        deviation = abs(Fraction(est.mid) + g1)
                        slack = 1 if est.rigorous else 10  # an estimated error gets a margin
                        row["momentum"] = "satisfied" if deviation <= slack * Fraction(est.radius) else "violated"
                    else:
                        row["momentum"] = ""
                except SphsymError as exc:
                    row.update(value="", error_bound="", method=str(exc).split(";")[0][:100], rigorous=False,
                               momentum="not applicable" if name == "dv" else "")
                rows.append(row)
    return rows


def csv_text(scene: Scene, rows: list[dict], command: str) -> str:
    from sphsym.apps.tables import commented_csv

    meta = {"generator": f"sphsym {__version__}", "command": command, "scene": scene.name,
            "profile": scene.profile.name, "shape": scene.preset or f"h = {scene.expression}",
            "gamma": inputs.text(scene.gamma), "digits": str(scene.digits),
            **{f"quantity {q}": SCENE_QUANTITIES[q].description for q in scene.quantities}}
    header = [*scene.grid[0], "convention", "component", "quantity", "value", "error_bound", "method", "rigorous",
              "momentum"]
    return commented_csv(meta, header, [[r[k] for k in header] for r in rows])


def figure_axis(scene: Scene) -> str | None:
    """The parameter a scene's figure is drawn against: the first one given as a list."""
    for k in scene.grid[0]:
        if len({p[k] for p in scene.grid}) > 1:
            return k
    return None


def report_section(scene: Scene, rows: list[dict], figure: str | None) -> str:
    """A LaTeX fragment for ``\\input``: the scene, its plan and its rows (needs booktabs, longtable, graphicx)."""
    from sphsym.apps.document import tex

    params = list(scene.grid[0])
    cols = [*params, "convention", "component", "quantity", "value", "error_bound"]
    lines = [rf"\subsection*{{Scene {tex(scene.name)}}}"]
    if scene.description:
        lines.append(tex(scene.description))
    lines += [r"\begin{itemize}", *(rf"\item {tex(ln)}" for ln in plan(scene)), r"\end{itemize}"]
    if figure:
        lines += [r"\begin{center}", rf"\includegraphics[width=0.95\linewidth]{{{figure}}}", r"\end{center}"]
    lines += [rf"\begin{{longtable}}{{{'l' * (len(cols) - 2)}rr}}", r"\toprule",
              " & ".join(tex(c) for c in cols) + r" \\", r"\midrule", r"\endhead"]
    for r in rows:
        cells = [tex(r[c]) if r[c] != "" else "--" for c in cols]
        if r["value"] == "":
            cells[-2] = tex(r["method"])[:60]
        elif not r["rigorous"]:
            cells[-1] = r"$\sim$" + cells[-1]  # an estimated error (the 2-D rule), not a bound
        lines.append(" & ".join(cells) + r" \\")
    lines += [r"\bottomrule", r"\end{longtable}",
              tex("Values are rounded to the digits their bound certifies; error_bound bounds |printed - true|, "
                  "except where it is marked ~: there it is the 2-D product rule's estimate from halving the grid, "
                  "not a bound."), ""]
    return "\n".join(lines)


def write_outputs(scene: Scene, rows: list[dict], folder: Path, command: str) -> list[Path]:
    """The table, figure and report fragment the scene names, inside ``folder``: each written to a
    temporary file and renamed, the table last (its presence means the run finished)."""
    from sphsym.apps.figures import scene_figure
    from sphsym.apps.outputs import atomic_write

    written = []
    table = folder / scene.outputs.get("table", f"{scene.name}.csv")
    if "figure" in scene.outputs:
        axis = figure_axis(scene)
        path = folder / scene.outputs["figure"]
        scene_figure(rows, axis, f"{scene.name}: profile {scene.profile.name}, "
                     f"{scene.preset or 'h = ' + str(scene.expression)}", path)  # type: ignore[arg-type]
        written.append(path)
    if "report" in scene.outputs:
        path = folder / scene.outputs["report"]
        atomic_write(path, report_section(scene, rows, scene.outputs.get("figure")))
        written.append(path)
    atomic_write(table, csv_text(scene, rows, command))
    return [*written, table]


__all__ = ["SCENE_QUANTITIES", "Scene", "SceneQuantity", "compute", "csv_text", "figure_axis", "load", "plan",
           "report_section", "write_outputs"]
