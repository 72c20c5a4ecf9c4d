"""Certified reference tables: CSV that pandas reads as it is.

Each row is an exact decimal omega (printed with 12 significant digits and used as
that decimal), and for each quantity its certified value and error bound.
"""

from __future__ import annotations

import csv
import io

import mpmath

from sphsym.api.quantities import QUANTITIES, quantity
from sphsym.api.values import value
from sphsym.model import inputs
from sphsym.progress import Progress


def grid(omega_min: str, omega_max: str, points: int) -> list[str]:
    """Log-spaced omegas as short exact decimals."""
    lo, hi = inputs.positive(omega_min, "omega-min"), inputs.positive(omega_max, "omega-max")
    if lo >= hi:
        raise inputs.InputError(f"omega-min = {omega_min} must be below omega-max = {omega_max}")
    if not 2 <= points <= 10**6:
        raise inputs.InputError(f"points = {points} is out of range; give 2..1000000")
    with mpmath.workdps(30):
        a = mpmath.log10(mpmath.mpf(lo.numerator) / lo.denominator)
        b = mpmath.log10(mpmath.mpf(hi.numerator) / hi.denominator)
        return [mpmath.nstr(mpmath.power(10, a + (b - a) * i / (points - 1)), 12, strip_zeros=False)
                for i in range(points)]


def table(quantities: list[str], omegas: list[str], *, digits: int = 50, convention: str = "paper",
          gamma: str = "5/3", progress: bool | None = None) -> str:
    for q in quantities:
        quantity(q)  # an unknown name fails before any row is computed
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    header = ["omega"]
    for q in quantities:
        header += [q, f"{q}_error_bound"]
    writer.writerow(header + ["method"])
    method = ""
    with Progress(len(omegas), "table rows", show=progress) as bar:
        for i, w in enumerate(omegas):
            row = [w]
            for q in quantities:
                r = value(q, w, digits=digits, convention=convention,
                          gamma=gamma if QUANTITIES[q].uses_gamma else None)
                row += [r.value, r.error_bound]
                method = r.method
            writer.writerow(row + [method])
            if i % 25 == 0:
                bar.step(i + 1)
    return out.getvalue()
