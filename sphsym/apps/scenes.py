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
from collections.abc import Iterable
from dataclasses import dataclass, field
from fractions import Fraction
from functools import cached_property
from pathlib import Path

import sympy as sp

import sphsym.deadline as deadline
from sphsym.api import PRODUCT_GRIDS
from sphsym.api.engine import GUARD_DIGITS, NotApplicable, Point
from sphsym.api.quantities import BY_FAMILY, QUANTITIES, Quantity
from sphsym.api.verdict import KernelVerdict
from sphsym.errors import InputError, NotCertified, Unsupported
from sphsym.model import inputs
from sphsym.model.conventions import Convention, parse
from sphsym.model.expressions import parse as parse_expression
from sphsym.model.profile import PROFILES, KernelProfile, from_pieces
from sphsym.model.setting import Setting, shape_of
from sphsym.model.shape import AXES, SHAPES, SIGNED_PARAMETERS, Shape, custom, from_tensor
from sphsym.version import __version__

KEYS = {"name", "description", "profile", "conventions", "gamma", "components", "quantities", "digits", "shape",
        "outputs", "particles", "kernel"}
#: [kernel]: the user's own kernel code (run only by sphsym check-kernel --allow-code).
KERNEL_KEYS = {"python", "w", "reach"}
#: [particles] of a scene: SPH sums of the scene's own kernel over lattices or the user's positions.
PARTICLE_KEYS = {"lattices", "h_ratios", "offset", "positions"}
#: Keys of the older particle-scene format (sphsym lattice --scene) and what to write instead here.
OLD_PARTICLE_KEYS = {"lattice": "lattices", "conventions": "the scene's conventions", "omega": "the scene's [shape]",
                     "sigmas": "sphsym lattice --scene (the noise study)", "realisations": "sphsym lattice --scene",
                     "noise_h": "sphsym lattice --scene", "noise_lattice": "sphsym lattice --scene"}
OUTPUT_KEYS = {"table", "figure", "report"}


@dataclass(frozen=True)
class UserCode:
    """A scene's [kernel]: where the user's gradient (and value) functions are, and the reach.
    Nothing is imported here: a scene alone never runs code."""

    module: str  # the resolved path of MODULE.py beside the scene
    grad: str  # function names in it
    w: str | None
    reach: float

    def describe(self) -> str:
        return f"{self.module} ({self.grad}{', ' + self.w if self.w else ''})"


_NAME = r"[A-Za-z_][A-Za-z0-9_]*"


def _user_code(path: str, given: object, base: Path) -> UserCode | None:
    import re

    if given is None:
        return None
    if not isinstance(given, dict) or set(given) - KERNEL_KEYS or "python" not in given:
        raise InputError(f"scene {path}: [kernel] takes python = \"MODULE:FUNCTION\" (the gradient), optionally "
                         "w = \"MODULE:FUNCTION\" and reach = the largest |d|/h0 where W != 0")
    refs = []
    for key in ("python", "w"):
        ref = given.get(key)
        if ref is None:
            refs.append(None)
            continue
        dotted, slashed = rf"{_NAME}(?:\.{_NAME})*", rf"(?:{_NAME}/)*{_NAME}\.py"
        if not isinstance(ref, str) or not re.fullmatch(rf"(?:{dotted}|{slashed}):{_NAME}", ref):
            raise InputError(f"scene {path}: kernel.{key} = {inputs.short_input(ref)}; accepted: \"MODULE:FUNCTION\" "
                             "with MODULE a file MODULE.py beside the scene, a package path such as userk.asph, or "
                             "userk/asph.py (below the scene's folder)")
        refs.append(ref.split(":"))
    modules = {r[0] for r in refs if r is not None}
    if len(modules) != 1:
        raise InputError(f"scene {path}: kernel.python and kernel.w must name functions of one module")
    name = modules.pop()
    module = base.joinpath(*(name[:-3].split("/") if name.endswith(".py") else name.split("."))).with_suffix(".py")
    if not module.is_file():
        raise InputError(f"scene {path}: kernel module {module} does not exist (it must be beside the scene or in a "
                         "folder below it)")
    reach = given.get("reach", 2)
    if isinstance(reach, bool) or not isinstance(reach, (int, float)) or not 0 < reach <= 64:
        raise InputError(f"scene {path}: kernel.reach must be a number in (0, 64] (|d|/h0 beyond which W = 0)")
    return UserCode(str(module), refs[0][1], refs[1][1] if refs[1] else None, float(reach))


