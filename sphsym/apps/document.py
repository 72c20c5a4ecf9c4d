"""``sphsym report``: the derivation regenerated as LaTeX (and PDF), section by section.

Every number and equation in the document is generated here from the ledger run, the
package's values and the printed equations transcribed in ``derivations/``; none is
typed.  Long equations are set with ``breqn`` (``dmath*``), which breaks them over
lines.  The text is deterministic: two runs on the same inputs give the same bytes.
"""

from __future__ import annotations

import csv
import importlib
import io
import json
import os
import re
import shutil
import stat
import subprocess
import tempfile
from functools import lru_cache
from pathlib import Path

import sympy as sp

from sphsym.api.analysis import limits, roots
from sphsym.api.checks import Check
from sphsym.api.quantities import QUANTITIES
from sphsym.api.values import value
from sphsym.apps.figures import Figure
from sphsym.apps.outputs import output
from sphsym.apps.typeset import PLAIN_NAME, include_name, math, tex, text
from sphsym.derivation.twobody import coefficient
from sphsym.derivations.section3 import ROOT_X as PRINTED_ROOT_X
from sphsym.derivations.section3 import ROOT_Z as PRINTED_ROOT_Z
from sphsym.errors import InputError, SphsymError
from sphsym.evaluation.methods import METHODS
from sphsym.model.conventions import ALL, parse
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


def _regular(path: Path) -> bool:
    """A regular file (through a link): only these are read or copied, so a link to
    ``/dev/zero`` or a FIFO planted beside the report is never read."""
    try:
        return stat.S_ISREG(path.stat().st_mode)
    except OSError:
        return False


@lru_cache(maxsize=1)  # derived_forms simplifies: once per process for the report and show
def forms() -> tuple[dict[str, sp.Basic], dict[str, dict[str, sp.Basic]]]:
    """Printed equations and engine-derived forms by ledger id, from ``derivations/``."""
    from sphsym.ledger.run import SECTIONS

    printed: dict[str, sp.Basic] = {}
    derived: dict[str, dict[str, sp.Basic]] = {}
    for name in SECTIONS:
        module = importlib.import_module(name)
        printed.update(getattr(module, "PRINTED", {}))
        if hasattr(module, "derived_forms"):
            derived.update(module.derived_forms())
    return printed, derived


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
    small, normal = (r"\begingroup\small", r"\endgroup") if display == "dmath*" else ("", "")
    if printed is not None:
        out += [rf"\noindent\textit{{{printed_label(c)}:}}", small, rf"\begin{{{display}}}", math(printed, as_built=True),
                rf"\end{{{display}}}", normal]
    if derived:
        for reading, expr in derived.items():
            out += [rf"\noindent\textit{{Derived ({tex(reading)}):}}", small, rf"\begin{{{display}}}",
                    math(expr, long_fractions=True), rf"\end{{{display}}}", normal]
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
            r"\medskip\noindent The three readings side by side ($\gamma = 5/3$, $C = 1$; 12 digits, each certified by "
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
        rf"${math(lim.value * sp.Rational(2, 3))}$ for {q} as $\omega \to {_TO[lim.where]}$"
        for q, lim in finite) + r" ($\gamma = 5/3$).")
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
           r"Every value is certified by arb to 30 significant digits; the bound is beside it ($\gamma = 5/3$).",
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


def _speed(reports: Path) -> list[str]:
    out = [r"\section{Speed against accuracy}"]
    bench = reports / "bench.json"
    if (reports / "bench-pareto.png").is_file():
        out += [r"\begin{figure}[htbp]\centering\includegraphics[width=\textwidth]{bench-pareto.png}",
                r"\caption{Time per value against correct significant digits, one curve per method, from the last "
                r"full \texttt{sphsym bench} run on the machine that made this report (CPU time).}\end{figure}"]
    if bench.is_file():
        data = json.loads(bench.read_text())
        out += [r"{\small\begin{longtable}{p{0.14\textwidth}p{0.42\textwidth}p{0.26\textwidth}l}\toprule target & goal & "
                r"measured & met\\\midrule\endhead"]
        for t in data.get("targets", []):
            out.append(rf"{tex(t['name'])} & {tex(t['goal'])} & {tex(t['measured'])} & "
                       rf"{ {True: 'yes', False: 'no', None: '--'}.get(t['met'], tex(t['met']))}\\")
        out += [r"\bottomrule\end{longtable}}"]
    return out


