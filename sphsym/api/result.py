"""What a user gets back: the estimate rendered to a decimal with a bound on that decimal.

Only digits the bound certifies are printed: the value is rounded to the requested
number of significant digits from an exact midpoint whose radius is far smaller, and
``error_bound`` bounds |printed value - true value| (radius plus the rounding),
rounded up.
"""

from __future__ import annotations

import html
import re
from collections.abc import Callable
from dataclasses import dataclass, field, fields
from typing import Any

from sphsym.evaluation.estimate import Estimate, render, render_parts
from sphsym.model.setting import DEFAULT_GAMMA

#: The keys of ``sphsym value --json``, in order.
JSON_KEYS = ("quantity", "omega", "gamma", "convention", "profile", "digits", "value", "error_bound", "method",
             "bound", "rigorous")
#: The profile of a Result that does not name one (the paper's Eq. 8 cubic spline).
PAPER_PROFILE = "monaghan-lattanzio"


@dataclass(frozen=True)
class Result:
    """One value as printed.

    Attributes
    ----------
    value : str
        Decimal string, ``digits`` significant digits (``bound == "relative"``), or
        ``digits`` decimal places (``bound == "absolute"``, used at a zero), or the
        exact value (``bound == "exact"``).
    error_bound : str
        Upper bound on |value - true value|, two digits, rounded up.  For a method
        that is not rigorous (``rigorous`` False) it is that method's own estimate.
    method : str
        What produced the estimate.
    estimate : Estimate
        The unrounded estimate behind the printed value (exact midpoint and radius).
    """

    quantity: str
    omega: str
    gamma: str
    convention: str
    digits: int
    value: str
    error_bound: str
    method: str
    bound: str = "relative"
    rigorous: bool = True
    #: The kernel profile the value is of (``sphsym.PROFILES``).
    profile: str = PAPER_PROFILE
    #: The Setting the value is of (None from the command line's SymPy-free path: the paper's kernel).
    setting: Any = field(default=None, repr=False, compare=False)
    #: The Estimate, or a function making it on first read (:attr:`estimate`): the lean path
    #: (:mod:`sphsym.api.lean`) renders from integers, and most callers never look at the
    #: exact Fractions behind the printed digits.
    source: Estimate | Callable[[], Estimate] | None = field(default=None, repr=False, compare=False)
    #: True when the whole ball is known to round to ``value`` (the lean path decided it);
    #: None when not decided here (:func:`sphsym.evaluation.estimate.rounds_uniquely` decides).
    correctly_rounded: bool | None = field(default=None, repr=False, compare=False)

    @property
    def estimate(self) -> Estimate | None:
        """The unrounded estimate behind the printed value (exact midpoint and radius)."""
        source = self.source
        if source is not None and not isinstance(source, Estimate):
            source = source()
            object.__setattr__(self, "source", source)
        return source

    def as_dict(self) -> dict:
        return {f.name: getattr(self, f.name) for f in fields(self)
                if f.name not in ("source", "correctly_rounded", "setting")}

    def __float__(self) -> float:
        return float(self.value)

    def _status(self) -> str:
        return "rigorous" if self.rigorous else "estimate"

    def _repr_latex_(self) -> str:
        r"""The value with its bound, typeset for Jupyter (``text/latex``).

        Example
        -------
        >>> import sphsym
        >>> print(sphsym.value("dvx", "2", digits=12)._repr_latex_())  # doctest: +ELLIPSIS
        $\mathrm{dv}_{x}(\omega=2) = -2.21231127511 \pm ...\times10^{-12}\quad\text{(paper; ...; rigorous)}$
        """
        where = rf"(\omega={latex_number(self.omega)})" if self.omega else ""
        if self.gamma and self.gamma != str(DEFAULT_GAMMA):
            where = where[:-1] + rf", \gamma={latex_number(self.gamma)})" if where else rf"(\gamma={latex_number(self.gamma)})"
        bound = r"\ \text{(exact)}" if self.bound == "exact" else rf" \pm {latex_number(self.error_bound)}"
        note = latex_text(f"({self.convention}; {self.method}; {self._status()})")
        return f"${quantity_latex(self.quantity)}{where} = {latex_number(self.value)}{bound}\\quad{note}$"

    def _repr_html_(self) -> str:
        """The value with its bound as a small HTML table (every field escaped).

        Example
        -------
        >>> import sphsym
        >>> "<table" in sphsym.value("dvx", "2", digits=12)._repr_html_()
        True
        """
        bound = "exact" if self.bound == "exact" else html_number(self.error_bound)
        cells = [("quantity", html.escape(self.quantity)), ("omega", html.escape(self.omega)),
                 ("gamma", html.escape(self.gamma)), ("convention", html.escape(self.convention)),
                 ("value", f"<code>{html.escape(self.value)}</code>"), ("error bound", "&plusmn; " + bound),
                 ("method", html.escape(self.method)), ("status", self._status())]
        return html_table([name for name, _ in cells], [[cell for _, cell in cells]], raw=True)


