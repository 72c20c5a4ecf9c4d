"""Scene outputs: the CSV table, the kernel verdicts' tables and lines, the LaTeX fragment, the figure.

Everything here writes what :mod:`sphsym.api.scene` computed (rows, verdicts): the table, figure
and report fragment a scene names, inside the output folder, or its table alone: where each goes
checked before the work (:func:`destination`), then all written by one call (:func:`write`).
"""

from __future__ import annotations

import os
from pathlib import Path

from sphsym.api.scene import SCENE_QUANTITIES, Row, Scene
from sphsym.api.verdict import KernelVerdict
from sphsym.apps.figures import scene_figure
from sphsym.apps.options import json_of_csv
from sphsym.apps.outputs import Output, atomic_write, folder, output, outputs
from sphsym.apps.tables import commented_csv
from sphsym.apps.typeset import include_name, tex
from sphsym.errors import InputError
from sphsym.model import inputs
from sphsym.model.shape import AXES
from sphsym.version import __version__


def _description(family: str) -> str:
    """A family's description without its component (``dv_x/dt ...`` -> ``dv^k/dt ...``)."""
    return {"dv": "dv^k/dt = (gamma-1) C^k int x^k dW/dx^k d^3x with C^k = 1 (Eqs. 20-21); -(gamma-1) when the "
                  "momentum equation holds",
            "S": "naive scaling S^kk = dv^k|sphere / dv^k (Eq. 22), same profile and convention",
            "eq32": "Eq. 32 coefficient K of (gamma-1) u G_k/h_0^2 for the scene's profile, each reading"}.get(
        family, SCENE_QUANTITIES[family].description)


def verdict_rows(checked: list[tuple[dict[str, str], str, KernelVerdict]]) -> list[dict]:
    """One row per moment of every verdict (the CSV body and the consistency figure's input)."""
    rows = []
    for where, conv, v in checked:
        for key, (text, bound, method, rigorous) in v.continuum.items():
            quantity, _, comp = key.partition(".")
            rows.append({**where, "convention": conv, "component": comp, "quantity": quantity, "value": text,
                         "error_bound": bound, "method": method, "rigorous": rigorous})
    return rows


def verdict_summary(checked: list[tuple[dict[str, str], str, KernelVerdict]]) -> list[dict]:
    """The verdicts as table rows: N, the verdict in words, and the fix."""
    rows = []
    for where, conv, v in checked:
        n = v.continuum.get("normalisation", ("-",))[0]
        fix = ("renormalise by 1/N" if v.renormalise else "correction matrix L" if v.correction else "") if not v.ok else ""
        rows.append({**where, "convention": conv, "N": n, "verdict": v.summary, "fix": fix or "-"})
    return rows


def defect_lines(checked: list[tuple[dict[str, str], str, KernelVerdict]]) -> list[str]:
    """Each defect and note with its measured value, bound and tolerance (after the table)."""
    lines = []
    for where, conv, v in checked:
        at = " ".join(f"{k}={x}" for k, x in where.items())
        for d in (*v.defects, *v.notes):
            kind = "note" if d in v.notes else "defect"
            lines.append(f"{conv}{' ' + at if at else ''}: {kind} {d.name}: {d.measured} (bound {d.bound}, tolerance "
                         f"{d.tolerance}; {d.where}) {d.detail}")
        if v.correction is not None:
            lines.append(f"{conv}{' ' + at if at else ''}: correction L = -(F^T)^-1 = "
                         + "[" + "; ".join(" ".join(f"{x:.6g}" for x in row) for row in v.correction) + "]")
        for r in v.lattices if v.correction is not None else ():  # the fix shown where it is needed
            lines.append(f"{conv}{' ' + at if at else ''}: {r.lattice} h0/dx={r.h0_dx:g}: max |F+I| = {r.error:.2e}, "
                         f"corrected {r.corrected_error:.2e} ({r.neighbours} neighbours)")
    return lines


