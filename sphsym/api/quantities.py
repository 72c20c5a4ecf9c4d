"""The registry of quantities: what each one is, what it needs, and how it is evaluated.

Each :class:`Quantity` says whether it takes omega, gamma and a convention and which
methods apply; ``value``, ``values``, ``roots``, ``table``, the benchmark and the
command line's choices read :data:`QUANTITIES`, so adding a quantity is one entry.
An option that does not apply to a quantity is an error that names what does.

``dvx`` and ``dvz`` are dv_x/dt and dv_z/dt of Eqs. 20 and 21 with C = 1: the
(gamma - 1) C^l prefactor times the integral of x^l dw/dx^k, k = l.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from fractions import Fraction

from flint import ctx

from sphsym.api.engine import Point
from sphsym.errors import InputError, Unsupported
from sphsym.evaluation.backends import compile_expr
from sphsym.evaluation.estimate import Estimate, from_arb
from sphsym.evaluation.methods import METHODS
from sphsym.model.conventions import Convention
from sphsym.model.setting import Setting
from sphsym.model.shape import AXES
from sphsym.symbolic.store import Derivation, derive, trusted
from sphsym.symbolic.twobody import VARIANTS, coefficient


@dataclass(frozen=True)
class Request:
    """One evaluation, with every option already parsed and checked against the quantity.

    ``setting`` is the kernel (profile, shape, convention, gamma); ``point`` the values
    of its shape's parameters (``{"omega": w}`` for the paper's family, empty for a fixed
    shape and for Eq. 32, which depends on the profile only).
    """

    setting: Setting
    point: tuple[tuple[str, Fraction], ...]
    digits: int
    method: str

    @property
    def convention(self) -> Convention:
        return self.setting.convention

    @property
    def gamma(self) -> Fraction:
        return self.setting.gamma

    @property
    def omega(self) -> Fraction | None:
        return dict(self.point).get("omega")

    def at(self) -> Point:
        return Point(self.setting, dict(self.point), self.digits, method=self.method)


@dataclass(frozen=True)
class Quantity:
    """A quantity the paper's analysis defines.

    ``family`` and ``component`` are how a scene names it (``dv`` with component ``x``
    is ``dvx``); ``axis`` is (k, l) of int x^l dw/dx^k for the integral quantities, else
    None.  ``vectorised`` quantities have a double-precision array path (``values``).
    """

    name: str
    description: str
    compute: Callable[[Point], Estimate]
    family: str
    component: str | None = None
    needs_omega: bool = True
    uses_gamma: bool = False
    uses_convention: bool = True
    methods: tuple[str, ...] = ("auto",)
    axis: tuple[int, int] | None = None
    vectorised: bool = False
    per_point: bool = True
    axisymmetric_only: bool = False

    def evaluate(self, req: Request) -> Estimate:
        """The quantity for one request (a Point of its own: nothing shared with other requests)."""
        return self.compute(req.at())


def integral(name: str, conv: Convention, setting: Setting | None = None) -> Derivation:
    """The derivation behind an integral quantity (dvx, dvz) under ``conv`` for the paper's family
    in omega (of ``setting``'s profile, default the Monaghan & Lattanzio spline)."""
    q = quantity(name)
    if q.axis is None:
        raise Unsupported(f"{name} is not an integral quantity; these are: {', '.join(integral_names())}")
    if setting is not None and setting.family is None:
        raise Unsupported(f"{name}: closed forms in omega are derived for a family in omega; "
                          f"{setting.shape_name} is a fixed shape")
    # trusted: what this feeds (roots, limits, arrays, the stored program) has no check of its own
    # at its precision, so a derivation read from disk is made again first (store.trusted).
    return trusted(derive(*q.axis, conv, None, None if setting is None else setting.profile))


def _dv(k: int) -> Callable[[Point], Estimate]:
    return lambda at: at.dv(k)


def _scaling(k: int) -> Callable[[Point], Estimate]:
    return lambda at: at.S(k)


def _zeroth(k: int) -> Callable[[Point], Estimate]:
    return lambda at: at.gradient_integral(k)


def _first(k: int, l: int) -> Callable[[Point], Estimate]:
    return lambda at: at.first(k, l)


def _pair_term(variant: str) -> Callable[[Point], Estimate]:
    def evaluate(at: Point) -> Estimate:
        c = coefficient(variant, at.setting.profile).value
        if c.is_Rational:
            return Estimate(Fraction(int(c.p), int(c.q)), Fraction(0), "exact rational (SymPy)", True, "exact")
        # A profile with transcendental moments (the truncated Gaussian): the closed form in arb.

        with ctx.workdps(at.digits + 20):
            return from_arb(compile_expr(c, (), "arb")(), "closed form (SymPy), arb")

    return evaluate


_INTEGRAL_METHODS = tuple(METHODS)
_ENTRIES = (
    *(Quantity(f"dv{a}", f"dv_{a}/dt with C_{a} = 1 (Eqs. 20-21): -(gamma-1) when the momentum equation holds",
               _dv(k), "dv", a, uses_gamma=True, methods=_INTEGRAL_METHODS, axis=(k, k), vectorised=(a != "y"))
      for k, a in enumerate(AXES)),
    *(Quantity(f"S{a}{a}", f"naive scaling S^{a}{a} = dv_{a}|sphere / dv_{a} (Eq. 22), same profile and convention",
               _scaling(k), "S", a) for k, a in enumerate(AXES)),
    Quantity("Ez", "noise E_z relative to a sphere (Eq. 29) from the per-volume I_z of Eq. 25",
             Point.Ez, "Ez", "z", axisymmetric_only=True),
    Quantity("Ezcorr", "corrected noise |S_zz| E_z (Eq. 28), a magnitude", Point.Ezcorr, "Ezcorr",
             "z", axisymmetric_only=True),
    Quantity("normalisation", "N = int W d^3x: 1 for a normalised kernel", Point.normalisation, "normalisation",
             None, needs_omega=True),
    *(Quantity(f"zeroth.{a}", f"int dW/dx^{a} d^3x: 0 for a zeroth-order consistent gradient", _zeroth(k), "zeroth", a)
      for k, a in enumerate(AXES)),
    *(Quantity(f"first.{a}{b}", f"F^{a}{b} = int x^{a} dW/dx^{b} d^3x: -delta for a first-order consistent gradient",
               _first(l, k), "first", f"{a}{b}") for k, a in enumerate(AXES) for l, b in enumerate(AXES)),
    *(Quantity(f"eq32.{v}", f"Eq. 32 coefficient K of (gamma-1) u G_k/h_0^2 under the reading {v}", _pair_term(v),
               "eq32", v, needs_omega=False, uses_convention=False, per_point=False) for v in VARIANTS),
)
QUANTITIES: dict[str, Quantity] = {q.name: q for q in _ENTRIES}
#: Quantities by (family, component), as scenes name them.
BY_FAMILY: dict[tuple[str, str | None], Quantity] = {(q.family, q.component): q for q in _ENTRIES}
QUANTITY_FAMILIES: tuple[str, ...] = tuple(dict.fromkeys(q.family for q in _ENTRIES))


def quantity(name: object) -> Quantity:
    if not isinstance(name, str):
        raise InputError(f"quantity must be a name (str), not {type(name).__name__}; accepted: {', '.join(QUANTITIES)}")
    try:
        return QUANTITIES[name]
    except KeyError:
        raise InputError(f"unknown quantity {name!r}; accepted: {', '.join(QUANTITIES)}") from None


def integral_names() -> list[str]:
    return [n for n, q in QUANTITIES.items() if q.axis is not None]


__all__ = ["BY_FAMILY", "QUANTITY_FAMILIES", "QUANTITIES", "Quantity", "Request", "integral", "integral_names", "quantity"]