def result_of(quantity: str, omega: str, gamma: str, convention: str, digits: int, est: Estimate | Any, *,
              rendered: tuple[str, str] | None = None, setting: Any = None) -> Result:
    """``est`` rendered to ``digits`` digits as the Result a user gets (the one place a Result is made).

    ``est`` is an Estimate, or a :class:`sphsym.api.lean.Ball` (integer parts, its Estimate
    made only if read); ``rendered`` is the (value, error_bound) that
    :func:`~sphsym.evaluation.estimate.render_if_unique` already made of a Ball."""
    if isinstance(est, Estimate):
        text, bound, status = render(est, digits)
        source: Any = est
    else:
        text, bound, status = (*rendered, est.status) if rendered else render_parts(*est.parts, est.status, digits)
        source = est.to_estimate
    # The frozen dataclass's own __init__ sets each of the 13 fields through object.__setattr__;
    # filling __dict__ at once is the same object at a third of the cost (a Result per value of a
    # 1000-value batch).
    result = object.__new__(Result)
    result.__dict__.update(quantity=quantity, omega=omega, gamma=gamma, convention=convention, digits=digits,
                           value=text, error_bound=bound, method=est.method, bound=status, rigorous=est.rigorous,
                           source=source, correctly_rounded=True if rendered else None,
                           profile=PAPER_PROFILE if setting is None else setting.profile.name, setting=setting)
    return result


def result_template(quantity: str, gamma: str, convention: str, digits: int, setting: Any) -> dict:
    """What every Result of one parsed request shares (:func:`lean_result` fills in the rest)."""
    return dict(quantity=quantity, gamma=gamma, convention=convention, digits=digits, bound="relative",
                rigorous=True, correctly_rounded=True, setting=setting,
                profile=PAPER_PROFILE if setting is None else setting.profile.name)


def lean_result(template: dict, omega: str, value: str, error_bound: str, est: Any) -> Result:
    """The Result :func:`result_of` makes of a lean Ball whose rendering is already decided
    (``rendered``): the request's shared fields copied at once, four set per value."""
    result = object.__new__(Result)
    d = result.__dict__
    d.update(template)
    d["omega"], d["value"], d["error_bound"], d["method"], d["source"] = omega, value, error_bound, est.method, \
        est.to_estimate
    return result


#: The quantity families' symbols (``dv`` with component ``x`` is ``dv_x``).
_FAMILY_LATEX = {"dv": r"\mathrm{dv}", "S": "S", "Ez": "E", "zeroth": r"\mathrm{zeroth}", "first": r"\mathrm{first}",
                 "normalisation": r"\mathrm{N}", "eq32": r"K_{32}"}


