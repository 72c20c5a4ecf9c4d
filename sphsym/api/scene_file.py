"""A scene file read and checked at the door, in one pass, into a :class:`Scene` (:func:`load`).

Nothing here computes a value: :func:`load_data` checks the form of every key, then runs the model's
parsers in one place, then builds the Scene and proves what a run would otherwise find late; every
problem is one InputError naming the key (:mod:`sphsym.api.scene` re-exports the loader).  The older
particle-scene format of ``sphsym lattice --scene`` is read here too (:func:`lattice_options`), so a
scene file has one reader.
"""

from __future__ import annotations

import itertools
import os
import re
import stat
import tomllib
from dataclasses import dataclass, field
from fractions import Fraction
from functools import cached_property
from pathlib import Path

import sympy as sp

from sphsym.api.lattices import LATTICES
from sphsym.api.particles import check_reaches, kernel_for, read_positions
from sphsym.api.quantities import QUANTITIES, Quantity
from sphsym.errors import InputError
from sphsym.evaluation.kinks import kink_problem
from sphsym.evaluation.positivity import prove_positive, single_valued_problem
from sphsym.model import inputs
from sphsym.model.conventions import Convention, parse
from sphsym.model.expressions import parse as parse_expression
from sphsym.model.profile import PROFILES, KernelProfile, from_pieces
from sphsym.model.setting import DEFAULT_GAMMA, Setting, shape_of
from sphsym.model.shape import AXES, SHAPES, SIGNED_PARAMETERS, Shape, custom, from_tensor, h0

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


def read_user_code(path: str, given: object, base: Path) -> UserCode | None:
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


def read_particles(path: str, given: object, base: Path) -> Particles | None:
    if given is None:
        return None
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
    for p in resolved:
        read_positions(p)  # checked now: a bad file fails before any work
    return Particles(tuple(lattices), tuple(float(x) for x in ratios), offset, resolved)


#: A scene file larger than this is refused unread: scenes are a few hundred bytes.
MAX_SCENE_BYTES = 2**20


#: The UTF-8 byte order mark some editors write first: stripped, as TOML readers that users know do.
_BOM = b"\xef\xbb\xbf"


def read_toml(path: str) -> dict:
    """A scene file's TOML as plain data; an unreadable or malformed file is one InputError.

    Only a regular file of at most :data:`MAX_SCENE_BYTES` is read (a folder, ``/dev/zero`` or a
    FIFO is refused before any byte), opened non-blocking; a leading UTF-8 byte order mark is
    dropped; invalid UTF-8 and nesting too deep for the parser are input errors, not tracebacks."""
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


def number_text(value: object, what: str, path: str) -> str:
    """A TOML number or string as the text read exactly: a float is its shortest repr (0.5 -> "0.5",
    the decimal the user typed), never its binary expansion; nan and inf are refused."""
    if isinstance(value, float):
        if value != value or value in (float("inf"), float("-inf")):
            raise InputError(f"scene {path}: {what} = {value}; accepted: a finite number")
        return repr(value)
    return str(value)


_SUFFIXES = {"table": (".csv",), "figure": (".png", ".pdf"), "report": (".tex",)}


def read_outputs(path: str, given: object) -> dict[str, str]:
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


#: Keys of a particle scene (``sphsym lattice --scene``) and the command-line option each sets.
LATTICE_SCENE_KEYS = {"lattice": "lattice", "conventions": "convention", "omega": "omega", "h_ratios": "h_ratios",
                      "offset": "offset", "sigmas": "sigma", "realisations": "realisations", "noise_h": "noise_h",
                      "noise_lattice": "noise_lattice"}


def lattice_options(path: str) -> dict[str, str]:
    """The options a particle scene gives ``sphsym lattice`` (option name -> its text), read by the
    same reader as every scene and checked like the command line's own options afterwards.

    Its keys may sit at the top or in [particles]; a name is held to the rule of every scene's names."""
    data = read_toml(path)
    particles = data.get("particles", data)
    if not isinstance(particles, dict):
        raise InputError(f"scene {path}: [particles] must be a table of {', '.join(LATTICE_SCENE_KEYS)}")
    unknown = set(particles) - set(LATTICE_SCENE_KEYS) - {"name", "description"}
    if unknown:
        raise InputError(f"scene {path}: unknown keys {', '.join(sorted(unknown))}; "
                         f"accepted: {', '.join(LATTICE_SCENE_KEYS)}")
    for table in {id(data): data, id(particles): particles}.values():  # the rule of every scene's names
        if "name" in table:
            inputs.name(table["name"], f"scene {path}: name")
    out = {}
    for key, option in LATTICE_SCENE_KEYS.items():
        if key in particles:
            v = particles[key]
            if isinstance(v, bool) or not isinstance(v, (str, int, float, list)):
                raise InputError(f"scene {path}: {key} must be a string, number or list")
            out[option] = ",".join(map(str, v)) if isinstance(v, list) else str(v)
    return out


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

    @cached_property
    def axisymmetric(self) -> bool:
        """Whether h is independent of phi (a grid varies the parameters, never the form): for the plan and the cost."""
        return self.shape_at(self.grid[0]).is_axisymmetric

    @cached_property
    def figure_axis(self) -> str | None:
        """The parameter a scene's figure is drawn against: the first one given as a list."""
        return next((k for k in self.grid[0] if len({p[k] for p in self.grid}) > 1), None)

    @property
    def gamma_text(self) -> str:
        """Gamma as the scene's tables write it (``5/3``)."""
        return inputs.text(self.gamma)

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


