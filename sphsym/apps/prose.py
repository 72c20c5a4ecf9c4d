"""Check text (derived forms, evidence) as a referee reads it: SymPy's syntax typeset.

The ledger's checks describe what they derived in short sentences that embed SymPy's
string form (``limit integrand (sin(theta)**5 + sin(theta)**3)/(2*cos(theta)**2),
integral oo``).  That form is right for ``check.json`` (it parses back), but in a PDF
``**``, ``oo`` and ``Derivative(`` are noise.  :func:`latex` splits the text at its
separators (``; : , = -> ~`` outside parentheses), typesets every piece that is a SymPy
expression (parsed with nothing but SymPy's own classes, never ``eval`` of arbitrary
names: only identifiers, numbers, operators and parentheses reach the parser) with
SymPy's LaTeX printer, and escapes the rest as text; ``True``/``False`` read "yes"/"no".
"""

from __future__ import annotations

import re
from collections.abc import Callable

import sympy as sp

#: What a SymPy string form is made of: no quotes, dots of attributes, brackets or braces.
_EXPRESSION = re.compile(r"[A-Za-z0-9_ ]*(?:[-+*/()^ A-Za-z0-9_.]*)")
_SAFE = re.compile(r"[-+*/()A-Za-z0-9_. ,']+")
_IDENT = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")
_OPERATOR = re.compile(r"\*\*|[*/^]|\w\(|[+-]\s*\w|\boo\b|\bpi\b|\bomega\b|\btheta\b|\bsqrt\b")
_PROSE = re.compile(r"[A-Za-z]{3,}\s+[A-Za-z]{3,}")
_SEPARATORS = ("; ", ": ", ", ", ". ", " = ", " -> ", " ~ ", " <= ", " >= ", " < ", " > ")
_WORDS = {"True": "yes", "False": "no", "None": "none"}
_FUNCTIONS = {name: getattr(sp, name) for name in (
    "sin", "cos", "tan", "sqrt", "log", "exp", "atan", "atanh", "asin", "asinh", "acos", "Abs", "sign",
    "Derivative", "Integral", "hyper", "Piecewise", "Rational", "Integer", "Float", "Symbol", "Function",
    "Eq", "Max", "Min", "Heaviside", "erf", "gamma", "factorial", "binomial", "legendre")}
_CONSTANTS = {"pi": sp.pi, "oo": sp.oo, "I": sp.I, "E": sp.E, "zoo": sp.zoo}
#: Names of more than three letters that are mathematics, not words of the prose around it.
_MATH_NAMES = {"alpha", "beta", "gamma", "delta", "epsilon", "zeta", "theta", "kappa", "lambda", "omega",
               "sigma", "kappa", "chi", "psi", "sqrt"} | set(_FUNCTIONS) | set(_CONSTANTS)


def _is_word(name: str) -> bool:
    """A name of the prose (``integrand``, ``ellipsoid``) rather than a symbol (``x_i``, ``m2``)."""
    stem = name.split("_")[0]
    return len(stem) > 3 and stem.isalpha() and stem not in _MATH_NAMES


def _split(text: str) -> list[str]:
    """``text`` cut at the separators that lie outside mathematical parentheses (separators
    kept).  A parenthesis that opens prose ("(its last factor ...") does not hide the
    separators inside it; one that groups mathematics ("h(x, y, z)", "(sin(theta) + 1)") does."""
    out, stack, start, i = [], [], 0, 0
    while i < len(text):
        ch = text[i]
        if ch in "([{":
            prose = (i == 0 or text[i - 1].isspace()) and re.match(r"[(\[{]\s*[A-Za-z]{2,}\s", text[i:]) is not None
            stack.append(prose)
        elif ch in ")]}":
            if stack:
                stack.pop()
        elif not any(not p for p in stack):
            sep = next((s for s in _SEPARATORS if text.startswith(s, i)), None)
            if sep:
                out += [text[start:i], sep]
                i += len(sep)
                start = i
                continue
        i += 1
    out.append(text[start:])
    return [p for p in out if p]