#: The sections built from other commands' outputs: (title, the file it reads, the command that
#: writes it into the report's folder).  A section whose file is absent is left out, and said so.
OPTIONAL_SECTIONS = (
    ("Particle sums", "lattice.json", "sphsym lattice --scene scenes/particles.toml --out DIR"),
    ("Which results depend on the kernel profile", "profile-dependence.csv", "sphsym profiles --out DIR/profile-dependence.csv"),
    ("Scenes", "scenes", "sphsym run scenes/fig2.toml --out DIR/scenes (each scene)"),
    ("Does the kernel work?", "conservation.csv", "sphsym conservation --out DIR/conservation.csv"),
    ("Speed against accuracy", "bench.json", "sphsym bench --out DIR"),
)


def missing_sections(reports: Path) -> list[tuple[str, str]]:
    """(title, command) of each optional section whose input is not in ``reports``."""
    return [(title, command) for title, name, command in OPTIONAL_SECTIONS if not (reports / name).exists()]


def _left_out(reports: Path) -> list[str]:
    missing = missing_sections(reports)
    if not missing:
        return []
    return [r"\section*{Sections left out}", r"\addcontentsline{toc}{section}{Sections left out}",
            r"Their inputs are not in this report's folder; each is written by the command beside it "
            r"(\texttt{bash scripts/check.sh} writes them all into \texttt{reports/}).", r"\begin{itemize}",
            *(rf"\item {tex(title)}: \texttt{{{tex(command)}}}" for title, command in missing), r"\end{itemize}"]


def _particles(reports: Path) -> list[str]:
    """The particle-lattice section, from the committed lattice run (``sphsym lattice``)."""
    path = reports / "lattice.json"
    if not path.is_file():
        return []
    data = json.loads(path.read_text())
    out = [r"\section{Particle sums}",
           r"The continuum integrals above against actual SPH sums, $(\gamma-1)\sum_j d_j^k\,\partial_k W(d_j)$, "
           r"over particle lattices at unit number density (\texttt{sphsym lattice}; " + tex(data["metadata"]["command"])
           + r"). Not applicable: " + tex(", ".join(data["not_applicable"])) + r" (the reciprocal Jacobian is not a "
           r"vector field).",
           r"{\small\begin{longtable}{llrrrrrr}\toprule lattice & convention & $dv_x$ continuum & sum & order & "
           r"$dv_z$ continuum & sum & order\\\midrule\endhead"]
    for e in data["convergence"]:
        cells = " & ".join(f"{e[a]['continuum']:.6f} & {e[a]['sum']:.6f} & "
                           f"{e[a]['order']:.2f}{'' if e[a].get('order_meaningful', True) else '$^*$'}" for a in ("x", "z"))
        out.append(rf"{tex(e['lattice'])} & {tex(e['convention'])} & {cells}\\")
    out.append(r"\bottomrule\end{longtable}}")
    out.append(r"{\small $^*$ not a meaningful order: fewer than 3 points, $p\le 0$, or an rms residual of "
               r"$\log|\mathrm{error}|$ above 0.5 (the error follows no power law).\par}")
    for name, caption in (("lattice-convergence", "Convergence of the particle sums to the continuum values "
                           "(chain-volume-ratio and chain-volume-full coincide: a constant normalisation has no "
                           "derivative)."),
                          ("lattice-noise", "Measured noise of perturbed lattices beside the Section 4 prediction.")):
        if (reports / f"{name}.pdf").is_file():
            out += [r"\begin{figure}[htbp]\centering", rf"\includegraphics[width=0.95\textwidth]{{{name}.pdf}}",
                    rf"\caption{{{tex(caption)}}}\end{{figure}}"]
    return out + [r"\clearpage"]


