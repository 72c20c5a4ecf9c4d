"""The command line's fast path for an integral quantity: a certified value without SymPy.

``sphsym value dvz --omega 2`` should take well under half a second as a whole process,
and SymPy's import alone is 0.25-0.45 s here.  When :func:`sphsym.api.values.value`
evaluates an integral quantity (dvx, dvz) through its elementary form A + B L(s) (no
cancelling pole), it also keeps that form as a plain-data program in the cache
(:func:`remember`); :func:`value` then reads it back, builds it over arb
(:mod:`sphsym.evaluation.program`) and runs the same certification, scaling and
rendering as the SymPy path: the same operations in the same order, so the same ball
and the same digits (tested against the SymPy path).  Anything else -- another
quantity or method, no stored program -- returns None and the caller takes the SymPy path.
"""

from __future__ import annotations

from fractions import Fraction
from typing import Any

from flint import ctx

from sphsym.api.result import Result, result_of
from sphsym.derivation.cache import store, stored
from sphsym.evaluation.estimate import to_arb
from sphsym.evaluation.precision import certified_form
from sphsym.evaluation.program import ProgramError, build
from sphsym.model import inputs
from sphsym.model.conventions import Convention, parse

#: Defaults of ``value`` (imported by :mod:`sphsym.api.values`: defined once, here).
DEFAULT_GAMMA = Fraction(5, 3)
DEFAULT_CONVENTION = "paper"
#: Guard digits an integral quantity is evaluated with (``quantities._integral``).
GUARD_DIGITS = 2


_REMEMBERED: set[tuple[str, str]] = set()


def remembered(name: str, conv: Convention) -> bool:
    """Whether :func:`remember` has looked at this quantity in this process."""
    return (name, conv.code) in _REMEMBERED


def remember(name: str, conv: Convention, derivation: Any) -> None:
    """Keep the derivation's A + B L(s) as a program for :func:`value`, if it has one without a pole
    (looked at once per process and quantity)."""
    if (name, conv.code) in _REMEMBERED:
        return
    _REMEMBERED.add((name, conv.code))
    ef = derivation.elementary
    if ef is None or ef.pole or stored("program", (name, conv.code)) is not None:
        return
    from sphsym.derivation.serial import Unencodable, encode

    try:
        tree = encode(ef.expr)["sympy"]
    except Unencodable:
        return
    store("program", (name, conv.code), {"tree": tree, "parameter": ef.param.name, "kind": ef.basis.kind})


def value(name: str, omega: object, *, gamma: object = None, digits: object = 30,
          convention: str | Convention | None = None, method: str | None = None) -> Result | None:
    """The Result :func:`sphsym.api.values.value` gives, from a stored program; None when there is none."""
    if method not in (None, "auto") or not isinstance(name, str) or omega is None:
        return None
    conv = parse(DEFAULT_CONVENTION if convention is None else convention)
    entry = stored("program", (name, conv.code))
    if not isinstance(entry, dict):
        return None
    try:
        f = build(entry["tree"], entry["parameter"])
        kind = str(entry["kind"])
    except (ProgramError, KeyError, TypeError, ValueError):
        return None
    w = inputs.positive(omega, "omega")
    g = inputs.gamma_value(DEFAULT_GAMMA if gamma is None else gamma)
    d = inputs.digits_value(digits)
    x = Fraction(w)

    def at(prec: int) -> Any:
        with ctx.workprec(prec):
            return f(to_arb(x))

    est = certified_form(at, kind, w, d + GUARD_DIGITS).scaled(g - 1)
    return result_of(name, inputs.text(w), inputs.text(g), conv.name, d, est)


__all__ = ["DEFAULT_CONVENTION", "DEFAULT_GAMMA", "GUARD_DIGITS", "remember", "remembered", "value"]