def summary_text(summary: list[dict]) -> str:
    """The verdicts as an aligned text table (the first thing check-kernel prints)."""
    if not summary:
        return ""
    cols = list(summary[0])
    widths = {c: max(len(c), *(len(str(r[c])) for r in summary)) for c in cols}
    lines = ["  ".join(c.ljust(widths[c]) for c in cols).rstrip(), "  ".join("-" * widths[c] for c in cols)]
    lines += ["  ".join(str(r[c]).ljust(widths[c]) for c in cols).rstrip() for r in summary]
    return "\n".join(lines)


#: The stated convention of every moment column (docs/kernels.md, the CSV header, JSON).
MOMENT_CONVENTION = "F^kl = int x^k dW/dx^l d^3x (component kl: position k, gradient l); zeroth.k = int dW/dx^k d^3x"


def kernel_check_csv(scene: Scene, checked: list, command: str) -> str:
    meta = {"generator": f"sphsym {__version__}", "command": command, "scene": scene.name,
            "profile": scene.profile.name, "shape": scene.shape_text, "digits": str(scene.digits),
            "moments": MOMENT_CONVENTION, "consistent kernel": "normalisation 1, zeroth 0, first -delta_kl"}
    for row in verdict_summary(checked):  # read back by the report's kernel section
        at = " ".join(f"{k}={row[k]}" for k in scene.grid[0])
        meta[f"verdict {at} {row['convention']}".replace("  ", " ")] = (f"N {row['N']}; verdict {row['verdict']}; "
                                                                         f"fix {row['fix']}")
    rows = verdict_rows(checked)
    header = [*scene.grid[0], "convention", "component", "quantity", "value", "error_bound", "method", "rigorous"]
    return commented_csv(meta, header, [[r[k] for k in header] for r in rows])


def user_kernel_csv(scene: Scene, v: KernelVerdict, command: str) -> str:
    """The user kernel's quadratures (one row per moment and scale) and its lattice sums."""
    meta = {"generator": f"sphsym {__version__}", "command": command, "scene": scene.name,
            "user code": scene.user_kernel.describe(), "moments": MOMENT_CONVENTION,
            "consistent kernel": "normalisation 1, zeroth 0, first -delta_kl", "verdict": v.summary,
            "quadrature": "double-precision product rule, error estimated by halving the grids"}
    out = []
    for key, (text, bound, method, _) in v.continuum.items():
        quantity, _, comp = key.split(" ")[0].partition(".")
        out.append(["continuum", "", quantity, comp, text, bound, method])
    for r in v.lattices:
        if r.normalisation is not None:
            out.append([r.lattice, format(r.h0_dx, "g"), "normalisation", "", repr(r.normalisation), "", "particle sum"])
        for k, a in enumerate(AXES):
            out.append([r.lattice, format(r.h0_dx, "g"), "zeroth", a, repr(r.zeroth[k]), "", "particle sum"])
        for k, a in enumerate(AXES):
            for l, b in enumerate(AXES):
                out.append([r.lattice, format(r.h0_dx, "g"), "first", a + b, repr(r.first[k][l]), "", "particle sum"])
    return commented_csv(meta, ["lattice", "h0_dx", "quantity", "component", "value", "error_bound", "method"], out)


def csv_text(scene: Scene, rows: list[Row], command: str) -> str:
    meta = {"generator": f"sphsym {__version__}", "command": command, "scene": scene.name,
            "profile": scene.profile.name, "shape": scene.shape_text,
            "gamma": scene.gamma_text, "digits": str(scene.digits),
            **{f"quantity {q}": _description(q) for q in scene.quantities}}
    header = [*scene.grid[0], "convention", "component", "quantity", "value", "error_bound", "method", "rigorous",
              "momentum"]
    if scene.particles is not None:  # the sums join the same tidy table
        header[len(scene.grid[0]) + 3:len(scene.grid[0]) + 3] = ["lattice", "h0_dx"]
        header.append("continuum")
    return commented_csv(meta, header, [[r.columns.get(k, "") for k in header] for r in rows])


