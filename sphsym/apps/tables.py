"""Certified reference tables, as CSV (pandas: ``read_csv(path, comment="#", dtype=str)``)
or JSON, with their metadata.

One row per (omega, quantity, convention), tidy.  Each omega is an exact decimal (as
given, or printed with 12 significant digits for a generated grid, and used as exactly
that decimal).  Each value is **correctly rounded** to ``digits`` significant digits:
the arb ball is narrowed until both of its ends round to the same decimal, so the
printed value is within half a unit of its last digit of the true one
(``rounding = "correct"``).  Where that cannot be done (the value is zero, exactly at
a root, or a pole) the row says ``rounding = "bound"`` and ``error_bound`` holds an
absolute bound instead.  Metadata (a ``#`` header in CSV, an object in JSON) gives the
package version, conventions, gamma, C, the kernel profile, methods, digits, the
command and the SHA-256 of the rows.  Two runs give the same bytes.
"""

from __future__ import annotations

import csv
import hashlib
import io
import json
import os
import re
import sys
from collections.abc import Iterable, Sequence
from decimal import Decimal
from fractions import Fraction

import mpmath
import sympy as sp

import sphsym.deadline as deadline
from sphsym.api import round_significant, round_up, rounds_uniquely
from sphsym.api.analysis import limits, roots
from sphsym.api.quantities import QUANTITIES, quantity
from sphsym.api.result import Result
from sphsym.api.values import certified_values, value
from sphsym.errors import SphsymError
from sphsym.executor import distributed, pool
from sphsym.model import conventions, inputs
from sphsym.model.conventions import parse
from sphsym.model.profile import monaghan_lattanzio
from sphsym.model.setting import DEFAULT_GAMMA, Setting
from sphsym.progress import Progress
from sphsym.version import __version__

COLUMNS = ("omega", "quantity", "convention", "value", "error_bound", "rounding", "method")
#: Rows computed in one process below this; above it every core is used.
PARALLEL_FROM = 400


def grid(omega_min: str, omega_max: str, points: int, *, spacing: str = "log") -> list[str]:
    """``points`` omegas from ``omega_min`` to ``omega_max``, log- or linearly spaced, as
    12-digit exact decimals."""
    lo, hi = inputs.positive(omega_min, "omega-min"), inputs.positive(omega_max, "omega-max")
    if lo >= hi:
        raise inputs.InputError(f"omega-min = {omega_min} must be below omega-max = {omega_max}")
    if not 2 <= points <= 10**6:
        raise inputs.InputError(f"points = {points} is out of range; give 2..1000000")
    if spacing not in ("log", "linear"):
        raise inputs.InputError(f"spacing {spacing!r} is not one of log, linear")
    with mpmath.workdps(30):
        a, b = (mpmath.mpf(x.numerator) / x.denominator for x in (lo, hi))
        if spacing == "log":
            a, b = mpmath.log10(a), mpmath.log10(b)
            pts = [mpmath.power(10, a + (b - a) * i / (points - 1)) for i in range(points)]
        else:
            pts = [a + (b - a) * i / (points - 1) for i in range(points)]
        return [mpmath.nstr(p, 12, strip_zeros=False) for p in pts]


def _plain(d: Decimal, digits: int) -> str:
    return format(d, "f") if -6 <= d.adjusted() < digits else format(d, "E")


def certified_cell(name: str, omega: str, conv: str, gamma: str | None, digits: int,
                   setting: Setting | None = None) -> tuple[str, str, str, str]:
    """(value, error_bound, rounding, method) of one cell: ``value`` is correctly rounded where
    its whole ball rounds to one decimal (``correct``, bound half a unit in the last digit)."""
    return cell_of(value(name, omega, digits=digits, convention=conv, gamma=gamma, setting=setting), digits)


def cell_of(r: Result, digits: int) -> tuple[str, str, str, str]:
    """(value, error_bound, rounding, method) of a Result, as :func:`certified_cell` gives it."""
    if r.correctly_rounded:  # the lean path already knows (its Fractions are never made)
        half_ulp = Fraction(1, 2) * Fraction(10) ** (Decimal(r.value).adjusted() - digits + 1)
        return r.value, round_up(half_ulp), "correct", r.method
    est = r.estimate
    if est.status == "exact":
        return r.value, "0", "exact", r.method
    if est.status == "relative" and rounds_uniquely(est, digits):
        a = round_significant(Fraction(est.mid), digits)
        half_ulp = Fraction(1, 2) * Fraction(10) ** (a.adjusted() - digits + 1)
        return r.value, round_up(half_ulp), "correct", r.method
    # Zero in the ball, or a rounding boundary within it at every guard: printed with a bound.
    return r.value, r.error_bound, "bound", r.method


