"""The report's section "Does the kernel work?": the shipped kernel scenes' verdicts
(``sphsym check-kernel``, reports/kernels/) and the conservation table (``sphsym conservation``,
reports/conservation.csv), as the main command wrote them."""

from __future__ import annotations

import csv
import io
from pathlib import Path

from sphsym.apps.document import tex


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


def section(reports: Path) -> list[str]:
    """LaTeX lines (empty when the main command has not written the inputs)."""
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
           r"{\small\begin{longtable}{lllllll}\toprule",
           r"scene & point & convention & $N$ & zeroth order & first order & defect\\\midrule\endhead"]
    for path in files:
        for point, convention, f in _verdicts(path):
            cells = (path.stem, point or "--", convention, f.get("N", ""), f.get("zeroth order", ""),
                     f.get("first order", ""), f.get("defect", ""))
            out.append(" & ".join(tex(x) for x in cells) + r"\\")
    out += [r"\bottomrule\end{longtable}}"]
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

        def listed(key: str) -> str:
            got = [f"{r['form']} ({r['dh/dx terms']} dh/dx terms)" for r in rows if r[key] == "yes"]
            return ", ".join(got) if got else "none"

        out += [r"\bottomrule\end{longtable}}",
                tex(f"Measured here: conserve linear momentum to rounding (<= 1e-12): {listed('conserves linear')}. "
                    f"Conserve angular momentum: {listed('conserves angular')}.")]
    return out


__all__ = ["section"]
