"""``sphsym bench``: runs the repository's ``benchmarks/`` package.

The benchmark code lives outside the engine (``benchmarks/speed.py``): it measures
the package and nothing in the package depends on it.  It is installed beside
``sphsym`` from a source checkout, so it is imported like any package.
"""

from __future__ import annotations

from types import ModuleType

from sphsym.errors import InputError


def load() -> ModuleType:
    try:
        from sphsym.benchmarks import speed  # lazy: present in a source checkout only (the ImportError below)
    except ImportError:
        raise InputError("the benchmarks package is not installed; sphsym bench runs from a source checkout "
                         "(git clone, then pip install -e .)") from None
    return speed


#: Rows of the method table in the README: (label, method name in the bench rows).
README_METHODS = (
    ("`sphsym.value`, end to end (certified)", "sphsym.value (end to end)"),
    ("bare arb A + B·L(s) at the final precision (the limit)", "bare arb A + B L(s) at the final precision"),
    ("closed form ₂F₁, arb (certified)", "closed form (2F1), arb"),
    ("closed form A + B·L, mpmath", "closed form (atan), mpmath"),
    ("plain `acb.integral` of the printed θ-integrand", "plain acb.integral (printed integrand)"),
    ("plain `mpmath.quad` of the printed θ-integrand on [0, π]", "plain mpmath.quad (printed integrand)"),
    ("the same, split at π/2", "plain mpmath.quad split at pi/2 (printed integrand)"),
)


def readme_block(data: dict) -> str:
    """The README's speed tables, from ``reports/bench.json``: every target as measured, then the
    time per value of each method for dvx at omega = 2 (a test keeps the README equal to this)."""
    out = ["| target | measured | met |", "|---|---|---|"]
    for t in data["targets"]:
        met = {True: "yes", False: "**no**", None: "–"}[t["met"]]
        out.append(f"| {t['name']}: {t['goal']} | {t['measured']} | {met} |")
    out += ["", "| dvx at ω = 2, median per value (CPU) | 50 digits | 1000 digits |", "|---|---|---|"]
    for label, method in README_METHODS:
        cells = []
        for digits in (50, 1000):
            hit = [r for r in data["rows"] if r["quantity"] == "dvx" and r["omega"] == "2" and r["method"] == method
                   and r["digits"] == digits]
            cells.append(f"{hit[0]['seconds'] * 1e3:.3g} ms" if hit and hit[0]["seconds"] == hit[0]["seconds"] else "–")
        out.append(f"| {label} | {cells[0]} | {cells[1]} |")
    return "\n".join(out)


__all__ = ["README_METHODS", "load", "readme_block"]
