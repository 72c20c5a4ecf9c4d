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

from sphsym.api import METHODS, coefficient
from sphsym.api.analysis import limits, roots
from sphsym.api.checks import Check
from sphsym.api.quantities import QUANTITIES
from sphsym.api.values import value
from sphsym.apps.figures import Figure
from sphsym.apps.outputs import output
from sphsym.derivations.section3 import ROOT_X as PRINTED_ROOT_X
from sphsym.derivations.section3 import ROOT_Z as PRINTED_ROOT_Z
from sphsym.errors import InputError, SphsymError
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
_ESCAPES = {"\\": r"\textbackslash{}", "{": r"\{", "}": r"\}", "$": r"\$", "&": r"\&", "#": r"\#",
            "^": r"\^{}", "_": r"\_", "%": r"\%", "~": r"\~{}", "<": r"$<$", ">": r"$>$", "|": r"$|$",
            "…": r"\ldots{}", "−": "-", "±": r"$\pm$", "≤": r"$\le$", "≥": r"$\ge$"}


#: A file name LaTeX reads as it is (``\includegraphics``, ``\input``): no character TeX or
#: graphicx gives a meaning (``{ } % # ^ ~ \`` and spaces), no path.
_PLAIN_NAME = re.compile(r"[A-Za-z0-9._-]+")
_INCLUDE_LINE = re.compile(r"\\includegraphics(\[[^\]\n]*\])?\{([^\n]*)\}\s*$")


def tex(text: object) -> str:
    """Plain text made safe for LaTeX (no math, no commands from the input).

    Every character TeX gives a meaning (``\\ { } % $ & # _ ^ ~``) becomes its printed form,
    so ``^^5c`` cannot form TeX's ``^^`` notation (each ``^`` is ``\\^{}``); a line break or
    other control character becomes a space or ``?`` (a blank line would end the paragraph
    inside a heading's argument); non-ASCII beyond the table becomes ``?``.
    """
    s = str(text).replace("+/-", "±").replace("<=", "≤").replace(">=", "≥")
    # "--" would print as an en dash (a TeX ligature, even in typewriter type): a command's
    # "--out" must read back from the PDF as two hyphens, so they are kept apart.
    return "".join(_ESCAPES.get(ch, ch) if 32 <= ord(ch) < 127 or ch in _ESCAPES
                   else " " if ch in "\t\n\r\f\v" else "?" for ch in s).replace("--", "-{}-").replace("-{}--", "-{}-{}-")


def include_name(name: str, what: str = "figure") -> str:
    """A file name for ``\\includegraphics`` or ``\\input``, as given, or InputError: only
    ``[A-Za-z0-9._-]`` (``a}b.png`` would end the argument early, ``%`` comment out the rest)."""
    if not _PLAIN_NAME.fullmatch(name) or name.startswith("."):
        raise InputError(f"{what} {name!r} cannot be included in LaTeX; accepted: file names of letters A-Z a-z, "
                         "digits, '.', '_' and '-' (not starting with '.')")
    return name


def _regular(path: Path) -> bool:
    """A regular file (through a link): only these are read or copied, so a link to
    ``/dev/zero`` or a FIFO planted beside the report is never read."""
    try:
        return stat.S_ISREG(path.stat().st_mode)
    except OSError:
        return False


def _checked_fragment(path: Path) -> str:
    """A scene fragment's name for ``\\input``, after every ``\\includegraphics`` in it is checked
    to name a plain file (a scene figure named ``a}b.png`` would stop pdflatex with "Extra }")."""
    if not _regular(path):
        raise InputError(f"scene section {path} is not a regular file; remove it, or write it with sphsym run")
    for line in path.read_text(errors="replace").splitlines():
        if r"\includegraphics" in line:
            match = _INCLUDE_LINE.search(line)
            include_name(match.group(2) if match else line.strip(), f"figure in {path.name}")
    return include_name(path.name, "scene section")


def prose(text: object) -> str:
    """Check text with its SymPy expressions typeset (:mod:`sphsym.apps.prose`), the rest escaped."""
    from sphsym.apps import prose as _prose

    return _prose.latex(text, tex)