@dataclass(frozen=True)
class Particles:
    """A scene's [particles]: lattices, h0/dx values, the particle's offset, user position files."""

    lattices: tuple[str, ...]
    h_ratios: tuple[float, ...]
    offset: str = "origin"
    positions: tuple[str, ...] = ()  # resolved paths of .npy / .csv files


def _particles(path: str, given: object, base: Path) -> Particles | None:
    if given is None:
        return None
    from sphsym.api.lattices import LATTICES

    if not isinstance(given, dict):
        raise InputError(f"scene {path}: [particles] must be a table with {', '.join(sorted(PARTICLE_KEYS))}")
    old = sorted(set(given) & set(OLD_PARTICLE_KEYS))
    if old:
        raise InputError(f"scene {path}: [particles] {old[0]} belongs to the older particle-scene format; here write "
                         f"{OLD_PARTICLE_KEYS[old[0]]} (accepted keys: {', '.join(sorted(PARTICLE_KEYS))})")
    unknown = sorted(set(given) - PARTICLE_KEYS)
    if unknown:
        raise InputError(f"scene {path}: [particles] has unknown keys {', '.join(unknown)}; accepted: "
                         f"{', '.join(sorted(PARTICLE_KEYS))}")
    positions = given.get("positions", [])
    positions = [positions] if isinstance(positions, str) else positions
    lattices = given.get("lattices", [] if positions else ["sc"])
    if not isinstance(lattices, list) or not all(isinstance(x, str) and x in LATTICES for x in lattices):
        raise InputError(f"scene {path}: particles.lattices must be a list from {', '.join(LATTICES)}")
    ratios = given.get("h_ratios", [4, 8])
    if (not isinstance(ratios, list) or not 1 <= len(ratios) <= 32
            or not all(isinstance(x, (int, float)) and not isinstance(x, bool) and 0 < x <= 64 for x in ratios)):
        raise InputError(f"scene {path}: particles.h_ratios must be a list of 1..32 numbers in (0, 64]")
    offset = given.get("offset", "origin")
    if offset not in ("origin", "random"):
        raise InputError(f"scene {path}: particles.offset must be origin or random")
    if not isinstance(positions, list) or not all(isinstance(x, str) and x and "\0" not in x for x in positions):
        raise InputError(f"scene {path}: particles.positions must be a file name or a list of them (.npy or .csv)")
    resolved = tuple(str(base / x) for x in positions)
    from sphsym.api.particles import read_positions

    for p in resolved:
        read_positions(p)  # checked now: a bad file fails before any work
    return Particles(tuple(lattices), tuple(float(x) for x in ratios), offset, resolved)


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
#: A scene file larger than this is refused unread: scenes are a few hundred bytes.
MAX_SCENE_BYTES = 2**20


#: The UTF-8 byte order mark some editors write first: stripped, as TOML readers that users know do.
_BOM = b"\xef\xbb\xbf"


def read_toml(path: str) -> dict:
    """A scene file's TOML as plain data; an unreadable or malformed file is one InputError.

    Only a regular file of at most :data:`MAX_SCENE_BYTES` is read (a folder, ``/dev/zero`` or a
    FIFO is refused before any byte), opened non-blocking; a leading UTF-8 byte order mark is
    dropped; invalid UTF-8 and nesting too deep for the parser are input errors, not tracebacks."""
    import os
    import stat

    accepted = f"accepted: a scene file (TOML, .toml) of at most {MAX_SCENE_BYTES} bytes"
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK)
    except OSError as exc:
        raise InputError(f"cannot read scene {path}: {exc.strerror}") from None
    st = os.fstat(fd)
    if not stat.S_ISREG(st.st_mode):  # checked on the descriptor, before a file object is made of it
        os.close(fd)
        what = "is a directory" if stat.S_ISDIR(st.st_mode) else "is not a regular file"
        raise InputError(f"scene {path} {what}; {accepted}")
    with os.fdopen(fd, "rb") as fh:
        if st.st_size > MAX_SCENE_BYTES:
            raise InputError(f"scene {path} is {st.st_size} bytes; accepted: at most {MAX_SCENE_BYTES}")
        raw = fh.read(MAX_SCENE_BYTES + 1)
    if not raw.strip():
        raise InputError(f"scene {path} is empty; a scene names at least its [shape] or quantities (see README)")
    if raw.startswith(_BOM):  # written by editors that mark UTF-8 so: not part of the TOML
        raw = raw[len(_BOM):]
    try:
        return tomllib.loads(raw.decode("utf-8"))
    except UnicodeDecodeError as exc:
        raise InputError(f"scene {path} is not UTF-8 (byte {exc.start}); accepted: a UTF-8 TOML file") from None
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"scene {path} is not valid TOML: {exc}") from None
    except RecursionError:
        raise InputError(f"scene {path} nests too deeply for a scene (accepted: a few levels of tables)") from None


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
    outputs = _outputs(path, data.get("outputs", {}))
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
        tensor = tuple(tuple(_number_text(e, f"shape.tensor entry {e!r}", path) for e in r) for r in tensor)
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
        values = [_number_text(v, f"parameter {name}", path) for v in values]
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
                  inputs.gamma_value(data.get("gamma", "5/3") if isinstance(data.get("gamma", "5/3"), str)
                                     else str(data["gamma"])),
                  tuple(components), digits, preset, expression, grid, symbols,
                  tuple(dict.fromkeys(quantities)), outputs, text("description", ""), tensor,
                  _particles(path, data.get("particles"), base), _user_code(path, data.get("kernel"), base))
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
    from sphsym.api.particles import check_reaches, kernel_for, read_positions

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


