"""The lean certified path: dv_x, dv_z of a family in omega from its closed form, with no
per-call work but the arb evaluation and exact integer rounding.

:meth:`sphsym.api.engine.Point.dv` reaches the same ball through the general machinery
(a Point, its memo, the method registry, the precision loop, Fractions); that costs
about twenty times the arb evaluation at 15 digits.  Here what does not change between
calls -- the derivation, the compiled arb form, the method's name -- is looked up once
per (quantity, setting) and kept in :data:`PLANS`, and each call is:

1. the closed form's ball at the precision the general loop starts at (``bits(D) + 30``);
2. if its relative accuracy already reaches the goal (it does, away from a zero of the
   value), the ball scaled by gamma - 1 exactly, in integers: mid = man 2^exp p/q;
3. otherwise None, and the caller takes the general path, which raises the precision.

So every value this path returns is the one the general path returns: the same ball
(the general loop's first step is the same evaluation at the same precision, and its
test is the same), the same exact scaling, the same rounding
(:func:`sphsym.evaluation.estimate.render_parts`).  A test compares the two over random
omega, conventions, profiles and digits.

:func:`estimates` is the batch form: one plan, one working precision set for all the
omegas, and the general path only for the entries whose ball was too wide.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from fractions import Fraction
from functools import lru_cache
from typing import Any, NamedTuple

from flint import arb, ctx, fmpq, fmpz

from sphsym.evaluation.estimate import SMALL_BITS, Estimate, _coprime, _render_common
from sphsym.evaluation.precision import GUARD_DIGITS, bits


@dataclass(frozen=True)
class Plan:
    """What one (quantity, setting) needs on every call: the compiled arb forms and their names.

    ``pole`` is True when A + B L(s) cancels near some omega; then the form is chosen per
    omega by :func:`sphsym.evaluation.closed.form` (an mpmath test), as the general path does.
    """

    elementary: Any  # compiled arb function of omega, or None
    elementary_method: str
    hypergeometric: Any  # compiled arb function of omega (the 2F1 form)
    hypergeometric_method: str
    pole: bool
    closed_form: Any
    elementary_form: Any
    scale: Fraction  # gamma - 1
    scale_parts: tuple[int, int]  # gamma - 1 as (p, q)
    scale_fmpz: tuple[Any, Any]  # the same as fmpz, for long mantissas


#: Plans by (quantity name, setting); None where the lean path does not apply.
PLANS: dict[tuple[str, Any], Plan | None] = {}


def clear() -> None:
    """Forget every plan (they hold compiled forms; a test that swaps derivations calls this)."""
    PLANS.clear()


def plan(name: str, axis: tuple[int, int] | None, setting: Any, method: str) -> Plan | None:
    """The plan of ``name`` under ``setting``, or None where the general path must run: a
    method other than auto, a shape that is not a family in omega, an integrand the
    engine treats apart (zero, or depending on h_0), or no closed form."""
    if axis is None or method != "auto" or setting.family is None or axis[0] != axis[1]:
        return None
    key = (name, setting)
    try:
        return PLANS[key]
    except KeyError:
        pass
    if len(PLANS) >= 1024:  # a sweep over many settings (gamma is part of the key): start again
        PLANS.clear()
    PLANS[key] = built = _build(axis, setting)
    return built


def _build(axis: tuple[int, int], setting: Any) -> Plan | None:
    from sphsym.evaluation.closed import compiled
    from sphsym.model.shape import h0
    from sphsym.symbolic.store import derive, trusted

    # trusted: the lean path's values have no check at their own precision (store.trusted)
    d = trusted(derive(axis[0], axis[1], setting.convention, None, setting.profile))
    if d.integrand == 0 or d.integrand.has(h0) or d.closed_form is None:
        return None
    cf, ef = d.closed_form, d.elementary
    return Plan(elementary=None if ef is None else compiled(ef.expr, (cf.param,), "arb"),
                elementary_method="" if ef is None else f"closed form ({ef.basis.kind}), arb",
                hypergeometric=compiled(cf.expr, (cf.param,), "arb"), hypergeometric_method="closed form (2F1), arb",
                pole=ef is not None and ef.pole, closed_form=cf, elementary_form=ef,
                scale=setting.gamma - 1,
                scale_parts=((setting.gamma - 1).numerator, (setting.gamma - 1).denominator),
                scale_fmpz=(fmpz((setting.gamma - 1).numerator), fmpz((setting.gamma - 1).denominator)))


def _form(p: Plan, omega: Fraction) -> tuple[Any, str]:
    if p.elementary is None:
        return p.hypergeometric, p.hypergeometric_method
    if p.pole:
        from sphsym.evaluation.closed import form

        _, kind = form(p.closed_form, p.elementary_form, omega)
        if kind == "2F1":
            return p.hypergeometric, p.hypergeometric_method
    return p.elementary, p.elementary_method


class Ball(NamedTuple):
    """A certified value as exact integer parts (mid = mn/md, radius = rn/rd), so rounding and
    rendering read the integers; :meth:`to_estimate` makes the Fractions when someone asks."""

    parts: tuple[Any, Any, Any, Any]
    method: str
    rigorous: bool = True
    status: str = "relative"

    def to_estimate(self) -> Estimate:
        mn, md, rn, rd = self.parts
        return Estimate(_fraction(mn, md), _fraction(rn, rd), self.method, self.rigorous, self.status)


def _scaled(ball: Any, p: Plan, method: str) -> Ball:
    """The ball times gamma - 1, exactly: mid = man 2^e p/q and radius = rman 2^re p/q over one
    denominator q 2^-min(e, re), so rounding works on three integers."""
    man, exp = ball.mid().man_exp()
    rman, rexp = ball.rad().man_exp()  # the radius ball is exact: its own midpoint
    exp, rexp = int(exp), int(rexp)
    low = min(exp, rexp)
    if man.bit_length() < SMALL_BITS and abs(low) < SMALL_BITS:  # short: Python ints, each operation cheaper
        man, rman = int(man), int(rman)
        num, den = p.scale_parts
    else:  # long: all fmpz (mixing the two kinds converts on every operation)
        num, den = p.scale_fmpz
    mn, rn = (man << (exp - low)) * num, (rman << (rexp - low)) * num
    if low >= 0:
        mn, rn = mn << low, rn << low
    else:
        den = den << -low
    return Ball((mn, den, rn, den), method)


def rendered(p: Plan, omega: Fraction, digits: int, printed: int) -> tuple[Ball, tuple[str, str] | None] | None:
    """:func:`estimate` at ``digits`` and, when every point of its ball rounds to one
    ``printed``-digit decimal that its radius certifies, that decimal and its bound
    (:func:`sphsym.evaluation.estimate.render_if_unique`, one denominator); None when the ball
    is too wide (the general path's precision loop takes over)."""
    f, method = _form(p, omega)
    goal = _goal(digits)
    with ctx.workprec(goal + 30):
        ball = f(arb(fmpq(omega.numerator, omega.denominator)))
    if not ball.is_finite() or ball.rel_accuracy_bits() < goal:
        return None
    b = _scaled(ball, p, method)
    mn, den, rn, _ = b.parts
    return b, (None if mn == 0 or rn == 0 else _render_common(mn, rn, den, printed))


def _fraction(num: Any, den: Any) -> Fraction:
    """num/den (den > 0) as a Fraction, reduced by one gcd (FLINT's for long integers)."""
    g = num.gcd(den) if isinstance(num, fmpz) else math.gcd(num, den)
    return _coprime(int(num // g), int(den // g))


def estimate(p: Plan, omega: Fraction, digits: int) -> Ball | None:
    """(gamma - 1) F^kk at ``omega`` certified to ``digits`` (+ the engine's guard digits), or
    None when the first ball is too wide (the general path's precision loop takes over)."""
    f, method = _form(p, omega)
    goal = _goal(digits)
    with ctx.workprec(goal + 30):
        ball = f(_arb(omega))
    if not ball.is_finite() or ball.rel_accuracy_bits() < goal:
        return None
    return _scaled(ball, p, method)


def estimates(p: Plan, omegas: Sequence[Fraction], digits: int) -> list[Ball | None]:
    """:func:`estimate` at every omega, with the working precision set once for the batch."""
    return [None if got is None else got[0] for got in renders(p, omegas, digits, None)]


def renders(p: Plan, omegas: Sequence[Fraction], digits: int,
            printed: int | None) -> list[tuple[Ball, tuple[str, str] | None] | None]:
    """:func:`rendered` at every omega (no rendering with ``printed`` None): one working
    precision, one goal and, for a form that does not change with omega, one form for the
    whole batch; per omega only the evaluation, the exact scaling and one rounding."""
    goal = _goal(digits)
    out: list[tuple[Ball, tuple[str, str] | None] | None] = []
    append = out.append
    forms = [_form(p, w) for w in omegas] if p.pole or p.elementary is None else None
    f, method = (p.elementary, p.elementary_method) if forms is None else (None, "")
    with ctx.workprec(goal + 30):
        for i, w in enumerate(omegas):
            if forms is not None:
                f, method = forms[i]
            ball = f(arb(fmpq(w.numerator, w.denominator)))
            if not ball.is_finite() or ball.rel_accuracy_bits() < goal:
                append(None)
                continue
            b = _scaled(ball, p, method)
            mn, den, rn, _ = b.parts
            append((b, None if printed is None or mn == 0 or rn == 0 else _render_common(mn, rn, den, printed)))
    return out


@lru_cache(maxsize=256)
def _goal(digits: int) -> int:
    """The general loop's goal in bits for ``digits`` printed digits (plus the engine's guard)."""
    return bits(digits + GUARD_DIGITS)


def _arb(omega: Fraction) -> Any:
    return arb(fmpq(omega.numerator, omega.denominator))


__all__ = ["PLANS", "Ball", "Plan", "clear", "estimate", "estimates", "plan", "rendered", "renders"]
