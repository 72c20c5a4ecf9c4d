"""Exact parsing of user numbers: a string "0.7" means the decimal 0.7 exactly.

Floats are read through their shortest repr (0.7 -> "0.7"), so ``omega=0.7`` and
``omega="0.7"`` agree; ints, Fractions, Decimals and mpmath numbers are exact.
User input is never handed to ``eval`` or ``sympify``.
"""

from __future__ import annotations

import math
import re
from decimal import Decimal, InvalidOperation, localcontext
from fractions import Fraction
from numbers import Rational

import mpmath

from sphsym.errors import InputError

MIN_DIGITS, MAX_DIGITS = 1, 5000
_FRACTION = re.compile(r"^\s*([+-]?\d+)\s*/\s*(\d+)\s*$")


__all__ = ["InputError", "digits_value", "exact", "gamma_value", "positive", "short", "text"]


def exact(value: object, what: str) -> Fraction:
    """``value`` as an exact rational; strings may be decimals or p/q."""
    if isinstance(value, bool):
        raise InputError(f"{what} must be a number, not a bool")
    if isinstance(value, Fraction):
        return value
    if isinstance(value, Rational):
        return Fraction(int(value.numerator), int(value.denominator))
    if isinstance(value, float):
        if not math.isfinite(value):
            raise InputError(f"{what} = {value!r} is not finite; give a positive finite number")
        return Fraction(Decimal(repr(value)))
    if isinstance(value, Decimal):
        if not value.is_finite():
            raise InputError(f"{what} = {value} is not finite; give a positive finite number")
        return Fraction(value)
    if isinstance(value, mpmath.mpf):
        if not mpmath.isfinite(value):
            raise InputError(f"{what} = {value} is not finite; give a positive finite number")
        sign, man, exp, _ = value._mpf_  # man_exp drops the sign
        return (-1) ** sign * Fraction(int(man)) * (Fraction(2) ** int(exp))
    if isinstance(value, str):
        text = value.strip()
        match = _FRACTION.match(text)
        if match:
            num, den = int(match.group(1)), int(match.group(2))
            if den == 0:
                raise InputError(f"{what} = {value!r} divides by zero")
            return Fraction(num, den)
        try:
            dec = Decimal(text)
        except InvalidOperation:
            raise InputError(
                f"{what} = {value!r} is not a number; give a decimal such as 0.7 or 1e-3, or p/q"
            ) from None
        if not dec.is_finite():
            raise InputError(f"{what} = {value!r} is not finite; give a positive finite number")
        return Fraction(dec)
    raise InputError(
        f"{what} has type {type(value).__name__}; give a str, int, float, Fraction, Decimal or mpmath mpf"
    )


def positive(value: object, what: str) -> Fraction:
    x = exact(value, what)
    if x <= 0:
        raise InputError(f"{what} = {value} is not positive; give a number > 0")
    return x


def gamma_value(value: object) -> Fraction:
    x = exact(value, "gamma")
    if x <= 1:
        raise InputError(f"gamma = {value} must be > 1 (adiabatic index; the paper uses 5/3)")
    return x


def digits_value(value: object) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        try:
            value = int(str(value))
        except ValueError:
            raise InputError(f"digits = {value!r} is not an integer; give {MIN_DIGITS}..{MAX_DIGITS}") from None
    if not MIN_DIGITS <= value <= MAX_DIGITS:
        raise InputError(f"digits = {value} is out of range; give {MIN_DIGITS}..{MAX_DIGITS}")
    return value


def text(x: Fraction) -> str:
    """A short exact spelling of a rational: a terminating decimal where there is one."""
    if x.denominator == 1:
        return str(x.numerator)
    d = x.denominator
    while d % 2 == 0:
        d //= 2
    while d % 5 == 0:
        d //= 5
    if d == 1:
        with localcontext() as context:
            context.prec = len(str(x.denominator)) * 4 + len(str(x.numerator)) + 10
            return format(Decimal(x.numerator) / Decimal(x.denominator), "f")
    return f"{x.numerator}/{x.denominator}"


def short(x: Fraction, width: int = 24) -> str:
    """``text(x)`` when it is short, else x to 6 significant digits (for messages, not for values)."""
    exact_text = text(x) if x.denominator.bit_length() < 4000 else ""
    if exact_text and len(exact_text) <= width:
        return exact_text
    with localcontext() as context:
        context.prec = 6
        return format(Decimal(x.numerator) / Decimal(x.denominator), "E") + " (approx.)"
