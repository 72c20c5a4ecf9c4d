"""The record of one check: what the paper states, what was derived, and two verdicts.

Defined below ``derivations/`` (which builds these records) and below the ledger
(which runs them), so neither needs to import the other's caller.

Every entry gets two verdicts by one rule, :func:`verdicts_from`, applied to the
entry's own evidence:

* ``step``: does the line follow from the paper's previous line (or the stated
  premises) *as printed*?  An error is charged once, where it is made.
* ``exact``: is the line true under exact calculus from the paper's premises?  An
  inherited error makes every later line untrue, though each of its steps follows.
"""

from __future__ import annotations

import html
import re
from dataclasses import dataclass, field

from sphsym.api.result import html_table, latex_text
from sphsym.errors import SphsymError

VERDICTS = ("follows", "does-not-follow", "typo", "not-checkable")
FOLLOWS, DOES_NOT_FOLLOW, TYPO, NOT_CHECKABLE = VERDICTS


def verdicts_from(step_ok: bool | None, exact_ok: bool | None, *, resumes: bool = False) -> tuple[str, str]:
    """(step, exact) from the two comparisons of a check: the one rule for every entry.

    ``None`` means there is nothing to compare (a definition or a premise).  A line
    that matches neither the printed reading nor exact calculus is a typo when the
    chain resumes after it (``resumes``, set only for such a line): both verdicts say
    so, since the line carries no derivation of its own.  Otherwise each comparison
    gives follows or does-not-follow.
    """
    if step_ok is False and exact_ok is False and resumes:
        return TYPO, TYPO

    def one(ok: bool | None) -> str:
        return NOT_CHECKABLE if ok is None else FOLLOWS if ok else DOES_NOT_FOLLOW

    return one(step_ok), one(exact_ok)


class Prose(str):
    """Text that holds mathematics as SymPy objects, for the record of a check.

    Its value as a ``str`` is the plain form (``check.json``, the terminal, Markdown: SymPy's
    ``str`` of each object), so every reader of a check's text works unchanged; ``parts``
    keeps the objects themselves, so the report prints them with SymPy's LaTeX printer and
    never re-reads mathematics out of a string.  Built by :func:`say` and :func:`joined`.
    """

    parts: tuple[object, ...]

    def __new__(cls, *parts: object) -> Prose:
        flat: list[object] = []
        for part in parts:
            if isinstance(part, Prose):
                flat.extend(part.parts)
            elif isinstance(part, str):
                flat.append(part)
            elif _is_sympy(part):
                flat.append(part)
            else:
                flat.append(str(part))
        obj = super().__new__(cls, "".join(p if isinstance(p, str) else str(p) for p in flat))
        obj.parts = tuple(flat)
        return obj

    def __reduce__(self):  # pickled with its objects, not as the plain string
        return (Prose, self.parts)


def _is_sympy(x: object) -> bool:
    import sympy as sp  # lazy: 1.5 s (-X importtime); the ledger and apps.report import this module without SymPy

    return isinstance(x, sp.Basic | sp.MatrixBase)


def say(*parts: object) -> Prose:
    """Text and SymPy objects in reading order: ``say("limit ", expr, " as omega -> 0")``."""
    return Prose(*parts)


def joined(separator: str, items: object) -> Prose:
    """``separator.join(items)`` keeping the SymPy objects of every item that is :class:`Prose`."""
    parts: list[object] = []
    for i, item in enumerate(items):  # type: ignore[arg-type]
        if i:
            parts.append(separator)
        parts.append(item)
    return Prose(*parts)


def _as_bool(x: object) -> bool | None:
    """numpy and SymPy booleans become ``bool`` so a record pickles and compares plainly."""
    return None if x is None else bool(x)