def _rows(task: tuple) -> list[list[str]]:
    """The rows of one batch of omegas for one (quantity, convention): certified together
    (:func:`sphsym.api.values.certified_values`); a cell that has no value (a pole) makes
    the batch fall back to one cell at a time, so the others keep theirs."""
    ws, name, conv, gamma, digits, setting = task
    try:
        results = certified_values(name, ws, digits=digits, convention=conv, gamma=gamma, setting=setting)
    except SphsymError:
        return [_row((w, name, conv, gamma, digits, setting)) for w in ws]
    return [[w, name, conv, *cell_of(r, digits)] for w, r in zip(ws, results)]


#: Omegas per batch: large enough that a batch's set-up is nothing, small enough to share out.
BATCH = 64


def _row(task: tuple) -> list[str]:
    w, name, conv, gamma, digits, setting = task
    try:
        v, bound, rounding, method = certified_cell(name, w, conv, gamma, digits, setting)
    except SphsymError as exc:  # a pole (S or E_z,corr at a root): no value, and why
        v, bound, rounding, method = "", "", "none", str(exc).split(";")[0][:120]
    return [w, name, conv, v, bound, rounding, method]


def table(quantities: list[str], omegas: list[str], *, digits: int = 50, convention: str | list[str] = "paper",
          gamma: str | None = None, progress: bool | None = None, fmt: str = "csv", command: str | None = None,
          workers: int | None = None, setting: Setting | None = None) -> str:
    """The table as text (``fmt`` "csv" or "json"); see the module docstring."""
    conventions = [convention] if isinstance(convention, str) else list(convention)
    names = [parse(c).name for c in conventions]  # an unknown convention fails here
    for q in quantities:
        if not quantity(q).needs_omega:
            accepted = ", ".join(n for n, e in QUANTITIES.items() if e.needs_omega)
            raise inputs.InputError(f"{q} takes no omega, so it has no table; accepted: {accepted}")
    if fmt not in ("csv", "json"):
        raise inputs.InputError(f"format {fmt!r} is not one of csv, json")
    for w in omegas:
        inputs.positive(w, "omega")
    g = inputs.text(inputs.gamma_value(DEFAULT_GAMMA if gamma is None else gamma))  # None: the default, 5/3
    cells = len(omegas) * len(quantities) * len(names)
    n = workers if workers is not None else (os.cpu_count() or 1)
    parallel = distributed() or (n > 1 and cells >= PARALLEL_FROM)
    size = min(BATCH, max(1, -(-len(omegas) // (4 * n)))) if parallel else BATCH
    # Batches of omegas per (quantity, convention); the rows are put back in (omega, quantity, convention) order.
    batches = [(omegas[i:i + size], q, c, g if QUANTITIES[q].uses_gamma else None, digits, setting)
               for q in quantities for c in names for i in range(0, len(omegas), size)]
    done: dict[tuple[str, str, str], list[str]] = {}
    made = 0  # rows made (a repeated omega is a row of its own, though one entry of done)
    # A live bar on a terminal only: a table's progress is not worth CI log lines.
    with Progress(cells, "table cells", show=sys.stderr.isatty() if progress is None else progress) as bar:
        if parallel:
            with pool(n) as executor:
                for batch_rows in executor.map(_rows, batches):
                    done.update(((r[0], r[1], r[2]), r) for r in batch_rows)
                    made += len(batch_rows)
                    bar.step(made)
                    deadline.done(f"{made} of {cells} table cells")
        else:
            for batch in batches:
                batch_rows = _rows(batch)
                done.update(((r[0], r[1], r[2]), r) for r in batch_rows)
                made += len(batch_rows)
                bar.step(made)
                deadline.done(f"{made} of {cells} table cells")
    rows = [done[(w, q, c)] for w in omegas for q in quantities for c in names]
    return _render(rows, fmt, _metadata(rows, names, g, digits, command, quantities, setting))


def _metadata(rows: list[list[str]], conventions: list[str], gamma: str, digits: int, command: str | None,
              quantities: list[str], setting: Setting | None = None) -> dict:
    body = "\n".join(",".join(r) for r in rows).encode()
    return {
        "generator": f"sphsym {__version__}",
        "command": command or "sphsym.apps.tables.table(...)",
        "quantities": ", ".join(quantities),
        "conventions": ", ".join(conventions),
        "gamma": gamma,
        "C": "1 (C^k = 1 along the quantity's axis)",
        "profile": monaghan_lattanzio().name if setting is None else setting.profile.name,
        **({} if setting is None else {"shape": setting.shape_name}),
        "methods": ", ".join(sorted({r[6] for r in rows if r[5] != "none"})),
        "digits": str(digits),
        "rounding": "correct: |value - true| <= half a unit in the last digit; bound: |value - true| <= error_bound; "
                    "none: no finite value (a pole)",
        "rows": str(len(rows)),
        "rows_sha256": hashlib.sha256(body).hexdigest() + " (of the rows, cells joined by ',' and rows by newlines)",
    }


def _render(rows: list[list[str]], fmt: str, meta: dict) -> str:
    if fmt == "json":  # one row per line: readable, and diffs stay small
        counts = {**meta, "digits": int(meta["digits"]), "rows": int(meta["rows"])}  # numbers as numbers
        head = json.dumps({"metadata": counts, "columns": list(COLUMNS)}, indent=1)[:-2]
        return head + ',\n "rows": [\n' + ",\n".join("  " + _json_row(r) for r in rows) + "\n ]\n}\n"
    return commented_csv(meta, COLUMNS, rows)


_JSON_NUMBER = re.compile(r"-?(0|[1-9][0-9]*)(\.[0-9]+)?([eE][-+]?[0-9]+)?")


def _json_row(row: list[str]) -> str:
    """A row as a JSON list: decimal cells (omega, value, bound) as JSON numbers written with
    exactly their printed digits (``json.loads(..., parse_float=decimal.Decimal)`` reads them
    back exactly), the rest as strings."""
    return "[" + ", ".join(cell if _JSON_NUMBER.fullmatch(cell) else json.dumps(cell) for cell in row) + "]"


def _one_line(text: object) -> str:
    """``text`` with every non-printable character (line breaks, carriage returns, other
    controls, Unicode line separators) spelled as its escape (``\\n``, ``\\x1b``, ``\\u2028``):
    a metadata value from the user (a scene's name) must not start a line of its own,
    where a ``comment="#"`` reader would take it for the header or a row."""
    s = str(text)
    if s.isprintable():
        return s
    return "".join(ch if ch.isprintable() else ch.encode("unicode_escape").decode("ascii") for ch in s)


def commented_csv(meta: dict, header: Sequence[str], rows: Iterable[Sequence]) -> str:
    """CSV with its metadata as ``# key: value`` lines first (pandas: ``comment="#"``); each key
    and value is kept on its one line (:func:`_one_line`)."""
    out = io.StringIO()
    for k, v in meta.items():
        out.write(",".join(map(_inert, f"# {_one_line(k)}: {_one_line(v)}".split(","))) + "\n")
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow([_cell(c) for c in header])
    writer.writerows([_cell(c) for c in row] for row in rows)
    return out.getvalue()


#: What makes a spreadsheet read a cell as a formula (OWASP's list): = + - @ and a tab or CR first.
_FORMULA = re.compile(r"\s*(=|@|\t|\r|[+-](?=[^0-9.]))")


def _inert(text: str) -> str:
    """``text`` with a quote before a formula's first character (``=HYPERLINK(...)`` ->
    ``'=HYPERLINK(...)``), so a spreadsheet shows it as text; numbers (``-2.5``, ``+1e-3``) are
    left as they are."""
    return "'" + text if _FORMULA.match(text) else text


def _cell(value: object) -> object:
    """A CSV cell: a string from anywhere (a scene's name, a parameter's) with control characters
    escaped and a formula made inert; numbers as they are."""
    return _inert(_one_line(value)) if isinstance(value, str) else value


def roots_and_limits(digits: int = 100) -> str:
    """Every convention's roots of dvx and dvz (arb-certified) and their limits as omega -> 0
    and oo (exact, from SymPy; finite ones also to ``digits`` digits), as JSON."""
    out: dict = {"metadata": {"generator": f"sphsym {__version__}", "gamma": str(DEFAULT_GAMMA), "digits": str(digits),
                              "roots": "arb sign scan on 1e-6..1e6, arb bisection; value +/- error_bound",
                              "limits": "of the integral without (gamma - 1): exact (SymPy), leading term when "
                                        "divergent"}, "conventions": {}}
    for conv in conventions.ALL:  # read at call time (a test narrows the registry)
        entry: dict = {"preset": conv.name, "roots": {}, "limits": {}}
        for name in ("dvx", "dvz"):
            entry["roots"][name] = [r.as_dict() for r in roots(name, conv, digits)]
            lims = {}
            for lim in limits(name, conv):
                lims[lim.where] = {"value": sp.sstr(lim.value),
                                   "leading": None if lim.leading is None else sp.sstr(lim.leading),
                                   "decimal": None if lim.leading is not None else sp.N(lim.value, digits).__str__()}
            entry["limits"][name] = lims
        out["conventions"][conv.code] = entry
    return json.dumps(out, indent=1) + "\n"


__all__ = ["COLUMNS", "certified_cell", "commented_csv", "grid", "roots_and_limits", "table"]
