"""The setting: the one object every command, scene, table, particle sum and report section takes.

A :class:`Setting` is the kernel a user asks about -- its radial profile, its shape
h(theta, phi), the convention of the gradient and gamma -- as a frozen, hashable value
of exact parts, so that it is at once what users name, what functions take and what
caches are keyed by.

The shape is always a :class:`~sphsym.model.shape.Shape`, whose free parameters, if any,
are given per evaluation point. A name (a family of :data:`FAMILIES` or a preset of
``sphsym.SHAPES``) is parsed once, at the door (:func:`shape_of`); the family's Shape is
built once per process (the paper's ellipsoid costs one trigsimp). Whether a setting's
shape *is* a family in omega -- where the closed forms in omega, the lean certified path
and the derivation cache's by-name key apply -- is :attr:`Setting.family`, decided by
equality with the family's own Shape, so a user who builds the same ellipsoid gets the
same answers by the same route.

Examples
--------
>>> s = make_setting(profile="wendland-c2", convention="consistent")
>>> s.profile.name, s.shape.name, s.family, s.convention.name, s.gamma
('wendland-c2', 'paper-ellipsoid', 'paper-ellipsoid', 'consistent', Fraction(5, 3))
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace
from fractions import Fraction
from functools import lru_cache
from typing import TYPE_CHECKING

from sphsym.errors import InputError
from sphsym.model import inputs
from sphsym.model.conventions import Convention
from sphsym.model.conventions import parse as parse_convention

if TYPE_CHECKING:
    from sphsym.model.shape import Shape  # for the annotations only: no import at run time

#: Defaults of every command and function: the paper's own setting (Eq. 8 profile, the
#: ellipsoid of Eqs. 13-15, the paper's reading of the gradient, gamma = 5/3).
DEFAULT_PROFILE = "monaghan-lattanzio"
DEFAULT_SHAPE = "paper-ellipsoid"
DEFAULT_CONVENTION = "paper"
DEFAULT_GAMMA = Fraction(5, 3)


@lru_cache(maxsize=1)
def _paper_family():
    """Built once: Shape is immutable, and building it (SymPy) cost a fifth of a value."""
    from sphsym.model.shape import paper_ellipsoid  # lazy: shape imports SymPy (1.5 s, -X importtime)

    return paper_ellipsoid()


#: One-parameter shape families named by a string (their parameter is ``omega``).
FAMILIES: dict[str, Callable] = {"paper-ellipsoid": _paper_family}


@dataclass(frozen=True)
class Setting:
    """Profile x shape x convention x gamma.

    Attributes
    ----------
    profile : KernelProfile
        The radial profile f(q) (:data:`sphsym.model.profile.PROFILES` or a user's pieces).
    shape : Shape
        h(theta, phi); a name (:func:`shape_of`) is parsed to its Shape at the door.
    convention : Convention
        How the gradient is taken (:mod:`sphsym.model.conventions`).
    gamma : Fraction
        The adiabatic index (> 1), exact.
    """

    profile: object  # KernelProfile (kept untyped here: the model imports no SymPy until needed)
    shape: Shape
    convention: Convention
    gamma: Fraction = DEFAULT_GAMMA

    def __post_init__(self) -> None:
        from sphsym.model.shape import Shape  # lazy: shape imports SymPy; the command line's first value builds none

        if not isinstance(self.shape, Shape):  # a name belongs to shape_of, at the door; never stored
            raise InputError(f"Setting.shape must be a Shape, not {type(self.shape).__name__}; "
                             "use make_setting(shape=NAME) or sphsym.model.setting.shape_of(NAME)")

    @property
    def family(self) -> str | None:
        """The name of the family of :data:`FAMILIES` this shape is (a family in omega: the
        closed forms in omega apply), or None for any other shape."""
        name = self.shape.name
        return name if name in FAMILIES and self.shape == FAMILIES[name]() else None

    @property
    def shape_name(self) -> str:
        return self.shape.name

    @property
    def parameters(self) -> tuple[str, ...]:
        """The shape's free parameters, given per evaluation point (omega for a family)."""
        return tuple(sorted(s.name for s in self.shape.params))

    def with_convention(self, convention: str | Convention) -> Setting:
        return replace(self, convention=parse_convention(convention))

    def describe(self) -> str:
        """One line for a table's metadata or a report."""
        return (f"profile {self.profile.name}, shape {self.shape_name}, convention {self.convention.name}, "
                f"gamma {inputs.text(self.gamma)}")


def profile_of(profile: object):
    """A profile by name (:data:`~sphsym.model.profile.PROFILES`) or a KernelProfile as it is."""
    from sphsym.model.profile import PROFILES, KernelProfile  # lazy: profile imports SymPy (1.5 s)

    if profile is None:
        profile = DEFAULT_PROFILE
    if isinstance(profile, KernelProfile):
        return profile
    if isinstance(profile, str) and profile in PROFILES:
        return PROFILES[profile]()
    raise InputError(f"unknown profile {inputs.short_input(profile)}; accepted: {', '.join(PROFILES)}, or a "
                     "KernelProfile (sphsym.model.profile.from_pieces)")


def shape_of(shape: object, parameters: dict | None = None) -> Shape:
    """The Shape of a family name of :data:`FAMILIES` (None: the default family), of a shape
    preset of ``sphsym.SHAPES`` (its parameters in ``parameters``, exact), or a Shape as it is."""
    from sphsym.model.shape import SHAPES, Shape  # lazy: shape imports SymPy (1.5 s)

    if shape is None:
        shape = DEFAULT_SHAPE
    if isinstance(shape, Shape):
        return shape
    if isinstance(shape, str) and shape in FAMILIES:
        return FAMILIES[shape]()
    if isinstance(shape, str) and shape in SHAPES:
        import sympy as sp  # lazy: 1.5 s (-X importtime), only for a preset's parameters

        preset, given = SHAPES[shape], dict(parameters or {})
        if set(given) != set(preset.parameters):
            raise InputError(f"shape preset {shape} takes parameters {', '.join(preset.parameters) or 'none'}; given "
                             f"{', '.join(sorted(given)) or 'none'}")
        exact = {k: inputs.exact(v, f"parameter {k}") for k, v in given.items()}  # a float: its binary value
        return preset.build({k: sp.Rational(v.numerator, v.denominator) for k, v in exact.items()})
    raise InputError(f"unknown shape {inputs.short_input(shape)}; accepted: {', '.join(FAMILIES)} (a family in "
                     "omega), a preset of sphsym.SHAPES, a Shape (sphsym.model.shape), or a scene file (--scene) "
                     "for expressions and tensors")


def make_setting(*, profile: object = None, shape: object = None, convention: str | Convention | None = None,
                 gamma: object = None) -> Setting:
    """A Setting from names or objects; every part is checked and a bad one named with what is accepted."""
    return Setting(profile_of(profile), shape_of(shape),
                   parse_convention(DEFAULT_CONVENTION if convention is None else convention),
                   inputs.gamma_value(DEFAULT_GAMMA if gamma is None else gamma))


__all__ = ["DEFAULT_CONVENTION", "DEFAULT_GAMMA", "DEFAULT_PROFILE", "DEFAULT_SHAPE", "FAMILIES", "Setting",
           "make_setting", "profile_of", "shape_of"]
