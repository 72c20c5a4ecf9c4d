"""Time against correct digits, for every evaluation method sphsym has.

Each method evaluates dvx, dvz (the integral of Eqs. 20-21 without gamma - 1) or
E_z (Eq. 29) at a few omega.  Its value is scored against an arb reference at twice
the digits (correct digits = -log10 |relative error|, capped at the digits asked)
and timed as the median over repeats.  The targets of the speed issue are then
measured as ratios within the same run.  A measurement, not a test: nothing here
asserts speed.
"""

from __future__ import annotations

import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from fractions import Fraction
from functools import lru_cache
from pathlib import Path

import mpmath
import numpy as np
import scipy.integrate
import sympy as sp
from flint import arb, ctx

from sphsym.api.analysis import roots
from sphsym.api.quantities import integral
from sphsym.api.values import value, values
from sphsym.apps.tables import grid, table
from sphsym.derivation.integrand import Integrand, u
from sphsym.derivation.noise import derive as derive_noise
from sphsym.derivation.noise import noise_expression
from sphsym.evaluation.backends import compile_expr
from sphsym.evaluation.closed import closed_form_arb, closed_form_mpmath
from sphsym.evaluation.estimate import to_arb
from sphsym.evaluation.quadrature import quad_arb, quad_mpmath
from sphsym.model.conventions import ALL, parse
from sphsym.model.shape import omega as omega_symbol
from sphsym.model.shape import paper_ellipsoid, theta

OMEGAS = (Fraction(1, 2), Fraction(2), Fraction(10**6))
QUICK_DIGITS = (8, 15, 30, 50)
FULL_DIGITS = (8, 15, 30, 50, 100, 300, 1000)
#: Above these digits a method takes seconds to minutes per value and is not run.
MAX_DIGITS = {"mpmath tanh-sinh": 100, "mpmath Gauss-Legendre": 100, "plain mpmath.quad (printed integrand)": 100,
             "plain mpmath.quad split at pi/2 (printed integrand)": 100, "plain acb.integral (printed integrand)": 300,
              "arb acb.integral": 300, "closed form (2F1), mpmath": 300}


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


@dataclass
class Target:
    name: str
    goal: str
    measured: str
    met: bool | None  # None: not measured in this run
    detail: str = ""


@dataclass
class Report:
    rows: list[Row] = field(default_factory=list)
    targets: list[Target] = field(default_factory=list)


def _mp(x: object) -> mpmath.mpf:
    """An mpmath number from an Estimate's exact midpoint (Fraction) or anything mpmath reads."""
    return mpmath.mpf(x.numerator) / x.denominator if isinstance(x, Fraction) else mpmath.mpf(x)


def _correct(value: mpmath.mpf, reference: mpmath.mpf, digits: int) -> float:
    value, reference = _mp(value), _mp(reference)
    if value == reference:
        return float(digits)
    err = abs(value - reference) / abs(reference)
    return float(min(digits, max(0.0, -mpmath.log10(err))))


def _time(fn: Callable[[], object], repeats: int) -> tuple[float, float, object]:
    times, out = [], None
    for _ in range(repeats):
        t = time.process_time()
        out = fn()
        times.append(time.process_time() - t)
    return statistics.median(times), (max(times) - min(times)) / 2, out


# --- What is measured: each quantity as a closed form and as an integral ----------


@dataclass
class Case:
    """One quantity: its closed forms, its integrand, and how the integral maps to it."""

    name: str
    closed: Callable[[Fraction, int], mpmath.mpf]  # the default certified path
    reference: Callable[[Fraction, int], mpmath.mpf]  # independent of ``closed`` where possible
    methods: Callable[[Fraction, int], dict[str, Callable[[], object]]]
    double: Callable[[float], tuple[Callable[[], object], Callable[[], object]]]  # (scipy, numpy)
    numpy_label: str = "numpy closed form, one value"


def _plain_quad(integrand: sp.Expr, var: sp.Symbol, interval: tuple, w: Fraction, digits: int,
                post: Callable = lambda x: x) -> Callable[[], object]:
    """mpmath.quad of the integrand with no help: the baseline a user would write first.

    Written as a user would: ``sympy.lambdify`` to mpmath (pi becomes ``mpmath.pi``,
    not a SymPy evaluation per call) and the interval's ends computed once.
    """
    f = sp.lambdify((var, omega_symbol), integrand, "mpmath")
    with mpmath.workdps(digits):
        a, b = (mpmath.mpf(sp.N(e, digits + 5)) for e in interval)

    def go():
        with mpmath.workdps(digits):
            x = mpmath.mpf(w.numerator) / w.denominator
            return post(mpmath.quad(lambda t: f(t, x), [a, b]))
    return go


def _split_quad(integrand: sp.Expr, var: sp.Symbol, w: Fraction, digits: int) -> Callable[[], object]:
    """mpmath.quad of the printed theta-integrand split at theta = pi/2 (where the flattened
    kernel's integrand peaks): the first thing a user adds when the plain call is slow."""
    f = sp.lambdify((var, omega_symbol), integrand, "mpmath")

    def go():
        with mpmath.workdps(digits):
            x = mpmath.mpf(w.numerator) / w.denominator
            return mpmath.quad(lambda t: f(t, x), [0, mpmath.pi / 2, mpmath.pi])
    return go


def _plain_acb(integrand: sp.Expr, var: sp.Symbol, w: Fraction, digits: int) -> Callable[[], object]:
    """python-flint's acb.integral of the printed theta-integrand on [0, pi], at the precision
    of the digits asked, no panels, no precision loop: what a flint user writes."""
    from flint import acb

    from sphsym.evaluation.precision import bits

    f = compile_expr(integrand, (var, omega_symbol), "acb")

    def go():
        with ctx.workprec(bits(digits) + 20):
            x = acb(to_arb(w))
            return acb.integral(lambda t, analytic: f(t, x, analytic=analytic), 0, acb.pi()).real.mid()
    return go


