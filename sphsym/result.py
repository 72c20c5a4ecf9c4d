"""Results handed to users: a decimal string, a bound on its error, the method.

Only digits the bound certifies are printed: the value is rounded to the requested
number of significant digits from an enclosure whose radius is far smaller, and
``error_bound`` bounds |printed value - true value| (enclosure radius plus the
rounding), rounded up.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from decimal import ROUND_CEILING, ROUND_HALF_EVEN, Decimal, localcontext
from fractions import Fraction

import mpmath

from .numerics import Estimate


@dataclass(frozen=True)
class Result:
    """One certified value.

    Attributes
    ----------
    value : str
        Decimal string, ``digits`` significant digits (``bound == "relative"``) or
        ``digits`` decimal places (``bound == "absolute"``, used at a zero).
    error_bound : str
        Upper bound on |value - true value|, two digits, rounded up.
    method : str
        What produced the enclosure.
    """

    quantity: str
    omega: str
    gamma: str
    convention: str
    digits: int
    value: str
    error_bound: str
    method: str
    bound: str = "relative"
    rigorous: bool = True

    def as_dict(self) -> dict:
        return asdict(self)

    def __float__(self) -> float:
        return float(self.value)


def _fraction(x: mpmath.mpf) -> Fraction:
    sign, man, exp, _ = mpmath.mpf(x)._mpf_  # man_exp drops the sign
    if not man:
        return Fraction(0)
    return (-1) ** sign * Fraction(int(man)) * Fraction(2) ** int(exp)


def _round_up(x: Fraction, digits: int = 2) -> str:
    if x == 0:
        return "0"
    with localcontext() as context:
        context.prec = digits
        context.rounding = ROUND_CEILING
        d = Decimal(x.numerator) / Decimal(x.denominator)
        return f"{+d:.{digits - 1}E}"


def certified_decimal(estimate: Estimate, digits: int) -> tuple[str, str]:
    """(value, error_bound) strings from an estimate whose radius is small enough."""
    mid = _fraction(estimate.mid)
    rad = _fraction(estimate.radius)
    if estimate.relative and mid != 0 and rad > 0:
        # Never print a digit the bound does not certify: keep |rad| below half a unit
        # in the last printed place.
        allowed = int(mpmath.floor(mpmath.log10(abs(estimate.mid) / (2 * estimate.radius)))) + 1
        digits = max(1, min(digits, allowed))
    with localcontext() as context:
        context.prec = digits + 40
        exact_mid = Decimal(mid.numerator) / Decimal(mid.denominator)
        context.rounding = ROUND_HALF_EVEN
        if estimate.relative:
            context.prec = digits
            printed = +exact_mid
            if printed != 0:  # keep trailing zeros: exactly `digits` significant digits
                context.prec = digits + 40
                printed = printed.quantize(Decimal(1).scaleb(printed.adjusted() - digits + 1))
        else:
            printed = exact_mid.quantize(Decimal(1).scaleb(-digits))
    error = rad + abs(Fraction(printed) - mid)
    return _plain(printed, digits), _round_up(error)


def _plain(d: Decimal, digits: int) -> str:
    """Fixed notation when it is short, scientific otherwise; keeps trailing zeros."""
    exponent = d.adjusted()
    if -6 <= exponent < digits:
        return format(d, "f")
    return format(d, "E")
