"""The one result type of every numeric path: an exact midpoint, a radius, and how it was made.

An :class:`Estimate` keeps its midpoint and radius as exact rationals (``Fraction``)
for a single value, or as arrays of doubles (each double is itself an exact number)
for the vectorised path.  Conversions from arb balls and mpmath numbers are exact,
so no rounding happens between the backend and the printed decimal; the only
rounding is the final one to D digits (:func:`render`), and it is added to the bound.

Nothing here reads the caller's global mpmath or arb precision.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from decimal import Context, Decimal
from fractions import Fraction
from typing import Any

from flint import arb, fmpq, fmpz

from sphsym.model import inputs

#: ``relative``: the radius is small against the value (a relative bound was reached);
#: ``absolute``: only an absolute bound was reached (at or next to a zero);
#: ``exact``: the value is an exact rational.
STATUSES = ("relative", "absolute", "exact")


@dataclass(frozen=True)
class Estimate:
    """A value, a bound on |value - truth|, the method, whether the bound is rigorous, a status.

    For one value ``mid`` and ``radius`` are exact ``Fraction`` objects.  For an array
    (:func:`sphsym.api.quantities.values`) they are numpy arrays of doubles, ``omega``
    holds the inputs and ``condition`` says how much the final sum cancelled.

    ``rigorous`` is True only for enclosures (arb) and exact rationals; mpmath's error
    and the double path's rounding count are estimates.
    """

    mid: Any
    radius: Any
    method: str
    rigorous: bool
    status: str = "relative"
    omega: Any = None  # numpy arrays on the vectorised path
    condition: Any = None

    def __post_init__(self) -> None:
        if self.status not in STATUSES:
            raise ValueError(f"status {self.status!r} is not one of {', '.join(STATUSES)}")

    # Array spelling: the double path's users read value/error.
    @property
    def value(self) -> Any:
        return self.mid

    @property
    def error(self) -> Any:
        return self.radius

    @property
    def relative(self) -> bool:
        return self.status != "absolute"

    def contains(self, other: object, *, slack: float = 1.0) -> bool:
        """Whether this interval meets ``other`` (an Estimate or a number), both widened by ``slack``."""
        if isinstance(other, Estimate):
            return abs(self.mid - other.mid) <= Fraction(slack) * (self.radius + other.radius)
        return abs(self.mid - exact(other)) <= Fraction(slack) * self.radius

    def scaled(self, factor: Fraction) -> Estimate:
        """``factor`` times this value: exact in rationals, so the radius only scales."""
        return replace(self, mid=self.mid * factor, radius=self.radius * abs(factor))

    def reciprocal(self, method: str) -> Estimate:
        """1/value; the radius is the exact worst case over the ball."""
        m = abs(self.mid)
        if m <= self.radius:
            raise ZeroDivisionError("the ball contains zero")
        return replace(self, mid=1 / self.mid, radius=self.radius / (m * (m - self.radius)), method=method,
                       status="relative" if self.status != "exact" else "exact")

    def times(self, other: Estimate, method: str) -> Estimate:
        """The product of two values; the radius bounds every product of points in the two balls."""
        radius = abs(self.mid) * other.radius + abs(other.mid) * self.radius + self.radius * other.radius
        exact_both = self.status == other.status == "exact"
        return Estimate(self.mid * other.mid, radius, method, self.rigorous and other.rigorous,
                        "exact" if exact_both else "relative")

    def absolute(self) -> Estimate:
        return replace(self, mid=abs(self.mid))


def exact(x: object) -> Fraction:
    """An exact rational from an arb ball's midpoint, an mpmath number, an int, float or Fraction.

    The arb and mpmath cases read the binary mantissa and exponent, so nothing is rounded.
    """
    if isinstance(x, Fraction):
        return x
    if isinstance(x, int | float):
        return Fraction(x)
    if type(x).__module__.startswith("mpmath"):  # mpmath is imported only by those who made one
        import mpmath  # lazy: 0.2 s (-X importtime); the command line's first value makes no mpf

        if not mpmath.isfinite(x):
            raise ArithmeticError(f"{x} is not a finite number")
        return inputs.mpf_fraction(x)  # the one mpf -> Fraction conversion (binary mantissa and exponent)
    man_exp = getattr(x, "man_exp", None)  # flint arb (its midpoint) or arf-like
    if man_exp is not None:
        if not x.is_finite():
            raise ArithmeticError(f"{x} is not a finite number")
        man, exp = x.mid().man_exp() if hasattr(x, "mid") else man_exp()
        return _binary(int(man), int(exp))
    raise TypeError(f"cannot convert {type(x).__name__} exactly")


def _binary(man: int, exp: int) -> Fraction:
    """man * 2**exp as a Fraction.  The common power of two is removed by a bit count, so the
    Fraction is built from coprime parts without a gcd (at 1000 digits math.gcd of the
    mantissa and the power of two costs ~30 us, several times the arb evaluation)."""
    if exp >= 0:
        return Fraction(man << exp)
    if man == 0:
        return Fraction(0)
    shift = min((man & -man).bit_length() - 1, -exp)
    return _coprime(man >> shift, 1 << (-exp - shift))


def _coprime(numerator: int, denominator: int) -> Fraction:
    """A Fraction from parts known to be coprime (denominator > 0), skipping the gcd where the
    running Python lets us (3.12+: _from_coprime_ints; 3.11: _normalize=False)."""
    build = getattr(Fraction, "_from_coprime_ints", None)
    if build is not None:
        return build(numerator, denominator)
    try:
        return Fraction(numerator, denominator, _normalize=False)  # type: ignore[call-arg]
    except TypeError:
        return Fraction(numerator, denominator)


def to_arb(x: Fraction) -> Any:
    """An exact rational as an arb ball (exact where the precision holds it, else rounded outward)."""
    return arb(fmpq(x.numerator, x.denominator))


def radius_of(ball: Any) -> Fraction:
    """An arb ball's radius as an exact rational (arb stores it as a short binary number)."""
    man, exp = ball.rad().mid().man_exp()
    return _binary(int(man), int(exp))