def velocity_case(name: str) -> Case:
    conv = parse("paper")
    d = integral(name, conv)
    cf, ef = d.closed_form, d.elementary
    printed = Integrand(paper_ellipsoid(), conv).reduced(*((0, 0) if name == "dvx" else (2, 2)))
    g_np = compile_expr(d.integrand, (u, omega_symbol), "numpy")
    f_2f1_np = compile_expr(cf.expr, (omega_symbol,), "numpy")

    def methods(w: Fraction, digits: int) -> dict[str, Callable[[], object]]:
        from sphsym.evaluation.closed import ball_at
        from sphsym.evaluation.precision import bits

        bare, _ = ball_at(cf, ef, w)
        return {
            "closed form (atan), arb": lambda: closed_form_arb(cf, w, digits, elementary=ef).mid,
            "closed form (2F1), arb": lambda: closed_form_arb(cf, w, digits, max_bits=200_000).mid,
            "closed form (atan), mpmath": lambda: closed_form_mpmath(cf, w, digits, elementary=ef).mid,
            "closed form (2F1), mpmath": lambda: closed_form_mpmath(cf, w, digits).mid,
            "arb acb.integral": lambda: quad_arb(d.integrand, omega_symbol, w, digits).mid,
            "mpmath tanh-sinh": lambda: quad_mpmath(d.integrand, omega_symbol, w, digits).mid,
            "mpmath Gauss-Legendre": lambda: quad_mpmath(d.integrand, omega_symbol, w, digits,
                                                         method="gauss-legendre").mid,
            "plain mpmath.quad (printed integrand)": _plain_quad(printed, theta, (0, sp.pi), w, digits),
            "plain mpmath.quad split at pi/2 (printed integrand)": _split_quad(printed, theta, w, digits),
            "plain acb.integral (printed integrand)": _plain_acb(printed, theta, w, digits),
            # gamma = 2 makes the (gamma - 1) prefactor 1, so the value is the integral itself.
            "sphsym.value (end to end)": lambda: value(name, w, gamma=2, digits=digits).estimate.mid,
            "bare arb A + B L(s) at the final precision": lambda: bare(bits(digits + 2) + 30).mid(),
        }

    def double(x: float):
        return (lambda: scipy.integrate.quad(lambda v: g_np(v, x), -1, 1, limit=200)[0],
                lambda: f_2f1_np(np.full(1, x))[0])

    return Case(
        name,
        closed=lambda w, digits: closed_form_arb(cf, w, digits, elementary=ef).mid,
        reference=lambda w, digits: closed_form_arb(cf, w, digits, max_bits=400_000).mid,
        methods=methods, double=double, numpy_label="numpy closed form (2F1 by scipy hyp2f1), one value",
    )


def noise_case() -> Case:
    """E_z = sqrt(J(omega)/J(1)), J = int_0^pi I_z^2 dtheta (Eq. 29)."""
    conv = parse("paper")
    n = derive_noise(conv)
    square = sp.expand(n.contribution**2)
    j1 = n.second_moment.subs(omega_symbol, 1)
    expr = noise_expression(conv)
    f_arb = compile_expr(expr, (omega_symbol,), "arb")
    f_mp = compile_expr(expr, (omega_symbol,), "mpmath")
    f_np = compile_expr(expr, (omega_symbol,), "numpy")
    sq_np = compile_expr(square, (theta, omega_symbol), "numpy")
    sq_mp = compile_expr(square, (theta, omega_symbol), "mpmath")
    sq_acb = compile_expr(square, (theta, omega_symbol), "acb")
    j1_np = float(j1)

    def closed(w: Fraction, digits: int) -> mpmath.mpf:
        with ctx.workdps(digits + 20):
            return mpmath.mpf(f_arb(to_arb(w)).mid())

    def post(integral):
        return mpmath.sqrt(integral / mpmath.mpf(sp.N(j1, mpmath.mp.dps + 5)))

    def quad(w: Fraction, digits: int, method: str):
        def go():
            with mpmath.workdps(digits + 10):
                x = mpmath.mpf(w.numerator) / w.denominator
                return post(mpmath.quad(lambda t: sq_mp(t, x), [0, mpmath.pi / 2, mpmath.pi], method=method))
        return go

    def acb_integral(w: Fraction, digits: int):
        def go():
            from flint import acb
            with ctx.workdps(digits + 10):
                x = acb(to_arb(w))
                total = acb.integral(lambda t, a: sq_acb(t, x, analytic=a), 0, acb.pi())
                return post(mpmath.mpf(total.real.mid()))
        return go

    def methods(w: Fraction, digits: int) -> dict[str, Callable[[], object]]:
        def mp_closed():
            with mpmath.workdps(digits + 10):
                return f_mp(mpmath.mpf(w.numerator) / w.denominator)
        return {
            "closed form (algebraic), arb": lambda: closed(w, digits),
            "closed form (algebraic), mpmath": mp_closed,
            "arb acb.integral": acb_integral(w, digits),
            "mpmath tanh-sinh": quad(w, digits, "tanh-sinh"),
            "mpmath Gauss-Legendre": quad(w, digits, "gauss-legendre"),
            "plain mpmath.quad (printed integrand)": _plain_quad(square, theta, (0, sp.pi), w, digits, post),
        }

    def double(x: float):
        return (lambda: float(np.sqrt(scipy.integrate.quad(lambda t: sq_np(t, x), 0, np.pi, limit=200)[0] / j1_np)),
                lambda: f_np(np.full(1, x))[0])

    # Algebraic closed form: the reference is the same expression at twice the digits.
    return Case("Ez", closed=closed, reference=closed, methods=methods, double=double,
                numpy_label="numpy closed form (algebraic), one value")


# --- The run ---------------------------------------------------------------------


def run(*, quick: bool = False, progress: bool | None = None) -> Report:
    digit_list = QUICK_DIGITS if quick else FULL_DIGITS
    progress = sys.stderr.isatty() if progress is None else progress
    report = Report()
    cases = [velocity_case("dvx"), velocity_case("dvz"), noise_case()]
    for case in cases:
        for w in (OMEGAS[:2] if quick else OMEGAS):
            for digits in digit_list:
                _say(progress, f"{case.name} omega={float(w):g} digits={digits}")
                with mpmath.workdps(2 * digits + 20):
                    reference = case.reference(w, 2 * digits)
                repeats = (3 if quick else 5) if digits <= 100 else 2
                for method, fn in case.methods(w, digits).items():
                    if digits > MAX_DIGITS.get(method, 10**9):
                        continue
                    try:
                        with mpmath.workdps(2 * digits + 20):
                            med, spread, value = _time(fn, repeats if digits <= 100 or "closed" in method else 1)
                            good = _correct(value, reference, digits)
                    except (ArithmeticError, ValueError):
                        continue
                    report.rows.append(Row(case.name, method, digits, str(w), med, spread, good))
            with mpmath.workdps(40):
                reference = case.reference(w, 30)
            scipy_fn, numpy_fn = case.double(float(w))
            for method, fn in (("scipy.integrate.quad", scipy_fn), (case.numpy_label, numpy_fn)):
                try:
                    with np.errstate(all="ignore"):
                        med, spread, value = _time(fn, 5)
                    good = _correct(mpmath.mpf(float(value)), reference, 16) if np.isfinite(value) else 0.0
                except (ZeroDivisionError, ValueError, OverflowError):
                    med, spread, good = float("nan"), 0.0, 0.0
                report.rows.append(Row(case.name, method, 16, str(w), med, spread, good))
    report.rows += _vectorised_rows(quick)
    report.targets = targets(report.rows, quick=quick, progress=progress)
    _say(progress, None)
    return report


