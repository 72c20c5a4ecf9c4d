"""Accuracy of the double-precision array path ``sphsym.values`` under all 8 conventions.

What is measured: for every convention in ``sphsym.model.conventions.ALL`` that has an
elementary form A + B L(s), and for dvx and dvz (gamma = 5/3, so the value is
(2/3) F(omega)), ``values(name, omega_array, convention=..., extended=True)`` is
called once on an adversarial sample of omega:

* log-uniform over 1e-12..1e12 and over 0.5..2 (seeded ``numpy.random.Generator``);
* 1 +- 10^-k for k = 1..16 (where the kernel is nearly a sphere);
* each root of the quantity under that convention (``sphsym.api.analysis.roots``),
  the double nearest it and root * (1 +- 10^-k) for k = 1..16;
* the range ends 1e-12, 1e12, 0.5, 2 and the points an outside review reported
  (2.082024617767239e-11, 5.143800459854565e-07, 15.81941409552427).

Against what: every entry is compared with the same elementary form evaluated in arb
(python-flint) at 256 bits at the exact double omega, times arb(2)/3 -- not with the
package's own double or longdouble path.  The ulp of a reference r is
``np.spacing(abs(float(r)))``.

The default path (``path="pieces"``, piecewise fits) is scored the same way, in ulp at every
entry (its zeros are factored out, so relative error keeps its meaning next to a root).

Reported per (convention, quantity): the largest error in ulp among entries whose
reported condition (|A| + |B L|) / |A + B L| is at most 1000, where it occurs and its
condition; the largest absolute error among entries with condition above 1000 (near a
root, where relative error has no meaning); how many entries had a true error above
their own ``.error`` estimate (an a-priori estimate, not a bound: should be 0) and the
worst ratio error / estimate; and the worst of each across conventions.  A measurement,
not a test: nothing here asserts.

Run (from the repository root)::

    .venv/bin/python -m sphsym.benchmarks.double_accuracy            # full run, 200000 points: about 3 minutes CPU
    .venv/bin/python -m sphsym.benchmarks.double_accuracy --quick --out /tmp    # 20000 points: about 30 s
    .venv/bin/python -m sphsym.benchmarks.double_accuracy --points N

It writes reports/double-accuracy.json and reports/double-accuracy.md (atomically).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import tempfile
import time
from datetime import UTC, datetime
from fractions import Fraction
from pathlib import Path

import numpy as np
from flint import arb, ctx

from sphsym.api.analysis import roots
from sphsym.api.quantities import integral
from sphsym.api.values import values
from sphsym.evaluation.backends import compile_expr
from sphsym.evaluation.estimate import to_arb
from sphsym.model.conventions import ALL, Convention
from sphsym.model.symbols import omega as omega_symbol

QUANTITIES = ("dvx", "dvz")
#: Default random points per (convention, quantity); 16 pairs at 15-75 us per arb reference.
DEFAULT_POINTS = 200_000
QUICK_POINTS = 20_000
WIDE = (1e-12, 1e12)
NEAR_SPHERE = (0.5, 2.0)
#: Entries up to this condition are scored in ulp, above it in absolute error.
CONDITIONED = 1000.0
PRECISION = 256
ROOT_DIGITS = 20
#: Points where an outside review measured errors above the README's claims.
REVIEW_POINTS = (2.082024617767239e-11, 5.143800459854565e-07, 15.81941409552427)
REPORTS = Path(__file__).resolve().parent.parent / "reports"

#: Where a sample point comes from (stored as a code per entry).
SOURCES = ("log-uniform 1e-12..1e12", "log-uniform 0.5..2", "1 +- 10^-k", "root +- 10^-k", "range end", "review point")


def _log_uniform(rng: np.random.Generator, lo: float, hi: float, n: int) -> np.ndarray:
    return np.exp(rng.uniform(math.log(lo), math.log(hi), n))


def sample(rng: np.random.Generator, points: int, root_values: list[float]) -> tuple[np.ndarray, np.ndarray]:
    """The omegas and, per entry, the index in SOURCES of where it came from."""
    k = 10.0 ** -np.arange(1, 17)
    wide = _log_uniform(rng, *WIDE, points - points // 2)
    near = _log_uniform(rng, *NEAR_SPHERE, points // 2)
    sphere = np.unique(np.concatenate([1 - k, 1 + k]))
    at_roots = np.unique(np.concatenate([np.concatenate([[r], r * (1 - k), r * (1 + k)]) for r in root_values])) \
        if root_values else np.empty(0)
    ends = np.array([WIDE[0], WIDE[1], NEAR_SPHERE[0], NEAR_SPHERE[1]])
    review = np.array(REVIEW_POINTS)
    parts = (wide, near, sphere, at_roots, ends, review)
    w = np.concatenate(parts)
    source = np.concatenate([np.full(p.size, i, dtype=np.int8) for i, p in enumerate(parts)])
    return w, source


def _roots(found: list) -> list[float]:
    """Each root's exact midpoint, rounded to the nearest double."""
    return [float(r.estimate.mid) for r in found]


