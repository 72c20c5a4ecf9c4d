"""``sphsym report``: the derivation regenerated as LaTeX (and PDF), section by section.

Every number and equation in the document is generated here from the ledger run, the
package's values and the printed equations transcribed in ``derivations/``; none is
typed.  Long equations are set with ``breqn`` (``dmath*``), which breaks them over
lines.  The text is deterministic: two runs on the same inputs give the same bytes.
"""

from __future__ import annotations

import hashlib
import importlib
import os
import re
import shutil
import subprocess
import tempfile
from functools import lru_cache
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path

import sympy as sp

from sphsym.api import METHODS, coefficient
from sphsym.api.analysis import limits, roots
from sphsym.api.checks import Check
from sphsym.api.quantities import QUANTITIES
from sphsym.api.values import value
from sphsym.apps.figures import Figure
from sphsym.apps.outputs import output
from sphsym.apps.sections import (
    OPTIONAL_SECTIONS,
    _kernels,
    _left_out,
    _particles,
    _scenes,
    _speed,
    conservation_summary,
    missing_sections,
)
from sphsym.apps.sections import regular as _regular
from sphsym.apps.typeset import PLAIN_NAME, include_name, math, tex, text
from sphsym.derivations._helpers import evaluated
from sphsym.derivations.section3 import ROOT_X as PRINTED_ROOT_X
from sphsym.derivations.section3 import ROOT_Z as PRINTED_ROOT_Z
from sphsym.errors import SphsymError
from sphsym.ledger.run import SECTIONS
from sphsym.model.conventions import ALL, parse
from sphsym.model.setting import DEFAULT_GAMMA
from sphsym.version import __version__

SECTION_TITLES = {
    "section2": "Section 2: the SPH momentum equation for a kernel of arbitrary shape (Eqs. 1--12)",
    "section3": "Section 3: the ellipsoidal kernel (Eqs. 13--21)",
    "section4": "Section 4: scaling and noise (Eqs. 22--29)",
    "section5": "Section 5: the two-body interaction (Eqs. 30--35) and the closing claims",
}
_TO = {"0": "0", "oo": r"\infty"}
#: The ends and centre of Fig. 1's range, and the sign changes as the paper prints them
#: (transcribed once, in derivations/section3.py).
SUMMARY_OMEGAS = ("0.5", PRINTED_ROOT_X, "1", PRINTED_ROOT_Z, "2")
SUMMARY_READINGS = ("paper", "chain-angular-ratio", "consistent")
_PLAIN_NAME = PLAIN_NAME


@lru_cache(maxsize=1)  # derived_forms simplifies: once per process for the report and show
def forms(section: str | None = None, check_id: str | None = None) -> tuple[dict[str, sp.Basic],
                                                                           dict[str, dict[str, sp.Basic]]]:
    """Printed equations and engine-derived forms by ledger id, from ``derivations/``: of every
    section, or of ``section`` alone ("section3": what ``sphsym show`` of one of its ids needs;
    each section's derived forms cost seconds of SymPy), and there at least those of
    ``check_id`` (a section may leave out what that id does not show)."""
    printed: dict[str, sp.Basic] = {}
    derived: dict[str, dict[str, sp.Basic]] = {}
    for name in SECTIONS:
        if section is not None and name.rsplit(".", 1)[1] != section:
            continue
        module = importlib.import_module(name)
        printed.update(getattr(module, "PRINTED", {}))
        if hasattr(module, "derived_forms"):
            derived.update(module.derived_forms(check_id) if check_id is not None else module.derived_forms())
    return printed, derived


def built_as_printed(form: sp.Basic) -> bool:
    """Whether a printed form was built with evaluation off (its terms in the page's order, which
    the printer keeps) rather than transcribed as ordinary SymPy (printed in SymPy's order, where
    ``order="none"`` would give ``-1 + gamma``): rebuilt with evaluation on, it changes."""
    try:
        return evaluated(form) != form
    except (TypeError, ValueError):  # a form SymPy cannot rebuild is kept as built
        return True


