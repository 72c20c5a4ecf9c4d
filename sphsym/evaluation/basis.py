"""The two elementary bases of the closed forms, in arb, without SymPy.

L(s) = int_0^1 du / (1 + (s - 1) u^2) (atan/atanh) and K(s) = int_0^1 du / sqrt(1 + (s - 1) u^2)
(asinh/asin), written so that neither cancels: with t = s - 1 and x = sqrt(|t|),
atan(x)/x for t > 0 and (log1p(x) - log(s)/2)/x for t < 0 (no 1 - x as s -> 0); near
s = 1 their Taylor series with the tail as a ball.  Used by the backends' arb and acb
tables and by the SymPy-free programs of :mod:`sphsym.evaluation.program`.
"""

from __future__ import annotations

import math
from collections.abc import Callable

from flint import arb, ctx, fmpq


def _branches(s: arb, coefficient: Callable[[int], fmpq], above: Callable, below: Callable) -> arb:
    """above(x, s)/x for t > 0, below(x, s)/x for t < 0; near s = 1 the series with its tail as
    a ball, so that t = 0 (and balls straddling 0) need no division by x."""
    t = s - 1
    size = t.abs_upper()
    if size < arb(2) ** -8:
        return _series(t, size, coefficient)
    if t > 0:
        x = t.sqrt()
        return above(x, s) / x
    if t < 0:
        x = (-t).sqrt()
        return below(x, s) / x
    return arb.nan()


def arb_atan_ratio(s: arb) -> arb:
    # series: sum (-t)^k/(2k+1)
    return _branches(s, lambda k: fmpq(1, 2 * k + 1), lambda x, s: x.atan(), lambda x, s: x.log1p() - s.log() / 2)


def _series(t: arb, size: arb, coefficient: Callable[[int], fmpq]) -> arb:
    """sum_k c_k (-t)^k with |c_k| <= 1/(2k+1), and its tail as a ball (|t| < 2^-8)."""
    if size == 0:
        return arb(1)
    n = int(ctx.prec / max(1.0, -float(size.log().mid()) / math.log(2))) + 2
    total = arb(0)
    for k in range(n - 1, -1, -1):
        total = total * (-t) + arb(coefficient(k))
    tail = size**n / ((2 * n + 1) * (1 - size))
    return total + arb(0, tail.mid() + tail.rad())


def arb_asinh_ratio(s: arb) -> arb:
    # series: sum binomial(2k, k)/4^k (-t)^k/(2k+1); binomial(2k, k)/4^k <= 1
    return _branches(s, lambda k: fmpq(math.comb(2 * k, k), 4**k * (2 * k + 1)),
                     lambda x, s: x.asinh(), lambda x, s: arb.atan2(x, s.sqrt()))


__all__ = ["arb_asinh_ratio", "arb_atan_ratio"]