def _scenes(reports: Path) -> list[str]:
    """Profile dependence (``sphsym profiles``) and the shipped scenes' sections (``sphsym run``)."""
    out = []
    path = reports / "profile-dependence.csv"
    if path.is_file():
        rows = list(csv.DictReader(ln for ln in path.read_text().splitlines() if not ln.startswith("#")))
        out += [r"\section{Which results depend on the kernel profile}",
                r"Every quantity of the analysis evaluated for every profile of the registry (\texttt{sphsym "
                r"profiles}), each with its own normalisation and moments derived by SymPy, on the paper's ellipsoid "
                r"at $\omega = 1/2$ and $2$; \emph{independent} means the certified intervals of all profiles share a "
                r"point at every point and convention. Eq.~11's radial moment (Section 2) is why.",
                r"{\small\begin{longtable}{lllllrr}\toprule quantity & component & convention & $\omega$ & verdict & "
                r"lowest & highest\\\midrule\endhead"]
        for r in rows:
            out.append(" & ".join(tex(r[c]) for c in ("quantity", "component", "convention", "omega", "verdict",
                                                       "lowest", "highest")) + r"\\")
        out.append(r"\bottomrule\end{longtable}}")
    tables = sorted(f for f in (reports / "scenes").glob("*.csv") if not f.name.startswith(".")) \
        if (reports / "scenes").is_dir() else []
    if tables:
        out += [r"\section{Scenes}", r"The shipped scenes (\texttt{scenes/}) as \texttt{sphsym run SCENE -{}-out "
                r"reports/scenes} writes them: each scene's figure here, its values in the files named below "
                r"(the report quotes no file it did not write itself: a scene's own LaTeX section is not input)."]
        for path in tables:
            out += _scene(path)
        out += [r"\subsection*{What is where}", r"{\small\begin{longtable}{lp{0.62\textwidth}}\toprule",
                r"file (in \texttt{reports/scenes/}) & what it holds\\\midrule\endhead"]
        for path in tables:
            out += _scene_files(path)
        out.append(r"\bottomrule\end{longtable}}")
    return [*out, r"\clearpage"] if out else []


def _scene_header(path: Path) -> tuple[dict[str, str], list[str], int]:
    """(the '# key: value' lines, the column names, the number of rows) of a scene's CSV."""
    header: dict[str, str] = {}
    lines = [ln for ln in path.read_text(encoding="utf-8", errors="replace").splitlines() if ln.strip()]
    for line in lines:
        if line.startswith("# ") and ": " in line:
            key, _, value_ = line[2:].partition(": ")
            header.setdefault(key, value_)
    body = [ln for ln in lines if not ln.startswith("#")]
    columns = next(csv.reader([body[0]])) if body else []
    return header, columns, max(len(body) - 1, 0)


def _scene(path: Path) -> list[str]:
    """One scene: its name, what its quantities are (from its table's header) and its figure."""
    if not _regular(path):
        raise InputError(f"scene table {path} is not a regular file; remove it, or write it with sphsym run")
    include_name(path.name, "scene table")
    header, _, rows = _scene_header(path)
    name = path.stem.removeprefix("scene-")
    out = [rf"\subsection*{{Scene {tex(name)}}}",
           rf"\texttt{{{tex(header.get('command', 'sphsym run'))}}}: profile {tex(header.get('profile', '?'))}, "
           rf"shape {tex(header.get('shape', '?'))}, $\gamma = {tex(header.get('gamma', '?'))}$; {rows} values in "
           rf"\texttt{{{tex(path.name)}}}."]
    quantities = [(k.removeprefix("quantity "), v) for k, v in header.items() if k.startswith("quantity ")]
    if quantities:
        out += [r"\begin{itemize}", *(rf"\item \texttt{{{tex(k)}}}: {tex(v)}" for k, v in quantities), r"\end{itemize}"]
    figure = path.with_suffix(".png")
    if _regular(figure):
        out += [r"\begin{figure}[htbp]\centering",
                rf"\includegraphics[width=0.95\textwidth]{{scenes/{include_name(figure.name, 'scene figure')}}}",
                rf"\caption{{Scene {tex(name)} (\texttt{{{tex(figure.name)}}}).}}\end{{figure}}"]
    return out


def _scene_files(path: Path) -> list[str]:
    """The rows of "What is where" for one scene: its table, figure and LaTeX section."""
    _, columns, rows = _scene_header(path)
    out = [rf"\texttt{{{tex(path.name)}}} & the values: {rows} row{'' if rows == 1 else 's'} of {tex(', '.join(columns))}; the lines "
           r"starting with \# name the command, profile, shape, $\gamma$ and each quantity\\"]
    for suffix, what in ((".png", "the figure shown above"),
                         (".tex", "the scene's own LaTeX section (table and figure), for a document of your own")):
        if _regular(path.with_suffix(suffix)):
            out.append(rf"\texttt{{{tex(path.with_suffix(suffix).name)}}} & {what}\\")
    return out


