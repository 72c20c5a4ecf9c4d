"""Exact parsing of user numbers: a string "0.7" means the decimal 0.7 exactly.

A float (Python's or numpy's) is its exact binary value: ``0.7`` is
0.6999999999999999555910790149937383830547332763671875, the number a double-precision
path computes with, so every path reads a float alike (``"0.7"`` is the decimal 0.7);
strings, ints, Fractions, Decimals and mpmath numbers are exact as written.  User input is never handed to ``eval`` or
``sympify``.

Accepted range (so that no input, however long, takes more than a moment to reject):
at most :data:`MAX_CHARS` characters, ASCII only; a decimal exponent of magnitude at
most :data:`MAX_EXPONENT`; at most :data:`MAX_NUMBER_DIGITS` digits in a numerator or
denominator.  Digits are the ASCII 0-9 and nothing else: Python's own ``int`` and
``Decimal`` also read ``1_000`` and Arabic-Indic digits, which a user who typed them
did not mean as the number they become.

User text that ends up in outputs (a scene's description) goes through :func:`label`: one
printable line of bounded length, so it cannot start a line of a CSV comment block or a
LaTeX file.  A *name* (a scene's, a ``[profile]``'s, a parameter's) is stricter,
:func:`name`: it becomes a file name, a CSV column, a ``# scene:`` cell, a LaTeX heading
and a word in error lines, so only letters, digits, ``-`` and ``_`` are accepted.  Every
echo of user text in an error line goes through :func:`printable`.
"""

from __future__ import annotations

import math
import re
from decimal import Decimal, InvalidOperation, localcontext
from fractions import Fraction
from numbers import Rational, Real
from typing import Any

from sphsym.errors import InputError

MIN_DIGITS, MAX_DIGITS = 1, 5000
MAX_CHARS = 10_000
MAX_EXPONENT = 4000
MAX_NUMBER_DIGITS = 4000
_MAX_BITS = int(MAX_NUMBER_DIGITS * 3.3219280948873626) + 1  # 10**MAX_NUMBER_DIGITS in bits
_FRACTION = re.compile(r"^\s*([+-]?[0-9]+)\s*/\s*([0-9]+)\s*$")
_INTEGER = re.compile(r"[+-]?[0-9]+")  # ASCII digits only: re's [0-9] is the literal range
_RANGE = (f"numbers of at most {MAX_NUMBER_DIGITS} digits with a decimal exponent within "
          f"+-{MAX_EXPONENT}")


def _bounded(x: Fraction, value: object, what: str) -> Fraction:
    """``x`` if its numerator and denominator are within the accepted size."""
    if max(x.numerator.bit_length(), x.denominator.bit_length()) > _MAX_BITS:
        raise InputError(f"{what} = {short_input(value)} is too large or too finely given; accepted: {_RANGE}")
    return x


def short_input(value: object, width: int = 24) -> str:
    """A user's input, cut for a message (never converted: it may be huge)."""
    if _huge(value):
        return f"an int of about {int(value.bit_length() / 3.3219)} digits"  # type: ignore[union-attr]
    text = value if isinstance(value, str) else repr(value)
    return repr(text) if len(text) <= width else repr(text[:width - 1] + "…")


def _huge(value: object) -> bool:
    return isinstance(value, int) and value.bit_length() > _MAX_BITS


__all__ = ["InputError", "digits_value", "exact", "gamma_value", "label", "mpf_fraction", "name", "positive",
           "printable", "short", "text"]