def _number_text(value: object, what: str, path: str) -> str:
    """A TOML number or string as the text read exactly: a float is its shortest repr (0.5 -> "0.5",
    the decimal the user typed), never its binary expansion; nan and inf are refused."""
    if isinstance(value, float):
        if value != value or value in (float("inf"), float("-inf")):
            raise InputError(f"scene {path}: {what} = {value}; accepted: a finite number")
        return repr(value)
    return str(value)


def _check_positive(path: str, scene: Scene) -> None:
    """h(theta, phi) one function on the sphere
    (:func:`~sphsym.evaluation.positivity.single_valued_problem`), and > 0 and finite in every
    direction at every grid point (h0 = 1), proved by
    interval arithmetic (:func:`~sphsym.evaluation.positivity.prove_positive`): a kernel with
    h <= 0 somewhere is no kernel, and a sampled check misses zeros between its samples."""
    from sphsym.api import prove_positive, single_valued_problem
    from sphsym.model.shape import h0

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
    from sphsym.api.cost import value_seconds

    axisym = scene.shape_at(scene.grid[0]).is_axisymmetric
    per = (0.3 if axisym else 0.5) * max(1.0, value_seconds(scene.digits, "quad-arb") / value_seconds(15, "quad-arb"))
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


def compute(scene: Scene, *, workers: int | None = None) -> list[dict]:
    """Every row the scene asks for, in a tidy layout: one row per (point, convention,
    component, quantity), then the profile-only Eq. 32 rows.

    A grid of PARALLEL_FROM points or more is spread over ``workers`` processes (default:
    every core); the rows come back in the grid's order.
    """
    import os

    from sphsym.executor import distributed, pool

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
    from sphsym.api.particles import read_positions, setting_sums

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


def _description(family: str) -> str:
    """A family's description without its component (``dv_x/dt ...`` -> ``dv^k/dt ...``)."""
    return {"dv": "dv^k/dt = (gamma-1) C^k int x^k dW/dx^k d^3x with C^k = 1 (Eqs. 20-21); -(gamma-1) when the "
                  "momentum equation holds",
            "S": "naive scaling S^kk = dv^k|sphere / dv^k (Eq. 22), same profile and convention",
            "eq32": "Eq. 32 coefficient K of (gamma-1) u G_k/h_0^2 for the scene's profile, each reading"}.get(
        family, SCENE_QUANTITIES[family].description)


def _pair_rows(scene: Scene) -> list[dict]:
    """Eq. 32's coefficient for the scene's profile under every reading (the registry's eq32.*
    entries), each calculus reading cross-checked by the Cartesian quadrature of int dw/dz."""
    from sphsym.api import cartesian_check, render

    rows = []
    setting = scene.setting(scene.conventions[0], scene.grid[0])[0]
    for q in (e for e in QUANTITIES.values() if e.family == "eq32"):
        variant = q.component
        est = q.compute(Point(setting, {}, scene.digits))
        text, bound, _ = render(est, scene.digits)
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
    from sphsym.api import render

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
                    text, bound, _ = render(est, scene.digits)
                    row.update(value=text, error_bound=bound, method=est.method, rigorous=est.rigorous, estimate=est)
                    target = _consistent_value(family, comp, g1)
                    if target is not None:
                        deviation = abs(Fraction(est.mid) - target)
                        slack = 1 if est.rigorous else 10  # an estimated error gets a margin
                        row["momentum"] = "satisfied" if deviation <= slack * Fraction(est.radius) else "violated"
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
    from sphsym.api.verdict import check_setting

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