def expression(text: str) -> sp.Basic | None:
    """``text`` as a SymPy expression when it is one (SymPy's string form), else None."""
    s = text.strip()
    if not s or not _SAFE.fullmatch(s) or not _OPERATOR.search(s) or s.count("(") != s.count(")"):
        return None
    if "__" in s or re.search(r"\.\s*[A-Za-z_]", s):  # no dunders, no attribute access
        return None
    if any(_is_word(name) for name in _IDENT.findall(s)):
        return None
    from sympy.parsing.sympy_parser import parse_expr, standard_transformations

    s = re.sub(r"([A-Za-z])'", r"\1_prime", s)  # f' (a derivative's name) as a symbol f_prime
    if "'" in s:
        return None
    names: dict[str, object] = {**_FUNCTIONS, **_CONSTANTS}
    for name in set(_IDENT.findall(s)) - set(names):
        # A name followed by ( is an undefined function (h(x, y, z)), any other a symbol.
        shown = name.replace("_prime", "'")
        names[name] = sp.Function(shown) if re.search(rf"\b{name}\(", s) else sp.Symbol(shown)
    try:
        expr = parse_expr(s, local_dict=names, global_dict={"__builtins__": {}, **names},
                          transformations=standard_transformations)
    except Exception:  # noqa: BLE001 - anything that does not parse stays text
        return None
    return expr if isinstance(expr, sp.Basic) else None


def _math(expr: sp.Basic) -> str:
    return "$" + sp.latex(expr) + "$"


def latex(text: object, escape: Callable[[str], str]) -> str:
    """``text`` as LaTeX: its SymPy expressions typeset, the rest passed through ``escape``."""
    out = []
    for piece in _split(str(text)):
        if piece in _SEPARATORS:
            out.append({" -> ": r" $\to$ ", " ~ ": r" $\sim$ "}.get(piece, escape(piece)))
            continue
        out.append(_piece(piece, escape))
    return "".join(out)


def _piece(piece: str, escape: Callable[[str], str]) -> str:
    # Closing punctuation and unmatched closing parentheses are text, not part of an expression.
    body = piece.rstrip(".;, ")
    while body.count(")") > body.count("(") and body.endswith(")"):
        body = body[:-1]
    if body != piece and body:
        return _piece(body, escape) + escape(piece[len(body):])
    stripped = piece.strip()
    if stripped in _WORDS:
        return piece.replace(stripped, _WORDS[stripped])
    if not _PROSE.search(stripped):
        expr = expression(stripped)
        if expr is not None:
            lead = piece[: len(piece) - len(piece.lstrip())]
            return lead + _math(expr)
    # Prose, perhaps ending in an expression ("limit integrand (sin(theta)**5 + ...)/2"):
    # the longest tail after a space that is an expression is typeset.
    spaces = [m.start() for m in re.finditer(r" ", piece)]
    for at in spaces:
        tail = piece[at + 1:]
        if _PROSE.search(tail):
            continue
        expr = expression(tail)
        if expr is not None:
            return _words(piece[: at + 1], escape) + _math(expr)
    return _words(piece, escape)


def _words(text: str, escape: Callable[[str], str]) -> str:
    """Prose: True/False as yes/no, ``x**2`` as x^2 with a real superscript."""
    text = re.sub(r"\b(True|False|None)\b", lambda m: _WORDS[m.group(1)], text)
    parts = re.split(r"\*\*(\(?[-0-9/.]+\)?|\w+)", text)
    out = [escape(parts[0])]
    for power, rest in zip(parts[1::2], parts[2::2]):
        out.append("$^{" + escape(power.strip("()")) + "}$" + escape(rest.replace("*", " ")))
    return "".join(out).replace("*", " ")


__all__ = ["expression", "latex"]