def _say(progress: bool, text: str | None) -> None:
    if progress:
        print("\r" + " " * 60 + "\r" + (text or ""), end="" if text else "", file=sys.stderr, flush=True)


def _any_omega(n: int, seed: int = 3) -> np.ndarray:
    """A mixed array: log-uniform over 1e-12..1e12, 1 +- tiny, and the two roots' neighbourhoods."""
    rng = np.random.default_rng(seed)
    found = [float(r.value) for name in ("dvx", "dvz") for r in roots(name, parse("paper"), 17)]  # certified roots
    parts = [10 ** rng.uniform(-12, 12, n - n // 5),
             1 + rng.uniform(-1, 1, n // 10) * 10.0 ** rng.integers(-16, -1, n // 10),
             rng.choice(found, n // 10) * (1 + rng.normal(0, 1e-6, n // 10))]
    return np.concatenate(parts)


def _vectorised_rows(quick: bool) -> list[Row]:
    rows = []
    mixed = _any_omega(10**6)
    sweep = np.linspace(0.5, 2, 10**6)  # where the paper's dv_z cancels everywhere
    rng = np.random.default_rng(11)
    tiny = 1.0 + rng.integers(-10**6, 10**6, 10**6) * 2.0**-52  # 1 +- a few million ulp
    for name in ("dvx", "dvz"):
        acc = double_accuracy(name, 2000 if quick else 20000)
        # Digits from the worst relative error up to condition 1000 (1 ulp <= 2^-52 relative).
        good = float(-np.log10(max(acc["max_ulp"], 1.0) * 2.0**-52))
        fitted_good = float(-np.log10(max(acc["pieces_max_ulp"], 0.5) * 2.0**-52))
        for label, w in (("mixed 1e-12..1e12", mixed), ("0.5..2", sweep), ("1 +- tiny", tiny)):
            values(name, w)  # fit the binades this array needs (and compile the loop) outside the timing
            med, spread, _ = _time(lambda: values(name, w), 3 if quick else 7)
            rows.append(Row(name, "sphsym.values (pieces, the default)", 16, label, med / w.size, spread / w.size,
                            fitted_good, values_per_second=w.size / med))
            med, spread, _ = _time(lambda: values(name, w, path="direct"), 3 if quick else 7)
            rows.append(Row(name, "sphsym.values (direct, longdouble refinement)", 16, label, med / w.size,
                            spread / w.size, good, values_per_second=w.size / med))
        med, spread, _ = _time(lambda: values(name, mixed, path="direct", extended=False), 3 if quick else 7)
        rows.append(Row(name, "sphsym.values (direct), extended=False", 16, "mixed 1e-12..1e12", med / mixed.size,
                        spread / mixed.size, float("nan"), values_per_second=mixed.size / med))
    return rows


def first_call_seconds() -> tuple[float, float]:
    """CPU seconds of the first ``values("dvz", ...)`` in a fresh process: on 0.5..2 (two binades
    fitted, the loop compiled or loaded from numba's cache) and on the mixed array (48 binades)."""
    code = ("import time, numpy as np\nfrom sphsym.api.values import values\nfrom sphsym.api.quantities import integral\n"
            "from sphsym.model.conventions import parse\nintegral('dvz', parse('paper'))\n"
            "t = time.process_time(); values('dvz', np.linspace(0.5, 2, 1000)); a = time.process_time() - t\n"
            "t = time.process_time(); values('dvz', 10 ** np.linspace(-12, 12, 1000)); b = time.process_time() - t\n"
            "print(a, b)\n")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    a, b = done.stdout.split()
    return float(a), float(b)


@lru_cache(maxsize=8)
def double_accuracy(name: str, n: int) -> dict[str, float]:
    """Max error of ``sphsym.values`` against arb on a mixed sample of n omegas.

    Relative error (in ulp) where the condition of the final sum is at most 1000, which
    the longdouble refinement covers; absolute error closer to a root, where relative
    error has no meaning.  The reference is the A + B L form in arb (certified; the
    form itself is tested against arb's 2F1 and acb.integral in tests/).
    """
    w = _any_omega(n, seed=5)
    r = values(name, w, path="direct")
    fitted = values(name, w).value
    d = integral(name, parse("paper"))
    f = compile_expr(d.elementary.expr, (omega_symbol,), "arb")
    worst_ulp, worst_abs, conditioned, worst_fitted = 0.0, 0.0, 0, 0.0
    with ctx.workprec(256):
        for x, v, c, vf in zip(w, r.value, r.condition, fitted):
            exact = f(to_arb(Fraction(float(x)))) * arb(2) / 3  # gamma - 1 = 2/3
            ref = float(exact.mid())
            err = abs(float((arb(float(v)) - exact).mid()))
            worst_fitted = max(worst_fitted, abs(float((arb(float(vf)) - exact).mid())) / float(np.spacing(abs(ref))))
            if c <= 1000:
                conditioned += 1
                worst_ulp = max(worst_ulp, err / float(np.spacing(abs(ref))))
            else:
                worst_abs = max(worst_abs, err)
    return {"points": n, "well_conditioned": conditioned, "max_ulp": worst_ulp, "max_abs_near_roots": worst_abs,
            "pieces_max_ulp": worst_fitted}


def targets(rows: list[Row], *, quick: bool, progress: bool) -> list[Target]:
    out = []
    # 1. 50 digits: sphsym.value end to end against each baseline a user would write (the fastest
    #    of them at each point is the one the ratio is taken against).
    ratios = []
    for name in ("dvx", "dvz"):
        for w in ("1/2", "2"):
            fair = [(r.seconds, r.method) for r in rows if r.quantity == name and r.omega == w and r.digits == 50
                    and r.method.startswith("plain") and r.correct_digits >= 45]
            med, _, _ = _time(lambda: value(name, Fraction(w), digits=50), 50)
            if fair:
                best = min(fair)
                ratios.append((best[0] / med, name, w, med, best[0], best[1]))
    worst = min(ratios)
    out.append(Target("50 digits", "sphsym.value >= 100x faster than the fastest hand-written baseline "
                      "(mpmath.quad on [0, pi], split at pi/2, or acb.integral)",
                      f"{worst[0]:.0f}x (worst of dvx, dvz at omega = 1/2, 2; against {worst[5]})", worst[0] >= 100,
                      "; ".join(f"{n} at {w}: {m * 1e3:.3f} ms vs {p * 1e3:.2f} ms ({b})"
                                for _, n, w, m, p, b in ratios)))
    # 1b. sphsym.value against the bare arb evaluation of the same A + B L(s) form at the final precision.
    overhead = []
    from sphsym.evaluation.closed import ball_at
    from sphsym.evaluation.precision import bits

    for digits in (15, 50, 1000, 5000):
        per = []
        for w in (Fraction(1, 10**12), Fraction(1, 2), Fraction(2), Fraction(10**12)):
            d = integral("dvz", parse("paper"))
            at, _ = ball_at(d.closed_form, d.elementary, w)
            prec = bits(digits + 2) + 30
            bare, _, _ = _time(lambda: at(prec), 21)
            ours, _, _ = _time(lambda: value("dvz", w, digits=digits), 21)
            per.append(ours / bare)
        overhead.append((digits, statistics.median(per)))
    by_digits = dict(overhead)
    detail = ("; ".join(f"{d} digits: {o:.2f}x" for d, o in overhead)
              + "; medians over omega = 1e-12, 1/2, 2, 1e12; bare: the compiled A + B L(s) ball at the precision "
              "value's loop starts at (dvz, paper, the same call the lean path makes). What is left is Python: "
              "parsing nothing (the options are remembered), but the exact rounding to the printed decimal and the "
              "bound in integers, the exact scaling by gamma - 1, the Result and the ball's mantissa read out")
    out.append(Target("value overhead, 50 digits", "sphsym.value within 2x of the bare arb evaluation of the "
                      "same form", f"{by_digits[50]:.2f}x", by_digits[50] <= 2, detail))
    out.append(Target("value overhead, 1000 digits", "sphsym.value within 1.5x of the bare arb evaluation",
                      f"{by_digits[1000]:.2f}x", by_digits[1000] <= 1.5, detail))
    # 1b'. Certified values in bulk: one precision for the batch (sphsym.values(..., digits=D)).
    bulk = certified_bulk(n=200 if quick else 1000)
    worst_bulk = max(r for _, r, _, _ in bulk)
    out.append(Target("certified values in bulk", "sphsym.values(q, omegas, digits=D) within 1.2x of bare arb per "
                      "value for >= 1000 values", f"{worst_bulk:.2f}x (worst over 15, 50, 1000 digits)",
                      worst_bulk <= 1.2,
                      "; ".join(f"{d} digits: {r:.2f}x ({ours * 1e6:.0f} us against {bare * 1e6:.0f} us per value)"
                                for d, r, ours, bare in bulk)
                      + f"; dvz, {200 if quick else 1000} omegas in 0.5..1.5 (exact decimals); bare: the compiled "
                      "form's ball per omega at the batch's precision, in one loop"))
    # 1c. Startup: a whole process, CPU and wall, with bytecode as an installed package has it
    #     (this machine sets PYTHONDONTWRITEBYTECODE, which recompiles every module at every start).
    env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
    _child_cpu(["value", "dvz", "--omega", "2"], env)  # the derivation into the cache first
    starts = [_child_cpu(["value", "dvz", "--omega", "2"], env) for _ in range(5)]
    walls = [_child_wall(["value", "dvz", "--omega", "2"], env) for _ in range(5)]
    start, wall = statistics.median(c for c, _ in starts), statistics.median(walls)
    interpreter = statistics.median(_interpreter_wall(env) for _ in range(5))
    out.append(Target("startup", "`sphsym value dvz --omega 2` as a whole process under 0.3 s wall",
                      f"{wall:.2f} s wall, {start:.2f} s CPU (medians of 5, cached derivation)", wall < 0.3,
                      "the SymPy-free path (sphsym.api.fast): the A + B L(s) form kept as a plain-data program "
                      "and built over arb; importing SymPy alone would take 0.25-0.45 s. Wall time includes "
                      f"the interpreter's own start ({interpreter:.2f} s for python -c pass, median of 5) and "
                      "whatever else the machine runs; bytecode written and read as an installed package's"))
    # 2. 1000 digits.
    slow = []
    for name in ("dvx", "dvz"):
        for w in OMEGAS:
            med, _, _ = _time(lambda: value(name, w, digits=1000), 9)
            slow.append((med, name, w))
    t = max(slow)
    out.append(Target("1000 digits", "a certified 1000-digit dvx or dvz in under 10 ms",
                      f"{t[0] * 1e3:.2f} ms (slowest: {t[1]} at omega = {t[2]})", t[0] < 0.010,
                      "sphsym.value(..., digits=1000), median of 9, omega in 1/2, 2, 1e6"))
    # 3. Double precision, per array kind: the default path (pieces), with the direct path beside it.
    def per_kind(method: str) -> dict[str, float]:
        kinds: dict[str, float] = {}
        for r in rows:
            if r.method == method:
                kinds[r.omega] = min(kinds.get(r.omega, float("inf")), r.values_per_second)
        return kinds

    fitted, direct = per_kind("sphsym.values (pieces, the default)"), per_kind("sphsym.values (direct, longdouble refinement)")
    acc = {name: double_accuracy(name, 2000 if quick else 20000) for name in ("dvx", "dvz")}
    fitted_ulp = max(a["pieces_max_ulp"] for a in acc.values())
    max_ulp = max(a["max_ulp"] for a in acc.values())
    slowest = min(fitted.values())
    first_sweep, first_mixed = first_call_seconds()
    out.append(Target("double precision", ">= 1e7 values/s on one core on every array kind, at most 1 ulp",
                      f"{slowest:.3g} values/s (slowest kind); {fitted_ulp:.2f} ulp worst on a random mixed sample",
                      slowest >= 1e7 and fitted_ulp <= 1,
                      "sphsym.values (path=pieces, the default), values/s (slowest of dvx, dvz, 1e6 arrays): "
                      + ", ".join(f"{k}: {v:.3g}" for k, v in fitted.items())
                      + f"; first call in a fresh process {first_sweep:.2f} s CPU on 0.5..2, {first_mixed:.2f} s on "
                      "1e-12..1e12 (binades fitted on first use); the exhaustive measurement is tests/test_pieces.py "
                      "and python -m sphsym.benchmarks.double_accuracy (reports/double-accuracy.md). The direct path "
                      "(A + B L in numpy, longdouble refinement): " + ", ".join(f"{k}: {v:.3g}" for k, v in direct.items())
                      + f" values/s, {max_ulp:.2f} ulp where its condition is <= 1000"))
    # 4. Table.
    omegas = grid("0.5", "2", 1000)
    med, _, _ = _time(lambda: table(["dvx", "dvz"], omegas, digits=50, progress=False, workers=1), 1 if quick else 3)
    out.append(Target("table", "1000-point, 50-digit certified table of dvx and dvz in under 10 s",
                      f"{med:.2f} s", med < 10, "sphsym.tables.table, omega 0.5..2"))
    # 5. sphsym check, cold and cached.
    if quick:
        out.append(Target("check", "sphsym check under 30 s CPU cold, under 5 s cached", "not measured (--quick)",
                          None))
    else:
        _say(progress, "sphsym check (cold, then cached)")
        cold, warm, ok = check_times()
        out.append(Target("check", "sphsym check under 30 s CPU cold, under 5 s cached",
                          f"{cold:.1f} s cold, {warm:.1f} s cached" + ("" if ok else " (check FAILED)"),
                          ok and cold < 30 and warm < 5,
                          "CPU time of `sphsym check --quiet` in a fresh cache folder, then again. Cold, the time "
                          "is SymPy's: the 75 checks derive every section's integrands, moments and closed forms "
                          "under ten conventions (simplify, integrate, series), spread over thousands of calls with "
                          "no single one dominating (profile in docs/benchmarks.md)"))
    # 5b. The suite and the main command: timed by their own scripts (scripts/timing.sh), read here.
    out += [recorded_target("test suite", "test-suite", "bash scripts/test.sh: pytest part under 180 s wall, no "
                            "test weakened", 180),
            recorded_target("main command", "main-command", "bash scripts/check.sh (setup excluded) under 4 min wall",
                            240)]
    # 5c. Commands a user waits on: show (warm cache), and a refusal before any SymPy work.
    _child_cpu(["show", "eq20"], dict(os.environ))  # the derivation into the cache first
    show_cpu, show_ok = _child_cpu(["show", "eq20"], dict(os.environ))
    out.append(Target("show", "`sphsym show eq20` under 2 s CPU (cached derivations)",
                      f"{show_cpu:.2f} s CPU" + ("" if show_ok else " (FAILED)"), show_ok and show_cpu < 2,
                      "CPU of the child process, the second of two runs (the first fills the cache)"))
    refusal_cpu, refusal_wall, refusal_status = refusal_time()
    out.append(Target("refusal", "a 10,000-point phi-dependent scene over its budget refused in under 2 s",
                      f"{refusal_wall:.2f} s wall, {refusal_cpu:.2f} s CPU (exit {refusal_status})",
                      refusal_status == 2 and refusal_wall < 2,
                      "sphsym run on a triaxial-ratios scene with a 100 x 100 grid of ratios (h depends on phi), "
                      "--budget 1: the estimate comes before any SymPy work and the refusal is exit 2"))
    # 6. Particle sums: kernel-gradient evaluations per CPU second, and the default particle scene.
    from sphsym.apps.particles import throughput

    _say(progress, "particle kernel gradients")
    tp = throughput(n=200_000 if quick else 2_000_000)
    detail = (f"ours {tp['ours_per_s']:.3g}/s against {tp['baseline_per_s']:.3g}/s for SymPy's whole Piecewise "
              f"gradient lambdified to numpy (the obvious way), {tp['convention']}, omega = {tp['omega']}, max "
              f"relative difference {tp['max_rel_diff']:.1e}")
    if not quick:
        _say(progress, "the default particle scene")
        scene_cpu, ok = scene_time()
        detail += f"; default particle scene (scenes/particles.toml): {scene_cpu:.0f} s CPU" + ("" if ok else " (FAILED)")
    if not quick:
        _say(progress, "scenes against computing everything")
        ratios = scene_ratios()
        worst = min(everything / mine for _, mine, everything in ratios)
        out.append(Target("scenes", "a scene computes only what it asks for (time against everything at 30 digits; "
                          "13 for a phi-dependent shape, the most its 2-D rule certifies)",
                          f"{worst:.1f}x less work (least saving over the shipped scenes)", worst > 1,
                          "; ".join(f"{n}: {m:.1f} s against {e:.1f} s CPU" for n, m, e in ratios)))
    out.append(Target("particles", ">= 2e7 kernel-gradient evaluations per second on one core",
                      f"{tp['ours_per_s']:.3g}/s ({tp['ours_per_s'] / tp['baseline_per_s']:.1f}x the baseline)",
                      tp["ours_per_s"] >= 2e7, detail))
    _say(progress, "kernel gradients against a hand-written numba loop")
    hand = against_hand_written(n=200_000 if quick else 2_000_000)
    worst = hand["worst"]
    out.append(Target("compiled kernel", "sphsym.kernel_gradient within 1.2x of a hand-written numba loop of the "
                      "same kernel (benchmarks/hand_kernel.py), for every profile and convention",
                      f"{hand['ratio']:.2f}x the hand-written loop's time (worst: {worst['profile']}, "
                      f"{worst['convention']}; {worst['ours_per_s']:.3g} against {worst['hand_per_s']:.3g} offsets/s, "
                      "all three components)", hand["ratio"] <= 1.2 and not hand["others"],
                      "; ".join(f"{c['profile']} {c['convention']}: {c['ratio']:.2f}x ({c['ours_per_s']:.3g}/s; numpy "
                                f"path {c['numpy_per_s']:.3g}/s; fused sum of d^l dW/dx^k {c['fused_per_s']:.3g}/s; "
                                f"max relative difference {c['max_rel_diff']:.1e})"
                                for c in hand["cases"])
                      + f"; paper ellipsoid omega = 2, {hand['n']} offsets, each convention against its own "
                      "hand loop (chain-volume-* and chain-det-*, ratio or full, are one field on this shape, det G = 1: one loop)"
                      + ("" if not hand["others"] else "; no hand-written loop, against the numpy path: "
                         + ", ".join(f"{o['convention']} {o['ours_per_s']:.3g}/s vs {o['numpy_per_s']:.3g}/s"
                                     for o in hand["others"]))))
    _say(progress, "the exported C kernel against the hand-written numba loop")
    exported = exported_against_hand_written(n=200_000 if quick else 2_000_000)
    if exported is not None:
        out.append(Target("exported C kernel", "sphsym export-kernel's C (cc -O2, through ctypes on a numpy array) "
                          "within 1.2x of the hand-written numba loop", f"{exported['ratio']:.2f}x the hand-written "
                          "loop's time (worst of the cubic spline and Wendland C2)", exported["ratio"] <= 1.2,
                          "; ".join(f"{c['profile']}: {c['ratio']:.2f}x ({c['ours_per_s']:.3g} against "
                                    f"{c['hand_per_s']:.3g} offsets/s)" for c in exported["cases"])
                          + f"; chain-volume-full, paper ellipsoid omega = 2, {exported['n']} offsets, "
                          "sphsym_grad_w_array"))
    return out


def exported_against_hand_written(*, n: int = 2_000_000, omega: str = "2", repeats: int = 3) -> dict | None:
    """CPU time of the exported C (sphsym_grad_w_array through ctypes) against
    benchmarks/hand_kernel.py on the same offsets; None without a C compiler."""
    import ctypes
    import shutil

    from sphsym.benchmarks import hand_kernel

    from sphsym.api.export import export_kernel
    from sphsym.api.particles import best_cpu, kernel
    from sphsym.model.setting import make_setting

    if shutil.which("cc") is None:
        return None
    rng, cases = np.random.default_rng(1), []
    pointer = ctypes.POINTER(ctypes.c_double)
    with tempfile.TemporaryDirectory() as tmp:
        for profile, conv in ((p, c) for p, c in HAND_CASES if c == "chain-volume-full"):
            source = Path(tmp) / f"{profile}.c"
            source.write_text(export_kernel(make_setting(profile=profile, convention=conv), "c", values={"omega": omega}))
            subprocess.run(["cc", "-O2", "-shared", "-fPIC", "-o", str(source.with_suffix(".so")), str(source), "-lm"],
                           check=True)
            lib = ctypes.CDLL(str(source.with_suffix(".so")))
            lib.sphsym_grad_w_array.argtypes = [ctypes.c_long, pointer, ctypes.c_double, pointer]
            reach = kernel(omega, conv, profile).reach
            d = np.ascontiguousarray(rng.uniform(-2.2 * reach, 2.2 * reach, size=(n, 3)))
            out = np.empty((n, 3))

            def ours(d=d, out=out, lib=lib) -> None:
                lib.sphsym_grad_w_array(len(d), d.ctypes.data_as(pointer), 1.0, out.ctypes.data_as(pointer))

            hand_kernel.gradients(d[:8], float(Fraction(omega)), 1.0, profile)
            mine = best_cpu(ours, repeats)
            hand = best_cpu(lambda d=d, profile=profile: hand_kernel.gradients(d, float(Fraction(omega)), 1.0, profile),
                            repeats)
            cases.append({"profile": profile, "ratio": mine / hand, "ours_per_s": n / mine, "hand_per_s": n / hand})
    return {"n": n, "cases": cases, "ratio": max(c["ratio"] for c in cases)}


#: The (profile, convention) pairs timed against a hand-written loop: every vector-field
#: convention (jacobian chain) for the cubic spline and Wendland C2, each against its own loop in
#: benchmarks/hand_kernel.py (volume and det, ratio and full, are one field on the paper's
#: ellipsoid, det G = 1: one loop serves those four).
HAND_CASES = tuple((profile, c.code) for c in ALL if c.is_vector_field
                   for profile in ("monaghan-lattanzio", "wendland-c2"))
#: Conventions timed against the numpy path only (no hand-written loop of theirs): none.
OTHER_CONVENTIONS: tuple[str, ...] = ()


def against_hand_written(*, n: int = 2_000_000, omega: str = "2", repeats: int = 3) -> dict:
    """CPU time of sphsym's compiled gradient against its own hand-written loop
    (benchmarks/hand_kernel.py) on the same offsets, per profile and convention (both compiled
    before timing; best of ``repeats``, the two interleaved so that a load spike hits both), with
    the numpy path and the fused moment sum beside it; the other conventions (none now) against
    the numpy path alone."""
    from sphsym.benchmarks import hand_kernel

    from sphsym.api.compiled_kernel import gradients, moment_sums
    from sphsym.api.particles import best_cpu, kernel

    rng = np.random.default_rng(1)
    w = float(Fraction(omega))
    cases = []
    for profile, conv in HAND_CASES:
        ker = kernel(omega, conv, profile)
        d = rng.uniform(-2.2 * ker.reach, 2.2 * ker.reach, size=(n, 3))
        gradients(ker.setting, d[:8], 1.0)
        moment_sums(ker.setting, d[:8], 1.0)
        hand_kernel.gradients(d[:8], w, 1.0, profile, conv)
        ours = hand = float("inf")
        for _ in range(5 * repeats):  # 15 ms a call: cheap rounds, and the least of many is the loop's own time
            ours = min(ours, best_cpu(lambda: gradients(ker.setting, d, 1.0), 1))
            hand = min(hand, best_cpu(lambda: hand_kernel.gradients(d, w, 1.0, profile, conv), 1))
        numpy_path = best_cpu(lambda: [_numpy_component(ker, d, k) for k in range(3)], repeats)
        a, b = gradients(ker.setting, d, 1.0), hand_kernel.gradients(d, w, 1.0, profile, conv)
        ok = np.isfinite(a) & np.isfinite(b)
        diff = float(np.max(np.abs(a[ok] - b[ok])) / max(np.max(np.abs(b[ok])), 1e-300))
        fused = best_cpu(lambda: moment_sums(ker.setting, d, 1.0), repeats)
        cases.append({"profile": profile, "convention": conv, "ours_per_s": n / ours, "hand_per_s": n / hand,
                      "numpy_per_s": n / numpy_path, "ratio": ours / hand, "max_rel_diff": diff,
                      "fused_per_s": n / fused})
    others = []
    for conv in OTHER_CONVENTIONS:
        ker = kernel(omega, conv)
        d = rng.uniform(-2.2 * ker.reach, 2.2 * ker.reach, size=(n, 3))
        gradients(ker.setting, d[:8], 1.0)
        ours = best_cpu(lambda: gradients(ker.setting, d, 1.0), repeats)
        numpy_path = best_cpu(lambda: [_numpy_component(ker, d, k) for k in range(3)], repeats)
        others.append({"convention": conv, "ours_per_s": n / ours, "numpy_per_s": n / numpy_path})
    worst = max(cases, key=lambda c: c["ratio"])
    return {"n": n, "cases": cases, "others": others, "ratio": worst["ratio"], "worst": worst}


def _numpy_component(ker, d: np.ndarray, k: int) -> np.ndarray:
    from sphsym.api.particles import _compiled

    return _compiled(ker.setting, k)(d, 1.0)


def _takes(scene, conv) -> bool:
    """Whether the scene's shape takes convention ``conv`` (its normalisation's cube exists)."""
    from sphsym.errors import SphsymError

    try:
        setting, _ = scene.setting(conv, scene.grid[0])
        conv.normalisation_cube(setting.shape)
    except SphsymError:
        return False
    return True


def scene_ratios() -> list[tuple[str, float, float]]:
    """(scene, CPU seconds of sphsym run's computation, of "everything at the default digits":
    every convention the shape takes, all three components, every quantity, 30 digits) for every shipped
    scene, both cold (disk cache off, in-memory derivations and quadrature nodes cleared), one core.

    A shape that depends on phi is computed by the double-precision 2-D rule, which certifies at most
    DOUBLE_DIGITS (13) digits: its "everything" is at those digits, since at 30 every value is refused
    before any work and "everything" would be no work at all (it measured 3.3 s against the kernel
    scene's 6.2 s: the symbolic set-up only)."""
    from dataclasses import replace

    from sphsym.api import engine
    from sphsym.api import scene as scenes
    from sphsym.derivation import noise
    from sphsym.derivation.store import derive
    from sphsym.evaluation import quadrature
    from sphsym.model.conventions import ALL

    out = []
    folder = Path(__file__).resolve().parents[1] / "scenes"
    saved = os.environ.get("SPHSYM_CACHE_DIR")
    os.environ["SPHSYM_CACHE_DIR"] = "off"
    try:
        for path in sorted(folder.glob("*.toml")):
            if path.name == "particles.toml":
                continue
            scene = scenes.load(str(path))
            # Every convention the scene's shape takes (the det normalisation needs <h^3> in closed form).
            digits = 30 if scene.shape_at(scene.grid[0]).is_axisymmetric else quadrature.DOUBLE_DIGITS
            everything = replace(scene, conventions=tuple(c for c in ALL if _takes(scene, c)), components=("x", "y", "z"),
                                 digits=digits, quantities=tuple(scenes.SCENE_QUANTITIES))
            times = []
            for s in (scene, everything):
                for cache in (derive, noise.contribution, engine._sphere_integral, engine._sphere_noise_moment,
                              quadrature._gauss_legendre):
                    cache.cache_clear()
                t = time.process_time()
                scenes.compute(s, workers=1)
                times.append(time.process_time() - t)
            out.append((path.name, times[0], times[1]))
    finally:
        if saved is None:
            os.environ.pop("SPHSYM_CACHE_DIR", None)
        else:
            os.environ["SPHSYM_CACHE_DIR"] = saved
    return out


def scene_time() -> tuple[float, bool]:
    """CPU time (this process's children) of ``sphsym lattice scenes/particles.toml``."""
    scene = Path(__file__).resolve().parents[1] / "scenes" / "particles.toml"
    with tempfile.TemporaryDirectory() as folder:
        return _child_cpu(["lattice", str(scene), "--out", folder], dict(os.environ))


def _interpreter_wall(env: dict[str, str]) -> float:
    """Wall seconds of ``python -c pass``: the part of a command's start that is not sphsym's."""
    t = time.perf_counter()
    subprocess.run([sys.executable, "-c", "pass"], env=env, check=False)
    return time.perf_counter() - t


def _child_wall(args: list[str], env: dict[str, str]) -> float:
    """Wall seconds of ``python -m sphsym ARGS``: what a user waits for."""
    t = time.perf_counter()
    subprocess.run([sys.executable, "-m", "sphsym", *args], env=env, check=False, stdout=subprocess.DEVNULL,
                   stderr=subprocess.DEVNULL)
    return time.perf_counter() - t


def certified_bulk(*, n: int = 1000) -> list[tuple[int, float, float, float]]:
    """(digits, ratio, ours per value, bare per value): sphsym.values(..., digits=D) over n
    omegas against the bare ball of the same compiled form at each omega, in one loop at
    the same precision (CPU, best of 3)."""
    from flint import fmpq

    from sphsym.api import lean
    from sphsym.api.particles import best_cpu
    from sphsym.api.values import _request

    ws = [Fraction(1, 2) + Fraction(k, n) for k in range(n)]
    out = []
    for digits in (15, 50, 1000):
        m = n if digits < 1000 else max(50, n // 5)
        sub = ws[:m]
        values("dvz", sub[:2], digits=digits)
        p = _request("dvz", sub[0], None, digits, None, None, None, None, None, None).plan
        f, _ = lean._form(p, sub[0])
        prec = lean._goal(digits) + 30

        def bare():
            with ctx.workprec(prec):
                for w in sub:
                    f(arb(fmpq(w.numerator, w.denominator))).mid()

        ours = best_cpu(lambda: values("dvz", sub, digits=digits), 3) / m
        base = best_cpu(bare, 3) / m
        out.append((digits, ours / base, ours, base))
    return out


#: What a recorded run depends on: a record is current while none of these changed since its commit.
RECORDED_SOURCES = ("sphsym", "tests", "scripts", "benchmarks", "derivations", "scenes", "examples", "pyproject.toml")
#: Where scripts/timing.sh records what a whole run of scripts/test.sh or scripts/check.sh cost.
TIMINGS = Path(__file__).resolve().parents[1] / "build" / "timings"


def recorded_target(name: str, record: str, goal: str, limit_s: float) -> Target:
    """A target read from the record its own script wrote (wall seconds against ``limit_s``); not
    measured when there is none, and not met when the sources changed since the record's commit."""
    path = TIMINGS / f"{record}.json"
    try:
        data = json.loads(path.read_text())
        wall, cpu, status = float(data["wall_s"]), float(data["cpu_s"]), int(data["status"])
        commit, date, load = str(data["commit"]), str(data["date"]), str(data.get("load", "?"))
    except (OSError, ValueError, KeyError, TypeError):
        return Target(name, goal, f"not measured (no {path.relative_to(path.parents[2])}: run the script first)", None,
                      "scripts/timing.sh writes the record at the end of a whole run")
    # Current when no file the run depends on differs between its commit and this checkout (a
    # commit of regenerated reports after the run does not make it stale).
    same = subprocess.run(["git", "diff", "--quiet", commit, "--", *RECORDED_SOURCES], capture_output=True,
                          cwd=TIMINGS.parents[1], check=False).returncode == 0
    stale = "" if same else f" (of commit {commit}, whose sources differ from this checkout's)"
    return Target(name, goal, f"{wall:.0f} s wall, {cpu:.0f} s CPU" + stale + ("" if status == 0 else " (FAILED)"),
                  status == 0 and wall < limit_s and not stale,
                  f"recorded by scripts/timing.sh at {date}, load average {load} (1, 5, 15 min); CPU is every "
                  "child process's (both pytest workers)")


def refusal_time() -> tuple[float, float, int]:
    """(CPU s, wall s, exit status) of ``sphsym run`` refusing a 10,000-point phi-dependent scene over
    a 1 s budget."""
    ratios = ", ".join(f'"{1 + k / 50}"' for k in range(100))
    scene = ('name = "bench-refusal"\nconventions = ["chain-angular-ratio"]\ncomponents = ["x", "y", "z"]\n'
             'quantities = ["dv"]\ndigits = 10\n[shape]\npreset = "triaxial-ratios"\n'
             f"parameters = {{ ratio_y = [{ratios}], ratio_z = [{ratios}] }}\n")
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "refusal.toml"
        path.write_text(scene)
        before, t = os.times(), time.perf_counter()
        done = subprocess.run([sys.executable, "-m", "sphsym", "run", str(path), "--budget", "1", "--out",
                               str(Path(folder) / "out.csv")], check=False, capture_output=True)
        wall, after = time.perf_counter() - t, os.times()
    cpu = (after.children_user - before.children_user) + (after.children_system - before.children_system)
    return cpu, wall, done.returncode


def _child_cpu(args: list[str], env: dict[str, str]) -> tuple[float, bool]:
    """CPU seconds (user + system) of ``python -m sphsym ARGS`` and its own children, and whether it succeeded.
    The child's CPU, not this process's and not wall time, so a loaded machine does not inflate it."""
    before = os.times()
    done = subprocess.run([sys.executable, "-m", "sphsym", *args], env=env, check=False,
                          stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    after = os.times()
    return (after.children_user - before.children_user) + (after.children_system - before.children_system), \
        done.returncode == 0


def check_times() -> tuple[float, float, bool]:
    """CPU times (user + system of the child) of a cold and a cached ``sphsym check``, and
    whether both succeeded.  The child's CPU, not this process's and not wall time, so a
    loaded machine does not inflate it."""
    times, ok = [], True
    with tempfile.TemporaryDirectory() as folder:
        env = {**os.environ, "SPHSYM_CACHE_DIR": folder}
        for _ in range(2):
            cpu, done = _child_cpu(["check", "--quiet"], env)
            times.append(cpu)
            ok = ok and done
    return times[0], times[1], ok


# --- Output ------------------------------------------------------------------------


def markdown(report: Report) -> str:
    out = ["# sphsym bench", "",
           "Measured on this machine by `sphsym bench` (a measurement, not a test). Convention `paper`.", "",
           "## Targets", "", "| target | goal | measured | met | detail |", "|---|---|---|---|---|"]
    for t in report.targets:
        met = {True: "yes", False: "**no**", None: "-"}[t.met]
        out.append(f"| {t.name} | {t.goal} | {t.measured} | {met} | {t.detail} |")
    out += ["", "## Every method", "",
            "Median seconds per value over repeats (spread = half the range), and the digits that agree with an "
            "arb reference at twice the digits (the 2F1 closed form for dvx and dvz, so the default atan form is "
            "scored by an independent one).", "",
            "| quantity | omega | method | digits asked | correct digits | median time | spread | values/s |",
            "|---|---|---|---|---|---|---|---|"]
    for r in report.rows:
        vps = f"{r.values_per_second:.3g}" if r.values_per_second else "-"
        good = "-" if r.correct_digits != r.correct_digits else f"{r.correct_digits:.1f}"
        took = f"{r.seconds * 1e3:.3g} ms" if r.seconds == r.seconds else "raised"
        out.append(f"| {r.quantity} | {r.omega} | {r.method} | {r.digits} | {good} | "
                   f"{took} | {r.spread * 1e3:.2g} ms | {vps} |")
    return "\n".join(out) + "\n"


def pareto_plot(report: Report, path: Path) -> bool:
    """Time against correct digits, one curve per method; False when matplotlib is absent."""
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return False
    fig, axes = plt.subplots(1, 3, figsize=(15, 5.8), sharey=True)
    methods = sorted({r.method for r in report.rows if r.omega == "2"})
    # sphsym's own paths and the hand-written baselines in colour, each in the legend; every
    # other method (the individual engines) as a thin grey line under one legend entry: 17
    # coloured entries were unreadable.
    shown = [m for m in methods if m.startswith(("sphsym", "plain"))]
    colours = {m: plt.get_cmap("tab10")(i % 10) for i, m in enumerate(shown)}
    for ax, name in zip(axes, ("dvx", "dvz", "Ez")):
        for m in methods:
            pts = sorted((r.correct_digits, r.seconds) for r in report.rows
                         if r.method == m and r.omega == "2" and r.quantity == name and r.seconds == r.seconds)
            if pts:
                if m in colours:
                    ax.plot([p[0] for p in pts], [p[1] for p in pts], marker="o", color=colours[m], label=m)
                else:
                    ax.plot([p[0] for p in pts], [p[1] for p in pts], marker=".", color="0.65", lw=0.8)
        for r in report.rows:  # the vectorised path: time per value within a 1e6 array
            if r.quantity == name and r.method == "sphsym.values (pieces, the default)" and r.omega.startswith("mixed"):
                ax.plot([r.correct_digits], [r.seconds], marker="*", markersize=14, color="black", linestyle="")
        ax.set_yscale("log")
        ax.set_xlabel(f"correct significant digits ({name}, omega = 2)")
        ax.grid(True, which="both", alpha=0.3)
    axes[0].set_ylabel("seconds per value (median)")
    handles = [plt.Line2D([], [], color=colours[m], marker="o", label=m) for m in shown]
    if len(shown) < len(methods):
        handles.append(plt.Line2D([], [], color="0.65", marker=".", lw=0.8,
                                  label=f"the {len(methods) - len(shown)} engines behind them (bench.md names each)"))
    handles.append(plt.Line2D([], [], color="black", marker="*", markersize=12, linestyle="",
                              label="sphsym.values (default path): per value in a 1e6 array (mixed omega)"))
    fig.legend(handles=handles, loc="lower center", ncol=3, fontsize=9, frameon=False)
    fig.suptitle("sphsym bench: time against accuracy (lower right is better)")
    fig.tight_layout(rect=(0, 0.13, 1, 1))
    from sphsym.apps.outputs import write_binary

    try:  # an unpredictable temporary beside the target, through a link, never reading it
        write_binary(path, lambda fh: fig.savefig(fh, format="png", dpi=110), "bench-pareto.png")
    finally:
        plt.close(fig)
    return True


def to_json(report: Report) -> str:
    return json.dumps({"targets": [asdict(t) for t in report.targets], "rows": [asdict(r) for r in report.rows]},
                      indent=2) + "\n"


if __name__ == "__main__":
    rep = run(quick="--quick" in sys.argv)
    print(markdown(rep))
