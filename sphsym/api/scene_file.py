"""A scene file's parts, read and checked at the door: the TOML itself, [kernel], [particles], [outputs].

Nothing here computes: each reader turns plain TOML data into a checked value or one InputError
naming the key (:mod:`sphsym.api.scene` assembles them into a Scene).  The older particle-scene
format of ``sphsym lattice --scene`` is read here too (:func:`lattice_options`), so a scene file
has one reader.
"""

from __future__ import annotations

import os
import re
import stat
import tomllib
from dataclasses import dataclass
from pathlib import Path

from sphsym.api.lattices import LATTICES
from sphsym.api.particles import read_positions
from sphsym.errors import InputError
from sphsym.model import inputs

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
