"""``sphsym bench``: time against correct digits, for every evaluation method.

Each method evaluates dvx or dvz (the integral, without gamma - 1) at a few omega;
its value is scored against an arb closed-form reference at twice the digits
(correct digits = -log10 |relative error|, capped at the digits asked), and timed
as the median over repeats.  A measurement, not a test: nothing here asserts speed.
"""

from __future__ import annotations

import json
import statistics
import sys
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass
from fractions import Fraction

import mpmath
import numpy as np
import scipy.integrate

from .backends import compile_expr
from .conventions import parse
from .integrand import u
from .numerics import closed_form_arb, closed_form_mpmath, quad_arb, quad_mpmath
from .quantities import derive
from .shape import omega as omega_symbol

OMEGAS = (Fraction(1, 2), Fraction(2), Fraction(10**6))
QUICK_DIGITS = (8, 15, 30, 50)
FULL_DIGITS = (8, 15, 30, 50, 100, 300, 1000)


@dataclass
class Row:
    quantity: str
    method: str
    digits: int
    omega: str
    seconds: float  # median per value
    spread: float  # (max - min) / 2 over repeats
    correct_digits: float
    values_per_second: float | None = None


def _correct(value: mpmath.mpf, reference: mpmath.mpf, digits: int) -> float:
    if value == reference:
        return float(digits)
    err = abs(value - reference) / abs(reference)
    return float(min(digits, max(0.0, -mpmath.log10(err))))


def _time(fn: Callable[[], object], repeats: int) -> tuple[float, float, object]:
    times, out = [], None
    for _ in range(repeats):
        t = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t)
    return statistics.median(times), (max(times) - min(times)) / 2, out


def run(*, quick: bool = False, quantities: tuple[str, ...] = ("dvx", "dvz"), progress: bool = True) -> list[Row]:
    digit_list = QUICK_DIGITS if quick else FULL_DIGITS
    conv = parse("paper")
    rows: list[Row] = []
    for name in quantities:
        d = derive(name, conv)
        cf = d.closed_form
        f_np = compile_expr(cf.expr, (omega_symbol,), "numpy")
        g_np = compile_expr(d.integrand, (u, omega_symbol), "numpy")
        for w in (OMEGAS[:2] if quick else OMEGAS):
            for digits in digit_list:
                if progress:
                    print(f"\r{name} omega={float(w):g} digits={digits:<5}", end="", file=sys.stderr, flush=True)
                with mpmath.workdps(2 * digits + 20):
                    reference = closed_form_arb(cf, w, 2 * digits).mid
                repeats = (3 if quick else 5) if digits <= 100 else 2
                methods: dict[str, Callable[[], object]] = {
                    "closed form, arb": lambda: closed_form_arb(cf, w, digits).mid,
                    "closed form, mpmath": lambda: closed_form_mpmath(cf, w, digits).mid,
                    "arb acb.integral": lambda: quad_arb(d.integrand, omega_symbol, w, digits).mid,
                    "mpmath tanh-sinh": lambda: quad_mpmath(d.integrand, omega_symbol, w, digits).mid,
                    "mpmath Gauss-Legendre": lambda: quad_mpmath(d.integrand, omega_symbol, w, digits,
                                                                 method="gauss-legendre").mid,
                    "plain mpmath.quad (printed integrand)": _plain_quad(d.integrand, w, digits),
                }
                if digits > 100:  # the quadratures take seconds to minutes here
                    for slow in ("mpmath tanh-sinh", "mpmath Gauss-Legendre", "arb acb.integral",
                                 "plain mpmath.quad (printed integrand)"):
                        methods.pop(slow)
                for method, fn in methods.items():
                    try:
                        # Results are read at the reference's precision, not mpmath's default.
                        with mpmath.workdps(2 * digits + 20):
                            med, spread, value = _time(fn, repeats)
                    except ArithmeticError:
                        continue
                    with mpmath.workdps(2 * digits + 20):
                        rows.append(Row(name, method, digits, str(w), med, spread,
                                        _correct(mpmath.mpf(value), reference, digits)))
            # Double precision: scipy.quad and the vectorised closed form.
            with mpmath.workdps(40):
                reference = closed_form_arb(cf, w, 30).mid
            xw = float(w)
            try:
                med, spread, value = _time(lambda: scipy.integrate.quad(lambda x: g_np(x, xw), -1, 1, limit=200)[0], 5)
                good = _correct(mpmath.mpf(value), reference, 16)
            except (ZeroDivisionError, ValueError, OverflowError):
                good = 0.0  # e.g. a - (a - 1) u^2 = 0 in double at u = 1 for omega = 1e6
            rows.append(Row(name, "scipy.integrate.quad", 16, str(w), med, spread, good))
            grid = np.full(100_000, xw)
            with np.errstate(all="ignore"):
                med, spread, values = _time(lambda: f_np(grid), 3)
            v0 = float(values[0])
            good = _correct(mpmath.mpf(v0), reference, 16) if np.isfinite(v0) else 0.0
            rows.append(Row(name, "numpy closed form (vectorised)", 16, str(w), med / grid.size, spread / grid.size,
                            good, values_per_second=grid.size / med))
    if progress:
        print("\r" + " " * 50 + "\r", end="", file=sys.stderr)
    return rows


def _plain_quad(integrand, w: Fraction, digits: int) -> Callable[[], object]:
    f = compile_expr(integrand, (u, omega_symbol), "mpmath")

    def go():
        with mpmath.workdps(digits):
            x = mpmath.mpf(w.numerator) / w.denominator
            return mpmath.quad(lambda t: f(t, x), [-1, 1])
    return go


def markdown(rows: list[Row]) -> str:
    out = ["# sphsym bench", "",
           "Median seconds per value over repeats (spread = half the range), and the digits that agree with an "
           "arb closed-form reference at twice the digits. Convention `paper`. Measured on this machine by "
           "`sphsym bench`; not a test.", "",
           "| quantity | omega | method | digits asked | correct digits | median time | spread | values/s |",
           "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        vps = f"{r.values_per_second:.3g}" if r.values_per_second else "-"
        out.append(f"| {r.quantity} | {r.omega} | {r.method} | {r.digits} | {r.correct_digits:.1f} | "
                   f"{r.seconds * 1e3:.3g} ms | {r.spread * 1e3:.2g} ms | {vps} |")
    return "\n".join(out) + "\n"


def pareto_plot(rows: list[Row], path: str) -> bool:
    """Time against correct digits, one curve per method; False when matplotlib is absent."""
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return False
    fig, ax = plt.subplots(figsize=(8, 5))
    methods = sorted({r.method for r in rows})
    for m in methods:
        pts = sorted((r.correct_digits, r.seconds) for r in rows if r.method == m and r.omega == "2"
                     and r.quantity == "dvx")
        if pts:
            ax.plot([p[0] for p in pts], [p[1] for p in pts], marker="o", label=m)
    ax.set_yscale("log")
    ax.set_xlabel("correct significant digits (dvx, omega = 2)")
    ax.set_ylabel("seconds per value (median)")
    ax.set_title("sphsym bench: time against accuracy")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return True


def to_json(rows: list[Row]) -> str:
    return json.dumps([asdict(r) for r in rows], indent=2) + "\n"
