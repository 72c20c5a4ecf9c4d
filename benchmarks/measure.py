"""What the bench records and how it times: a row per method and point, a target per goal,
CPU medians over repeats, correct digits against a reference.  Shared by every bench module.
"""

from __future__ import annotations

import statistics
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from fractions import Fraction

import mpmath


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
    #: :func:`host_loop_seconds` before and after the run: the host's speed while it was measured.
    host_loop_s: list[float] = field(default_factory=list)


def host_loop_seconds() -> float:
    """CPU seconds of a fixed pure-Python workload (3e6 loop iterations; scripts/timing.sh times the
    same loop after a whole run): this machine's CPU seconds for one piece of work move about 2x
    between its quiet and busy phases, so every time the bench reports is read against this."""
    t = time.process_time()
    s = 0
    for i in range(3 * 10**6):
        s += i * i % 7
    return time.process_time() - t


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


def _say(progress: bool, text: str | None) -> None:
    if progress:
        print("\r" + " " * 60 + "\r" + (text or ""), end="" if text else "", file=sys.stderr, flush=True)
