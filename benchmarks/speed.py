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
from dataclasses import asdict
from fractions import Fraction
from pathlib import Path

import mpmath
import numpy as np
from sphsym.benchmarks.bulk import (
    _any_omega,  # noqa: F401  (tests read speed._any_omega: the bench's face)
    _vectorised_rows,
    certified_bulk,
    double_accuracy,
    first_call_seconds,
)
from sphsym.benchmarks.commands import (
    _child_cpu,
    _child_wall,
    _interpreter_wall,
    check_times,
    refusal_time,
    scene_ratios,
    scene_time,
)
from sphsym.benchmarks.kernels import against_hand_written, exported_against_hand_written
from sphsym.benchmarks.measure import Report, Row, Target, _correct, _say, _time, host_loop_seconds
from sphsym.benchmarks.methods import noise_case, velocity_case

from sphsym.api.quantities import integral
from sphsym.api.values import value
from sphsym.apps.tables import grid, table
from sphsym.model.conventions import parse

OMEGAS = (Fraction(1, 2), Fraction(2), Fraction(10**6))
QUICK_DIGITS = (8, 15, 30, 50)
FULL_DIGITS = (8, 15, 30, 50, 100, 300, 1000)
#: Above these digits a method takes seconds to minutes per value and is not run.
MAX_DIGITS = {"mpmath tanh-sinh": 100, "mpmath Gauss-Legendre": 100, "plain mpmath.quad (printed integrand)": 100,
             "plain mpmath.quad split at pi/2 (printed integrand)": 100, "plain acb.integral (printed integrand)": 300,
              "arb acb.integral": 300, "closed form (2F1), mpmath": 300}


# --- The run ---------------------------------------------------------------------


def run(*, quick: bool = False, progress: bool | None = None) -> Report:
    digit_list = QUICK_DIGITS if quick else FULL_DIGITS
    progress = sys.stderr.isatty() if progress is None else progress
    report = Report(host_loop_s=[host_loop_seconds()])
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
    report.host_loop_s.append(host_loop_seconds())
    _say(progress, None)
    return report


def targets(rows: list[Row], *, quick: bool, progress: bool) -> list[Target]:
    out = []
    # 1. 50 digits: sphsym.value end to end against each baseline a user would write (the fastest
    #    of them at each point is the one the ratio is taken against).
    # The two are timed here, interleaved (3 rounds of each, the least median of each kept): timed
    # minutes apart, a change of the host's speed between them moved the ratio by half (132x, 83x).
    ratios = []
    for name in ("dvx", "dvz"):
        for w in ("1/2", "2"):
            fair = [(r.seconds, r.method) for r in rows if r.quantity == name and r.omega == w and r.digits == 50
                    and r.method.startswith("plain") and r.correct_digits >= 45]
            if fair:
                fastest = min(fair)[1]
                baseline = velocity_case(name).methods(Fraction(w), 50)[fastest]
                med, base = float("inf"), float("inf")
                for _ in range(3):
                    med = min(med, _time(lambda: value(name, Fraction(w), digits=50), 50)[0])
                    with mpmath.workdps(2 * 50 + 20):  # as the rows timed it
                        base = min(base, _time(baseline, 5)[0])
                ratios.append((base / med, name, w, med, base, fastest))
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
        speed = data.get("host_loop_s")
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
                  f"recorded by scripts/timing.sh at {date}, load average {load} (1, 5, 15 min)"
                  + (f", host loop {float(speed):.2f} s CPU after the run (the bench's header says what that is)"
                     if isinstance(speed, int | float) else "") + "; CPU is every child process's (both pytest workers)")


# --- Output ------------------------------------------------------------------------


def markdown(report: Report) -> str:
    speed = " and ".join(f"{x:.2f} s" for x in report.host_loop_s)
    out = ["# sphsym bench", "",
           "Measured on this machine by `sphsym bench` (a measurement, not a test). Convention `paper`.", "",
           *([f"Host speed: a fixed pure-Python loop (3e6 iterations) took {speed} CPU before and after the run; "
              "this machine's CPU time for the same work moves about 2x between its quiet and busy phases, so "
              "absolute times here are of that phase (the ratios are taken within one run).", ""]
             if len(report.host_loop_s) == 2 else []),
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
    return json.dumps({"targets": [asdict(t) for t in report.targets], "rows": [asdict(r) for r in report.rows],
                       "host_loop_s": report.host_loop_s},
                      indent=2) + "\n"


if __name__ == "__main__":
    rep = run(quick="--quick" in sys.argv)
    print(markdown(rep))