def math(expr: sp.Basic) -> str:
    return sp.latex(expr)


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
           *([rf"\noindent\textit{{The paper states:}} {tex(c.paper)}\par"] if printed is None else [])]
    if printed is not None:
        out += [rf"\noindent\textit{{{printed_label(c)}:}}", rf"\begin{{{display}}}", math(printed),
                rf"\end{{{display}}}"]
    if derived:
        for reading, expr in derived.items():
            out += [rf"\noindent\textit{{Derived ({tex(reading)}):}}", rf"\begin{{{display}}}", math(expr),
                    rf"\end{{{display}}}"]
    else:
        out.append(r"\noindent\textit{Derived:} " + "; ".join(
            rf"\textsf{{{tex(k)}}}: {prose(v)}" for k, v in c.derived.items()) + r"\par")
    out += [rf"\noindent\textit{{Why:}} {prose(reason)}\par",
            rf"{{\small\noindent\textit{{Evidence:}} {prose(c.evidence)}\par}}", ""]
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
    out = [r"\section{Figures}"]
    for f in figures:
        width = r"0.98\textwidth" if f.name in ("fig1", "fig-wide") else r"0.6\textwidth"
        name = include_name(f"{f.name}.pdf")
        out += [r"\begin{figure}[htbp]\centering", rf"\includegraphics[width={width}]{{{name}}}",
                rf"\caption{{{tex(f.caption)}}}\label{{{f.name}}}", r"\end{figure}"]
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
    return [r"\section*{Sections left out}", r"ddcontentsline{toc}{section}{Sections left out}",
            r"Their inputs are not in this report's folder; each is written by the command beside it "
            r"(	exttt{bash scripts/check.sh} writes them all into 	exttt{reports/}).", r"egin{itemize}",
            *(rf"\item {tex(title)}: 	exttt{{{tex(command)}}}" for title, command in missing), r"\end{itemize}"]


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
    import csv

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
    fragments = sorted(f for f in (reports / "scenes").glob("*.tex") if not f.name.startswith(".")) \
        if (reports / "scenes").is_dir() else []
    if fragments:
        out += [r"\section{Scenes}", r"The shipped scenes (\texttt{scenes/}) as \texttt{sphsym run SCENE -{}-out "
                r"reports/scenes} writes them; each section is the scene's own LaTeX output.",
                r"\graphicspath{{scenes/}}"]
        out += [rf"\input{{scenes/{_checked_fragment(f)}}}" for f in fragments]
    return [*out, r"\clearpage"] if out else []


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
        fields = dict(part.strip().partition(" ")[::2] for part in body.split(";"))  # "N 2.0; verdict ...; fix ..."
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
           r"$F^{kl}=\int x^k\,\partial_l W\,d^3x=-\delta_{kl}$: then the SPH momentum equation is exact for a "
           r"linear pressure. The divergence theorem gives $F=-N I$ for the full gradient of any kernel, so $F=-NI$ "
           r"with $N\neq 1$ is a \emph{normalisation} defect (the fix: divide by $N$), $\int\nabla W\neq 0$ or "
           r"$F\neq -NI$ a \emph{gradient} defect (the fix for $F\neq -I$: the correction matrix "
           r"$L=-(F^{T})^{-1}$). The normalisation \texttt{volume} is $1/(\pi h_0^3)$, det $H$ only where the shape "
           r"keeps $h_0^3=abc$; \texttt{det} is $1/(\pi\langle h^3\rangle)$ with "
           r"$\langle h^3\rangle=\frac{1}{4\pi}\oint h^3\,d\Omega$, $\det G\,f(|Gx|)$ for an ellipsoid or a tensor, "
           r"normalised for every shape. The verdicts of the shipped kernel scenes (\texttt{sphsym check-kernel}, "
           r"\texttt{reports/kernels/}; docs/kernels.md):",
           r"{\small\begin{longtable}{lp{3.2cm}llp{4.2cm}l}\toprule",
           r"scene & point & convention & $N$ & verdict & fix\\\midrule\endhead"]
    for path in files:
        for point, convention, f in _verdicts(path):
            cells = (path.stem, point or "--", convention, f.get("N", ""), f.get("verdict", ""), f.get("fix", ""))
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