def printed_label(c: Check) -> str:
    """"As printed", unless the line is a transcription's line with a missing factor restored
    (``eq20.line1-restored``): then it says so, since that form is not what the page shows."""
    return "As printed, with the missing factor restored" if c.id.endswith("-restored") else "As printed"


def _verdict(v: str) -> str:
    return {"follows": r"\textbf{follows}", "does-not-follow": r"\textbf{does not follow}",
            "typo": r"\textit{typo}", "not-checkable": r"\textit{not checkable}"}[v]


def entry(c: Check, reason: str, printed: sp.Basic | None, derived: dict[str, sp.Basic], *,
          display: str = "dmath*") -> list[str]:
    """One ledger entry as LaTeX.  ``display`` is the environment of its equations: breqn's
    ``dmath*`` in the report (it breaks long lines), ``multline*`` for ``sphsym show --latex``,
    whose output must paste into an article that loads only amsmath."""
    back = r" {\small\hyperref[ledger-table]{(ledger)}}" if display == "dmath*" else ""
    out = [rf"\subsection*{{\texttt{{{tex(c.id)}}} --- {tex(c.equation)}{back}}}\label{{{_label(c.id)}}}",
           rf"\noindent step: {_verdict(c.step)}; exact: {_verdict(c.exact)}.\par",
           *([rf"\noindent\textit{{The paper states:}} {text(c.paper)}\par"] if printed is None else [])]
    # The report sets its displays a size smaller (breqn breaks at + and -, never inside a fraction
    # or a \left( \right) pair: the printed Eq. 21 is otherwise wider than the page).
    small, normal = ([r"\begingroup\small"], [r"\endgroup"]) if display == "dmath*" else ([], [])
    if printed is not None:
        out += [rf"\noindent\textit{{{printed_label(c)}:}}", *small, rf"\begin{{{display}}}",
                math(printed, as_built=built_as_printed(printed)), rf"\end{{{display}}}", *normal]
    if derived:
        for reading, expr in derived.items():
            out += [rf"\noindent\textit{{Derived ({tex(reading)}):}}", *small, rf"\begin{{{display}}}",
                    math(expr, long_fractions=True), rf"\end{{{display}}}", *normal]
    elif any(str(v) != "-" for v in c.derived.values()):  # a definition derives nothing
        out.append(r"\noindent\textit{Derived:} " + "; ".join(
            rf"\textsf{{{tex(k)}}}: {text(v, display)}" for k, v in c.derived.items()) + r"\par")
    out += [rf"\noindent\textit{{Why:}} {text(reason, display)}\par",
            rf"{{\small\noindent\textit{{Evidence:}} {text(c.evidence, display)}\par}}", ""]
    return out