def exact(value: object, what: str) -> Fraction:
    """``value`` as an exact rational; strings may be decimals or p/q."""
    if isinstance(value, bool):
        raise InputError(f"{what} must be a number, not a bool")
    if isinstance(value, Fraction):
        return _bounded(value, value, what)
    if isinstance(value, Rational):  # int and numpy integers
        return _bounded(Fraction(int(value.numerator), int(value.denominator)), value, what)
    if isinstance(value, float) or (type(value).__module__ == "numpy" and isinstance(value, Real)):
        if not math.isfinite(value):
            raise InputError(f"{what} = {value!r} is not finite; give a positive finite number")
        # The binary value itself (as_integer_ratio is exact for every numpy float, longdouble included):
        # the double paths compute with it, so the certified ones read it too (issue 26).
        return _bounded(Fraction(*value.as_integer_ratio()), value, what)
    if isinstance(value, Decimal):
        if not value.is_finite():
            raise InputError(f"{what} = {value} is not finite; give a positive finite number")
        return Fraction(value)
    if type(value).__module__.startswith("mpmath"):  # imported only by those who made an mpf
        import mpmath  # lazy: 0.2 s (-X importtime); parsing a number needs none

        if not isinstance(value, mpmath.mpf):
            raise InputError(f"{what} has type {type(value).__name__}; give a str, int, float, Fraction, Decimal or "
                             "mpmath mpf")
        if not mpmath.isfinite(value):
            raise InputError(f"{what} = {value} is not finite; give a positive finite number")
        _, man, exp, _ = value._mpf_
        if max(int(man).bit_length() + max(int(exp), 0), -int(exp)) > _MAX_BITS:
            raise InputError(f"{what} = {mpmath.nstr(value, 8)} is out of range; accepted: {_RANGE}")
        return mpf_fraction(value)
    if isinstance(value, str):
        if len(value) > MAX_CHARS:
            raise InputError(f"{what} is {len(value)} characters long; accepted: at most {MAX_CHARS}")
        if not value.isascii():
            raise InputError(f"{what} = {short_input(value)} has characters other than ASCII; "
                             "give digits 0-9, a decimal point, e/E and a sign")
        if "_" in value:  # Decimal("1_000") is 1000: not what a user typing 1_000 checked
            raise InputError(f"{what} = {short_input(value)} has an underscore; "
                             "give digits 0-9, a decimal point, e/E and a sign, or p/q")
        text = value.strip()
        match = _FRACTION.match(text)
        if match:
            if max(len(match.group(1).lstrip("+-")), len(match.group(2))) > MAX_NUMBER_DIGITS:
                raise InputError(f"{what} = {short_input(value)} has too many digits; accepted: {_RANGE}")
            num, den = int(match.group(1)), int(match.group(2))
            if den == 0:
                raise InputError(f"{what} = {value!r} divides by zero")
            return Fraction(num, den)
        try:
            dec = Decimal(text)
        except InvalidOperation:
            raise InputError(
                f"{what} = {short_input(value)} is not a number; give a decimal such as 0.7 or 1e-3, or p/q"
            ) from None
        if not dec.is_finite():
            raise InputError(f"{what} = {short_input(value)} is not finite; give a positive finite number")
        digits = len(dec.as_tuple().digits)
        # Checked before Fraction(dec), which would expand 1e99999999 into 10**99999999.
        if digits > MAX_NUMBER_DIGITS or (dec and abs(dec.adjusted()) > MAX_EXPONENT):
            raise InputError(f"{what} = {short_input(value)} is out of range; accepted: {_RANGE}")
        return Fraction(dec)
    raise InputError(
        f"{what} has type {type(value).__name__}; give a str, int, float, Fraction, Decimal or mpmath mpf"
    )


def mpf_fraction(value: Any) -> Fraction:
    """A finite mpf exactly, from its binary mantissa and exponent (no size limit: for
    the package's own numbers; user input goes through :func:`exact`)."""
    sign, man, exp, _ = value._mpf_  # man_exp drops the sign
    return (-1) ** sign * Fraction(int(man)) * (Fraction(2) ** int(exp))


def positive(value: object, what: str) -> Fraction:
    x = exact(value, what)
    if x.numerator <= 0:  # (on the numerator: a Fraction comparison costs ten times as much, per omega of a batch)
        raise InputError(f"{what} = {short(x)} is not positive; give a number > 0")
    return x


def gamma_value(value: object) -> Fraction:
    x = exact(value, "gamma")
    if x <= 1:
        raise InputError(f"gamma = {value} must be > 1 (the adiabatic index)")
    return x


def digits_value(value: object) -> int:
    """A number of significant digits.  A non-int is read from its text by ASCII digits only:
    ``int()`` alone would take ``1_0`` and Arabic-Indic digits as 10."""
    if isinstance(value, bool) or not isinstance(value, int):
        if isinstance(value, str) and len(value) > 12:
            raise InputError(f"digits = {short_input(value)} is not an integer in {MIN_DIGITS}..{MAX_DIGITS}")
        spelled = (value if isinstance(value, str) else str(value)).strip()
        if not _INTEGER.fullmatch(spelled):
            raise InputError(f"digits = {short_input(value)} is not an integer; give {MIN_DIGITS}..{MAX_DIGITS} "
                             "in the digits 0-9 (no underscores, no other scripts' digits)")
        value = int(spelled)
    if not MIN_DIGITS <= value <= MAX_DIGITS:
        raise InputError(f"digits = {value} is out of range; give {MIN_DIGITS}..{MAX_DIGITS}")
    return value


