"""A parser for untrusted expressions such as ``h0*exp(eps*P4(cos(theta)))``.

Scene files come from other people, so their expressions are never handed to
``eval``, ``sympify`` or ``parse_expr``.  This is a small recursive-descent parser that
builds SymPy objects from their parts (``sp.Add``, ``sp.Mul``, ``sp.Pow``) and knows
only:

* numbers: ASCII decimals (``0.25``, ``1e-3``), read exactly as rationals;
* names: ``theta``, ``phi``, ``h0``, ``pi``, ``E`` and the parameters the caller
  declares;
* operators ``+ - * / ^ **`` and parentheses;
* the functions in :data:`FUNCTIONS` and the Legendre polynomials ``P0`` ... ``P8``.

Limits (so that no input is expensive to reject): at most :data:`MAX_LENGTH`
characters, nesting depth :data:`MAX_DEPTH`, numbers of at most 40 characters (decimal
exponent within +-100) and
numeric exponents of magnitude at most :data:`MAX_POWER`.  Every error is an
:class:`~sphsym.errors.InputError` that names the position and what is accepted.
"""

from __future__ import annotations

import re
from fractions import Fraction

import sympy as sp

from sphsym.errors import InputError
from sphsym.model.symbols import h0, phi, theta

MAX_LENGTH, MAX_DEPTH, MAX_POWER = 2000, 60, 64
FUNCTIONS = {"sin": sp.sin, "cos": sp.cos, "tan": sp.tan, "exp": sp.exp, "log": sp.log, "sqrt": sp.sqrt,
             "abs": sp.Abs, "asin": sp.asin, "acos": sp.acos, "atan": sp.atan, "sinh": sp.sinh,
             "cosh": sp.cosh, "tanh": sp.tanh}
CONSTANTS = {"pi": sp.pi, "E": sp.E}
_TOKEN = re.compile(r"\s*(?:(?P<num>[0-9]+(?:\.[0-9]*)?(?:[eE][+-]?[0-9]+)?|\.[0-9]+(?:[eE][+-]?[0-9]+)?)"
                    r"|(?P<name>[A-Za-z_][A-Za-z0-9_]*)|(?P<op>\*\*|[-+*/^(),]))")
_LEGENDRE = re.compile(r"P([0-8])")


def parse(text: str, *, parameters: dict[str, sp.Symbol] | None = None, what: str = "expression") -> sp.Expr:
    """``text`` as a SymPy expression in theta, phi, h0 and the declared ``parameters``."""
    if not isinstance(text, str):
        raise InputError(f"{what} must be a string, not {type(text).__name__}")
    if len(text) > MAX_LENGTH:
        raise InputError(f"{what} is {len(text)} characters long; accepted: at most {MAX_LENGTH}")
    if not text.isascii():
        raise InputError(f"{what} has characters other than ASCII; accepted: digits, names, + - * / ^ ( ) ,")
    return _Parser(text, dict(parameters or {}), what).run()