def from_arb(ball: Any, method: str, *, status: str = "relative") -> Estimate:
    """An arb ball as an Estimate, exactly: the same midpoint and radius, no rounding."""
    return Estimate(exact(ball), radius_of(ball), method, True, status)


def from_mpmath(value: Any, error: Any, method: str) -> Estimate:
    """An mpmath value and mpmath's own error estimate (not a bound)."""
    return Estimate(exact(value), exact(abs(error)), method, False)


def floor_log10(x: Fraction) -> int:
    """floor(log10(x)) for x > 0, exactly, without a logarithm at the precision of x."""
    if x <= 0:
        raise ValueError("floor_log10 needs x > 0")
    return _floor_log10(x.numerator, x.denominator)


def _floor_log10(num: int, den: int) -> int:
    """floor(log10(num/den)) for num, den > 0.

    The bit lengths give the answer to within one; two exact comparisons settle it.
    Costs two big-integer powers of ten, not a multiprecision log10.
    """
    k = int((num.bit_length() - den.bit_length()) * 0.30102999566398120)
    if _ge_power10(num, den, k):  # walk up or down from the guess (one step at most, in practice)
        while _ge_power10(num, den, k + 1):
            k += 1
        return k
    k -= 1
    while not _ge_power10(num, den, k):
        k -= 1
    return k


def _ge_power10(num: int, den: int, k: int) -> bool:
    """num/den >= 10**k, exactly."""
    if k >= 0:
        return num >= _pow10(k) * den
    return num * _pow10(-k) >= den


#: Below this many bits Python's own integers are faster than FLINT's (each fmpz operation
#: costs about 0.4 us of wrapping, a Python one 0.1 us); above it FLINT's quasi-linear
#: multiplication and division win (Python's division is quadratic).
SMALL_BITS = 2000
#: log10(2), to guess a decimal scale from bit lengths (the guess is then settled exactly).
_LOG10_2 = 0.30102999566398120


def _scale_guess(num: Any, den: Any) -> int:
    """floor(log10(num/den)) for num, den > 0, or one or two off: for long integers from the
    leading 60 bits of each (one off only next to a power of ten; the callers settle it exactly),
    since a bit-length guess alone is one off about half the time and each miss costs a product
    and a division at the full length."""
    ln, ld = num.bit_length(), den.bit_length()
    if ln < SMALL_BITS:  # short: the extra division would cost more than the miss it saves
        return math.floor((ln - ld) * _LOG10_2)
    top_num = int(num >> (ln - 60)) if ln > 60 else int(num) << (60 - ln)
    top_den = int(den >> (ld - 60)) if ld > 60 else int(den) << (60 - ld)
    return math.floor(math.log10(top_num / top_den) + (ln - ld) * _LOG10_2)


#: The powers of ten made so far (:func:`_pow10`); the renderers read it directly (a dict lookup
#: is a third of a cached call's cost, and a 15-digit rendering needs half a dozen powers).
_POWERS: dict[int, Any] = {}


