"""The report's sections built from other commands' outputs (particle sums, profile dependence,
scenes, kernel checks, conservation, the bench): each read from the report's folder as the main
command wrote it, left out and said so when its input is absent.  Everything read is escaped
text or a number; no file is ``\\input``.
"""

from __future__ import annotations

import csv
import io
import json
import stat
from pathlib import Path

from sphsym.apps.typeset import include_name, tex
from sphsym.errors import InputError


def regular(path: Path) -> bool:
    """A regular file (through a link): only these are read or copied, so a link to
    ``/dev/zero`` or a FIFO planted beside the report is never read."""
    try:
        return stat.S_ISREG(path.stat().st_mode)
    except OSError:
        return False


_regular = regular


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
    ("Particle sums", "lattice.json", "sphsym lattice scenes/particles.toml --out DIR"),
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
           r"$L=-(F^{T})^{-1}$). The normalisation \texttt{volume} is $1/(\pi h_0^3)$, $\det H$ only where the "
           r"shape keeps $h_0^3=abc$; \texttt{det} is $1/(\pi\langle h^3\rangle)$ with "
           r"$\langle h^3\rangle=\frac{1}{4\pi}\oint h^3\,d\Omega$, $\det G\,f(|Gx|)$ for an ellipsoid or a "
           r"tensor, normalised for every shape. The verdicts of the shipped kernel scenes (\texttt{sphsym "
           r"check-kernel}, \texttt{reports/kernels/}; \texttt{docs/kernels.md}):",
           r"\begin{center}\footnotesize\setlength{\tabcolsep}{4pt}\begin{tabular}{lp{2.3cm}llp{3.9cm}p{2.1cm}}\toprule",
           r"scene (kernel-) & point & convention & $N$ & verdict & fix\\\midrule"]
    for path in files:
        for point, convention, f in _verdicts(path):
            cells = (path.stem.removeprefix("kernel-"), point or "--", convention, f.get("N", ""),
                     f.get("verdict", ""), f.get("fix", ""))
            out.append(" & ".join(tex(x) for x in cells) + r"\\")
    out += [r"\bottomrule\end{tabular}\end{center}"]
    for path in files:
        if path.with_suffix(".png").is_file():
            out += [r"\begin{figure}[htbp]\centering",
                    rf"\includegraphics[width=0.72\textwidth]{{kernels/{include_name(path.stem + '.png')}}}",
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


__all__ = ["OPTIONAL_SECTIONS", "conservation_summary", "missing_sections", "regular"]
