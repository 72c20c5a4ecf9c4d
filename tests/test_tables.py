"""Certified tables: CSV that csv/pandas read, values checked against quadrature of the print."""

import csv
import io
from fractions import Fraction

import mpmath

from sphsym.apps.tables import grid, table


def test_table_rows_agree_with_quadrature_of_printed_eq20():
    omegas = grid("0.5", "2", 7)
    assert omegas[0] == "0.500000000000" and omegas[-1] == "2.00000000000"
    rows = list(csv.DictReader(io.StringIO(table(["dvx"], omegas, digits=25, progress=False))))
    assert len(rows) == 7
    with mpmath.workdps(35):
        for row in rows:
            a = mpmath.mpf(row["omega"]) ** 3
            q = -mpmath.mpf(3) / 4 * mpmath.quad(
                lambda t: mpmath.sin(t) ** 3 * (1 + 2 * (a - 1) / (a * mpmath.sin(t) ** 2 + mpmath.cos(t) ** 2)),
                [0, mpmath.pi / 2, mpmath.pi]) * mpmath.mpf(2) / 3
            assert abs(mpmath.mpf(row["dvx"]) - q) <= mpmath.mpf(row["dvx_error_bound"]) + mpmath.mpf(10) ** -30
            assert Fraction(row["dvx_error_bound"]) < Fraction(1, 10**24) * max(1, abs(Fraction(row["dvx"])))