def verdict_rows(checked: list[tuple[dict[str, str], str, KernelVerdict]]) -> list[dict]:
    """One row per moment of every verdict (the CSV body and the consistency figure's input)."""
    rows = []
    for where, conv, v in checked:
        for key, (text, bound, method, rigorous) in v.continuum.items():
            quantity, _, comp = key.partition(".")
            rows.append({**where, "convention": conv, "component": comp, "quantity": quantity, "value": text,
                         "error_bound": bound, "method": method, "rigorous": rigorous})
    return rows


def verdict_summary(checked: list[tuple[dict[str, str], str, KernelVerdict]]) -> list[dict]:
    """The verdicts as table rows: N, the verdict in words, and the fix."""
    rows = []
    for where, conv, v in checked:
        n = v.continuum.get("normalisation", ("-",))[0]
        fix = ("renormalise by 1/N" if v.renormalise else "correction matrix L" if v.correction else "") if not v.ok else ""
        rows.append({**where, "convention": conv, "N": n, "verdict": v.summary, "fix": fix or "-"})
    return rows


def defect_lines(checked: list[tuple[dict[str, str], str, KernelVerdict]]) -> list[str]:
    """Each defect and note with its measured value, bound and tolerance (after the table)."""
    lines = []
    for where, conv, v in checked:
        at = " ".join(f"{k}={x}" for k, x in where.items())
        for d in (*v.defects, *v.notes):
            kind = "note" if d in v.notes else "defect"
            lines.append(f"{conv}{' ' + at if at else ''}: {kind} {d.name}: {d.measured} (bound {d.bound}, tolerance "
                         f"{d.tolerance}; {d.where}) {d.detail}")
        if v.correction is not None:
            lines.append(f"{conv}{' ' + at if at else ''}: correction L = -(F^T)^-1 = "
                         + "[" + "; ".join(" ".join(f"{x:.6g}" for x in row) for row in v.correction) + "]")
        for r in v.lattices if v.correction is not None else ():  # the fix shown where it is needed
            lines.append(f"{conv}{' ' + at if at else ''}: {r.lattice} h0/dx={r.h0_dx:g}: max |F+I| = {r.error:.2e}, "
                         f"corrected {r.corrected_error:.2e} ({r.neighbours} neighbours)")
    return lines


def summary_text(summary: list[dict]) -> str:
    """The verdicts as an aligned text table (the first thing check-kernel prints)."""
    if not summary:
        return ""
    cols = list(summary[0])
    widths = {c: max(len(c), *(len(str(r[c])) for r in summary)) for c in cols}
    lines = ["  ".join(c.ljust(widths[c]) for c in cols).rstrip(), "  ".join("-" * widths[c] for c in cols)]
    lines += ["  ".join(str(r[c]).ljust(widths[c]) for c in cols).rstrip() for r in summary]
    return "\n".join(lines)


#: The stated convention of every moment column (docs/kernels.md, the CSV header, JSON).
MOMENT_CONVENTION = "F^kl = int x^k dW/dx^l d^3x (component kl: position k, gradient l); zeroth.k = int dW/dx^k d^3x"


def kernel_check_csv(scene: Scene, checked: list, command: str) -> str:
    from sphsym.apps.tables import commented_csv

    meta = {"generator": f"sphsym {__version__}", "command": command, "scene": scene.name,
            "profile": scene.profile.name, "shape": scene.shape_text, "digits": str(scene.digits),
            "moments": MOMENT_CONVENTION, "consistent kernel": "normalisation 1, zeroth 0, first -delta_kl"}
    for row in verdict_summary(checked):  # read back by the report's kernel section
        at = " ".join(f"{k}={row[k]}" for k in scene.grid[0])
        meta[f"verdict {at} {row['convention']}".replace("  ", " ")] = (f"N {row['N']}; verdict {row['verdict']}; "
                                                                         f"fix {row['fix']}")
    rows = verdict_rows(checked)
    header = [*scene.grid[0], "convention", "component", "quantity", "value", "error_bound", "method", "rigorous"]
    return commented_csv(meta, header, [[r[k] for k in header] for r in rows])


