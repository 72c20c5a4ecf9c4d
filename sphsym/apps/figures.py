"""The paper's figures redrawn beside exact calculus, as PDF (for the report) and PNG.

Every curve is computed by the package: dv/dt by :func:`sphsym.values` (double
precision with error estimates far below the line width), E_z and E_z,corr and the
marked points by :func:`sphsym.value` (certified), the sign changes by
:func:`sphsym.roots` and the asymptotes from :func:`sphsym.limits`.  Each
:class:`Figure` carries the caption that says so, with its numbers generated.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import sympy as sp

from sphsym.api.analysis import limits, roots
from sphsym.api.checks import joined, say
from sphsym.api.values import value, values
from sphsym.apps.outputs import write_binary
from sphsym.errors import SphsymError
from sphsym.model.conventions import parse
from sphsym.model.setting import DEFAULT_GAMMA
from sphsym.model.symbols import omega as omega_symbol

if TYPE_CHECKING:
    from matplotlib.figure import Figure as MplFigure  # for the annotations only: no import at run time

    from sphsym.api.scene import Row  # (the same)

#: The paper's Fig. 1 and 2 setting.
GAMMA = sp.Rational(DEFAULT_GAMMA.numerator, DEFAULT_GAMMA.denominator)  # the paper's, as Figs. 1-2 use it
READINGS = (("paper", "paper (as printed)", "-"), ("chain-angular-ratio", "chain rule, r/h-only gradient", "--"),
            ("consistent", "exact calculus (consistent)", ":"))


@dataclass(frozen=True)
class Figure:
    name: str  # file stem: NAME.pdf and NAME.png
    caption: str  # plain text, or Prose holding the SymPy objects it names (typeset by the report)


def _save(fig, folder: Path, name: str) -> None:
    """PDF and PNG, each written by :func:`_save_one` (never half-written)."""
    for ext in ("pdf", "png"):
        _save_one(fig, folder / f"{name}.{ext}")


def _save_one(fig, path: Path) -> None:
    """One file, format from its suffix, without dates or software names (byte-identical reruns).

    Written like every other output (:mod:`sphsym.apps.outputs`): to an unpredictable
    temporary name in the folder (a link planted at a fixed name is not followed), with
    the mode ``0666 & ~umask`` or the existing file's own, through a symlink, and in place
    on a device; a read-only existing file is refused.
    """
    ext = path.suffix.lstrip(".")
    options = {"metadata": {"CreationDate": None} if ext == "pdf" else {"Software": None},
               **({"dpi": 150} if ext == "png" else {})}
    write_binary(path, lambda fh: fig.savefig(fh, format=ext, **options), path.name)


def _pyplot():
    import matplotlib  # lazy: pyplot costs 2.0 s (-X importtime); sphsym.run_scene and the tables import this module

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt  # (the same: after the backend is chosen)

    plt.rcParams.update({"font.size": 10, "axes.grid": True, "grid.alpha": 0.3, "svg.hashsalt": "sphsym"})
    return plt


def _root_text(r) -> str:
    return r.value[:10]


def fig1(folder: Path) -> Figure:
    """Fig. 1: dv_x/dt and dv_z/dt against log omega on [log 0.5, log 2]."""
    plt = _pyplot()
    lw = np.linspace(np.log10(0.5), np.log10(2.0), 401)
    w = 10.0**lw
    fig, axes = plt.subplots(1, 2, figsize=(7.2, 3.2), sharey=False)
    marks = []
    for ax, name, label in zip(axes, ("dvx", "dvz"), ("$dv_x/dt$", "$dv_z/dt$")):
        for conv, legend, style in READINGS:
            ax.plot(lw, values(name, w, gamma=GAMMA, convention=conv).value, style, color="k", lw=1.2, label=legend)
        for r in roots(name, parse("paper"), 20):
            x = float(np.log10(float(r.value)))
            ax.axvline(x, color="0.5", lw=0.6)
            ax.plot([x], [0], "o", color="C3", ms=4)
            ax.annotate(f"$\\omega$ = {_root_text(r)}", (x, 0), textcoords="offset points", xytext=(4, 6), fontsize=8)
            marks.append(f"{name} at omega = {r.value[:16]} (+/- {r.error_bound})")
        ax.axhline(0, color="0.7", lw=0.6)
        ax.set_xlabel(r"$\log_{10}\omega$")
        ax.set_ylabel(label + rf"  ($\gamma = {DEFAULT_GAMMA}$, $C = 1$)")
    axes[0].legend(fontsize=7, loc="upper right")
    fig.tight_layout()
    _save(fig, folder, "fig1")
    plt.close(fig)
    return Figure("fig1", f"Fig. 1 redrawn: dv_x/dt (left) and dv_z/dt (right) against log omega, gamma = {DEFAULT_GAMMA}, C = 1. "
                  "Solid: the printed Eqs. 20-21 (convention paper); dashed: the chain rule with the r/h-only gradient "
                  "(chain-angular-ratio); dotted: exact calculus (consistent), -(gamma-1) = -2/3 for every omega. "
                  "Curves by the double-precision closed form A + B L(s) (sphsym.values); the sign changes, marked, "
                  "are arb-certified roots: " + "; ".join(marks) + ".")


def fig2(folder: Path) -> list[Figure]:
    """Fig. 2a and 2b: E_z,corr and E_z over the same range."""
    plt = _pyplot()
    lw = np.linspace(np.log10(0.5), np.log10(2.0), 241)
    grid = [f"{10.0 ** x:.12g}" for x in lw]
    root = roots("dvz", parse("paper"), 20)[0]
    out = []
    for name, quantity, ylabel in (("fig2a", "Ezcorr", r"$E_{z,\omega,\mathrm{corr}}$"), ("fig2b", "Ez", r"$E_{z,\omega}$")):
        fig, ax = plt.subplots(figsize=(4.2, 3.2))
        for conv, legend, style in READINGS[::2]:
            ys = []
            for w in grid:
                try:
                    ys.append(float(value(quantity, w, convention=conv, digits=8).value))
                except SphsymError:  # the pole of E_z,corr (Unsupported or NotCertified): a gap in the curve
                    ys.append(np.nan)
            ax.plot(lw, ys, style, color="k", lw=1.2, label=legend)
        if quantity == "Ezcorr":
            x = float(np.log10(float(root.value)))
            ax.axvline(x, color="C3", lw=0.8, ls="--")
            ax.set_yscale("log")
            # The label sits beside the pole's line at mid height, on a white ground, clear of the curves
            # (they rise to the pole at the top and run along the foot of the panel).
            ax.annotate(f"pole at $\\omega$ = {root.value[:10]}", (x, 0.6), xycoords=("data", "axes fraction"),
                        textcoords="offset points", xytext=(-5, 0), fontsize=8, color="C3", ha="right", va="bottom",
                        bbox={"boxstyle": "round,pad=0.2", "fc": "white", "ec": "none", "alpha": 0.9})
        ax.set_xlabel(r"$\log_{10}\omega$")
        ax.set_ylabel(ylabel)
        ax.legend(fontsize=7)
        fig.tight_layout()
        _save(fig, folder, name)
        plt.close(fig)
        what = ("E_z,corr = |S_zz| E_z (Eq. 28), the noise of the scaled acceleration relative to a sphere"
                if quantity == "Ezcorr" else "E_z (Eq. 29), the noise relative to a sphere")
        extra = (f" Under paper it has a pole at the root of the printed dv_z/dt, omega = {root.value[:16]} "
                 f"(+/- {root.error_bound}), marked; under consistent S_zz = 1 and E_z,corr = E_z."
                 if quantity == "Ezcorr" else "")
        out.append(Figure(name, f"Fig. {name[3:]} redrawn: {what}, against "
                          "log omega; solid: paper, dotted: consistent. Each point certified by arb to 8 digits "
                          f"(sphsym.value).{extra}"))
    return out


def _where(where: str) -> sp.Basic:
    """A limit's point ("0", "oo") as the SymPy number the caption prints."""
    return sp.oo if where == "oo" else sp.Integer(0)