def latex_text(text: str) -> str:
    r"""``text`` as ``\text{...}`` safe in LaTeX and MathJax: the specials escaped, and backslash,
    caret and tilde (which text mode cannot escape) set as math symbols.

    Example
    -------
    >>> print(latex_text("a_b {c} $5 50%"))
    \text{a\_b \{c\} \$5 50\%}
    """
    out = []
    for ch in str(text):
        if ch in "#$%&_{}":
            out.append("\\" + ch)
        elif ch in "\\^~":
            out.append({"\\": r"}\backslash\text{", "^": r"}\hat{}\text{", "~": r"}\sim\text{"}[ch])
        elif ch.isprintable():
            out.append(ch)
    return r"\text{" + "".join(out) + "}"


_NUMBER = re.compile(r"([+-]?[0-9]*\.?[0-9]+)[eE]([+-]?)0*([0-9]+)")


def latex_number(text: str) -> str:
    r"""A decimal, fraction or E-notation string as LaTeX (``4.9E-12`` -> ``4.9\times10^{-12}``);
    anything else becomes escaped text.

    Example
    -------
    >>> print(latex_number("4.9E-12"), latex_number("-5/3"), latex_number("0.5"))
    4.9\times10^{-12} -5/3 0.5
    """
    text = str(text)
    m = _NUMBER.fullmatch(text)
    if m:
        sign = "-" if m.group(2) == "-" else ""
        return f"{m.group(1)}\\times10^{{{sign}{m.group(3)}}}"
    if re.fullmatch(r"[+-]?[0-9]+(\.[0-9]*)?(/[0-9]+)?", text):
        return text
    return latex_text(text)


def html_number(text: str) -> str:
    """A decimal in E-notation as HTML (``4.9E-12`` -> ``4.9&times;10<sup>-12</sup>``), else escaped.

    Example
    -------
    >>> html_number("4.9E-12")
    '4.9&times;10<sup>-12</sup>'
    """
    m = _NUMBER.fullmatch(str(text))
    if m:
        return f"{m.group(1)}&times;10<sup>{'-' if m.group(2) == '-' else ''}{m.group(3)}</sup>"
    return html.escape(str(text))


def quantity_latex(name: str) -> str:
    r"""A quantity's symbol: ``dvx`` -> ``\mathrm{dv}_{x}``, ``Sxx`` -> ``S^{xx}``, ``first.xy`` ->
    ``\mathrm{first}_{xy}``, ``Ezcorr`` -> ``E_{z,\mathrm{corr}}``; an unknown name as text.

    Example
    -------
    >>> print(quantity_latex("dvz"), quantity_latex("Szz"))
    \mathrm{dv}_{z} S^{zz}
    """
    name = str(name)
    if name == "Ezcorr":
        return r"E_{z,\mathrm{corr}}"
    family, dot, comp = name.partition(".")
    if not dot:
        m = re.fullmatch(r"(dv|S|Ez|normalisation)([xyz]*)", name)
        if m is None:
            return latex_text(name)
        family, comp = m.group(1), m.group(2)
        if family == "Ez":
            comp = "z"
    symbol = _FAMILY_LATEX.get(family)
    if symbol is None:
        return latex_text(name)
    if not comp:
        return symbol
    if re.fullmatch(r"[xyz]+", comp):
        return f"{symbol}^{{{comp}}}" if family == "S" else f"{symbol}_{{{comp}}}"
    return f"{symbol}_{{{latex_text(comp)}}}"


def html_table(header: list[str], rows: list[list[object]], *, raw: bool = False) -> str:
    """A small HTML table; every cell is escaped unless ``raw`` (cells the caller escaped itself).

    Example
    -------
    >>> html_table(["a"], [["<b>"]])
    '<table><thead><tr><th>a</th></tr></thead><tbody><tr><td>&lt;b&gt;</td></tr></tbody></table>'
    """
    def cell(x: object) -> str:
        return str(x) if raw else html.escape(str(x))

    head = "".join(f"<th>{html.escape(str(h))}</th>" for h in header)
    body = "".join("<tr>" + "".join(f"<td>{cell(x)}</td>" for x in row) + "</tr>" for row in rows)
    return f"<table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"


__all__ = ["JSON_KEYS", "Result", "html_number", "html_table", "latex_number", "latex_text", "lean_result",
           "quantity_latex", "result_of", "result_template"]