def _appendix() -> list[str]:
    out = [r"\appendix", r"\section{How each number was obtained}",
           r"\paragraph{Derivation.} SymPy derives, from a general $h(\theta,\phi)$ and the Monaghan--Lattanzio "
           r"cubic spline, the $\theta$-integrand of $\int x^l\,\partial_k w\,d^3x$ under each convention "
           r"(Jacobian, normalisation, gradient), reduces it to moments $\int_0^1 u^{2m}(1+tu^2)^{-n}du$, and these "
           r"by exact recurrences to $A + B\,L(s)$ with one arctangent, logarithm or inverse hyperbolic sine.",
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


def _verdicts(path: Path) -> list[tuple[str, str, dict[str, str]]]:
    """(point, convention, {N, normalised, ...}) from a check-kernel CSV's '# verdict' lines."""
    out = []
    for line in path.read_text(encoding="utf-8").splitlines():
        if not line.startswith("# verdict "):
            continue
        head, _, body = line[len("# verdict "):].partition(": ")
        *point, convention = head.split(" ")
        fields = {}
        for part in body.split(";"):
            words = part.strip().split(" ")
            fields[" ".join(words[:-1])] = words[-1]
        out.append((" ".join(point), convention, fields))
    return out


def conservation_summary(rows: list[dict]) -> str:
    """Which forms conserve what, in one sentence, from the rows of reports/conservation.csv
    (the report and the README say it in these words, so the README is tested against the run)."""
    def listed(key: str) -> str:
        got = [f"{r['form']} ({r['dh/dx terms']} dh/dx terms)" for r in rows if r[key] == "yes"]
        return ", ".join(got) if got else "none"

    return (f"conserve linear momentum to rounding (<= 1e-12): {listed('conserves linear')}; "
            f"conserve angular momentum: {listed('conserves angular')}.")


def _kernels(reports: Path) -> list[str]:
    """The section "Does the kernel work?": the shipped kernel scenes' verdicts (sphsym check-kernel,
    reports/kernels/) and the conservation table (sphsym conservation), as the main command wrote
    them; empty when it has not."""
    folder, conservation = reports / "kernels", reports / "conservation.csv"
    files = sorted(folder.glob("*.csv")) if folder.is_dir() else []
    if not files and not conservation.is_file():
        return []
    out = [r"\section{Does the kernel work?}",
           r"A kernel is \emph{normalised} when $N=\int W\,d^3x=1$, \emph{zeroth-order consistent} when "
           r"$\int \nabla W\,d^3x=0$, and \emph{first-order consistent} when "
           r"$F^{kl}=\int x^l\,\partial_k W\,d^3x=-\delta_{kl}$: then the SPH momentum equation is exact for a "
           r"linear pressure. When $F\neq -I$ the defect is named: the divergence theorem gives $F=-N I$ for the full "
           r"gradient of any kernel, so $F=-NI$ with $N\neq 1$ is a \emph{normalisation} defect, anything else a "
           r"\emph{gradient} defect. The shipped kernel scenes, as \texttt{sphsym check-kernel} writes them "
           r"(\texttt{reports/kernels/}):",
           r"{\footnotesize\setlength{\tabcolsep}{4pt}\begin{longtable}{lllllll}\toprule",
           r"scene (kernel-) & point & convention & $N$ & zeroth order & first order & defect\\\midrule\endhead"]
    for path in files:
        for point, convention, f in _verdicts(path):
            cells = (path.stem.removeprefix("kernel-"), point or "--", convention, f.get("N", ""), f.get("zeroth order", ""),
                     f.get("first order", ""), f.get("defect", ""))
            out.append(" & ".join(tex(x) for x in cells) + r"\\")
    out += [r"\bottomrule\end{longtable}}"]
    for path in files:
        if path.with_suffix(".png").is_file():
            out += [r"\begin{figure}[htbp]\centering",
                    rf"\includegraphics[width=0.9\textwidth]{{kernels/{include_name(path.stem + '.png')}}}",
                    rf"\caption{{Scene {tex(path.stem)}: each moment's distance from a consistent kernel "
                    r"($F^{kl}+\delta_{kl}$, $N-1$, $\int\partial_k W$) per convention; zero is exact.}\end{figure}"]
    if conservation.is_file():
        rows = list(csv.DictReader(io.StringIO("".join(ln for ln in conservation.read_text(encoding="utf-8")
                                                       .splitlines(True) if not ln.startswith("#")))))
        out += [r"Conservation, when every particle carries its own smoothing tensor from a smooth seeded field "
                r"(\texttt{sphsym conservation}): the relative total linear momentum $|\sum_i \dot v_i|/\sum_i|\dot v_i|$ "
                r"and angular momentum $|\sum_i x_i\times\dot v_i|/\sum_i|x_i\times\dot v_i|$ of the pair forces under "
                r"each way codes symmetrise the kernel, with and without the $\partial h/\partial x$ terms a "
                r"position-dependent $h$ brings, and the worst pair defect $|F_{ij}+F_{ji}|/\max(|F_{ij}|,|F_{ji}|)$.",
                r"{\small\begin{longtable}{llllll}\toprule",
                r"form & $dh/dx$ terms & linear & conserves & angular & pair defect\\\midrule\endhead"]
        for r in rows:
            cells = (r["form"], r["dh/dx terms"], r["linear"], r["conserves linear"], r["angular"], r["pair_defect"])
            out.append(" & ".join(tex(x) for x in cells) + r"\\")

        out += [r"\bottomrule\end{longtable}}", tex("Measured here: " + conservation_summary(rows))]
        if conservation.with_suffix(".png").is_file():
            out += [r"\begin{figure}[htbp]\centering",
                    rf"\includegraphics[width=0.95\textwidth]{{{include_name(conservation.stem + '.png')}}}",
                    r"\caption{The relative total linear (top) and angular (bottom) momentum against $h_0/\Delta x$ "
                    r"and against the anisotropy of the tensor field, without the $\partial h/\partial x$ terms; "
                    r"the dotted line is $10^{-12}$.}\end{figure}"]
    return out


#: The paper, as its title page gives it (the seed text names no journal or year).
CITATION = (r"M.~Selhammar, \emph{The Use of Non-Spherical Kernels in Smooth Particle Hydrodynamics}, "
            r"Uppsala Astronomical Observatory, Box 515, S-751 21 Uppsala, Sweden.")
#: What the report's stamp is taken from: a commit that touches none of these leaves the
#: report's date and commit (and so its bytes) unchanged.
SOURCES = ("sphsym", "derivations", "scenes", "benchmarks", "pyproject.toml")


@lru_cache(maxsize=1)
def source_stamp() -> tuple[int, str]:
    """(seconds since 1970, commit) of the last commit that changed the package's sources:
    the report's date and provenance, stable across regenerations of the same sources (the
    commit that adds the regenerated reports does not move it).  (0, "unknown") outside git."""
    root = Path(__file__).resolve().parents[2]
    try:
        done = subprocess.run(["git", "-C", str(root), "log", "-1", "--format=%ct %H", "--", *SOURCES],
                              capture_output=True, text=True, timeout=20, check=False)
        epoch, commit = done.stdout.split()
        return int(epoch), commit
    except (OSError, ValueError, subprocess.SubprocessError):
        return 0, "unknown"


def _versions() -> str:
    from importlib.metadata import PackageNotFoundError, version

    out = []
    for name in ("sympy", "mpmath", "python-flint", "numpy", "scipy"):
        try:
            out.append(f"{name} {version(name)}")
        except PackageNotFoundError:
            out.append(f"{name} (not installed)")
    return ", ".join(out)


def _label(check_id: str) -> str:
    return "entry-" + re.sub(r"[^A-Za-z0-9]", "-", check_id)


def _date(epoch: int) -> str:
    import datetime

    return datetime.datetime.fromtimestamp(epoch, datetime.UTC).strftime("%Y-%m-%d")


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
    epoch, commit = source_stamp()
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
             rf"\date{{{_date(epoch)}}}",
             r"\begin{document}", r"\maketitle", *_abstract(checks),
             r"\noindent This report regenerates the derivation of Selhammar's paper~\cite{selhammar}. It derives it from its "
             r"premises with SymPy and sets each printed equation beside the one derived. Everything in it is "
             r"generated by the package; nothing is typed.",
             rf"\par\noindent{{\small Sources: commit \texttt{{{tex(commit[:12])}}} of {_date(epoch)}; "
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
              r"\phantomsection\addcontentsline{toc}{section}{\refname}",
              r"\begin{thebibliography}{1}", r"\bibitem{selhammar} " + CITATION, r"\end{thebibliography}",
              r"\end{document}", ""]
    return "\n".join(lines)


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
        if scenes.is_dir():  # the scenes' sections and figures (sphsym run --out reports/scenes)
            (Path(work) / "scenes").mkdir()
            _copy_inputs(scenes, Path(work) / "scenes", (".tex", ".png", ".pdf"))
        kernels = tex_path.parent / "kernels"
        if kernels.is_dir():  # the kernel scenes' consistency figures (sphsym check-kernel --out)
            (Path(work) / "kernels").mkdir()
            _copy_inputs(kernels, Path(work) / "kernels", (".png",))
        # A fixed date makes the PDF (its dates and /ID) the same on every run.
        env = {**os.environ, "SOURCE_DATE_EPOCH": str(source_stamp()[0]), "FORCE_SOURCE_DATE": "1"}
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


__all__ = ["build", "compile_pdf", "entry", "forms", "include_name", "math", "tex"]