def wide(folder: Path) -> Figure:
    """dv_x/dt and dv_z/dt over 1e-6 <= omega <= 1e6 with their leading asymptotes."""
    plt = _pyplot()
    lw = np.linspace(-6, 6, 601)
    w = 10.0**lw
    fig, axes = plt.subplots(1, 2, figsize=(7.2, 3.2))
    rows = []
    g1 = float(GAMMA - 1)
    for ax, name, label in zip(axes, ("dvx", "dvz"), ("$dv_x/dt$", "$dv_z/dt$")):
        for conv, legend, style in READINGS:
            ax.plot(lw, values(name, w, gamma=GAMMA, convention=conv).value, style, color="k", lw=1.2, label=legend)
        for lim in limits(name, parse("paper")):
            if lim.leading is not None:
                f = sp.lambdify(omega_symbol, lim.leading * (GAMMA - 1), "numpy")
                side = lw < 0.5 if lim.where == "0" else lw > -0.5
                ax.plot(lw[side], f(w[side]) * np.ones(side.sum()), color="C0", ls="-.", lw=1.8,
                        label="leading asymptote (paper)" if lim.where == "0" else None)
                rows.append(say(f"{name}, ω → ", _where(lim.where), ": ", lim.leading * (GAMMA - 1)))
            else:
                side = lw < 0.5 if lim.where == "0" else lw > -0.5
                ax.plot(lw[side], np.full(side.sum(), float(lim.value) * g1), color="C0", ls="-.", lw=1.8,
                        label="leading asymptote (paper)" if lim.where == "0" else None)
                rows.append(say(f"{name}, ω → ", _where(lim.where), ": ", lim.value * (GAMMA - 1)))
        ax.set_yscale("symlog", linthresh=1.0)
        # Plain numbers near zero (-1, 0, 1, 10), powers of ten only beyond: "10^0" and "-10^0"
        # beside "0" were hard to read.
        from matplotlib.ticker import FuncFormatter  # lazy: matplotlib, as _pyplot

        ax.yaxis.set_major_formatter(FuncFormatter(
            lambda y, _: f"{y:g}" if abs(y) < 100 else rf"$\pm 10^{{{round(np.log10(abs(y)))}}}$".replace(
                r"\pm ", "" if y > 0 else "-")))
        ax.set_xlabel(r"$\log_{10}\omega$ (axis ratio)")
        ax.set_ylabel(label + r" (in units of $u\,C$, symlog scale)")
        ax.set_title(f"{label} from $\\omega = 10^{{-6}}$ to $10^{{6}}$", fontsize=9)
    handles, labels = axes[1].get_legend_handles_labels()
    fig.legend(handles, labels, fontsize=7, loc="lower center", ncol=4)
    fig.tight_layout(rect=(0, 0.08, 1, 1))
    _save(fig, folder, "fig-wide")
    plt.close(fig)
    return Figure("fig-wide", say(f"dv_x/dt and dv_z/dt over 1e-6 <= omega <= 1e6 (symlog axis), gamma = {DEFAULT_GAMMA}, C = 1; "
                                  "line styles as in Fig. 1. Dash-dotted blue: the leading asymptotes of the printed "
                                  "equations, taken by SymPy from the elementary closed form: ", joined("; ", rows), "."))