def report_section(scene: Scene, plan: list[str], rows: list[Row], figure: str | None) -> str:
    """A LaTeX fragment for ``\\input``: the scene, its plan and its rows (needs booktabs, longtable, graphicx)."""
    params = list(scene.grid[0])
    cols = [*params, "convention", "component", "quantity", "value", "error_bound"]
    lines = [rf"\subsection*{{Scene {tex(scene.name)}}}"]
    if scene.description:
        lines.append(tex(scene.description))
    lines += [r"\begin{itemize}", *(rf"\item {tex(ln)}" for ln in plan), r"\end{itemize}"]
    if figure:
        lines += [r"\begin{center}", rf"\includegraphics[width=0.95\linewidth]{{{include_name(figure)}}}",
                  r"\end{center}"]
    lines += [rf"\begin{{longtable}}{{{'l' * (len(cols) - 2)}rr}}", r"\toprule",
              " & ".join(tex(c) for c in cols) + r" \\", r"\midrule", r"\endhead"]
    for r in rows:
        cells = [tex(r.columns[c]) if r.columns[c] != "" else "--" for c in cols]
        if r.value == "":
            cells[-2] = tex(r.method)[:60]
        elif not r.rigorous:
            cells[-1] = r"$\sim$" + cells[-1]  # an estimated error (the 2-D rule), not a bound
        lines.append(" & ".join(cells) + r" \\")
    lines += [r"\bottomrule", r"\end{longtable}",
              tex("Values are rounded to the digits their bound certifies; error_bound bounds |printed - true|, "
                  "except where it is marked ~: there it is the 2-D product rule's estimate from halving the grid, "
                  "not a bound."), ""]
    return "\n".join(lines)


def destination(scene: Scene, out: str | None, source: str) -> dict[str, Path] | Output:
    """Where the outputs go, each checked before any work (a name too long, a read-only file, two that
    are one file): a folder ``out`` takes every output the scene names (their paths by kind, the
    table always, last), else its table alone goes to the file ``out`` (refused when the scene names
    more) or standard output."""
    if out not in (None, "-") and os.path.isdir(out):
        where = folder(out, "--out")
        paths = {kind: where / scene.outputs[kind] for kind in ("figure", "report") if kind in scene.outputs}
        paths["table"] = where / scene.outputs.get("table", f"{scene.name}.csv")
        outputs(*((path, f"outputs.{kind}") for kind, path in paths.items()))
        return paths
    extra = sorted(set(scene.outputs) - {"table"})
    if extra and out not in (None, "-"):
        raise InputError(f"scene {source} also writes {', '.join(extra)}; give --out FOLDER (an existing folder)")
    return output(out or "-", "--out")


def write(scene: Scene, plan: list[str], rows: list[Row], where: dict[str, Path] | Output, command: str,
          fmt: str) -> list[str]:
    """Every output the scene asks for, where :func:`destination` checked (into a folder each renamed
    into place, the table last: its presence means the run finished; elsewhere the table alone, CSV or
    JSON); ``plan`` is the api's (:func:`sphsym.api.scene.plan`), for the report. Returns the lines
    that say what was written or skipped."""
    table = csv_text(scene, rows, command)
    if isinstance(where, Output):
        where.write(json_of_csv(table) if fmt == "json" else table)
        extra = sorted(set(scene.outputs) - {"table"})
        return [f"sphsym: skipped the scene's {' and '.join(extra)} (written only with --out FOLDER)"] if extra else []
    if "figure" in where:
        scene_figure(rows, scene.figure_axis, f"{scene.name}: profile {scene.profile.name}, "  # type: ignore[arg-type]
                     f"{scene.shape_text}", where["figure"])
    if "report" in where:
        atomic_write(where["report"], report_section(scene, plan, rows, scene.outputs.get("figure")))
    atomic_write(where["table"], table)
    return [f"wrote {inputs.printable(str(path))}" for path in where.values()]


__all__ = ["MOMENT_CONVENTION", "csv_text", "defect_lines", "destination", "kernel_check_csv", "report_section",
           "summary_text", "user_kernel_csv", "verdict_rows", "verdict_summary", "write"]
