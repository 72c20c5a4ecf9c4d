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
from functools import lru_cache

from flint import ctx

from sphsym.api.fast import GUARD_DIGITS
from sphsym.derivation.noise import noise_expression
from sphsym.derivation.store import Derivation, derive
from sphsym.derivation.twobody import VARIANTS, coefficient
from sphsym.errors import InputError, Unsupported
from sphsym.evaluation.closed import compiled
from sphsym.evaluation.estimate import Estimate, from_arb, to_arb
from sphsym.evaluation.methods import METHODS, method
from sphsym.evaluation.precision import certify
from sphsym.model import inputs
from sphsym.model.conventions import Convention
from sphsym.model.symbols import omega as _omega


@dataclass(frozen=True)
class Request:
    """One evaluation, with every option already parsed and checked against the quantity."""

    omega: Fraction | None
    gamma: Fraction | None
    digits: int
    convention: Convention | None
    method: str


@dataclass(frozen=True)
class Quantity:
    """A quantity the paper's analysis defines.

    ``axis`` is (k, l) of int x^l dw/dx^k for the integral quantities, else None.
    ``vectorised`` quantities have a double-precision array path (``values``).
    """

    name: str
    description: str
    evaluate: Callable[[Request], Estimate]
    needs_omega: bool = True
    uses_gamma: bool = False
    uses_convention: bool = True
    methods: tuple[str, ...] = ("auto",)
    axis: tuple[int, int] | None = None
    vectorised: bool = False


def integral(name: str, conv: Convention) -> Derivation:
    """The derivation behind an integral quantity (dvx, dvz) under ``conv``."""
    q = quantity(name)
    if q.axis is None:
        raise Unsupported(f"{name} is not an integral quantity; these are: {', '.join(integral_names())}")
    return derive(*q.axis, conv)


def _integral(k: int, l: int) -> Callable[[Request], Estimate]:
    def evaluate(req: Request) -> Estimate:
        d = derive(k, l, req.convention)
        return method(req.method)(d, req.omega, req.digits + GUARD_DIGITS).scaled(req.gamma - 1)

    return evaluate


def _reciprocal_integral(k: int, l: int, label: str) -> Callable[[Request], Estimate]:
    """S = dv|_1 / dv|_omega = -1 / F(omega), F the integral without gamma - 1 (F(1) = -1)."""

    def evaluate(req: Request) -> Estimate:
        base = METHODS["auto"](derive(k, l, req.convention), req.omega, req.digits + 4)
        if abs(base.mid) <= base.radius:
            raise Unsupported(f"{label} is singular at omega = {inputs.short(req.omega)} (dv = 0 there); give another omega")
        return base.reciprocal("closed form, arb; reciprocal").scaled(Fraction(-1))

    return evaluate


@lru_cache(maxsize=16)
def _noise_function(conv: Convention) -> Callable:
    return compiled(noise_expression(conv), (_omega,), "arb")


def _noise(req: Request) -> Estimate:
    f = _noise_function(req.convention)
    w = req.omega

    def at(prec: int):
        with ctx.workprec(prec):
            return f(to_arb(w))

    ball, status = certify(at, digits=req.digits + 2, what=f"E_z at omega = {inputs.short(w)}")
    return from_arb(ball, "closed form (SymPy integral of I_z^2), arb", status=status)


def _noise_corrected(req: Request) -> Estimate:
    s = _reciprocal_integral(2, 2, "Ezcorr")(Request(req.omega, None, req.digits + 2, req.convention, "auto"))
    return s.absolute().times(_noise(req), "closed forms, arb: |S_zz| E_z")


def _pair_term(variant: str) -> Callable[[Request], Estimate]:
    def evaluate(req: Request) -> Estimate:
        c = coefficient(variant).value
        return Estimate(Fraction(int(c.p), int(c.q)), Fraction(0), "exact rational (SymPy)", True, "exact")

    return evaluate


_INTEGRAL_METHODS = tuple(METHODS)
_ENTRIES = (
    Quantity("dvx", "dv_x/dt with C_x = 1 (Eq. 20)", _integral(0, 0), uses_gamma=True,
             methods=_INTEGRAL_METHODS, axis=(0, 0), vectorised=True),
    Quantity("dvz", "dv_z/dt with C_z = 1 (Eq. 21)", _integral(2, 2), uses_gamma=True,
             methods=_INTEGRAL_METHODS, axis=(2, 2), vectorised=True),
    Quantity("Sxx", "naive scaling S^xx = dv_x|_1 / dv_x|_omega (Eq. 22)", _reciprocal_integral(0, 0, "Sxx")),
    Quantity("Szz", "naive scaling S^zz = dv_z|_1 / dv_z|_omega (Eq. 22)", _reciprocal_integral(2, 2, "Szz")),
    Quantity("Ez", "noise E_z,omega relative to a sphere (Eq. 29)", _noise),
    Quantity("Ezcorr", "corrected noise |S_zz| E_z (Eq. 28), a magnitude", _noise_corrected),
    *(Quantity(f"eq32.{v}", f"Eq. 32 coefficient K under the reading {v}", _pair_term(v), needs_omega=False,
               uses_convention=False) for v in VARIANTS),
)
QUANTITIES: dict[str, Quantity] = {q.name: q for q in _ENTRIES}


def quantity(name: object) -> Quantity:
    if not isinstance(name, str):
        raise InputError(f"quantity must be a name (str), not {type(name).__name__}; accepted: {', '.join(QUANTITIES)}")
    try:
        return QUANTITIES[name]
    except KeyError:
        raise InputError(f"unknown quantity {name!r}; accepted: {', '.join(QUANTITIES)}") from None


def integral_names() -> list[str]:
    return [n for n, q in QUANTITIES.items() if q.axis is not None]


__all__ = ["QUANTITIES", "Quantity", "Request", "integral", "integral_names", "quantity"]