def all_figures(folder: Path) -> list[Figure]:
    return [fig1(folder), *fig2(folder), wide(folder)]



def consistency_figure(rows: list[dict], title: str, path: Path) -> None:
    """The nine F^kl + delta_kl (the distance from a first-order consistent kernel, F = -I) per
    convention, and N - 1 and the three int grad W beside them: grouped bars on a symlog axis, so
    an exact zero sits on the line and a defect of 1e-12 and one of 1 are both visible."""
    plt = _pyplot()
    conventions = list(dict.fromkeys(r["convention"] for r in rows))
    labels = [f"F{c}" for c in ("xx", "xy", "xz", "yx", "yy", "yz", "zx", "zy", "zz")] + ["N-1", "Gx", "Gy", "Gz"]
    fig, ax = plt.subplots(figsize=(7.5, 3.6))
    width = 0.8 / max(1, len(conventions))
    hatches = ["", "//", "..", "xx", "\\\\"]
    for i, conv in enumerate(conventions):
        got = {(r["quantity"], r["component"]): float(r["value"]) for r in rows
               if r["convention"] == conv and r["value"] not in ("", None)}
        ys = [got.get(("first", c[1:]), np.nan) + (1.0 if c[1] == c[2] else 0.0) for c in labels[:9]]
        ys += [got.get(("normalisation", ""), np.nan) - 1.0, *(got.get(("zeroth", a), np.nan) for a in "xyz")]
        ax.bar(np.arange(len(labels)) + (i - (len(conventions) - 1) / 2) * width, ys, width, label=conv,
               color=f"C{i}", hatch=hatches[i % len(hatches)], edgecolor="black", linewidth=0.4)
    ax.set_yscale("symlog", linthresh=1e-3)
    ax.axhline(0, color="black", lw=0.8)
    ax.set_xticks(np.arange(len(labels)), [c[1:] if c.startswith("F") else ("$N-1$" if c == "N-1" else
                                                                             f"$G_{c[1]}$") for c in labels])
    ax.set_xlabel(r"$kl$ of $F^{kl}+\delta_{kl}$;  then $N-1$ and $G_k=\int\partial_k W\,d^3x$", fontsize=9)
    ax.set_ylabel("distance from a consistent kernel")
    ax.set_title(title, fontsize=10)
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1), fontsize=8, frameon=False)
    fig.tight_layout()
    _save_one(fig, path)
    plt.close(fig)