def label(text: object, what: str, *, max_length: int = 200) -> str:
    """User text that is copied into outputs (a scene's name or description), as given.

    Only one line of printable characters is accepted: a line break, carriage return or
    other control or separator character would let the text start a line of its own in a
    CSV comment block (a forged header or row for ``comment="#"`` readers) or in a LaTeX
    file.  The length is bounded so that it fits a message and a heading.
    """
    accepted = f"one line of printable text, at most {max_length} characters"
    if not isinstance(text, str):
        raise InputError(f"{what} has type {type(text).__name__}; accepted: a string, {accepted}")
    if len(text) > max_length:
        raise InputError(f"{what} is {len(text)} characters long; accepted: {accepted}")
    if not text.isprintable():  # False for \n, \r, \t, \x1b, \x85, \u2028 and every other control
        bad = next(ch for ch in text if not ch.isprintable())
        raise InputError(f"{what} = {short_input(text)} has the non-printable character {bad!r}; accepted: {accepted}")
    return text


#: A name: a letter or digit, then letters, digits, '-' and '_' (ASCII), at most MAX_NAME in all.
MAX_NAME = 64
_NAME = re.compile(rf"[A-Za-z0-9][A-Za-z0-9_-]{{0,{MAX_NAME - 1}}}")
#: A parameter's name is also a word of the shape's expression: an identifier.
_PARAMETER = re.compile(rf"[A-Za-z_][A-Za-z0-9_]{{0,{MAX_NAME - 1}}}")
NAME_ACCEPTED = f"letters, digits, '-', '_' (ASCII, at most {MAX_NAME}, starting with a letter or digit)"
PARAMETER_ACCEPTED = f"an identifier: letters, digits, '_' (ASCII, at most {MAX_NAME}, not starting with a digit)"


def name(given: object, what: str, *, parameter: bool = False) -> str:
    """A name read from a file or an argument (a scene's, a ``[profile]``'s, a parameter's),
    checked at the door: it is copied into file names, CSV headers and ``# scene:`` cells,
    LaTeX and error lines, so only an identifier-like ASCII word is accepted (no control
    character, no ``=``/``@`` a spreadsheet would run, no brace LaTeX would read).  The
    refusal echoes the value escaped (:func:`short_input`: a repr, no raw control byte).

    >>> name("wendland-c2", "scene name")
    'wendland-c2'
    """
    pattern, accepted = (_PARAMETER, PARAMETER_ACCEPTED) if parameter else (_NAME, NAME_ACCEPTED)
    if not isinstance(given, str):
        raise InputError(f"{what} has type {type(given).__name__}; accepted: a string of {accepted}")
    if not pattern.fullmatch(given):
        raise InputError(f"{what} {short_input(given, 40)} is not accepted: {accepted}")
    return given


def printable(message: str) -> str:
    """``message`` with every non-printable character escaped (``\\x1b``, ``\\n``): the one
    helper every error line that echoes a user's path or text goes through, so no ESC clears
    a screen and no line break forges a line."""
    return "".join(c if c.isprintable() else c.encode("unicode_escape").decode() for c in message)


def text(x: Fraction) -> str:
    """A short exact spelling of a rational: a terminating decimal where there is one."""
    num, d = x.numerator, x.denominator
    if d == 1:
        return str(num)
    twos = (d & -d).bit_length() - 1
    odd = d >> twos
    fives = 0
    while odd % 5 == 0:
        odd //= 5
        fives += 1
    if odd == 1:  # x = n / (2^a 5^b): exactly max(a, b) decimals, the last one nonzero (x is reduced)
        places = max(twos, fives)
        digits = str(abs(num) * (10**places // d))
        if len(digits) <= places:
            digits = "0" * (places + 1 - len(digits)) + digits
        return f"{'-' if num < 0 else ''}{digits[:-places]}.{digits[-places:]}"
    return f"{num}/{d}"


def short(x: Fraction, width: int = 24) -> str:
    """``text(x)`` when it is short, else x to 6 significant digits (for messages, not for values)."""
    exact_text = text(x) if x.denominator.bit_length() < 4000 else ""
    if exact_text and len(exact_text) <= width:
        return exact_text
    with localcontext() as context:
        context.prec = 6
        return format(Decimal(x.numerator) / Decimal(x.denominator), "E") + " (approx.)"
