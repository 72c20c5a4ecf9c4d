"""A closed form as a program over arb balls, built from plain data without SymPy.

The command line's ``value`` must start in well under half a second, and SymPy's import
alone takes 0.25-0.45 s here.  So a derived form A + B L(s) is also kept (by
:mod:`sphsym.api.quantities`) as the plain-data tree that :mod:`sphsym.derivation.serial`
writes -- ``["Add", [...]]``, ``["Pow", [base, exp]]``, ``["Function", "AtanRatio", [...]]``
-- and this module turns that tree into nested closures over arb, the way the backends'
``arb`` table does for a SymPy expression.  It knows numbers, the one parameter, pi,
+, *, integer and half-integer powers and the two bases; anything else is
:class:`ProgramError`, and the caller falls back to the SymPy path.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from flint import arb, fmpq

from sphsym.evaluation.basis import arb_asinh_ratio, arb_atan_ratio

Node = Callable[[arb], arb]
FUNCTIONS: dict[str, Callable[[arb], arb]] = {"AtanRatio": arb_atan_ratio, "AsinhRatio": arb_asinh_ratio}
MAX_NODES = 10_000


def fold(parts: list[Callable[[Any], Any]], *, product: bool) -> Callable[[Any], Any]:
    """The node summing (or multiplying) its parts' values left to right, in the parts' order:
    shared with the backends' SymPy compiler, so a program and a compiled expression do the
    same operations in the same order (and give the same ball)."""
    first, rest = parts[0], parts[1:]
    if product:
        def mul(env: Any) -> Any:
            total = first(env)
            for p in rest:
                total = total * p(env)
            return total
        return mul

    def add(env: Any) -> Any:
        total = first(env)
        for p in rest:
            total = total + p(env)
        return total
    return add


class ProgramError(ValueError):
    """A tree this module does not evaluate (use the SymPy path)."""


def build(tree: Any, parameter: str) -> Node:
    """The program of ``tree`` as a function of the arb value of ``parameter``."""
    count = [0]
    return _node(tree, parameter, count)


def _node(t: Any, name: str, count: list[int]) -> Node:
    count[0] += 1
    if count[0] > MAX_NODES or not isinstance(t, list) or not t or not isinstance(t[0], str):
        raise ProgramError("not a program tree")
    head = t[0]
    if head == "Integer":
        n = int(t[1])
        return lambda x: arb(n)
    if head == "Rational":
        p, q = int(t[1]), int(t[2])
        return lambda x: arb(fmpq(p, q))
    if head == "Symbol":
        if t[1] != name:
            raise ProgramError(f"unknown symbol {t[1]!r}")
        return lambda x: x
    if head == "Constant" and t[1] == "pi":
        return lambda x: arb.pi()
    if head in ("Add", "Mul"):
        return fold([_node(a, name, count) for a in t[1]], product=head == "Mul")
    if head == "Pow":
        base, exp = t[1]
        b = _node(base, name, count)
        if exp[0] == "Integer":
            n = int(exp[1])
            return (lambda x: b(x) ** n) if n >= 0 else (lambda x: 1 / b(x) ** (-n))
        if exp[0] == "Rational" and int(exp[2]) == 2:  # b**(n/2) = sqrt(b)**n
            n = int(exp[1])
            return (lambda x: b(x).sqrt() ** n) if n >= 0 else (lambda x: 1 / b(x).sqrt() ** (-n))
        raise ProgramError("a power that is not integer or half-integer")
    if head == "Function" and t[1] in FUNCTIONS and len(t[2]) == 1:
        f, arg = FUNCTIONS[t[1]], _node(t[2][0], name, count)
        return lambda x: f(arg(x))
    raise ProgramError(f"no program for {head}")


__all__ = ["FUNCTIONS", "ProgramError", "build", "fold"]
