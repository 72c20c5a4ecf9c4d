"""Text and mathematics as LaTeX, for the report and ``sphsym show --latex``: one printer.

Mathematics is printed from SymPy objects by SymPy's LaTeX printer (:func:`math`), never
re-read from a string.  Text is escaped (:func:`tex`): every character TeX gives a meaning
becomes its printed form, and the Unicode a check's prose uses for mathematics (θ, x̂ᵏ, ∂,
∞, →) becomes the LaTeX of that symbol; nothing else is changed, so what a check or the
ledger says reads back from the PDF as it was written.  A check's :class:`~sphsym.api.checks.Prose`
holds its SymPy objects beside its words (:func:`text` prints each with its own printer).
"""

from __future__ import annotations

import re

import sympy as sp
from sympy.printing.latex import LatexPrinter

from sphsym.api.checks import Prose
from sphsym.errors import InputError

#: Characters TeX gives a meaning, and typographic ones, as LaTeX text.
_ESCAPES = {"\\": r"\textbackslash{}", "{": r"\{", "}": r"\}", "$": r"\$", "&": r"\&", "#": r"\#",
            "^": r"\^{}", "_": r"\_", "%": r"\%", "~": r"\~{}", "<": r"$<$", ">": r"$>$", "|": r"$|$",
            "…": r"\ldots{}", "−": "$-$", "±": r"$\pm$", "≤": r"$\le$", "≥": r"$\ge$", "–": "--", "—": "---",
            "’": "'", "‘": "`", "“": "``", "”": "''"}
#: Mathematical characters of the prose, as math-mode LaTeX.
_MATH = {"α": r"\alpha", "β": r"\beta", "γ": r"\gamma", "δ": r"\delta", "ε": r"\varepsilon", "θ": r"\theta",
         "κ": r"\kappa", "λ": r"\lambda", "μ": r"\mu", "π": r"\pi", "ρ": r"\rho", "σ": r"\sigma", "φ": r"\phi",
         "χ": r"\chi", "ψ": r"\psi", "ω": r"\omega", "Ω": r"\Omega", "Δ": r"\Delta", "∂": r"\partial", "ẑ": r"\hat{z}",
         "∞": r"\infty", "→": r"\to", "∼": r"\sim", "≈": r"\approx", "≠": r"\neq", "·": r"\cdot", "×": r"\times",
         "√": r"\surd", "∫": r"\int", "∑": r"\sum", "∇": r"\nabla", "∈": r"\in", "↔": r"\leftrightarrow",
         "⁰": "^{0}", "¹": "^{1}", "²": "^{2}", "³": "^{3}", "⁴": "^{4}", "⁵": "^{5}", "⁶": "^{6}", "⁻": "^{-}",
         "ʰ": "^{h}", "ᵀ": "^{T}", "ᵏ": "^{k}", "ˡ": "^{l}", "ⁿ": "^{n}", "ˣ": "^{x}", "ʸ": "^{y}", "ᶻ": "^{z}", "ᵖ": "^{p}", "ᵠ": "^{q}",
         "₀": "_{0}", "₁": "_{1}", "₂": "_{2}", "₃": "_{3}", "ᵢ": "_{i}", "ⱼ": "_{j}", "ₖ": "_{k}", "ₗ": "_{l}"}
_HAT = "\u0302"  # combining circumflex: x̂
#: A range of numbered things ("Eqs. 20-21", "lines 2-3"): its hyphen is a range's en dash.
_RANGE = re.compile(r"\b(Eqs\.|Figs\.|lines|Sections|Sects\.|pp\.)(\s+)(\d+)-(\d+)\b")
#: A file name LaTeX reads as it is (``\includegraphics``, ``\input``): no character TeX or
#: graphicx gives a meaning (``{ } % # ^ ~ \`` and spaces), no path.
PLAIN_NAME = re.compile(r"[A-Za-z0-9._-]+")


def _one(ch: str) -> str:
    if ch in _MATH:
        return "$" + _MATH[ch] + "$"
    if ch in _ESCAPES:
        return _ESCAPES[ch]
    if 32 <= ord(ch) < 127:
        return ch
    return " " if ch.isspace() else "?"