def _summary(checks: list[Check]) -> list[str]:
    tally = {w: {} for w in ("step", "exact")}
    for c in checks:
        for w in tally:
            v = getattr(c, w)
            tally[w][v] = tally[w].get(v, 0) + 1
    holds = [c.id for c in checks if c.exact == "follows"]
    fails = [c.id for c in checks if c.exact in ("does-not-follow", "typo")]
    out = [r"\section*{Summary}", r"\addcontentsline{toc}{section}{Summary}",
           rf"The ledger has {len(checks)} entries, each with two verdicts computed by its check: "
           r"\emph{step} (does the line follow from the paper's previous line, or stated premises, as printed?) "
           r"and \emph{exact} (is it true under exact calculus from the paper's premises?).",
           r"\begin{center}\begin{tabular}{lrrrr}\toprule verdict & follows & does not follow & typo & not checkable\\"
           r"\midrule"]
    for w in ("step", "exact"):
        t = tally[w]
        out.append(rf"{w} & {t.get('follows', 0)} & {t.get('does-not-follow', 0)} & {t.get('typo', 0)} & "
                   rf"{t.get('not-checkable', 0)}\\")
    out += [r"\bottomrule\end{tabular}\end{center}",
            r"\noindent\textbf{What holds under exact calculus:} " + ", ".join(rf"\texttt{{{tex(i)}}}" for i in holds)
            + r".\par\smallskip",
            r"\noindent\textbf{What does not:} " + ", ".join(rf"\texttt{{{tex(i)}}}" for i in fails) + r".\par",
            rf"\medskip\noindent The three readings side by side ($\gamma = {DEFAULT_GAMMA}$, $C = 1$; 12 digits, each certified by "
            r"arb): \emph{paper} is the printed Eqs.~20--21, \emph{chain-angular-ratio} the chain rule with Eq.~9's "
            r"$r/h$-only gradient, \emph{consistent} exact calculus.",
            r"\begin{center}\resizebox{\textwidth}{!}{\begin{tabular}{l" + "rr" * len(SUMMARY_READINGS) + r"}\toprule",
            r"$\omega$ & " + " & ".join(rf"\multicolumn{{2}}{{c}}{{{tex(n)}}}" for n in SUMMARY_READINGS) + r"\\",
            " & " + " & ".join(["$dv_x/dt$ & $dv_z/dt$"] * len(SUMMARY_READINGS)) + r"\\\midrule"]
    for w in SUMMARY_OMEGAS:
        cells = [value(q, w, convention=n, digits=12).value for n in SUMMARY_READINGS for q in ("dvx", "dvz")]
        out.append(f"{w} & " + " & ".join(cells) + r"\\")
    out += [r"\bottomrule\end{tabular}}\end{center}"]
    paper_roots = {q: roots(q, parse("paper"), 30) for q in ("dvx", "dvz")}
    none = [q for q in ("dvx", "dvz") if not roots(q, parse("consistent"), 10)]
    out += [r"\noindent Under \emph{paper} the printed equations change sign at (arb-certified)",
            r"\begin{itemize}"]
    out += [rf"\item ${'dv_x' if q == 'dvx' else 'dv_z'}/dt$: $\omega = {r.value}$ ($\pm$ {r.error_bound})"
            for q in ("dvx", "dvz") for r in paper_roots[q]]
    out += [r"\end{itemize}",
            rf"\noindent and under \emph{{consistent}} {'neither' if len(none) == 2 else 'only one'} changes sign "
            r"on $10^{-6} \le \omega \le 10^{6}$."]
    lims = {q: limits(q, parse("paper")) for q in ("dvx", "dvz")}
    finite = [(q, lim) for q, ls in lims.items() for lim in ls if lim.leading is None]
    out.append(r"The printed equations tend to " + "; ".join(
        rf"${math(lim.value * sp.Rational(DEFAULT_GAMMA - 1))}$ for {q} as $\omega \to {_TO[lim.where]}$"
        for q, lim in finite) + rf" ($\gamma = {DEFAULT_GAMMA}$).")
    k_paper = coefficient("direction-ratio-delta-xhat").value
    k_exact = coefficient("position-full").value
    out.append(rf"The paper's two-body steps give the coefficient ${math(k_paper)}$ of Eq.~32; exact calculus gives "
               rf"${math(k_exact)}$ (SymPy, exact; cross-checked by Cartesian quadrature in the ledger).")
    return out


def _figures(figures: list[Figure]) -> list[str]:
    """The paper's figures redrawn.  Each caption's short form (what hyperref stores with the label in
    the .aux) is the figure's name: a caption with mathematics in it read back differently on every
    pass, and LaTeX asked for a rerun forever."""
    out = [r"\section{Figures}"]
    for f in figures:
        width = r"0.98\textwidth" if f.name in ("fig1", "fig-wide") else r"0.6\textwidth"
        name = include_name(f"{f.name}.pdf")
        out += [r"\begin{figure}[htbp]\centering", rf"\includegraphics[width={width}]{{{name}}}",
                rf"\caption[{tex(f.name)}]{{{text(f.caption, display='')}}}\label{{{f.name}}}", r"\end{figure}"]
    return out + [r"\clearpage"]


