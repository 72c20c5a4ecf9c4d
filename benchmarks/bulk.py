"""Arrays of omega: the double paths' throughput and accuracy, a fresh process's first call, and
certified values in bulk against bare arb.
"""

from __future__ import annotations

import subprocess
import sys
from fractions import Fraction
from functools import lru_cache

import numpy as np
from flint import arb, ctx
from sphsym.benchmarks.measure import Row, _time

from sphsym.api.analysis import roots
from sphsym.api.quantities import integral
from sphsym.api.values import values
from sphsym.evaluation.backends import compile_expr
from sphsym.evaluation.estimate import to_arb
from sphsym.model.conventions import parse
from sphsym.model.shape import omega as omega_symbol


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
