"""The one precision-raising loop: every arb method asks it for a certified ball.

A method supplies ``at(prec) -> arb``, an evaluation at a working precision of
``prec`` bits that sets and restores that precision itself; the loop raises the
precision by what cancellation cost until the ball is tight enough, and never reads
the caller's global arb or mpmath precision.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from fractions import Fraction
from typing import Any

import sphsym.deadline as deadline
from sphsym.errors import NotCertified
from sphsym.evaluation.estimate import Estimate, from_arb, radius_of
from sphsym.model import inputs

#: Guard digits every integral is evaluated with beyond what its caller prints (the engine, the lean
#: and fast plans, scenes): ratios of integrals combine balls exactly, so nothing adds its own.
GUARD_DIGITS = 2


def bits(digits: int) -> int:
    """Working bits for ``digits`` decimal digits, with ten guard bits."""
    return int(math.ceil(digits * math.log2(10))) + 10


def certified_form(at: Callable[[int], Any], kind: str, omega: Fraction, digits: int, *, absolute: bool = True,
                   max_bits: int | None = None) -> Estimate:
    """A closed form's ball ``at(prec)`` certified to ``digits`` digits, as an Estimate: the one
    path from a compiled closed form (SymPy's or a stored program) to a certified value."""
    ball, status = certify(at, digits=digits, absolute=absolute, cap_bits=max_bits,
                           what=lambda: f"closed form at omega = {inputs.short(omega)}")
    suffix = " (absolute bound)" if status == "absolute" else ""
    return from_arb(ball, f"closed form ({kind}), arb{suffix}", status=status)


def certify(at: Callable[[int], Any], *, digits: int, what: str | Callable[[], str], absolute: bool = True,
            start_bits: int | None = None, cap_bits: int | None = None) -> tuple[Any, str]:
    """(ball, status): ``at`` at rising precision until its relative radius is below 10**-digits.

    Each retry adds the bits that cancellation cost (``goal - accuracy``) plus a guard,
    at most doubling the precision.  Past the cap for a relative bound, a ball whose
    radius is below 10**-digits is returned with status ``absolute`` (the value is at
    or next to a zero) when ``absolute`` allows it; beyond eight times that cap the
    loop gives up with :class:`NotCertified`.

    Fails when the value is zero or so close to it that even an absolute bound needs
    more than the cap, or when ``at`` never returns a finite ball.
    """
    goal = bits(digits)
    prec = start_bits or goal + 30
    relative_cap = cap_bits or 8 * goal + 2000
    absolute_cap = 8 * relative_cap if absolute else relative_cap
    tolerance = Fraction(1, 10**digits)
    last = None
    steps = 0
    while prec <= absolute_cap:
        deadline.check()  # between precision steps: a budget that ran out stops here
        ball = at(prec)
        steps += 1
        deadline.done(f"{steps} precision step{'s' * (steps > 1)}, the last at {prec} bits", inner=True)
        if ball.is_finite():
            last = ball
            accuracy = ball.rel_accuracy_bits()
            if accuracy >= goal:
                return ball, "relative"
            if absolute and prec >= relative_cap and radius_of(ball) < tolerance:
                return ball, "absolute"
            prec += min(prec, max(32, goal - accuracy + 32))
        else:
            prec *= 2
    what = what() if callable(what) else what  # a callable: the message is built only on failure
    if last is None:
        raise NotCertified(f"{what}: arb gave no finite enclosure up to {absolute_cap} bits")
    raise NotCertified(f"{what}: only certified to +/- {float(radius_of(last)):.3g} at {absolute_cap} bits; "
                       "ask for fewer digits or use an estimate method (closed-mpmath)")


__all__ = ["bits", "certified_form", "certify"]