def conservation_figure(sweeps: dict[str, list[dict]], path: Path) -> None:
    """Relative total linear and angular momentum of each symmetrisation against h0/dx and against
    the anisotropy of the tensor field (without the dh/dx terms): log axes, one marker and line
    style per form, so the curves stay apart in greyscale."""
    plt = _pyplot()
    fig, axes = plt.subplots(2, 2, figsize=(8, 5.6), sharey="row")
    styles = ["o-", "s--", "^-.", "v:", "D-"]
    for col, (key, label) in enumerate((("h0", "$h_0/\\Delta x$"), ("anisotropy", "anisotropy amplitude"))):
        rows = [r for r in sweeps[key] if r["dh/dx terms"] == "without"]
        forms = list(dict.fromkeys(r["form"] for r in rows))
        for row, (quantity, name) in enumerate((("linear", "linear momentum"), ("angular", "angular momentum"))):
            ax = axes[row][col]
            for i, form in enumerate(forms):
                sel = sorted((r[key], max(r[quantity], 1e-18)) for r in rows if r["form"] == form)
                ax.plot([a for a, _ in sel], [b for _, b in sel], styles[i % len(styles)], color=f"C{i}", ms=4,
                        lw=1, label=form)
            ax.set_yscale("log")
            ax.set_xlabel(label)
            if col == 0:
                ax.set_ylabel(f"relative total {name}")
    axes[0][0].axhline(1e-12, color="grey", lw=0.6, ls=":")
    handles, names = axes[0][0].get_legend_handles_labels()
    fig.legend(handles, names, loc="lower center", ncol=3, fontsize=8, frameon=False)
    fig.suptitle("Pair forces with a kernel per particle: what each symmetrisation conserves", fontsize=10)
    fig.tight_layout(rect=(0, 0.08, 1, 1))
    _save_one(fig, path)
    plt.close(fig)


__all__ = ["consistency_figure", "conservation_figure", "Figure", "all_figures", "fig1", "fig2", "figure_of_rows", "scene_figure", "wide"]