def reference_errors(d, w: np.ndarray, got: np.ndarray) -> tuple[np.ndarray, np.ndarray, int]:
    """(reference as the nearest double, |got - reference|, entries that needed the 2F1 form), in arb.

    The reference is the elementary form A + B L at PRECISION bits, widened to 4x and 16x
    where the ball has fewer than 80 correct bits (where A and B cancel a pole, next to
    omega = 1); at omega = 1 itself such a form is 0/0 and the 2F1 closed form, which
    the tests check the elementary one against, is used instead.
    """
    f = compile_expr(d.elementary.expr, (omega_symbol,), "arb")
    hyper = None
    ref = np.empty(w.size)
    err = np.empty(w.size)
    fallback = 0
    with ctx.workprec(PRECISION):
        two_thirds = arb(2) / 3  # gamma - 1 with gamma = 5/3
        for i, (x, v) in enumerate(zip(w.tolist(), got.tolist())):
            exact = f(to_arb(Fraction(x))) * two_thirds
            if not exact.rel_accuracy_bits() >= 80:
                exact = _widened(f, x)
                if exact is None:
                    hyper = hyper or compile_expr(d.closed_form.expr, (omega_symbol,), "arb")
                    exact = _widened(hyper, x)
                    fallback += 1
                if exact is None:
                    raise ArithmeticError(f"no 80-bit reference at omega = {x!r}")
            ref[i] = float(exact.mid())
            err[i] = abs(float((arb(v) - exact).mid())) if math.isfinite(v) else math.inf
    return ref, err, fallback


def _widened(f, x: float) -> arb | None:
    for prec in (PRECISION, 4 * PRECISION, 16 * PRECISION):
        with ctx.workprec(prec):
            exact = f(to_arb(Fraction(x))) * (arb(2) / 3)
            if exact.rel_accuracy_bits() >= 80:
                return exact
    return None


def _number(x: float) -> float | None:
    """A float that plain JSON can hold (None for inf or nan)."""
    return float(x) if math.isfinite(x) else None


def _at(i: int, w: np.ndarray, cond: np.ndarray, source: np.ndarray) -> dict:
    return {"omega": repr(float(w[i])), "condition": _number(float(cond[i])), "source": SOURCES[int(source[i])]}


def measure_one(name: str, conv: Convention, rng: np.random.Generator, points: int) -> dict | None:
    """The error summary of ``values(name, ..., convention=conv)`` on its adversarial sample (None: no A + B L form)."""
    d = integral(name, conv)
    if d.elementary is None:
        return None
    start = time.process_time()
    root_values = _roots(roots(name, conv, ROOT_DIGITS))
    w, source = sample(rng, points, root_values)
    got = values(name, w, convention=conv, path="direct", extended=True)  # one vectorised call
    value, estimate, cond = (np.asarray(a, dtype=float) for a in (got.value, got.error, got.condition))
    ref, err, fallback = reference_errors(d, w, value)
    fitted = np.asarray(values(name, w, convention=conv).value, dtype=float)  # the default path: pieces
    _, fitted_err, _ = reference_errors(d, w, fitted)
    pieces_ulp = fitted_err / np.spacing(np.abs(ref))
    ulp = err / np.spacing(np.abs(ref))
    good = cond <= CONDITIONED  # nan condition counts as ill-conditioned
    ill = ~good
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(estimate > 0, err / estimate, np.where(err == 0, 0.0, np.inf))
    out: dict = {"convention": conv.code, "name": conv.name, "quantity": name, "n": int(w.size),
                 "roots": [repr(r) for r in root_values], "n_conditioned": int(good.sum()), "n_ill_conditioned": int(ill.sum()),
                 "reference_from_2F1": fallback}
    if good.any():
        i = int(np.flatnonzero(good)[np.argmax(ulp[good])])
        out["max_ulp"] = {"ulp": float(ulp[i]), **_at(i, w, cond, source),
                          "error": float(err[i]), "reference": float(ref[i])}
        out["over_4_ulp"] = int((ulp[good] > 4).sum())
    else:
        out["max_ulp"], out["over_4_ulp"] = None, 0
    if ill.any():
        i = int(np.flatnonzero(ill)[np.argmax(err[ill])])
        out["max_abs_ill_conditioned"] = {"abs_error": _number(float(err[i])), **_at(i, w, cond, source),
                                          "reference": float(ref[i])}
    else:
        out["max_abs_ill_conditioned"] = None
    exceed = err > estimate
    i = int(np.argmax(ratio))
    out["estimate_exceeded"] = int(exceed.sum())
    out["worst_ratio"] = {"ratio": _number(float(ratio[i])), **_at(i, w, cond, source),
                          "error": _number(float(err[i])), "estimate": float(estimate[i])}
    out["exceedances"] = [{"omega": repr(float(w[j])), "ratio": _number(float(ratio[j])), "condition": _number(float(cond[j]))}
                          for j in np.flatnonzero(exceed)[np.argsort(-ratio[exceed])][:20]]
    k = int(np.argmax(pieces_ulp))
    out["pieces_max_ulp"] = {"ulp": float(pieces_ulp[k]), "omega": repr(float(w[k])), "source": SOURCES[int(source[k])]}
    out["pieces_over_1_ulp"] = int((pieces_ulp > 1).sum())
    out["cpu_seconds"] = time.process_time() - start
    return out