def _pow10(k: int) -> Any:
    """10**k, kept (rendering D digits needs the same few powers again and again): a Python
    int while it is small, else an fmpz (the two mix exactly)."""
    power = _POWERS.get(k)
    if power is None:
        if len(_POWERS) >= 1024:
            _POWERS.clear()
        power = _POWERS[k] = 10**k if k * 3.33 < SMALL_BITS else fmpz(10) ** k
    return power


def _round_half_even(num: int, den: int) -> int:
    """num/den (den > 0) rounded to the nearest integer, ties to even."""
    n, rem = divmod(num, den)
    twice = 2 * rem
    if twice > den or (twice == den and n % 2):
        n += 1
    return n


def _scaled_round(num: int, den: int, k: int) -> int:
    """num/den / 10**k rounded half-even."""
    return _round_half_even(num, den * _pow10(k)) if k >= 0 else _round_half_even(num * _pow10(-k), den)


def _significant(num: int, den: int, digits: int) -> tuple[int, int]:
    """(n, k) with n 10**k = num/den != 0 rounded half-even to ``digits`` significant digits."""
    k = _floor_log10(abs(num), den) - digits + 1
    n = _scaled_round(num, den, k)
    if abs(n) >= _pow10(digits):  # rounding carried into a new leading digit
        k += 1
        n = _scaled_round(num, den, k)
    return n, k


def round_significant(x: Fraction, digits: int) -> Decimal:
    """x != 0 rounded half-even to ``digits`` significant digits, as an exact Decimal."""
    n, k = _significant(x.numerator, x.denominator, digits)
    return _decimal(int(n), k)