def lattice_convergence(rows: list[dict], folder: Path) -> Figure:
    """|sum - continuum| against h0/dx on log-log axes, one panel per lattice."""
    plt = _pyplot()
    lattices = list(dict.fromkeys(r["lattice"] for r in rows))
    conventions = list(dict.fromkeys(r["convention"] for r in rows))
    fig, axes = plt.subplots(1, len(lattices), figsize=(2.2 * len(lattices) + 1.2, 3.2), sharey=True, squeeze=False)
    for ax, lat in zip(axes[0], lattices):
        for i, conv in enumerate(conventions):
            for axis, marker in (("x", "o"), ("z", "s")):
                sel = [r for r in rows if r["lattice"] == lat and r["convention"] == conv and r["axis"] == axis]
                # Series that coincide (a constant normalisation has no derivative) stay visible: the
                # earlier ones are drawn with larger hollow markers under the later ones.
                ax.loglog([r["h0_dx"] for r in sel], [max(r["error"], 1e-17) for r in sel], marker=marker,
                          ms=3 + 2.5 * (len(conventions) - 1 - i), mfc="none" if i % 2 == 0 else f"C{i}",
                          lw=1, color=f"C{i}", ls="-" if axis == "z" else ":",
                          label=f"{conv}, dv_{axis}" if lat == lattices[0] else None)
        ax.set_title(lat, fontsize=9)
        ax.set_xlabel(r"$h_0/\Delta x$")
    axes[0][0].set_ylabel(r"$|$sum $-$ continuum$|$")
    fig.legend(fontsize=8, loc="lower center", ncol=3, frameon=False)
    fig.tight_layout(rect=(0, 0.24, 1, 1))
    _save(fig, folder, "lattice-convergence")
    plt.close(fig)
    omega = rows[0]["omega"]
    return Figure("lattice-convergence", f"Particle sums against the continuum: |(gamma-1) sum_j d^k dW/dx^k - (gamma-1) "
                  f"int x^k dW/dx^k| against h0/dx for the paper's ellipsoid at omega = {omega}, per lattice (unit "
                  "number density, particle at the origin), per gradient convention with the chain-rule Jacobian; solid "
                  "dv_z, dotted dv_x. The continuum values are arb-certified (sphsym.value).")