def _ledger_table(checks: list[Check]) -> list[str]:
    out = [r"\section{The claims ledger}\label{ledger-table}",
           r"Each id links to its entry; each entry's heading links back here.",
           r"{\small\begin{longtable}{llll}\toprule id & equation & step & exact\\", r"\midrule\endhead"]
    for c in checks:
        out.append(rf"\hyperref[{_label(c.id)}]{{\texttt{{{tex(c.id)}}}}} & {tex(c.equation)} & {tex(c.step)} & "
                   rf"{tex(c.exact)}\\")
    return out + [r"\bottomrule\end{longtable}}"]


def _references() -> list[str]:
    out = [r"\section{Reference values}",
           rf"Every value is certified by arb to 30 significant digits; the bound is beside it ($\gamma = {DEFAULT_GAMMA}$).",
           r"{\footnotesize\begin{longtable}{lllp{0.42\textwidth}}\toprule quantity & convention & $\omega$ & "
           r"value ($\pm$ bound)\\"
           r"\midrule\endhead"]
    for conv in ALL:
        for q in ("dvx", "dvz"):
            for r in roots(q, conv, 30):
                out.append(rf"root of {q} & {tex(conv.code)} & -- & {r.value} ($\pm$ {r.error_bound})\\")
    for q in ("dvx", "dvz"):
        for lim in limits(q, parse("paper")):
            shown = lim.value if lim.leading is None else lim.leading
            out.append(rf"limit of {q}/($\gamma-1$) & paper & $\to {_TO[lim.where]}$ & ${math(shown)}$\\")
    for q in ("dvx", "dvz", "Sxx", "Szz", "Ez", "Ezcorr"):
        for conv in ("paper", "consistent"):
            for w in ("0.5", "2"):
                r = value(q, w, convention=conv, digits=30)
                out.append(rf"{q} & {conv} & {w} & {r.value} ($\pm$ {r.error_bound})\\")
    for name in QUANTITIES:
        if name.startswith("eq32."):
            r = value(name, digits=30)
            out.append(rf"{tex(name)} & -- & -- & {r.value}\\")
    return out + [r"\bottomrule\end{longtable}}"]


def _appendix() -> list[str]:
    out = [r"\appendix", r"\section{How each number was obtained}",
           r"\paragraph{Derivation.} SymPy derives, from a general $h(\theta,\phi)$ and the Monaghan--Lattanzio "
           r"cubic spline, the $\theta$-integrand of $\int x^l\,\partial_k w\,d^3x$ under each convention "
           r"(Jacobian, normalisation, gradient), reduces it to moments $\int_0^1 u^{2m}(1+tu^2)^{-n}du$, and these "
           r"by exact recurrences to $A + B\,L(s)$ with one arctangent, logarithm or inverse hyperbolic sine.",
           r"\paragraph{Conventions.} Every convention of the registry (\texttt{sphsym.model.conventions}), the "
           r"three switches the print does not flag; the report's tables use these codes:",
           r"\begin{center}{\small\begin{tabular}{lllll}\toprule code & alias & Jacobian & normalisation & gradient\\"
           r"\midrule",
           *(rf"\texttt{{{tex(c.code)}}} & {tex(c.name if c.name != c.code else '--')} & {tex(c.jacobian)} & "
             rf"{tex(c.normalisation)} & {tex(c.gradient)}\\" for c in ALL),
           r"\bottomrule\end{tabular}}\end{center}",
           r"\paragraph{Methods.} The registry of numeric methods:", r"\begin{itemize}"]
    for m in METHODS.values():
        out.append(rf"\item \texttt{{{tex(m.name)}}} ({'rigorous enclosure' if m.rigorous else 'estimate'}): "
                   rf"{tex(m.description)}.")
    out += [r"\end{itemize}",
            r"\paragraph{Precision.} A certified value is evaluated in arb at a working precision raised (doubled) "
            r"until the ball's radius meets half a unit in the last requested digit (or an absolute $10^{-D}$ at a "
            r"zero); every conversion to decimal widens the radius by its own rounding.",
            r"\paragraph{Cross-checks.} Each closed form is checked against quadrature (mpmath tanh--sinh and arb's "
            r"\texttt{acb.integral}) and against a quadrature of the gradient taken in Cartesian coordinates; "
            r"symbolic equalities are checked at random points at 40 digits before SymPy's \texttt{simplify} is "
            r"asked; roots are arb sign scans narrowed by arb bisection. The evidence line of each ledger entry "
            r"names what was compared."]
    return out


