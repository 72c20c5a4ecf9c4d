"""Certified tables: tidy CSV and JSON with metadata, each value correctly rounded (checked
against mpmath quadrature of the printed Eq. 20), byte-identical runs, and the committed
default tables regenerated."""

import csv
import hashlib
import io
import json
import shlex
from decimal import Decimal
from fractions import Fraction
from pathlib import Path

import mpmath
import pytest

from sphsym.apps.cli import main
from sphsym.apps.tables import COLUMNS, grid, table

ROOT = Path(__file__).resolve().parents[1]


def _rows(text):
    return list(csv.DictReader(io.StringIO("".join(ln for ln in text.splitlines(True) if not ln.startswith("#")))))


def _printed_eq20(w: str) -> mpmath.mpf:
    a = mpmath.mpf(w) ** 3
    return -mpmath.mpf(3) / 4 * mpmath.quad(
        lambda t: mpmath.sin(t) ** 3 * (1 + 2 * (a - 1) / (a * mpmath.sin(t) ** 2 + mpmath.cos(t) ** 2)),
        [0, mpmath.pi / 2, mpmath.pi]) * mpmath.mpf(2) / 3


def test_values_are_correctly_rounded_against_quadrature_of_printed_eq20():
    omegas = grid("0.5", "2", 7)
    assert omegas[0] == "0.500000000000" and omegas[-1] == "2.00000000000"
    rows = _rows(table(["dvx"], omegas, digits=25, progress=False))
    assert len(rows) == 7 and all(r["rounding"] == "correct" for r in rows)
    with mpmath.workdps(60):
        for row in rows:
            reference = mpmath.nstr(_printed_eq20(row["omega"]), 25, strip_zeros=False)
            assert Decimal(row["value"]) == Decimal(reference), (row, reference)
            assert Fraction(row["error_bound"]) <= Fraction(1, 2) * Fraction(10) ** (Decimal(row["value"]).adjusted() - 24)


def test_metadata_hash_and_byte_identical_runs():
    args = (["dvx", "Szz"], ["0.5", "1", "2"])
    a = table(*args, digits=12, convention=["paper", "consistent"], progress=False)
    assert a == table(*args, digits=12, convention=["paper", "consistent"], progress=False)
    meta = dict(ln[2:].split(": ", 1) for ln in a.splitlines() if ln.startswith("# "))
    assert {"generator", "command", "conventions", "gamma", "C", "profile", "methods", "digits", "rows_sha256"} <= set(meta)
    rows = [list(r.values()) for r in _rows(a)]
    assert len(rows) == 12 and list(_rows(a)[0]) == list(COLUMNS)
    body = "\n".join(",".join(r) for r in rows).encode()
    assert meta["rows_sha256"].split()[0] == hashlib.sha256(body).hexdigest()
    # Numbers are JSON numbers written with their printed digits: read back as text, they are the CSV cells.
    j = json.loads(table(*args, digits=12, convention=["paper", "consistent"], progress=False, fmt="json"),
                   parse_float=str, parse_int=str)
    assert j["rows"] == rows and j["metadata"]["rows_sha256"] == meta["rows_sha256"]


def test_parallel_rows_equal_serial_rows():
    omegas = grid("0.5", "2", 200)
    serial = table(["dvx", "dvz"], omegas, digits=15, progress=False, workers=1)
    assert table(["dvx", "dvz"], omegas, digits=15, progress=False, workers=2) == serial


def test_a_pole_is_a_row_without_value():
    from sphsym import roots
    from sphsym.model.conventions import parse

    root = roots("dvz", parse("paper"), 60)[0].value
    (row,) = _rows(table(["Szz"], [root], digits=10, progress=False))
    assert row["rounding"] in ("none", "bound", "correct")  # at the 60-digit root S is finite but huge, or undefined
    assert row["rounding"] != "correct" or abs(Fraction(row["value"])) > 10**40


@pytest.mark.parametrize("args, fragment", [
    (["table", "--omega", "1", "--omega-range", "1", "2", "3"], "not both"),
    (["table", "--quantity", "eq32.position-full", "--omega", "1"], "takes no omega"),
    (["table", "--omega-range", "1", "2", "x"], "not an integer"),
    (["table", "--convention", "paper,nope", "--omega", "1"], "unknown convention"),
])
def test_table_options_fail_in_one_line(args, fragment, capsys):
    assert main(args) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and fragment in err


def _commands():
    # check.sh's "${budget[@]}" expands to --budget SECONDS (a budget the run may take, not part of the table)
    lines = (ROOT / "scripts" / "check.sh").read_text().replace("\\\n", " ").replace('"${budget[@]}"', "--budget 7200")
    lines = lines.splitlines()
    return [shlex.split(ln)[1:] for ln in lines if ln.startswith(".venv/bin/sphsym table")]


@pytest.mark.parametrize("argv", _commands(), ids=lambda a: a[a.index("--out") + 1])
def test_committed_tables_are_current(argv, tmp_path, monkeypatch):
    """Each table of scripts/check.sh, regenerated, equals the committed file byte for byte.
    The roots and limits run on a small input, the printed equations' convention (the one with
    roots) and exact calculus' (the full run of every convention is scripts/check.sh's job):
    each convention's entry is computed on its own, so it must be the committed entry."""
    from sphsym.model import conventions

    i = argv.index("--out")
    committed = ROOT / argv[i + 1]
    fresh = tmp_path / committed.name
    small = "--roots-and-limits" in argv
    if small:
        monkeypatch.setattr(conventions, "ALL", [c for c in conventions.ALL if c.name in ("paper", "consistent")])
        assert len(conventions.ALL) == 2
    assert main([*argv[:i + 1], str(fresh), *argv[i + 2:]]) == 0
    if not small:
        assert fresh.read_text() == committed.read_text(), f"{committed} is stale: run bash scripts/check.sh"
        return
    got, want = json.loads(fresh.read_text()), json.loads(committed.read_text())
    assert got["metadata"] == want["metadata"] and len(got["conventions"]) == 2
    assert got["conventions"] == {code: want["conventions"][code] for code in got["conventions"]}, \
        f"{committed} is stale: run bash scripts/check.sh"
    assert json.dumps(got, indent=1) + "\n" == fresh.read_text()  # the committed file's layout