def _decimal(n: int, exponent: int) -> Decimal:
    """n * 10**exponent as an exact Decimal.  Decimal(int) reads the integer's digits directly
    (no str(), so Python's 4300-digit limit on int-to-str does not apply), and scaleb is exact
    in a context as wide as n."""
    return Decimal(n).scaleb(exponent, context=Context(prec=max(28, n.bit_length() // 3 + 10)))


def round_up(x: Fraction, digits: int = 2) -> str:
    """x >= 0 rounded up to ``digits`` significant digits, in E notation ("0" for zero)."""
    return _round_up(x.numerator, x.denominator, digits)


def _round_up(num: int, den: int, digits: int = 2) -> str:
    """num/den >= 0 rounded up to ``digits`` significant digits, in E notation ("0" for zero)."""
    if num == 0:
        return "0"
    mantissa, e = _round_up_parts(num, den, digits)
    return f"{mantissa[0]}.{mantissa[1:]}E{'+' if e >= 0 else '-'}{abs(e):02d}"


def _round_up_parts(num: Any, den: Any, digits: int) -> tuple[str, int]:
    """(the ``digits`` digits, the decimal exponent of the first) of num/den > 0 rounded up: the
    scale is guessed from the bit lengths and settled by the quotient itself (one division
    when the guess is right), so every path's bound is this one exact rounding."""
    powers = _POWERS
    low, high = powers.get(digits - 1) or _pow10(digits - 1), powers.get(digits) or _pow10(digits)
    k = _scale_guess(num, den) - digits + 1
    for _ in range(6):
        if k >= 0:
            n, rem = divmod(num, den * (powers.get(k) or _pow10(k)))
        else:
            n, rem = divmod(num * (powers.get(-k) or _pow10(-k)), den)
        if n < low:
            k -= 1
        elif n >= high:
            k += 1
        else:
            break
    else:  # pragma: no cover - the guess is within two of the scale
        raise ArithmeticError("round_up: no scale found")
    if rem:
        n += 1
        if n == high:  # 9.95 -> 10: one more digit before the point
            n, k = low, k + 1
    return str(n), k + digits - 1


def rounds_uniquely(est: Estimate, digits: int) -> bool:
    """Whether every point of the ball rounds to the same printed decimal (so the midpoint's
    rounding is the correct rounding of the true value).

    ``relative``: ``digits`` significant digits, the ball clear of zero; ``absolute``:
    ``digits`` decimal places.  An exact value, or an estimate that is not rigorous
    (its ends are not known to hold the truth), counts as unique: more precision would
    not make its last digit any more certain.
    """
    if est.status == "exact" or not est.rigorous:
        return True
    mn, md, rn, rd = parts(est)
    return unique_parts(mn, md, rn, rd, est.status, digits)


def parts(est: Estimate) -> tuple[Any, Any, Any, Any]:
    """(mid numerator, mid denominator, radius numerator, radius denominator): Python ints while
    they are short, fmpz once one of them is long (:data:`SMALL_BITS`)."""
    mid, rad = Fraction(est.mid), Fraction(est.radius)
    out = (mid.numerator, mid.denominator, rad.numerator, rad.denominator)
    if max(x.bit_length() for x in out) >= SMALL_BITS:  # all of one kind: mixing converts on every operation
        return tuple(fmpz(x) for x in out)  # type: ignore[return-value]
    return out


def unique_parts(mn: Any, md: Any, rn: Any, rd: Any, status: str, digits: int) -> bool:
    """:func:`rounds_uniquely` on the parts: the ball's ends over the common denominator
    md rd, never reduced (a Fraction sum would take a gcd of two 3000-bit numbers at 1000
    digits, several times the arb evaluation)."""
    lo, hi, den = mn * rd - rn * md, mn * rd + rn * md, md * rd
    if status == "absolute":
        return _scaled_round(lo, den, -digits) == _scaled_round(hi, den, -digits)
    if lo <= 0 <= hi:
        return False
    return _significant(lo, den, digits) == _significant(hi, den, digits)


def render(est: Estimate, digits: int) -> tuple[str, str, str]:
    """(value, error_bound, status) strings: ``est`` rounded to ``digits`` digits, the bound on the printed value.

    With status ``relative`` the value gets ``digits`` significant digits, fewer if
    the radius does not certify them (the radius stays below half a unit in the last
    printed place); with ``absolute`` it gets ``digits`` decimal places.  The bound is
    the radius plus the rounding to the printed decimal, rounded up to two digits.

    All of it is exact integer arithmetic on the numerators and denominators, in Python
    ints while they are short and in FLINT's fmpz once they are long (:data:`SMALL_BITS`): at
    1000 digits and beyond Python's own big integers (their division and decimal
    conversion are quadratic) cost ten times the arb evaluation.
    """
    return render_parts(*parts(est), est.status, digits)


def render_parts(mn: Any, md: Any, rn: Any, rd: Any, status: str, digits: int) -> tuple[str, str, str]:
    """:func:`render` of a ball given as integer parts mid = mn/md, radius = rn/rd (md, rd > 0, not
    necessarily in lowest terms: every step below is exact whatever the representation)."""
    if status == "exact" and mn == 0:
        return "0", "0", "exact"
    if status != "absolute" and mn != 0:
        if rn > 0:
            allowed = _floor_log10(abs(mn) * rd, 2 * rn * md) + 1  # floor(log10(|mid| / (2 rad))) + 1
            digits = max(1, min(digits, allowed))
        n, k = _significant(mn, md, digits)
        return *_relative_text_and_bound(n, k, mn, md, rn, rd, digits), status
    k = -digits
    n = _scaled_round(mn, md, k)
    status = "absolute" if status != "exact" or mn != 0 else status
    return _fixed(n, k), _bound(n, k, mn, md, rn, rd), status


def render_if_unique(mn: Any, md: Any, rn: Any, rd: Any, digits: int) -> tuple[str, str] | None:
    """(value, error_bound) of a ``relative`` ball whose every point rounds to the same
    ``digits``-digit decimal and whose radius certifies all of them; None otherwise.

    Exactly what :func:`unique_parts` and :func:`render_parts` give together in that case,
    in one pass: the rounding of the ball's two ends is the rounding of its midpoint
    (rounding is monotone), so it is not done a third time.
    """
    if mn == 0 or rn == 0:
        return None
    if md != rd:  # bring both over the common denominator md rd
        mn, rn, md = mn * rd, rn * md, md * rd
    return _render_common(mn, rn, md, digits)


def _render_common(mn: Any, rn: Any, den: Any, digits: int) -> tuple[str, str] | None:
    """:func:`render_if_unique` for mid = mn/den, radius = rn/den (rn > 0, mn != 0), in as few
    integer operations as it takes: the lean path's balls come this way, and at 15 digits
    every Python-level operation saved is a few percent of the arb evaluation.

    On magnitudes (half-even rounding is odd-symmetric), at a scale 10**k guessed from the bit
    lengths and moved by one until it is right: the lower end a - rn must have ``digits``
    digits at that scale (else the scale is too coarse, or the lower end carries, which
    :func:`render_parts` handles and this declines), the midpoint is rounded half-even to n
    by one division, and both ends must fall in n's rounding cell (a tie only where it goes
    to an even n).  Then both ends round to n at the scale their own leading digit gives,
    which is what :func:`unique_parts` asks and :func:`render_parts` prints.  A carry, ends that
    round apart or fewer certified digits answer None.
    """
    a = mn if mn > 0 else -mn
    lower = a - rn
    powers = _POWERS
    low_n = powers.get(digits - 1) or _pow10(digits - 1)
    if lower <= 0 or a < 2 * rn * low_n:  # straddles zero, or fewer digits certified
        return None
    high_n = powers.get(digits) or _pow10(digits)
    k = _scale_guess(a, den) - digits + 1  # the midpoint's scale, or one off
    for _ in range(4):
        if k >= 0:
            d, x, r = den * (powers.get(k) or _pow10(k)), a, rn
        else:
            s = powers.get(-k) or _pow10(-k)
            d, x, r = den, a * s, rn * s
        n, rem = divmod(x, d)
        t = 2 * rem  # twice the offset x - n d, rounding half-even next
        if t > d or (t == d and n & 1):
            n += 1
            t -= 2 * d
        # The lower end x - r = n d + t/2 - r must have ``digits`` digits at this scale; for n above
        # 10**(digits - 1) that holds whenever the ball fits n's cell (checked below).
        if n < low_n or (n == low_n and t < 2 * r):  # a finer scale
            k -= 1
            continue
        if n >= high_n:  # a coarser scale (the ends then carry or round apart: declined there)
            k += 1
            continue
        below, above = t - 2 * r + d, d - t - 2 * r  # twice the room to the cell's ends
        if below < 0 or above < 0 or ((below == 0 or above == 0) and n & 1):
            return None
        break
    else:
        return None
    # |printed - mid| + rad = (|t| / 2 + r) / d in units of 10**k: rounded up in those units, the
    # exponent moved by k (no product with 10**-k at the full length).
    mantissa, exponent = _round_up_parts(t + 2 * r if t >= 0 else 2 * r - t, 2 * d, 2)
    exponent += k
    bound = f"{mantissa[0]}.{mantissa[1:]}E{'+' if exponent >= 0 else '-'}{abs(exponent):02d}"
    body = str(n)  # once: at 1000 digits the decimal conversion is a tenth of the arb evaluation
    text = _fixed_body("" if mn > 0 else "-", body, k) if -6 <= k + len(body) - 1 < digits else \
        _scientific(n if mn > 0 else -n, k)
    return text, bound


def _relative_text_and_bound(n: Any, k: int, mn: Any, md: Any, rn: Any, rd: Any, digits: int) -> tuple[str, str]:
    text = _fixed(n, k) if -6 <= k + len(str(abs(n))) - 1 < digits else _scientific(n, k)
    return text, _bound(n, k, mn, md, rn, rd)


def _bound(n: Any, k: int, mn: Any, md: Any, rn: Any, rd: Any) -> str:
    """|printed - mid| + rad, rounded up: |n 10**k - mn/md| over the common denominator, plus rn/rd."""
    if k >= 0:
        diff, dd = abs(n * _pow10(k) * md - mn), md
    else:
        diff, dd = abs(n * md - mn * _pow10(-k)), md * _pow10(-k)
    return _round_up(diff * rd + rn * dd, dd * rd)


def _plain(d: Decimal, digits: int) -> str:
    """A Decimal in fixed notation when it is short, scientific otherwise; keeps trailing zeros."""
    exponent = d.adjusted()
    if -6 <= exponent < digits:
        return format(d, "f")
    return format(d, "E")


def _fixed(n: Any, k: int) -> str:
    """n 10**k in fixed notation, as Python's Decimal formats it with "f" (trailing zeros kept)."""
    return _fixed_body("-" if n < 0 else "", str(abs(n)), k)


def _fixed_body(sign: str, body: str, k: int) -> str:
    """:func:`_fixed` given the sign and the digits of |n| (so they are made once)."""
    if k >= 0:
        return sign + (body + "0" * k if body != "0" else "0")
    if len(body) <= -k:
        body = "0" * (-k - len(body) + 1) + body
    return f"{sign}{body[:k]}.{body[k:]}"


def _scientific(n: Any, k: int) -> str:
    """n 10**k in E notation, as Python's Decimal formats it with "E"."""
    sign, body = ("-" if n < 0 else ""), str(abs(n))
    e = k + len(body) - 1
    mantissa = body[0] + ("." + body[1:] if len(body) > 1 else "")
    return f"{sign}{mantissa}E{'+' if e >= 0 else '-'}{abs(e)}"


__all__ = ["STATUSES", "Estimate", "exact", "floor_log10", "from_arb", "from_mpmath", "radius_of", "render",
           "parts", "render_if_unique", "render_parts", "round_significant", "round_up", "rounds_uniquely", "to_arb", "unique_parts"]