#: The paper, as its title page gives it (the seed text names no journal or year).
CITATION = (r"M.~Selhammar, \emph{The Use of Non-Spherical Kernels in Smooth Particle Hydrodynamics}, "
            r"Uppsala Astronomical Observatory, Box 515, S-751 21 Uppsala, Sweden.")
#: Where the report's stamp goes: the SHA-256 of the document with this placeholder in its
#: place, so the stamp is a hash of what the report shows and of nothing else (a refactor
#: that leaves every result the same leaves the report's bytes the same).
STAMP_PLACEHOLDER = "@@sphsym-inputs@@"
#: The PDF's creation date (SOURCE_DATE_EPOCH): fixed, so the PDF's bytes, like the TeX's,
#: depend only on their contents. The stamp, not a date, says which inputs a report is of.
REPORT_EPOCH = 0


def stamp(text: str) -> str:
    """The first 16 hex digits of the SHA-256 of ``text`` (which holds the placeholder)."""
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def _versions() -> str:
    out = []
    for name in ("sympy", "mpmath", "python-flint", "numpy", "scipy"):
        try:
            out.append(f"{name} {version(name)}")
        except PackageNotFoundError:
            out.append(f"{name} (not installed)")
    return ", ".join(out)


def _label(check_id: str) -> str:
    return "entry-" + re.sub(r"[^A-Za-z0-9]", "-", check_id)


def _abstract(checks: list[Check]) -> list[str]:
    """What a referee reads first, from the same computations as the summary."""
    breaks = [c for c in checks if c.step == "does-not-follow"]
    paper_roots = {q: roots(q, parse("paper"), 3) for q in ("dvx", "dvz")}
    exact_roots = [q for q in ("dvx", "dvz") if roots(q, parse("consistent"), 10)]
    k_paper = coefficient("direction-ratio-delta-xhat").value
    k_def = coefficient("direction-ratio-true-xhat").value
    k_exact = coefficient("position-full").value
    root_text = " and ".join(rf"$\omega = {r.value}$" for q in ("dvx", "dvz") for r in paper_roots[q])
    return [r"\begin{abstract}",
            rf"Of the paper's {len(checks)} checked equations and claims, the paper's own step does not follow in "
            rf"{len(breaks)}. Two errors carry through to its conclusions. First, Eqs.~20--21 take "
            r"$\partial\theta/\partial\hat x^k$ as the reciprocal of $\partial\hat x^k/\partial\theta$ where "
            r"the chain rule gives the derivative itself (\texttt{eq20.line1-restored}). Second, Eq.~9's gradient "
            r"through $r/h$ drops the derivative of the kernel's normalisation $1/h^3$ (\texttt{eq9}). "
            rf"With the printed equations the adiabatic acceleration changes sign at {root_text}, as the paper says. "
            r"Under exact calculus it is $-(\gamma-1)C^k$ for every shape, with "
            + ("no" if not exact_roots else "some") + r" sign change, so the printed sign changes and the "
            r"finite asymptotes are artefacts of these two steps, not properties of "
            rf"non-spherical kernels. The two-body coefficient ${math(k_paper)}$ of Eq.~32 needs "
            r"$\partial\hat x^n/\partial\hat x^k = \delta^{nk}$. Eq.~9's own definition gives "
            rf"${math(k_def)}$, and exact calculus gives ${math(k_exact)}$. "
            rf"What still holds under exact calculus ({len([c for c in checks if c.exact == 'follows'])} entries) "
            r"is listed in the summary. Anisotropic kernels are consistent in the continuum when the gradient is "
            r"taken exactly; the failures the paper reports come from the steps above, and the particle and "
            r"conservation sections measure what remains in actual SPH sums.",
            r"\end{abstract}"]


