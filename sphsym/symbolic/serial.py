"""Plain-data encoding of cached values: JSON that can build nothing but data.

Reading a cache entry must never run code, so nothing here names a class or function
to call from the entry's own text.  :func:`encode` turns a value into JSON-ready lists
and dicts; :func:`decode` rebuilds it and accepts only

* ``None``, ``bool``, ``int``, ``str``, ``list``, ``tuple``, ``dict`` (string or
  tagged keys) and :class:`fractions.Fraction`;
* SymPy numbers (integers, rationals), symbols with their assumptions, the constants
  in :data:`CONSTANTS`, ``Add``, ``Mul``, ``Pow``, ``Tuple`` and the functions in
  :data:`FUNCTIONS`;
* the dataclasses and SymPy function classes the *caller* lists in ``types`` (the
  cache's user knows what it stored; the entry does not get to say).

Anything else raises :class:`Unencodable` on the way in (the value is then simply not
stored) or :class:`Undecodable` on the way out (the entry is a miss), and so does a
malformed node (``["Integer"]``) or a numeric exponent beyond :data:`MAX_EXPONENT`
(``x**(10**4000)``, whose evaluation alone would hang or exhaust memory): reading a
forged entry costs a moment and ends in a miss, never an exception.  SymPy is used to
build expressions from their parts (``Add(*args)``), never to parse text.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterable
from fractions import Fraction
from typing import Any

import sympy as sp


class Unencodable(TypeError):
    """A value with a part that has no plain-data encoding: store nothing."""


class Undecodable(ValueError):
    """An entry that is not what its reader expects: treat it as a miss."""


CONSTANTS: dict[str, sp.Basic] = {
    "pi": sp.pi, "E": sp.E, "I": sp.I, "oo": sp.oo, "-oo": -sp.oo, "zoo": sp.zoo, "nan": sp.nan,
}
FUNCTIONS: dict[str, type] = {f.__name__: f for f in (
    sp.sin, sp.cos, sp.tan, sp.asin, sp.acos, sp.atan, sp.atan2, sp.sinh, sp.cosh, sp.tanh, sp.asinh,
    sp.acosh, sp.atanh, sp.log, sp.exp, sp.Abs, sp.sign, sp.hyper, sp.gamma, sp.legendre,
)}
_OPERATORS: dict[str, type] = {"Add": sp.Add, "Mul": sp.Mul, "Pow": sp.Pow, "Tuple": sp.Tuple}
#: Limits that keep a forged entry from costing more than a moment to reject.
MAX_DEPTH = 400
MAX_INT_DIGITS = 20_000
#: Largest |p| and q of a numeric exponent p/q: SymPy evaluates Pow(2, 10**4000) eagerly
#: (it would never return), and the derived expressions use exponents of a few units.
MAX_EXPONENT = 256


def _names(types: Iterable[type]) -> dict[str, type]:
    return {t.__qualname__: t for t in types}


def encode(value: Any) -> Any:
    """``value`` as JSON-ready data; raises :class:`Unencodable` for anything not listed above."""
    return _enc(value, 0)


def _enc(v: Any, depth: int) -> Any:
    if depth > MAX_DEPTH:
        raise Unencodable("nested too deeply")
    d = depth + 1
    if v is None or isinstance(v, (bool, str)):
        return v
    if isinstance(v, int):
        return {"int": str(v)} if abs(v) >= 2**53 else v
    if isinstance(v, Fraction):
        return {"fraction": [str(v.numerator), str(v.denominator)]}
    if isinstance(v, list):
        return [_enc(x, d) for x in v]
    if isinstance(v, tuple):
        return {"tuple": [_enc(x, d) for x in v]}
    if isinstance(v, dict):
        return {"dict": [[_enc(k, d), _enc(x, d)] for k, x in v.items()]}
    if isinstance(v, sp.Basic):
        return {"sympy": _enc_sympy(v, d)}
    if isinstance(v, type) and issubclass(v, sp.Function):
        return {"function": v.__qualname__}
    if dataclasses.is_dataclass(v) and not isinstance(v, type):
        fields = {f.name: _enc(getattr(v, f.name), d) for f in dataclasses.fields(v) if f.init}
        return {"dataclass": type(v).__qualname__, "fields": fields}
    raise Unencodable(f"no plain-data encoding for {type(v).__qualname__}")


def _enc_sympy(e: sp.Basic, depth: int) -> Any:
    if depth > MAX_DEPTH:
        raise Unencodable("expression nested too deeply")
    d = depth + 1
    if isinstance(e, sp.Integer):
        return ["Integer", str(int(e))]
    if isinstance(e, sp.Rational):
        return ["Rational", str(e.p), str(e.q)]
    if isinstance(e, sp.Symbol) and type(e) is sp.Symbol:
        return ["Symbol", e.name, {k: bool(v) for k, v in e._assumptions_orig.items()}]
    if e.is_Atom:
        for name, c in CONSTANTS.items():
            if e == c:
                return ["Constant", name]
        raise Unencodable(f"no plain-data encoding for SymPy {type(e).__qualname__}")
    args = [_enc_sympy(a, d) for a in e.args]
    for name, op in _OPERATORS.items():
        if type(e) is op:
            return [name, args]
    if isinstance(e, sp.Function) or isinstance(e, sp.hyper):
        return ["Function", type(e).__qualname__, args]
    raise Unencodable(f"no plain-data encoding for SymPy {type(e).__qualname__}")


def decode(data: Any, *, types: Iterable[type] = ()) -> Any:
    """Rebuild what :func:`encode` wrote, allowing only the dataclasses and SymPy function
    classes in ``types`` besides the fixed tables; raises :class:`Undecodable` otherwise."""
    allowed = _names(types)
    try:
        return _dec(data, allowed, 0)
    except Undecodable:
        raise
    except (TypeError, ValueError, KeyError, IndexError, AttributeError, RecursionError) as exc:
        raise Undecodable(f"malformed entry ({type(exc).__name__})") from None


def _int(text: Any) -> int:
    if not isinstance(text, str) or len(text) > MAX_INT_DIGITS or not text.lstrip("-").isdigit() \
            or not text.lstrip("-").isascii():
        raise Undecodable("malformed integer")
    return int(text)


def _dec(v: Any, allowed: dict[str, type], depth: int) -> Any:
    if depth > MAX_DEPTH:
        raise Undecodable("nested too deeply")
    d = depth + 1
    if v is None or isinstance(v, (bool, str, int)):
        return v
    if isinstance(v, list):
        return [_dec(x, allowed, d) for x in v]
    if not isinstance(v, dict) or len(v) not in (1, 2):
        raise Undecodable("unexpected value")
    (tag, body), *rest = v.items()
    if tag == "int":
        return _int(body)
    if tag == "fraction":
        return Fraction(_int(body[0]), _int(body[1]))
    if tag == "tuple":
        return tuple(_dec(x, allowed, d) for x in body)
    if tag == "dict":
        return {_hashable(_dec(k, allowed, d)): _dec(x, allowed, d) for k, x in body}
    if tag == "sympy":
        return _dec_sympy(body, allowed, d)
    if tag == "function":
        cls = allowed.get(body)
        if not (isinstance(cls, type) and issubclass(cls, sp.Function)):
            raise Undecodable(f"function class {body!r} not expected here")
        return cls
    if tag == "dataclass":
        cls = allowed.get(body)
        if cls is None or not dataclasses.is_dataclass(cls):
            raise Undecodable(f"record type {body!r} not expected here")
        fields = rest[0][1] if rest and rest[0][0] == "fields" else None
        names = {f.name for f in dataclasses.fields(cls) if f.init}
        if not isinstance(fields, dict) or set(fields) - names:
            raise Undecodable(f"fields of {body!r} do not match")
        return cls(**{k: _dec(x, allowed, d) for k, x in fields.items()})
    raise Undecodable(f"unknown tag {tag!r}")


def _hashable(k: Any) -> Any:
    if isinstance(k, list):
        raise Undecodable("a list cannot be a key")
    return k


def _dec_sympy(node: Any, allowed: dict[str, type], depth: int) -> sp.Basic:
    if depth > MAX_DEPTH:
        raise Undecodable("expression nested too deeply")
    d = depth + 1
    if not isinstance(node, list) or not node or not isinstance(node[0], str):
        raise Undecodable("malformed expression")
    head = node[0]
    if head == "Integer":
        return sp.Integer(_int(node[1]))
    if head == "Rational":
        return sp.Rational(_int(node[1]), _int(node[2]))
    if head == "Symbol":
        name, assumptions = node[1], node[2]
        if not isinstance(name, str) or not isinstance(assumptions, dict) \
                or not all(isinstance(x, bool) for x in assumptions.values()):
            raise Undecodable("malformed symbol")
        return sp.Symbol(name, **assumptions)
    if head == "Constant":
        return CONSTANTS[node[1]]
    if head == "Pow":
        if not isinstance(node[1], list) or len(node[1]) != 2:
            raise Undecodable("malformed power")
        base, exp = (_dec_sympy(a, allowed, d) for a in node[1])
        if isinstance(exp, sp.Rational) and (abs(exp.p) > MAX_EXPONENT or exp.q > MAX_EXPONENT):
            raise Undecodable("an exponent beyond what a derivation holds")
        return sp.Pow(base, exp)
    if head in _OPERATORS:
        if not isinstance(node[1], list):
            raise Undecodable("malformed operator")
        return _OPERATORS[head](*[_dec_sympy(a, allowed, d) for a in node[1]])
    if head == "Function":
        cls = FUNCTIONS.get(node[1]) or allowed.get(node[1])
        if not (isinstance(cls, type) and issubclass(cls, (sp.Function, sp.hyper))):
            raise Undecodable(f"function {node[1]!r} not expected here")
        args = [_dec_sympy(a, allowed, d) for a in node[2]]
        return cls(*args)
    raise Undecodable(f"unknown expression node {head!r}")


__all__ = ["CONSTANTS", "FUNCTIONS", "MAX_EXPONENT", "Undecodable", "Unencodable", "decode", "encode"]