class _Parser:
    def __init__(self, text: str, parameters: dict[str, sp.Symbol], what: str) -> None:
        self.text, self.what = text, what
        self.names: dict[str, sp.Expr] = {"theta": theta, "phi": phi, "h0": h0, **CONSTANTS}
        for name, sym in parameters.items():
            if name in self.names or name in FUNCTIONS or _LEGENDRE.fullmatch(name):
                raise InputError(f"parameter name {name!r} is taken; choose another")
            self.names[name] = sym
        self.tokens = self._tokenize()
        self.i = 0
        self.depth = 0

    def _fail(self, why: str, pos: int | None = None) -> InputError:
        where = pos if pos is not None else (self.tokens[self.i][2] if self.i < len(self.tokens) else len(self.text))
        return InputError(f"{self.what}: {why} at character {where + 1}; accepted: numbers, theta, phi, h0, pi, E, "
                          f"declared parameters, + - * / ^, and {', '.join(FUNCTIONS)}, P0..P8")

    def _tokenize(self) -> list[tuple[str, str, int]]:
        out, pos = [], 0
        while pos < len(self.text):
            if self.text[pos:].strip() == "":
                break
            m = _TOKEN.match(self.text, pos)
            if not m or m.end() == pos:
                raise self._fail(f"unexpected {self.text[pos:].lstrip()[:1]!r}", pos)
            kind = m.lastgroup
            value = m.group(kind)
            if kind == "num" and (len(value) > 40 or ("e" in value.lower()
                                                     and abs(int(value.lower().split("e")[1])) > 100)):
                raise self._fail("a number longer than 40 characters or with an exponent beyond +-100", m.start(kind))
            out.append((kind, value, m.start(kind)))
            pos = m.end()
        if not out:
            raise InputError(f"{self.what} is empty; give an expression such as h0*(1 + cos(theta)**2/4)")
        return out

    def _peek(self) -> tuple[str, str, int] | None:
        return self.tokens[self.i] if self.i < len(self.tokens) else None

    def _take(self, value: str | None = None) -> tuple[str, str, int]:
        tok = self._peek()
        if tok is None or (value is not None and tok[1] != value):
            raise self._fail(f"expected {value!r}" if value else "unexpected end")
        self.i += 1
        return tok

    def run(self) -> sp.Expr:
        expr = self._sum()
        if self._peek() is not None:
            raise self._fail(f"unexpected {self._peek()[1]!r}")
        return expr

    def _nest(self) -> None:
        self.depth += 1
        if self.depth > MAX_DEPTH:
            raise self._fail(f"nested deeper than {MAX_DEPTH}")

    def _sum(self) -> sp.Expr:
        terms = [self._product()]
        while (tok := self._peek()) and tok[1] in "+-" and tok[0] == "op":
            self._take()
            nxt = self._product()
            terms.append(nxt if tok[1] == "+" else -nxt)
        return sp.Add(*terms)

    def _product(self) -> sp.Expr:
        factors = [self._unary()]
        while (tok := self._peek()) and tok[0] == "op" and tok[1] in ("*", "/"):
            self._take()
            nxt = self._unary()
            factors.append(nxt if tok[1] == "*" else sp.Pow(nxt, -1))
        return sp.Mul(*factors)

    def _unary(self) -> sp.Expr:
        tok = self._peek()
        if tok and tok[0] == "op" and tok[1] in "+-":
            self._take()
            self._nest()
            inner = self._unary()
            self.depth -= 1
            return inner if tok[1] == "+" else -inner
        return self._power()

    def _power(self) -> sp.Expr:
        base = self._atom()
        tok = self._peek()
        if tok and tok[0] == "op" and tok[1] in ("^", "**"):
            self._take()
            self._nest()
            exponent = self._unary()
            self.depth -= 1
            if exponent.is_number and exponent.is_Rational and abs(exponent) > MAX_POWER:
                raise self._fail(f"a numeric exponent beyond +-{MAX_POWER}")
            return sp.Pow(base, exponent)
        return base

    def _atom(self) -> sp.Expr:
        kind, value, pos = self._take()
        if kind == "num":
            return sp.Rational(Fraction(value))  # exact: "0.1" is 1/10
        if kind == "name":
            if self._peek() and self._peek()[1] == "(":
                return self._call(value, pos)
            if value not in self.names:
                raise self._fail(f"unknown name {value!r}", pos)
            return self.names[value]
        if value == "(":
            self._nest()
            inner = self._sum()
            self.depth -= 1
            self._take(")")
            return inner
        raise self._fail(f"unexpected {value!r}", pos)

    def _call(self, name: str, pos: int) -> sp.Expr:
        self._take("(")
        self._nest()
        arg = self._sum()
        self.depth -= 1
        self._take(")")
        if name in FUNCTIONS:
            return FUNCTIONS[name](arg)
        m = _LEGENDRE.fullmatch(name)
        if m:
            return sp.legendre(int(m.group(1)), arg)
        raise self._fail(f"unknown function {name!r}", pos)


__all__ = ["CONSTANTS", "FUNCTIONS", "MAX_DEPTH", "MAX_LENGTH", "MAX_POWER", "parse"]