#: Where a sentence ends: a full stop and a capital, not the abbreviations the ledger uses (Eq., Eqs., e.g.).
_SENTENCE_END = re.compile(r"(?<!\bEq)(?<!\bEqs)(?<!\bFig)(?<!\bSect)(?<!\be\.g)(?<!\bi\.e)\.\s+(?=[A-Z])")


def _first_sentence(reason: str) -> str:
    """The first sentence of a ledger reason, as written."""
    head = _SENTENCE_END.split(reason, maxsplit=1)[0].rstrip()
    return head if head.endswith(".") else head + "."


def inherited(checks: list[Check]) -> dict[str, list[str]]:
    """For each entry whose own step fails, the later entries of its section that only inherit
    it (their step follows, their exact verdict does not), up to the section's next failing step:
    how far the error carries, the measure the findings are ranked by."""
    out: dict[str, list[str]] = {}
    current: str | None = None
    section = None
    for c in checks:
        if c.section != section:
            section, current = c.section, None
        if c.step == "does-not-follow":
            current = c.id
            out[current] = []
        elif current is not None and c.step == "follows" and c.exact == "does-not-follow":
            out[current].append(c.id)
    return out


def _findings(checks: list[Check], reasons: dict[str, str]) -> list[str]:
    """The findings ranked by consequence: the paper's own failing steps first, the one that the
    most later lines inherit first, each in one sentence (the ledger's reason) with what it
    carries to; then the typos.  Definitions and premises (not checkable) are not findings: they
    are named once, after the list."""
    carried = inherited(checks)
    by_id = {c.id: c for c in checks}
    major = sorted(carried, key=lambda i: (-len(carried[i]), checks.index(by_id[i])))
    typos = [c for c in checks if "typo" in (c.step, c.exact)]
    premises = [c for c in checks if c.step == "not-checkable" and c.exact == "not-checkable"]

    def link(c: Check) -> str:
        return rf"\hyperref[{_label(c.id)}]{{\texttt{{{tex(c.id)}}}}} ({tex(c.equation)})"

    def item(c: Check) -> str:
        n = len(carried.get(c.id, []))
        reach = (f" It carries to {n} later {'entry' if n == 1 else 'entries'} of its section." if n else "")
        return rf"\item {link(c)}: {text(_first_sentence(reasons.get(c.id, '') or c.evidence))}{tex(reach)}"

    def listed(items: list[str]) -> list[str]:  # LaTeX refuses an empty list
        return [r"\begin{enumerate}", *items, r"\end{enumerate}"] if items else [r"\noindent None.\par"]

    return [r"\section*{Findings, ranked}", r"\addcontentsline{toc}{section}{Findings, ranked}",
            r"\textbf{Steps of the paper that do not follow}, the one that most later lines inherit first "
            r"(each links to its entry):", *listed([item(by_id[i]) for i in major]),
            r"\textbf{Typos} (a line that matches no reading while the lines after it do):",
            *listed([item(c) for c in typos]),
            *([r"\noindent Not findings: the definitions and premises the paper states, which no computation can "
               r"check (" + ", ".join(link(c) for c in premises) + ")."] if premises else [])]


