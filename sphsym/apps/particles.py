"""The particle study's writers: its tables and the README's block.  The sums themselves are
computed in the API stage (:mod:`sphsym.api.particles`); its names are re-exported here for
the command line and older callers."""

from __future__ import annotations

from sphsym.api.particles import *  # noqa: F403 - the public names of the computation
from sphsym.api.particles import __all__ as _computed
from sphsym.apps.tables import commented_csv


def order_text(axis_entry: dict) -> str:
    """A fitted order, bracketed when the fit does not support it (older lattice.json: as it is)."""
    text = f"{axis_entry['order']:.2f}"
    return text if axis_entry.get("order_meaningful", True) else f"({text})"


def readme_block(summary: dict) -> str:
    """The README's particle tables, from ``lattice.json``."""
    out = ["| lattice | convention | dv_x continuum | dv_x sum | order | dv_z continuum | dv_z sum | order |",
           "|---|---|---|---|---|---|---|---|"]
    h = None
    for e in summary["convergence"]:
        h = e["z"]["h0_dx"]
        out.append(f"| {e['lattice']} | `{e['convention']}` | " + " | ".join(
            f"{e[a]['continuum']:.6f} | {e[a]['sum']:.6f} | {order_text(e[a])}" for a in ("x", "z")) + " |")
    out += ["", f"Sums at h₀/Δx = {h:g}; order p fitted to |error| ∝ (h₀/Δx)⁻ᵖ over h₀/Δx ≥ 2 "
            f"(in brackets where it is not meaningful: fewer than 3 points, p ≤ 0 or an rms residual of log|error| "
            f"above 0.5, i.e. the error follows no power law). "
            f"Not applicable: {', '.join(summary['not_applicable'])} (the reciprocal Jacobian is not a vector field).",
            "", "| ω | " + " | ".join(f"measured, {c}, σ = {s}" for c, s in dict.fromkeys(
                (r["convention"], r["sigma"]) for r in summary["noise"])) + " | E_z paper | E_z consistent |"]
    groups = list(dict.fromkeys((r["convention"], r["sigma"]) for r in summary["noise"]))
    out.append("|---" * (len(groups) + 3) + "|")
    for w in dict.fromkeys(r["omega"] for r in summary["noise"]):
        sel = {(r["convention"], r["sigma"]): r for r in summary["noise"] if r["omega"] == w}
        any_row = next(iter(sel.values()))
        out.append(f"| {w} | " + " | ".join(f"{sel[g]['ratio']:.3f}" for g in groups)
                   + f" | {any_row['Ez_paper']:.3f} | {any_row['Ez_consistent']:.3f} |")
    return "\n".join(out)


def csv_text(rows: list[dict], meta: dict) -> str:
    return commented_csv(meta, list(rows[0]) if rows else [], [list(r.values()) for r in rows])



__all__ = [*_computed, "csv_text", "order_text", "readme_block"]