def tex(text: object) -> str:
    """Plain text made safe for LaTeX (no math, no commands from the input).

    Every character TeX gives a meaning (``\\ { } % $ & # _ ^ ~``) becomes its printed form,
    so ``^^5c`` cannot form TeX's ``^^`` notation (each ``^`` is ``\\^{}``); a line break or
    other control character becomes a space (a blank line would end the paragraph inside a
    heading's argument); the prose's mathematical Unicode (θ, x̂, ᵏ, ∂, ∞) becomes its LaTeX
    symbol; other non-ASCII becomes ``?``.  A hyphen between two numbers after "Eqs." or
    "lines" is the range's en dash.
    """
    s = _RANGE.sub(lambda m: f"{m[1]}{m[2]}{m[3]}\u2013{m[4]}", str(text)).replace(" -> ", " → ")
    s = s.replace("+/-", "±").replace("<=", "≤").replace(">=", "≥")
    out, i = [], 0
    while i < len(s):
        ch = s[i]
        if i + 1 < len(s) and s[i + 1] == _HAT:
            inner = _MATH.get(ch, ch if ch.isascii() and ch.isalpha() else "?")
            out.append(rf"$\hat{{{inner}}}$")
            i += 2
            continue
        if ch == _HAT:
            i += 1
            continue
        # "--" would print as an en dash (a TeX ligature, even in typewriter type): a command's
        # "--out" must read back from the PDF as two hyphens, so they are kept apart.
        out.append("-{}" if ch == "-" and i + 1 < len(s) and s[i + 1] == "-" else _one(ch))
        i += 1
    joined = re.sub(r"(?<!\\)\$\$", "", "".join(out))  # adjacent symbols in one formula: $\hat{x}^{k}$
    # A run of sub- or superscript letters is one script: δₖₗ is \delta_{kl}, not a double subscript.
    for script in ("_", r"\^"):
        joined = re.sub(rf"({script}\{{[^{{}}$]*)\}}{script}\{{", r"\1", joined)
        joined = re.sub(rf"({script}\{{[^{{}}$]*)\}}{script}\{{", r"\1", joined)
    return joined


class _Printer(LatexPrinter):
    """SymPy's LaTeX printer, with the derivative of a plain symbol set as the paper sets it:
    ``\\frac{\\partial h}{\\partial \\theta}`` (``d`` for the time derivative ``dv/dt``), not
    ``\\frac{d}{d\\theta} h``."""

    def _print_Derivative(self, expr: sp.Derivative) -> str:
        f = expr.expr
        if not isinstance(f, sp.Symbol):
            return super()._print_Derivative(expr)
        d = "d" if all(str(v) == "t" for v, _ in expr.variable_count) else r"\partial"
        n = sum(int(count) for _, count in expr.variable_count)
        top = f"{d}^{{{n}}} {self._print(f)}" if n > 1 else f"{d} {self._print(f)}"
        bottom = " ".join(f"{d} {self._print(v)}" + (f"^{{{count}}}" if count > 1 else "")
                          for v, count in expr.variable_count)
        return rf"\frac{{{top}}}{{{bottom}}}"


def math(expr: sp.Basic, *, as_built: bool = False, long_fractions: bool = False) -> str:
    """A SymPy object as LaTeX (math mode), by SymPy's printer.  ``as_built`` keeps the terms
    in the order they were built (a transcription made with evaluation off, which is the
    order of the page) rather than SymPy's canonical order; ``long_fractions`` sets a fraction
    whose numerator is much wider than its denominator as 1/den (num), which a display can break."""
    settings: dict[str, object] = {"order": "none"} if as_built else {}
    if long_fractions:
        settings["long_frac_ratio"] = 2
    return _Printer(settings).doprint(expr)


#: A formula in a check's text longer than this (in LaTeX characters) is displayed, not set inline:
#: inline mathematics cannot break, so a long one runs past the margin.
INLINE_LIMIT = 90


def text(t: object, display: str = "multline*") -> str:
    """A check's text as LaTeX: the SymPy objects of a :class:`Prose` printed by :func:`math`
    in ``$...$`` (a long one in a ``display`` environment of its own unless ``display`` is empty,
    as in a caption), every other part escaped
    by :func:`tex`; plain text is only escaped."""
    if not isinstance(t, Prose):
        return tex(t)
    out = []
    for part in t.parts:
        if isinstance(part, str):
            out.append(tex(part))
            continue
        latex = math(part)
        out.append(f"${latex}$" if len(latex) <= INLINE_LIMIT or not display else
                   rf"\begin{{{display}}}{math(part, long_fractions=True)}\end{{{display}}}")
    return "".join(out)


def include_name(name: str, what: str = "figure") -> str:
    """A file name for ``\\includegraphics`` or ``\\input``, as given, or InputError: only
    ``[A-Za-z0-9._-]`` (``a}b.png`` would end the argument early, ``%`` comment out the rest)."""
    if not PLAIN_NAME.fullmatch(name) or name.startswith("."):
        raise InputError(f"{what} {name!r} cannot be included in LaTeX; accepted: file names of letters A-Z a-z, "
                         "digits, '.', '_' and '-' (not starting with '.')")
    return name


__all__ = ["PLAIN_NAME", "include_name", "math", "tex", "text"]