def lattice_noise(rows: list[dict], folder: Path) -> Figure:
    """Measured spread ratio against omega, beside the Section 4 predictions."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(6.4, 3.6))
    groups = list(dict.fromkeys((r["convention"], r["sigma"]) for r in rows))
    sigmas = list(dict.fromkeys(r["sigma"] for r in rows))
    conventions = list(dict.fromkeys(r["convention"] for r in rows))
    for conv, sigma in groups:  # colour: sigma; marker and line style: the convention (greyscale-safe)
        j, k = sigmas.index(sigma), conventions.index(conv)
        sel = sorted((r for r in rows if (r["convention"], r["sigma"]) == (conv, sigma)), key=lambda r: float(r["omega"]))
        ax.plot([np.log10(float(r["omega"])) for r in sel], [r["ratio"] for r in sel], marker="os^v"[k % 4],
                ls=("-", "--", "-.")[k % 3], ms=3, lw=1, color=f"C{j}",
                label=f"measured, {conv}, sigma = {sigma} dx")
    ref = sorted({r["omega"]: r for r in rows}.values(), key=lambda r: float(r["omega"]))
    lw = [np.log10(float(r["omega"])) for r in ref]
    ax.plot(lw, [r["Ez_paper"] for r in ref], "k-", lw=1.4, label="E_z, paper (Eq. 29)")
    ax.plot(lw, [r["Ez_consistent"] for r in ref], "k:", lw=1.4, label="E_z, consistent")
    ax.set_yscale("log")
    ax.set_xlabel(r"$\log_{10}\omega$")
    ax.set_ylabel(r"spread of $dv_z/dt$ relative to the sphere")
    r0 = rows[0]
    ax.set_title(f"noise of perturbed {r0['lattice']} lattices, h0/dx = {r0['h0_dx']}, {r0['realisations']} "
                 "realisations", fontsize=8)
    ax.legend(fontsize=6, loc="center left", bbox_to_anchor=(1.02, 0.5), frameon=False)  # outside the data
    fig.tight_layout()
    _save(fig, folder, "lattice-noise")
    plt.close(fig)
    return Figure("lattice-noise", f"Noise: the standard deviation of dv_z/dt over {r0['realisations']} perturbed "
                  f"{r0['lattice']} lattices (Gaussian displacements of sigma dx, fixed seeds, the same displacements "
                  f"for every omega), h0/dx = {r0['h0_dx']}, relative to the sphere (omega = 1), beside the Section 4 "
                  "prediction E_z(omega) under paper (Eq. 29) and under consistent.")


def scene_figure(rows: list[Row], axis: str, title: str, path: Path) -> None:
    """One panel per (quantity, component) of a scene against its parameter ``axis``, one line per
    convention (and per value of the other parameters); written to ``path`` (.png or .pdf) atomically."""
    _pyplot()
    fig = figure_of_rows(rows, axis, title)
    _save_one(fig, path)


def figure_of_rows(rows: list[Row], axis: str, title: str) -> MplFigure:
    """The figure of :func:`scene_figure` as a matplotlib Figure, drawn without pyplot (so nothing
    is left open, no backend is chosen, and Jupyter shows it once, inline).

    Parameters
    ----------
    rows : list of Row
        A scene's rows (:func:`sphsym.api.scene.compute`): the parameters, convention,
        component, quantity and value of each are read.
    axis : str
        The parameter drawn on the x axis.
    title : str
        The figure's title.

    Returns
    -------
    matplotlib.figure.Figure

    Example
    -------
    >>> from sphsym.api.scene import Row
    >>> rows = [Row({"omega": w}, "paper", "x", "dv", v, "5E-5", "quad-arb", True)
    ...         for w, v in (("1", "-0.6667"), ("2", "-2.2123"))]
    >>> len(figure_of_rows(rows, "omega", "dv").axes)
    1
    """
    import matplotlib  # lazy: matplotlib, as _pyplot
    from matplotlib.figure import Figure as MplFigure  # (the same)

    with matplotlib.rc_context({"font.size": 10, "axes.grid": True, "grid.alpha": 0.3}):
        return _draw_rows(MplFigure, rows, axis, title)


#: Panel titles and y labels in words, by scene quantity.
QUANTITY_WORDS = {"dv": ("adiabatic acceleration (Eqs. 20-21)", "dv/dt (u = C = 1)"),
                  "S": ("naive scaling S (Eq. 22)", "S"),
                  "Ez": ("noise E_z (Eq. 29)", "E_z"),
                  "Ezcorr": ("corrected noise |S_zz| E_z (Eq. 28)", "|S_zz| E_z"),
                  "eq32": ("two-body coefficient (Eq. 32)", "coefficient"),
                  "normalisation": ("normalisation N = int W", "N"),
                  "first": ("first moment F^kl", "F^kl")}
AXIS_WORDS = {"omega": "omega (axis ratio)"}


def _pole_breaks(points: list[tuple[float, float]], signs: list[tuple[float, float]] | None
                 ) -> list[tuple[float, float, float]]:
    """Where a curve crosses a pole between two grid points: S = dv_sphere/dv changes sign only
    through one (dv_sphere never vanishes), and |S_zz| E_z has one where dv_z changes sign.
    Each is (where the reciprocal, interpolated linearly, vanishes: only to break the curve there;
    the two grid points that bracket it: all the grid certifies)."""
    source = signs if signs is not None else points
    out = []
    for (x0, y0), (x1, y1) in zip(source, source[1:]):
        if y0 == 0 or y1 == 0 or (y0 > 0) == (y1 > 0):
            continue
        if signs is None:  # S itself: 1/S is smooth through the pole
            r0, r1 = 1 / y0, 1 / y1
        else:  # dv itself vanishes there
            r0, r1 = y0, y1
        out.append((x0 + (x1 - x0) * r0 / (r0 - r1), x0, x1))
    return out


def _with_breaks(points: list[tuple[float, float]], poles: list[float]) -> tuple[list[float], list[float]]:
    xs, ys = [], []
    for i, (x, y) in enumerate(points):
        if i and any(points[i - 1][0] < p < x for p in poles):
            xs.append(float("nan"))
            ys.append(float("nan"))
        xs.append(x)
        ys.append(y)
    return xs, ys


def _draw_rows(make: type, scene_rows: list[Row], axis: str, title: str) -> MplFigure:
    rows = [r.columns for r in scene_rows if r.value != "" and r.point[axis] != ""]
    panels = list(dict.fromkeys((r["quantity"], r["component"]) for r in rows))
    others = [k for k in rows[0] if k not in (axis, "convention", "component", "quantity", "value", "error_bound",
                                                 "method", "rigorous", "momentum")] if rows else []
    ncols = min(3, max(1, len(panels)))
    nrows = max(1, -(-len(panels) // ncols))
    fig = make(figsize=(3.6 * ncols, 2.9 * nrows + 0.9))
    axes = fig.subplots(nrows, ncols, squeeze=False)
    xs_all = [float(r[axis]) for r in rows]
    log_x = bool(xs_all) and min(xs_all) > 0 and max(xs_all) / min(xs_all) >= 10
    legend: dict[str, object] = {}
    for ax, (quantity, comp) in zip(axes.flat, panels):
        sel = [r for r in rows if (r["quantity"], r["component"]) == (quantity, comp)]
        lines = list(dict.fromkeys((r["convention"], *(r[k] for k in others)) for r in sel))
        conventions = list(dict.fromkeys(key[0] for key in lines))
        variants = list(dict.fromkeys(key[1:] for key in lines))
        marked: set[float] = set()
        for key in lines:  # colour: the other parameters; line style: the convention (equal curves stay visible)
            i = variants.index(key[1:])
            pts = sorted((float(r[axis]), float(r["value"])) for r in sel
                         if (r["convention"], *(r[k] for k in others)) == key)
            poles: list[tuple[float, float, float]] = []
            if quantity == "S":
                poles = _pole_breaks(pts, None)
            elif quantity == "Ezcorr":
                dv = sorted((float(r[axis]), float(r["value"])) for r in rows
                            if r["quantity"] == "dv" and r["component"] == comp
                            and (r["convention"], *(r[k] for k in others)) == key)
                poles = _pole_breaks(pts, dv) if dv else []
            xs, ys = _with_breaks(pts, [p for p, _, _ in poles])
            label = key[0] + "".join(f", {k} = {v}" for k, v in zip(others, key[1:]))
            (handle,) = ax.plot(xs, ys, marker="os^v"[conventions.index(key[0]) % 4], ms=3, lw=1,
                                ls=("-", "--", ":", "-.")[conventions.index(key[0]) % 4], color=f"C{i % 10}",
                                label=label)
            legend.setdefault(label, handle)
            for p, lo, hi in poles:  # the bracket the grid gives, shaded, not a location it does not certify
                if round(p, 3) not in marked:
                    marked.add(round(p, 3))
                    ax.axvspan(lo, hi, color="0.92", lw=0, zorder=0)
                    ax.annotate(f"pole in ({lo:g}, {hi:g})", (hi, 1), xycoords=("data", "axes fraction"), fontsize=6,
                                rotation=90, va="top", ha="right", color="0.35")
        if marked:  # a pole: the y range of the values away from it, so the rest stays readable
            span = (max(xs_all) - min(xs_all)) or 1.0
            away = [float(r["value"]) for r in sel
                    if all(abs(float(r[axis]) - p) > 0.08 * span for p in marked)]
            if away:
                lo, hi = min(away), max(away)
                pad = 0.4 * ((hi - lo) or abs(hi) or 1.0)
                ax.set_ylim(lo - pad, hi + pad)
        if log_x:
            ax.set_xscale("log")
        ax.set_xlabel(AXIS_WORDS.get(axis, axis))
        words, ylabel = QUANTITY_WORDS.get(quantity, (quantity, quantity))
        ax.set_ylabel(ylabel + (f", {comp}" if quantity in ("dv", "S") else ""), fontsize=8)
        ax.set_title(words + (f", {comp} component" if quantity in ("dv", "S") else ""), fontsize=8)
    for ax in list(axes.flat)[len(panels):]:
        ax.set_visible(False)
    if legend:  # one legend for every panel, below them: never over the data
        fig.legend(list(legend.values()), list(legend), loc="lower center", ncol=min(4, len(legend)), fontsize=7,
                   frameon=False)
    fig.suptitle(title, fontsize=9)
    rows_of_legend = -(-len(legend) // 4) if legend else 0
    fig.tight_layout(rect=(0, min(0.3, 0.05 + 0.035 * rows_of_legend * 3 / max(1, nrows + 1)), 1, 0.97))
    return fig