def _worst(rows: list[dict], key: str, field: str) -> dict | None:
    found = [(r[key][field], r) for r in rows if r[key] is not None and r[key][field] is not None]
    if not found:
        return None
    _, r = max(found, key=lambda t: t[0])
    return {"convention": r["convention"], "quantity": r["quantity"], **r[key]}


def measure(points: int = DEFAULT_POINTS, seed: int = 0) -> dict:
    """Measure every (convention, quantity) on ``points`` random omegas plus the adversarial ones."""
    start = time.process_time()
    rng = np.random.default_rng(seed)
    rows, skipped = [], []
    for conv in ALL:
        for name in QUANTITIES:
            row = measure_one(name, conv, rng, points)
            if row is None:
                skipped.append(f"{conv.code} {name}")
            else:
                rows.append(row)
    overall = {
        "max_ulp_conditioned": _worst(rows, "max_ulp", "ulp"),
        "max_abs_ill_conditioned": _worst(rows, "max_abs_ill_conditioned", "abs_error"),
        "estimate_exceeded": sum(r["estimate_exceeded"] for r in rows),
        "worst_ratio": _worst(rows, "worst_ratio", "ratio"),
        "pieces_max_ulp": _worst(rows, "pieces_max_ulp", "ulp"),
        "pieces_over_1_ulp": sum(r["pieces_over_1_ulp"] for r in rows),
    }
    return {
        "what": "sphsym.values (double, extended=True) against the elementary form A + B L in arb at 256 bits, times 2/3",
        "points": points, "seed": seed, "condition_threshold": CONDITIONED, "precision_bits": PRECISION,
        "longdouble_mantissa_bits": int(np.finfo(np.longdouble).nmant),
        "date": datetime.now(UTC).strftime("%Y-%m-%d %H:%M UTC"), "machine": platform.machine(),
        "python": platform.python_version(), "numpy": np.__version__,
        "rows": rows, "skipped": skipped, "overall": overall, "cpu_seconds": time.process_time() - start,
    }


def _fmt(x: float | None, spec: str) -> str:
    return "-" if x is None else format(x, spec)