def build(checks: list[Check], reasons: dict[str, str], figures: list[Figure], reports: Path) -> str:
    """The whole LaTeX document."""
    printed, derived = forms()
    title = "The use of non-spherical kernels in SPH, checked equation by equation"
    lines = [r"\documentclass[10pt,a4paper]{article}", r"\usepackage[margin=2cm]{geometry}",
             r"\usepackage[T1]{fontenc}", r"\usepackage{lmodern}", r"\usepackage{amsmath,amssymb}", r"\usepackage{breqn}",
             r"\usepackage{graphicx,booktabs,longtable,xcolor}",
             r"\usepackage[colorlinks=true,linkcolor=blue!60!black,urlcolor=blue!60!black,citecolor=blue!60!black]"
             r"{hyperref}",
             rf"\hypersetup{{pdftitle={{{title}}}, pdfauthor={{sphsym {tex(__version__)}}}, "
             r"pdfsubject={Verification of M. Selhammar, The Use of Non-Spherical Kernels in Smooth Particle "
             r"Hydrodynamics}, pdfkeywords={SPH, anisotropic kernels, verification}}",
             r"\setlength{\parindent}{0pt}\setlength{\parskip}{3pt}\sloppy",
             # Float placement that fills pages: LaTeX's defaults (a bottom float at most 30 % of
             # the page, a float page at least half full) left figure pages half empty.
             r"\renewcommand{\topfraction}{0.9}\renewcommand{\bottomfraction}{0.8}"
             r"\renewcommand{\textfraction}{0.07}\renewcommand{\floatpagefraction}{0.75}"
             r"\setcounter{topnumber}{3}\setcounter{bottomnumber}{2}\setcounter{totalnumber}{4}",
             rf"\title{{{title}}}",
             rf"\author{{generated by sphsym {tex(__version__)} (\texttt{{sphsym report}})}}",
             rf"\date{{inputs \texttt{{{STAMP_PLACEHOLDER}}}}}",
             r"\begin{document}", r"\maketitle", *_abstract(checks),
             r"\noindent This report regenerates the derivation of Selhammar's paper~\cite{selhammar}. It derives it from its "
             r"premises with SymPy and sets each printed equation beside the one derived. Everything in it is "
             r"generated by the package; nothing is typed.",
             rf"\par\noindent{{\small Stamp \texttt{{{STAMP_PLACEHOLDER}}}: the SHA-256 of this document's own "
             r"text, so it changes exactly when what the report shows changes. Built with "
             rf"{tex(_versions())}.}}",
             r"\tableofcontents", *_summary(checks), *_findings(checks, reasons), r"\clearpage"]
    for section, title in SECTION_TITLES.items():
        lines.append(rf"\section{{{title}}}")
        for c in checks:
            if c.section == section:
                lines += entry(c, reasons.get(c.id, ""), printed.get(c.id), derived.get(c.id, {}))
        lines.append(r"\clearpage")
    lines += [*_figures(figures), *_ledger_table(checks), *_references(), *_particles(reports), *_kernels(reports),
              *_scenes(reports), *_speed(reports), *_left_out(reports), *_appendix(),
              # A page of its own: a contents line written before the heading names the page before a
              # break that the heading then falls after (the contents said 39, the page was 40).
              r"\clearpage\phantomsection\addcontentsline{toc}{section}{\refname}",
              r"\begin{thebibliography}{1}", r"\bibitem{selhammar} " + CITATION, r"\end{thebibliography}",
              r"\end{document}", ""]
    text = "\n".join(lines)
    return text.replace(STAMP_PLACEHOLDER, stamp(text))


def _copy_inputs(source: Path, work: Path, suffixes: tuple[str, ...], skip: str = "") -> None:
    """The plain-named regular files of ``source`` with these suffixes, copied into ``work``."""
    for item in source.iterdir():
        if item.suffix in suffixes and item.name != skip and _PLAIN_NAME.fullmatch(item.name) and _regular(item):
            shutil.copyfile(item, work / item.name)


#: pdflatex passes at most: the contents, then the page numbers they shift, then the labels.
MAX_PASSES = 5
_RERUN = re.compile(r"Rerun to get|Label\(s\) may have changed|Rerun LaTeX|longtable.*Rerun|may have changed\. Rerun")
_OVERFULL = re.compile(r"^Overfull \\[hv]box .*$", re.M)


