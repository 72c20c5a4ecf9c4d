"""The paper's quantities, derived under a convention, and certified values of them.

``dvx`` and ``dvz`` are dv_x/dt and dv_z/dt of Eqs. 20 and 21 with C = 1: the
(gamma - 1) C^l prefactor times the integral of x^l dw/dx^k, k = l.
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction
from functools import lru_cache

import mpmath
import sympy as sp

from . import inputs
from .closedform import ClosedForm, ElementaryForm, NoClosedForm, NoElementaryForm, elementary_form, reduce
from .conventions import Convention, ConventionError, accepted_names, parse
from .integrand import Integrand
from .numerics import (
    DoubleEstimate,
    Estimate,
    NotCertified,
    closed_form_arb,
    closed_form_arb_absolute,
    closed_form_double,
    closed_form_mpmath,
    quad_arb,
    quad_mpmath,
)
from .profile import KernelProfile, monaghan_lattanzio
from .result import Result, certified_decimal
from .shape import Shape, omega, paper_ellipsoid


@dataclass(frozen=True)
class Quantity:
    name: str
    description: str
    k: int
    l: int


QUANTITIES: dict[str, Quantity] = {
    "dvx": Quantity("dvx", "dv_x/dt with C_x = 1 (Eq. 20)", 0, 0),
    "dvz": Quantity("dvz", "dv_z/dt with C_z = 1 (Eq. 21)", 2, 2),
}
#: Derived from dvx/dvz or from Section 4; independent of gamma.
DERIVED = {
    "Sxx": "naive scaling S^xx = dv_x|_1 / dv_x|_omega (Eq. 22)",
    "Szz": "naive scaling S^zz = dv_z|_1 / dv_z|_omega (Eq. 22)",
    "Ez": "noise E_z,omega relative to a sphere (Eq. 29)",
    "Ezcorr": "corrected noise |S_zz| E_z (Eq. 28), a magnitude",
}


def eq32_names() -> list[str]:
    from .twobody import VARIANTS

    return [f"eq32.{v}" for v in VARIANTS]


def all_names() -> list[str]:
    return [*QUANTITIES, *DERIVED, *eq32_names()]


def quantity(name: str) -> Quantity:
    try:
        return QUANTITIES[name]
    except KeyError:
        raise inputs.InputError(
            f"unknown quantity {name!r}; accepted: {', '.join(all_names())}"
        ) from None


def resolve_convention(name: str | Convention) -> Convention:
    try:
        return parse(name)
    except ConventionError as err:
        raise inputs.InputError(str(err)) from None


@dataclass(frozen=True)
class Derivation:
    """The u-integrand (without gamma - 1), its closed form and the form A + B L(s) of it."""

    quantity: Quantity
    convention: Convention
    integrand: sp.Expr
    closed_form: ClosedForm | None
    elementary: ElementaryForm | None = None


@lru_cache(maxsize=64)
def derive(name: str, conv: Convention, shape: Shape | None = None,
           profile: KernelProfile | None = None) -> Derivation:
    from .cache import cached

    q = quantity(name)
    shape = shape or paper_ellipsoid()
    profile = profile or monaghan_lattanzio()

    def build() -> tuple:
        integrand = Integrand(shape, conv, profile).in_u(q.k, q.l)
        try:
            cf = reduce(integrand, omega)
        except NoClosedForm:
            return integrand, None, None
        try:
            ef = elementary_form(cf)
        except NoElementaryForm:
            ef = None
        return integrand, cf, ef

    integrand, cf, ef = cached("derive", (name, conv.code, shape.h, profile.pieces), build)
    return Derivation(q, conv, integrand, cf, ef)


METHODS = ("auto", "closed-arb", "closed-arb-2f1", "closed-mpmath", "closed-mpmath-2f1", "quad-arb",
           "quad-mpmath", "quad-mpmath-gl")


def estimate(name: str, omega_value: Fraction, conv: Convention, digits: int, *,
             method: str = "auto") -> Estimate:
    """The integral (without the gamma - 1 factor) by ``method``.

    ``auto`` is the certified closed form in arb (A + B L(s) where it exists, else
    2F1), falling back to ``acb.integral``.  Others: ``closed-arb``,
    ``closed-arb-2f1`` (the 2F1 form even where A + B L exists), ``closed-mpmath``,
    ``closed-mpmath-2f1``, ``quad-arb``, ``quad-mpmath`` (tanh-sinh) and
    ``quad-mpmath-gl`` (Gauss-Legendre).
    """
    d = derive(name, conv)
    if method in ("auto", "closed-arb") and d.closed_form is not None:
        return closed_form_arb(d.closed_form, omega_value, digits, elementary=d.elementary)
    if method == "closed-arb-2f1" and d.closed_form is not None:
        return closed_form_arb(d.closed_form, omega_value, digits)
    if method == "closed-mpmath" and d.closed_form is not None:
        return closed_form_mpmath(d.closed_form, omega_value, digits, elementary=d.elementary)
    if method == "closed-mpmath-2f1" and d.closed_form is not None:
        return closed_form_mpmath(d.closed_form, omega_value, digits)
    if method in ("auto", "quad-arb"):
        return quad_arb(d.integrand, omega, omega_value, digits)
    if method == "quad-mpmath":
        return quad_mpmath(d.integrand, omega, omega_value, digits)
    if method == "quad-mpmath-gl":
        return quad_mpmath(d.integrand, omega, omega_value, digits, method="gauss-legendre")
    raise inputs.InputError(
        f"unknown method {method!r}; accepted: {', '.join(METHODS)}"
    )


def scale(est: Estimate, factor: Fraction) -> Estimate:
    """est * factor, with the rounding of the product added to the bound."""
    f = mpmath.mpf(factor.numerator) / factor.denominator
    mid = est.mid * f
    ulp = mpmath.mpf(2) ** (2 - mpmath.mp.prec)
    radius = (est.radius * abs(f) + abs(mid) * ulp) * (1 + ulp)
    return Estimate(mid, radius, est.method, est.rigorous, est.relative)


def value(quantity_name: str, omega: object = None, *, gamma: object = Fraction(5, 3),
          digits: int = 30, convention: str | Convention = "paper", method: str = "auto") -> Result:
    """A certified value of ``quantity_name`` at ``omega``.

    Parameters
    ----------
    quantity_name : {"dvx", "dvz", "Sxx", "Szz", "Ez", "Ezcorr", "eq32.VARIANT"}
        ``eq32.VARIANT`` is the first-order coefficient of Eq. 32 under a reading
        (see :mod:`sphsym.twobody`); it needs no omega.
    omega : str, int, float, Fraction, Decimal or mpmath.mpf
        The axis ratio; the string "0.7" is the decimal 0.7 exactly.
    gamma : same types, > 1
        Adiabatic index; default exactly 5/3.
    digits : int
        Significant digits to print (an absolute bound of 10**-digits at a zero).
    convention : str
        ``paper``, ``consistent`` or ``JACOBIAN-NORMALISATION-GRADIENT``.
    method : str
        ``auto`` (certified: arb closed form, else ``acb.integral``) or one of the
        methods of :func:`estimate`; the mpmath ones carry mpmath's own error
        estimate (``rigorous=False``), not a bound.

    Examples
    --------
    >>> r = value("dvz", "1")
    >>> r.value, r.method
    ('-0.666666666666666666666666666667', 'closed form (atan), arb')
    """
    conv = resolve_convention(convention)
    if quantity_name in DERIVED or quantity_name.startswith("eq32."):
        return _derived_value(quantity_name, omega, gamma, digits, conv)
    q = quantity(quantity_name)
    w = inputs.positive(omega, "omega")
    g = inputs.gamma_value(gamma)
    digits = inputs.digits_value(digits)
    factor = g - 1
    d = derive(q.name, conv)
    with mpmath.workdps(digits + 20):
        try:
            est = estimate(q.name, w, conv, digits + 2, method=method)
        except NotCertified:
            if d.closed_form is None or method not in ("auto", "closed-arb"):
                raise
            est = closed_form_arb_absolute(d.closed_form, w, digits + 2, elementary=d.elementary)
        est = scale(est, factor)
        text, bound = certified_decimal(est, digits)
    return Result(
        quantity=q.name, omega=inputs.text(w), gamma=inputs.text(g), convention=conv.name,
        digits=digits, value=text, error_bound=bound, method=est.method,
        bound="relative" if est.relative else "absolute", rigorous=est.rigorous,
    )


def values(quantity_name: str, omega: object, *, gamma: object = Fraction(5, 3),
           convention: str | Convention = "paper", extended: bool = True) -> DoubleEstimate:
    """dvx or dvz at every omega of an array, in double precision, with error estimates.

    The fast path for sweeps: A + B L(s) in numpy (about 10^7 values per second on
    one core).  ``error`` is an a-priori rounding estimate, not an enclosure.
    ``condition`` says how much the final sum A + B L cancels.  Entries with a
    condition above 2 are recomputed in ``np.longdouble`` (``extended=False`` skips
    that: about twice as fast, but the error then grows with the condition), which
    keeps them within a few ulp up to a condition of about 1000; closer to a sign
    change the error is absolute (about 1e-19 times the size of the terms).  Use
    :func:`value` for certified digits.

    Examples
    --------
    >>> r = values("dvz", [0.5, 1.0, 2.0])
    >>> [round(float(v), 6) for v in r.value]
    [-1.752424, -0.666667, 0.968176]
    """
    import numpy as np

    q = quantity(quantity_name)
    conv = resolve_convention(convention)
    g = inputs.gamma_value(gamma)
    try:
        w = np.asarray(omega, dtype=float)
    except (TypeError, ValueError):
        raise inputs.InputError("omega must be an array of numbers > 0") from None
    if w.size and not (np.all(np.isfinite(w)) and np.all(w > 0)):
        raise inputs.InputError("omega must be finite and > 0 everywhere; got a value outside (0, inf)")
    if w.size and (w.min() < 1e-100 or w.max() > 1e100):
        raise inputs.InputError("the double-precision path accepts 1e-100 <= omega <= 1e100; use value() beyond")
    d = derive(q.name, conv)
    if d.elementary is None:
        raise inputs.InputError(f"no double-precision path under {conv.name} (no A + B L form); use value()")
    est = closed_form_double(d.elementary, w, extended=extended)
    p, q = (g - 1).numerator, (g - 1).denominator
    factor = p / q
    if p & (p - 1) == 0 and abs(p) < 2**52:  # p a power of two: value * p is exact, / q rounds once
        scaled = est.value * float(p) / float(q)
        roundings = 1
    else:  # the rounding of gamma - 1 and of the product
        scaled = est.value * factor
        roundings = 2
    error = est.error * abs(factor) + roundings * 2.0**-53 * np.abs(scaled)
    return DoubleEstimate(w, scaled, error, est.method, est.condition, est.rigorous)


def _derived_value(name: str, omega_in: object, gamma: object, digits: int, conv: Convention) -> Result:
    """Sxx, Szz, Ez, Ezcorr (certified by arb) and the Eq. 32 coefficients (exact rationals)."""
    from flint import arb, ctx

    from .backends import compile_expr, to_arb
    from .numerics import _from_arb

    digits = inputs.digits_value(digits)
    g = inputs.gamma_value(gamma)
    if name.startswith("eq32."):
        from .twobody import VARIANTS, coefficient

        variant = name[5:]
        if variant not in VARIANTS:
            raise inputs.InputError(f"unknown quantity {name!r}; accepted: {', '.join(all_names())}")
        c = coefficient(variant)
        with mpmath.workdps(digits + 20):
            est = Estimate(mpmath.mpf(c.value.p) / c.value.q, mpmath.mpf(0), "exact rational (SymPy)", True)
            text, bound = certified_decimal(est, digits)
        return Result(quantity=name, omega="-", gamma=inputs.text(g), convention=variant, digits=digits,
                      value=text, error_bound=bound, method=est.method)
    if omega_in is None:
        raise inputs.InputError(f"{name} needs omega; give --omega W with W > 0")
    w = inputs.positive(omega_in, "omega")
    with mpmath.workdps(digits + 20):
        if name in ("Sxx", "Szz", "Ezcorr"):
            base = estimate("dvx" if name == "Sxx" else "dvz", w, conv, digits + 4)
            # S = dv|_1 / dv|_omega = -1 / F(omega), F the integral without (gamma - 1).
            if abs(base.mid) <= base.radius:
                raise inputs.InputError(f"{name} is singular at omega = {omega_in} (dv = 0 there)")
            mid = -1 / base.mid
            rad = base.radius / (abs(base.mid) * (abs(base.mid) - base.radius))
            est = Estimate(mid, rad * (1 + mpmath.mpf(2) ** -50), "closed form, arb; reciprocal", True)
        if name in ("Ez", "Ezcorr"):
            from .noise import noise_expression

            f = compile_expr(noise_expression(conv), (sp.Symbol("omega", positive=True),), "arb")
            with ctx.workdps(digits + 30):
                e = f(to_arb(w))
            ez = _from_arb(e, "closed form (SymPy integral of I_z^2), arb")
            if name == "Ez":
                est = ez
            else:
                mid = abs(est.mid) * ez.mid
                rad = abs(est.mid) * ez.radius + ez.mid * est.radius + est.radius * ez.radius
                est = Estimate(mid, rad, "closed forms, arb: |S_zz| E_z", True)
        text, bound = certified_decimal(est, digits)
    del arb
    return Result(quantity=name, omega=inputs.text(w), gamma=inputs.text(g), convention=conv.name,
                  digits=digits, value=text, error_bound=bound, method=est.method)


__all__ = ["QUANTITIES", "Derivation", "Quantity", "accepted_names", "derive", "estimate", "value", "values"]