def markdown(result: dict) -> str:
    lines = [
        "# Accuracy of the double-precision path (`sphsym.values`)",
        "",
        f"{result['what']}. {result['points']} random omegas per row (half log-uniform over 1e-12..1e12, half over 0.5..2, "
        f"seed {result['seed']}) plus 1 +- 10^-k, each root and root * (1 +- 10^-k) for k = 1..16, the range ends and the "
        f"review's points. ulp = np.spacing(|reference|). Relative error is scored where condition <= {result['condition_threshold']:g}, "
        f"absolute error above. Generated by `python -m sphsym.benchmarks.double_accuracy` on {result['date']} "
        f"({result['machine']}, longdouble mantissa {result['longdouble_mantissa_bits']} bits); CPU time {result['cpu_seconds']:.0f} s.",
        "",
        "| convention | name | quantity | n | max ulp (cond <= 1000) | at omega | cond | entries > 4 ulp "
        "| n cond > 1000 | max abs error (cond > 1000) | at omega | cond | error > estimate | worst error/estimate | at omega |",
        "|---|---|---|---:|---:|---|---:|---:|---:|---:|---|---:|---:|---:|---|",
    ]
    for r in result["rows"]:
        u, a, q = r["max_ulp"], r["max_abs_ill_conditioned"], r["worst_ratio"]
        lines.append(" | ".join([
            f"| {r['convention']}", r["name"], r["quantity"], str(r["n"]),
            _fmt(u and u["ulp"], ".2f"), u["omega"] if u else "-", _fmt(u and u["condition"], ".3g"), str(r["over_4_ulp"]),
            str(r["n_ill_conditioned"]), _fmt(a and a["abs_error"], ".2e"), a["omega"] if a else "-",
            _fmt(a and a["condition"], ".3g"), str(r["estimate_exceeded"]), _fmt(q["ratio"], ".3f"), q["omega"] + " |",
        ]))
    o = result["overall"]
    parts = []
    if o["max_ulp_conditioned"]:
        u = o["max_ulp_conditioned"]
        parts.append(f"max {u['ulp']:.2f} ulp (cond <= 1000) for {u['convention']} {u['quantity']} at omega = {u['omega']} "
                     f"(condition {u['condition']:.3g})")
    if o["max_abs_ill_conditioned"]:
        a = o["max_abs_ill_conditioned"]
        parts.append(f"max absolute error {a['abs_error']:.2e} (cond > 1000) for {a['convention']} {a['quantity']} at omega = "
                     f"{a['omega']} (condition {a['condition']:.3g})")
    q = o["worst_ratio"]
    parts.append(f"{o['estimate_exceeded']} entries with error above their estimate; worst error/estimate "
                 f"{_fmt(q and q['ratio'], '.3f')} for {q['convention']} {q['quantity']} at omega = {q['omega']}")
    lines += ["", "Overall worst cases of the direct path (`path=\"direct\"`): " + "; ".join(parts) + "."]
    p = o["pieces_max_ulp"]
    lines += ["", "## The default path (`path=\"pieces\"`)", "",
              f"Worst error over every entry of every row: {p['ulp']:.3f} ulp for {p['convention']} {p['quantity']} at "
              f"omega = {p['omega']} ({p['source']}); {o['pieces_over_1_ulp']} entries above 1 ulp.", "",
              "| convention | quantity | max ulp | at omega | kind of point | entries > 1 ulp |", "|---|---|---:|---|---|---:|"]
    for r in result["rows"]:
        q = r["pieces_max_ulp"]
        lines.append(f"| {r['convention']} | {r['quantity']} | {q['ulp']:.3f} | {q['omega']} | {q['source']} | "
                     f"{r['pieces_over_1_ulp']} |")
    if result["skipped"]:
        lines += ["", "No elementary form (not measured): " + ", ".join(result["skipped"]) + "."]
    return "\n".join(lines) + "\n"


def _write(path: Path, text: str) -> None:
    """Write atomically: a temporary file in the same folder, then os.replace."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fh.write(text)
        os.replace(tmp, path)
    except BaseException:
        os.unlink(tmp)
        raise


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--points", type=int, default=None, help=f"random omegas per row (default {DEFAULT_POINTS})")
    parser.add_argument("--quick", action="store_true", help=f"{QUICK_POINTS} points per row (about 30 s)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", default=None, help="folder for double-accuracy.json and .md (default: reports for "
                        "the full run; --quick and --points need --out, as sphsym bench --quick does, so a short run "
                        "never overwrites the committed full-run reports)")
    args = parser.parse_args(argv)
    if (args.quick or args.points is not None) and args.out is None:
        parser.error("--quick and --points need --out FOLDER (the committed reports are the full run's)")
    out = Path(args.out) if args.out is not None else REPORTS
    if not out.is_dir():
        parser.error(f"--out {out} is not an existing folder")
    points = args.points if args.points is not None else QUICK_POINTS if args.quick else DEFAULT_POINTS
    result = measure(points, args.seed)
    _write(out / "double-accuracy.json", json.dumps(result, indent=1, allow_nan=False) + "\n")
    text = markdown(result)
    _write(out / "double-accuracy.md", text)
    print(text, end="")


if __name__ == "__main__":
    main()