def _findings(checks: list[Check]) -> list[str]:
    """The findings ranked: major (the paper's own step fails), minor (typos, not checkable)."""
    def item(c: Check) -> str:
        return (rf"\item \hyperref[{_label(c.id)}]{{\texttt{{{tex(c.id)}}}}} ({tex(c.equation)}): "
                rf"step {tex(c.step.replace('-', ' '))}, exact {tex(c.exact.replace('-', ' '))}")

    major = [c for c in checks if c.step == "does-not-follow"]
    minor = [c for c in checks if c.step in ("typo", "not-checkable") or c.exact == "typo"]
    out = [r"\section*{Findings, ranked}", r"\addcontentsline{toc}{section}{Findings, ranked}",
           r"\textbf{Major} (the paper's own step does not follow; each links to its entry):",
           r"\begin{enumerate}", *map(item, major), r"\end{enumerate}",
           r"\textbf{Minor} (typos in the print or the transcription, and statements that cannot be checked):",
           r"\begin{enumerate}", *map(item, minor), r"\end{enumerate}"]
    return out


def build(checks: list[Check], reasons: dict[str, str], figures: list[Figure], reports: Path) -> str:
    """The whole LaTeX document."""
    printed, derived = forms()
    epoch, commit = source_stamp()
    title = "The use of non-spherical kernels in SPH, checked equation by equation"
    lines = [r"\documentclass[10pt,a4paper]{article}", r"\usepackage[margin=2cm]{geometry}",
             r"\usepackage[T1]{fontenc}", r"\usepackage{lmodern}", r"\usepackage{amsmath,amssymb}", r"\usepackage{breqn}",
             r"\usepackage{graphicx,booktabs,longtable}", r"\usepackage[hidelinks]{hyperref}",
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
             r"\noindent This report regenerates the derivation of " + CITATION + r" It derives the paper from its "
             r"premises with SymPy and sets each printed equation beside the one derived. Everything in it is "
             r"generated by the package; nothing is typed.",
             rf"\par\noindent{{\small Sources: commit \texttt{{{tex(commit[:12])}}} of {_date(epoch)}; "
             rf"{tex(_versions())}.}}",
             r"\tableofcontents", *_summary(checks), *_findings(checks), r"\clearpage"]
    for section, title in SECTION_TITLES.items():
        lines.append(rf"\section{{{title}}}")
        for c in checks:
            if c.section == section:
                lines += entry(c, reasons.get(c.id, ""), printed.get(c.id), derived.get(c.id, {}))
        lines.append(r"\clearpage")
    lines += [*_figures(figures), *_ledger_table(checks), *_references(), *_particles(reports), *_kernels(reports),
              *_scenes(reports), *_speed(reports), *_left_out(reports), *_appendix(),
              r"\end{document}", ""]
    return "\n".join(lines)


def _copy_inputs(source: Path, work: Path, suffixes: tuple[str, ...], skip: str = "") -> None:
    """The plain-named regular files of ``source`` with these suffixes, copied into ``work``."""
    for item in source.iterdir():
        if item.suffix in suffixes and item.name != skip and _PLAIN_NAME.fullmatch(item.name) and _regular(item):
            shutil.copyfile(item, work / item.name)


def compile_pdf(tex_path: Path) -> tuple[bool, str]:
    """pdflatex (twice, for the contents and references) in a scratch folder; the PDF is then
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
        for _ in range(2):
            # A fixed date makes the PDF (its dates and /ID) the same on every run.
            env = {**os.environ, "SOURCE_DATE_EPOCH": str(source_stamp()[0]), "FORCE_SOURCE_DATE": "1"}
            done = subprocess.run([engine, "-interaction=nonstopmode", "-halt-on-error", "report.tex"], cwd=work,
                                  capture_output=True, text=True, check=False, env=env)
            if done.returncode:
                tail = [ln for ln in done.stdout.splitlines() if ln.startswith("!")][:1]
                return False, f"pdflatex failed: {tail[0] if tail else 'see report.log'}"
        log = (Path(work) / "report.log").read_text(errors="replace")
        overfull = log.count("Overfull \\hbox")
        with open(Path(work) / "report.pdf", "rb") as made:
            try:
                pdf_out.write_with(lambda fh: shutil.copyfileobj(made, fh))
            except SphsymError as err:
                return False, str(err)
    return True, f"report.pdf written ({overfull} overfull lines)"


__all__ = ["build", "compile_pdf", "entry", "forms", "include_name", "math", "tex"]