def overfull_boxes(log: str) -> list[str]:
    """The "Overfull \\hbox" (and vbox) lines of a pdflatex log: each is text past the margin."""
    return _OVERFULL.findall(log)


def compile_pdf(tex_path: Path) -> tuple[bool, str]:
    """pdflatex, pass after pass until no "Rerun" warning is left (contents and references stable),
    in a scratch folder; a log with an overfull box fails the build (0 is the rule).  The PDF is then
    written next to ``tex_path`` like every output (:mod:`sphsym.apps.outputs`: an
    unpredictable temporary name, through a link, a read-only report.pdf refused).
    Returns (done, message)."""
    engine = shutil.which("pdflatex")
    if engine is None:
        return False, ("no pdflatex: report.tex is written; install TeX with "
                       "'apt-get install texlive-latex-recommended latexmk' (as root) to get the PDF")
    try:
        pdf_out = output(tex_path.with_name("report.pdf"), "report.pdf")  # refused now, not after pdflatex
    except SphsymError as err:
        return False, str(err)
    if not _regular(tex_path):
        return False, f"{tex_path} is not a regular file (a device or pipe); write report.tex to a file for the PDF"
    with tempfile.TemporaryDirectory() as work:
        _copy_inputs(tex_path.parent, Path(work), (".pdf", ".png"), skip="report.pdf")
        shutil.copyfile(tex_path, Path(work) / "report.tex")
        scenes = tex_path.parent / "scenes"
        if scenes.is_dir():  # the scenes' figures (sphsym run --out reports/scenes); their .tex sections are
            # never \input (sections.py sets each scene from its table), so none is copied where TeX could read it
            (Path(work) / "scenes").mkdir()
            _copy_inputs(scenes, Path(work) / "scenes", (".png", ".pdf"))
        kernels = tex_path.parent / "kernels"
        if kernels.is_dir():  # the kernel scenes' consistency figures (sphsym check-kernel --out)
            (Path(work) / "kernels").mkdir()
            _copy_inputs(kernels, Path(work) / "kernels", (".png",))
        # A fixed date makes the PDF (its dates and /ID) the same on every run.
        env = {**os.environ, "SOURCE_DATE_EPOCH": str(REPORT_EPOCH), "FORCE_SOURCE_DATE": "1"}
        before = None
        for _ in range(MAX_PASSES):  # until the contents and references are stable
            done = subprocess.run([engine, "-interaction=nonstopmode", "-halt-on-error", "report.tex"], cwd=work,
                                  capture_output=True, text=True, check=False, env=env)
            if done.returncode:
                tail = [ln for ln in done.stdout.splitlines() if ln.startswith("!")][:1]
                return False, f"pdflatex failed: {tail[0] if tail else 'see report.log'}"
            log = (Path(work) / "report.log").read_text(errors="replace")
            # LaTeX asks for a rerun when a label moved, never when the contents did: the .toc
            # written by this pass must also be the one this pass typeset.
            after = tuple((Path(work) / f"report.{ext}").read_bytes() if (Path(work) / f"report.{ext}").is_file()
                          else b"" for ext in ("aux", "toc"))
            if after == before and not _RERUN.search(log):
                break
            before = after
        else:
            return False, f"report.pdf not written: the cross-references were still moving after {MAX_PASSES} pdflatex passes"
        overfull = overfull_boxes(log)
        if overfull:
            return False, (f"report.pdf not written: {len(overfull)} overfull boxes (text past the margin), the first: "
                           f"{overfull[0]}")
        with open(Path(work) / "report.pdf", "rb") as made:
            try:
                pdf_out.write_with(lambda fh: shutil.copyfileobj(made, fh))
            except SphsymError as err:
                return False, str(err)
    return True, "report.pdf written (no overfull box; contents and references stable)"


__all__ = ["OPTIONAL_SECTIONS", "build", "compile_pdf", "conservation_summary", "entry", "forms", "include_name",
           "math", "missing_sections", "tex", "text"]
