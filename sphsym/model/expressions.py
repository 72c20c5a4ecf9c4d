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
numeric exponents of magnitude at most :data:`MAX_POWER`, numbers built by powers of at
most :data:`MAX_DIGITS` digits (SymPy computes ``9^64^...`` eagerly), polynomial degree at
most :data:`MAX_DEGREE` and at most :data:`MAX_NODES` distinct sub-expressions (nested
``P8(P8(P8(q)))`` is short to type but long to integrate).  Every error is an
:class:`~sphsym.errors.InputError` that names the position and what is accepted.

Singular constants are refused where they are built: ``log(0)``, ``1/0`` and
``tan(pi/2)`` evaluate to SymPy's ``zoo`` (and ``0*zoo`` to ``nan``), which no backend can
evaluate; an expression containing ``zoo``, ``oo`` or ``nan`` anywhere is refused, naming
the sub-expression that produced it.
"""

from __future__ import annotations

import re
from fractions import Fraction

import sympy as sp

from sphsym.errors import InputError
from sphsym.model.symbols import h0, phi, theta

MAX_LENGTH, MAX_DEPTH, MAX_POWER = 2000, 60, 64
#: Bounds against compounding blow-ups: a number made by powers, the polynomial degree in the
#: symbols (function calls count as one symbol) and the distinct nodes of the parsed tree.
MAX_DIGITS, MAX_DEGREE, MAX_NODES = 1000, 64, 5000
#: SymPy's values for "no finite value": complex infinity (1/0, log(0)), +-infinity, not-a-number.
SINGULAR = frozenset({sp.zoo, sp.oo, -sp.oo, sp.nan})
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
        self._check_whole(expr)
        return expr

    def _end(self) -> int:
        """The character just after the last token taken."""
        kind, value, pos = self.tokens[self.i - 1]
        return pos + len(value)

    def _finite(self, node: sp.Expr, start: int) -> sp.Expr:
        """``node``, the value of the source from token ``start`` to here, unless SymPy
        evaluated it to (or around) a singular constant: that is refused naming the source.

        Only the node and its direct arguments are looked at: every deeper part was
        checked when it was built, so a new zoo/oo/nan can only appear at this level."""
        bad = next((a for a in (node, *node.args) if a in SINGULAR), None)
        if bad is not None:
            part = self.text[self.tokens[start][2]:self._end()].strip()
            raise InputError(f"{self.what}: {self.text.strip()} contains a singular constant ({part} = {bad}); "
                             f"accepted: {self._finite_hint()}")
        return node

    def _finite_hint(self) -> str:
        """What is accepted instead of a singular constant, in the terms of the caller."""
        where = "every direction" if self.what.startswith("shape") else "every value of its variables"
        return f"an expression finite for {where} (no 1/0, log(0), tan(pi/2))"

    def _check_whole(self, expr: sp.Expr) -> None:
        """Bounds on the finished tree, walked once per distinct node (a nested P8 shares its
        argument, so a walk of the tree as printed would be exponential)."""
        nodes: dict[sp.Basic, int] = {}  # distinct node -> polynomial degree bound
        stack: list[tuple[sp.Basic, bool]] = [(expr, False)]
        while stack:
            node, done = stack.pop()
            if node in nodes:
                continue
            if not done:
                stack.append((node, True))
                stack.extend((a, False) for a in node.args if a not in nodes)
                continue
            if node in SINGULAR:
                raise InputError(f"{self.what}: {self.text.strip()} contains a singular constant ({node}); "
                                 f"accepted: {self._finite_hint()}")
            nodes[node] = _degree(node, nodes)
            if len(nodes) > MAX_NODES:
                raise InputError(f"{self.what}: the expression has more than {MAX_NODES} distinct parts once "
                                 f"built; accepted: a smaller expression")
        if nodes[expr] > MAX_DEGREE:
            raise InputError(f"{self.what}: {self.text.strip()[:80]} has polynomial degree up to {nodes[expr]} "
                             f"(nested powers or Legendre polynomials); accepted: degree at most {MAX_DEGREE}")

    def _nest(self) -> None:
        self.depth += 1
        if self.depth > MAX_DEPTH:
            raise self._fail(f"nested deeper than {MAX_DEPTH}")

    def _sum(self) -> sp.Expr:
        start = self.i
        terms = [self._product()]
        while (tok := self._peek()) and tok[1] in "+-" and tok[0] == "op":
            self._take()
            nxt = self._product()
            terms.append(nxt if tok[1] == "+" else self._finite(-nxt, start))
        return self._finite(sp.Add(*terms), start) if len(terms) > 1 else terms[0]

    def _product(self) -> sp.Expr:
        start = self.i
        factors = [self._unary()]
        while (tok := self._peek()) and tok[0] == "op" and tok[1] in ("*", "/"):
            self._take()
            nxt = self._unary()
            factors.append(nxt if tok[1] == "*" else self._finite(sp.Pow(nxt, -1), start))
        return self._finite(sp.Mul(*factors), start) if len(factors) > 1 else factors[0]

    def _unary(self) -> sp.Expr:
        start = self.i
        tok = self._peek()
        if tok and tok[0] == "op" and tok[1] in "+-":
            self._take()
            self._nest()
            inner = self._unary()
            self.depth -= 1
            return inner if tok[1] == "+" else self._finite(-inner, start)
        return self._power()

    def _power(self) -> sp.Expr:
        start = self.i
        base = self._atom()
        tok = self._peek()
        if tok and tok[0] == "op" and tok[1] in ("^", "**"):
            self._take()
            self._nest()
            exponent = self._unary()
            self.depth -= 1
            if exponent.is_number and exponent.is_Rational and abs(exponent) > MAX_POWER:
                raise self._fail(f"a numeric exponent beyond +-{MAX_POWER}")
            if base.is_Rational and exponent.is_Integer:  # SymPy would compute it at once: bound its size first
                digits = int(abs(int(exponent)) * max(base.p.bit_length(), base.q.bit_length()) * 0.30103) + 1
                if digits > MAX_DIGITS:
                    part = self.text[self.tokens[start][2]:self._end()].strip()
                    raise InputError(f"{self.what}: {part[:80]} is a number of about {digits} digits; accepted: "
                                     f"numbers of at most {MAX_DIGITS} digits")
            return self._finite(sp.Pow(base, exponent), start)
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
        start = self.i - 1
        if name not in FUNCTIONS and not _LEGENDRE.fullmatch(name):  # before its arguments: max(a, b) names max
            raise self._fail(f"unknown function {name!r}", pos)
        self._take("(")
        self._nest()
        arg = self._sum()
        self.depth -= 1
        self._take(")")
        if name in FUNCTIONS:
            return self._finite(FUNCTIONS[name](arg), start)
        m = _LEGENDRE.fullmatch(name)
        assert m is not None  # the name was checked before the arguments
        return self._finite(sp.legendre(int(m.group(1)), arg), start)


def _degree(node: sp.Basic, known: dict[sp.Basic, int]) -> int:
    """An upper bound on the polynomial degree of ``node`` in its symbols, from the bounds
    ``known`` of its arguments; a function call of a non-constant counts as one symbol (its
    argument is bounded on its own), and 0 means a constant.  Only ``known`` is read, never
    ``free_symbols``: SymPy recomputes that by walking the whole tree, exponential for a
    nested P8."""
    if not node.args:
        return 1 if node.is_Symbol else 0
    if node.is_Add:
        return max(known[a] for a in node.args)
    if node.is_Mul:
        return sum(known[a] for a in node.args)
    if node.is_Pow:
        base, exponent = node.args
        if exponent.is_Rational:
            return known[base] * int(sp.ceiling(abs(exponent)))
        return max(known[base], known[exponent], 1) if known[base] or known[exponent] else 0
    return 1 if any(known[a] for a in node.args) else 0


__all__ = ["CONSTANTS", "FUNCTIONS", "MAX_DEGREE", "MAX_DEPTH", "MAX_DIGITS", "MAX_LENGTH", "MAX_NODES", "MAX_POWER",
           "SINGULAR", "parse"]