@dataclass
class Check:
    """One row of ``sphsym check``.

    ``derived`` maps a convention (or reading) to the value or expression derived
    under it.  ``step_ok`` and ``exact_ok`` are the check's two comparisons (None: not
    checkable); ``resumes``, for a line that matches no reading, says whether a later line
    of the same chain matches again;
    ``step`` and ``exact`` are computed from them by :func:`verdicts_from`, never given.
    ``crosscheck`` is False when two independent methods disagreed; ``recorded`` is the
    (step, exact) pair of ``derivations/ledger.toml``.
    """

    id: str
    equation: str
    paper: str
    derived: dict[str, str]
    evidence: str
    step_ok: bool | None
    exact_ok: bool | None
    resumes: bool = False
    crosscheck: bool = True
    recorded: dict[str, str] | None = None
    step: str = field(init=False)
    exact: str = field(init=False)
    section: str = field(default="", init=False, compare=False)  # "section2".."section5", set by the ledger

    def __post_init__(self) -> None:
        self.step_ok, self.exact_ok = _as_bool(self.step_ok), _as_bool(self.exact_ok)
        self.resumes, self.crosscheck = bool(self.resumes), bool(self.crosscheck)
        self.step, self.exact = verdicts_from(self.step_ok, self.exact_ok, resumes=self.resumes)

    @property
    def pair(self) -> dict[str, str]:
        return {"step": self.step, "exact": self.exact}

    @property
    def matches_record(self) -> bool:
        return self.recorded is not None and self.recorded == self.pair

    def _repr_latex_(self) -> str:
        r"""The entry typeset for Jupyter (``text/latex``): id, equation, the line as printed, both verdicts.

        Example
        -------
        >>> c = Check("eq16", "Eq. 16", "h0^2*omega", {"all": "omega*h0^2"}, "SymPy", True, True)
        >>> print(c._repr_latex_())
        $\text{eq16 (Eq. 16)}:\ h_{0}^{2} \omega\quad\text{step: follows; exact: follows}$
        """
        head = latex_text(f"{self.id} ({self.equation})")
        verdicts = latex_text(f"step: {self.step}; exact: {self.exact}"
                              + ("" if self.crosscheck else "; methods disagree"))
        return f"${head}:\\ {expression_latex(self.paper)}\\quad{verdicts}$"

    def _repr_html_(self) -> str:
        """The entry as a small HTML table (every text escaped; the printed line typeset by MathJax).

        Example
        -------
        >>> c = Check("eq16", "Eq. 16", "<b>", {"all": "x"}, "SymPy", True, False)
        >>> "&lt;b&gt;" in c._repr_html_() and "<b>" not in c._repr_html_()
        True
        """
        latex = _parsed_latex(self.paper)
        paper = f"\\({html.escape(latex)}\\)" if latex is not None else f"<code>{html.escape(self.paper)}</code>"
        derived = "<br>".join(f"{html.escape(str(k))}: <code>{html.escape(str(v))}</code>" for k, v in self.derived.items())
        cells = [("id", html.escape(self.id)), ("equation", html.escape(self.equation)), ("paper", paper),
                 ("derived", derived), ("step", html.escape(self.step)), ("exact", html.escape(self.exact)),
                 ("crosscheck", "agree" if self.crosscheck else "disagree"), ("evidence", html.escape(self.evidence))]
        return html_table([n for n, _ in cells], [[c for _, c in cells]], raw=True)

    def as_dict(self) -> dict:
        """The JSON row: the record's text and both verdicts (the raw booleans stay internal)."""
        return {"id": self.id, "equation": self.equation, "paper": self.paper, "derived": self.derived,
                "step": self.step, "exact": self.exact, "evidence": self.evidence,
                "crosscheck": self.crosscheck, "recorded": self.recorded, "matches_record": self.matches_record}


_IDENT = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")


def _parsed_latex(text: str) -> str | None:
    """``text`` (SymPy's or the paper's plain notation, sides joined by `` = ``) as LaTeX, parsed by
    the package's safe parser (nothing evaluated); None when a side does not parse."""
    import sympy as sp  # lazy: 1.5 s (-X importtime), as above

    from sphsym.model.expressions import _LEGENDRE, CONSTANTS, FUNCTIONS, parse  # lazy: imports SymPy

    sides = []
    for side in str(text).split(" = "):
        names = {n for n in _IDENT.findall(side) if n not in FUNCTIONS and n not in CONSTANTS
                 and n not in ("theta", "phi", "h0") and not _LEGENDRE.fullmatch(n)}
        try:
            sides.append(sp.latex(parse(side, parameters={n: sp.Symbol(n) for n in names}, what="paper")))
        except (SphsymError, ValueError, TypeError, RecursionError):
            return None
    return " = ".join(sides)


def expression_latex(text: str) -> str:
    r"""A line of the paper as LaTeX: parsed and typeset where the safe parser reads it (a note in
    ``[...]`` after two spaces stays text), else the text itself, escaped.

    Example
    -------
    >>> print(expression_latex("(gamma - 1)*omega**2"))
    \omega^{2} \left(\gamma - 1\right)
    >>> print(expression_latex("h = h_0 (omega sin^2)"))
    \text{h = h\_0 (omega sin}\hat{}\text{2)}
    """
    body, sep, note = str(text).partition("  [")
    latex = _parsed_latex(body)
    out = latex if latex is not None else latex_text(body)
    return out + (r"\ " + latex_text("[" + note) if sep else "")