#: The quantity families a scene may ask for (``dv`` with component ``x`` is the API's ``dvx``):
#: the API's registry, read here, not kept here.
SCENE_QUANTITIES: dict[str, Quantity] = {}
for _q in QUANTITIES.values():
    SCENE_QUANTITIES.setdefault(_q.family, _q)

#: Most points a scene's grid may have, and the range of a preset's axis ratios in a scene (far
#: beyond it the shape's SymPy forms grow without bound: omega = 1e200 took 39 s to plan).
MAX_GRID = 10_000
PRESET_RANGE = (Fraction(1, 10**6), Fraction(10**6))


def load(path: str) -> Scene:
    """Read and check a scene file (:func:`read_toml`, then :func:`load_data`)."""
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
    # The form of every key first: types, ranges, the grid's size, the tables read by their readers.
    unknown = set(data) - KEYS
    if unknown:
        raise InputError(f"scene {path}: unknown keys {', '.join(sorted(unknown))}; accepted: {', '.join(sorted(KEYS))}")
    given = data.get("profile", "monaghan-lattanzio")
    if isinstance(given, dict):  # a user's piecewise profile: [profile] name = ..., pieces = [[f, end], ...]
        if set(given) - {"name", "pieces"}:
            raise InputError(f"scene {path}: [profile] takes name and pieces")
    elif not (isinstance(given, str) and given in PROFILES):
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
    for name in params:  # checked before a message below echoes it
        inputs.name(name, f"scene {path}: parameter name", parameter=True)
    texts, count = {}, 1
    for name, values in params.items():
        values = values if isinstance(values, list) else [values]
        if not values or not all(isinstance(v, (str, int, float)) and not isinstance(v, bool) for v in values):
            raise InputError(f"scene {path}: parameter {name} must be a decimal string, a number or a list of them")
        texts[name] = [number_text(v, f"parameter {name}", path) for v in values]
        count *= len(values)
        if count > MAX_GRID:  # counted before anything is parsed or built
            raise InputError(f"scene {path}: the parameter grid has at least {count} points; accepted: at most "
                             f"{MAX_GRID}")
    description = data.get("description", "")
    if not isinstance(description, str):
        raise InputError(f"scene {path}: description must be a string")
    particles = read_particles(path, data.get("particles"), base)
    user_kernel = read_user_code(path, data.get("kernel"), base)

    # Then the model's parsers, in one place: a name becomes a file name, a CSV cell, a LaTeX heading and
    # a word of error lines, a description a CSV comment and a figure title (one printable line).
    scene_name = inputs.name(data.get("name", "scene"), f"scene {path}: name")
    profile = (from_pieces(inputs.name(given.get("name", "user-profile"), f"scene {path}: profile name"),
                           given.get("pieces", [])) if isinstance(given, dict) else PROFILES[given]())
    axes = {name: [inputs.exact(str(v), f"parameter {name}") for v in values] for name, values in texts.items()}
    for name, values in axes.items() if preset is not None else ():  # a preset's axis ratios: in range, > 0
        if name in SIGNED_PARAMETERS:
            continue
        far = [v for v in values if v > 0 and not PRESET_RANGE[0] <= v <= PRESET_RANGE[1]]
        if far:
            raise InputError(f"scene {path}: parameter {name} = {inputs.short(far[0])} of preset {preset}; "
                             f"accepted: {inputs.text(PRESET_RANGE[0])}..{inputs.text(PRESET_RANGE[1])} in a scene "
                             "(sphsym value takes any omega of the paper's family)")
        bad = [v for v in values if v <= 0]
        if bad:
            raise InputError(f"scene {path}: parameter {name} = {inputs.text(bad[0])} of preset {preset}; "
                             "accepted: numbers > 0 (axis ratios)")
    gamma = inputs.gamma_value(str(data.get("gamma", DEFAULT_GAMMA)))
    description = inputs.label(description, f"scene {path}: description", max_length=2000)
    conventions = tuple(parse(c) for c in convs)

    # Then the Scene, and what a run would otherwise find late, proved now, before any work.
    grid = tuple(dict(zip(axes, combo)) for combo in itertools.product(*axes.values())) or ({},)
    symbols = {n: sp.Symbol(n, real=True) for n in params} if expression is not None else {}
    scene = Scene(scene_name, profile, conventions, gamma, tuple(components), digits, preset, expression, grid,
                  symbols, tuple(dict.fromkeys(quantities)), outputs, description, tensor, particles, user_kernel)
    if "figure" in outputs and scene.figure_axis is None:
        raise InputError(f"scene {path}: outputs.figure needs a parameter given as a list (the figure's x axis)")
    if expression is not None:
        _check_positive(path, scene)  # parses h: a bad expression fails here
    if tensor is not None:
        scene.tensor_shape  # parse and check G now (symmetric, positive definite), before any work
    if particles is not None and user_kernel is None:  # a user's kernel is summed as it is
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