def user_kernel_csv(scene: Scene, v: KernelVerdict, command: str) -> str:
    """The user kernel's quadratures (one row per moment and scale) and its lattice sums."""
    from sphsym.apps.tables import commented_csv

    meta = {"generator": f"sphsym {__version__}", "command": command, "scene": scene.name,
            "user code": scene.user_kernel.describe(), "moments": MOMENT_CONVENTION,
            "consistent kernel": "normalisation 1, zeroth 0, first -delta_kl", "verdict": v.summary,
            "quadrature": "double-precision product rule, error estimated by halving the grids"}
    out = []
    for key, (text, bound, method, _) in v.continuum.items():
        quantity, _, comp = key.split(" ")[0].partition(".")
        out.append(["continuum", "", quantity, comp, text, bound, method])
    for r in v.lattices:
        if r.normalisation is not None:
            out.append([r.lattice, format(r.h0_dx, "g"), "normalisation", "", repr(r.normalisation), "", "particle sum"])
        for k, a in enumerate("xyz"):
            out.append([r.lattice, format(r.h0_dx, "g"), "zeroth", a, repr(r.zeroth[k]), "", "particle sum"])
        for k, a in enumerate("xyz"):
            for l, b in enumerate("xyz"):
                out.append([r.lattice, format(r.h0_dx, "g"), "first", a + b, repr(r.first[k][l]), "", "particle sum"])
    return commented_csv(meta, ["lattice", "h0_dx", "quantity", "component", "value", "error_bound", "method"], out)


def csv_text(scene: Scene, rows: list[dict], command: str) -> str:
    from sphsym.apps.tables import commented_csv

    meta = {"generator": f"sphsym {__version__}", "command": command, "scene": scene.name,
            "profile": scene.profile.name, "shape": scene.shape_text,
            "gamma": inputs.text(scene.gamma), "digits": str(scene.digits),
            **{f"quantity {q}": _description(q) for q in scene.quantities}}
    header = [*scene.grid[0], "convention", "component", "quantity", "value", "error_bound", "method", "rigorous",
              "momentum"]
    if scene.particles is not None:  # the sums join the same tidy table
        header[len(scene.grid[0]) + 3:len(scene.grid[0]) + 3] = ["lattice", "h0_dx"]
        header.append("continuum")
    return commented_csv(meta, header, [[r.get(k, "") for k in header] for r in rows])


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
        from sphsym.apps.document import include_name

        lines += [r"\begin{center}", rf"\includegraphics[width=0.95\linewidth]{{{include_name(figure)}}}",
                  r"\end{center}"]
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


def output_paths(scene: Scene, folder: Path) -> dict[str, Path]:
    """Where each output the scene names goes inside ``folder`` (the table always)."""
    paths = {kind: folder / scene.outputs[kind] for kind in ("figure", "report") if kind in scene.outputs}
    paths["table"] = folder / scene.outputs.get("table", f"{scene.name}.csv")
    return paths


def check_outputs(scene: Scene, folder: Path) -> None:
    """Every output the scene writes can be written (a name too long for the file system, a
    read-only file, two outputs that are one file): refused before any computation."""
    from sphsym.apps.outputs import outputs

    outputs(*((path, f"outputs.{kind}") for kind, path in output_paths(scene, folder).items()))


def write_outputs(scene: Scene, rows: list[dict], folder: Path, command: str) -> list[Path]:
    """The table, figure and report fragment the scene names, inside ``folder``: each written to a
    temporary file and renamed, the table last (its presence means the run finished)."""
    from sphsym.apps.figures import scene_figure
    from sphsym.apps.outputs import atomic_write

    written = []
    paths = output_paths(scene, folder)
    table = paths["table"]
    if "figure" in scene.outputs:
        axis = figure_axis(scene)
        path = paths["figure"]
        scene_figure(rows, axis, f"{scene.name}: profile {scene.profile.name}, "
                     f"{scene.shape_text}", path)  # type: ignore[arg-type]
        written.append(path)
    if "report" in scene.outputs:
        path = paths["report"]
        atomic_write(path, report_section(scene, rows, scene.outputs.get("figure")))
        written.append(path)
    atomic_write(table, csv_text(scene, rows, command))
    return [*written, table]


__all__ = ["SCENE_QUANTITIES", "Scene", "compute", "csv_text", "figure_axis", "load", "load_data", "plan",
           "check_outputs", "output_paths", "report_section", "write_outputs"]
