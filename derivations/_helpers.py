"""Shared pieces of the derivation chains: symbols and a line-by-line chain checker."""

from __future__ import annotations

from dataclasses import dataclass

import mpmath
import sympy as sp

from sphsym.evaluation.backends import compile_expr
from sphsym.evaluation.compare import Comparison, equal
from sphsym.model.shape import h0, omega, phi, theta
from sphsym.model.symbols import gamma

s, c = sp.sin(theta), sp.cos(theta)

__all__ = ["Line", "c", "chain_steps", "gamma", "h0", "omega", "phi", "s", "stage_equal", "theta"]


@dataclass(frozen=True)
class Line:
    """One printed line of a chain: an integrand over ``stage`` ("theta-phi" or "theta")."""

    label: str
    integrand: sp.Expr
    stage: str
    note: str = ""


def _phi_integrated_equal(a: sp.Expr, b: sp.Expr, samples: int = 4) -> bool:
    """int_0^2pi a dphi == int_0^2pi b dphi numerically at random theta, omega, gamma, h0."""
    import random

    syms = (theta, phi, omega, gamma, h0)
    fa = compile_expr(a, syms, "mpmath")
    fb = compile_expr(b, syms, "mpmath")
    rng = random.Random(11)
    with mpmath.workdps(30):
        for _ in range(samples):
            t = mpmath.mpf(rng.uniform(0.1, 3.0))
            rest = [mpmath.mpf(rng.uniform(0.4, 2.5)) for _ in range(3)]
            try:
                ia = mpmath.quad(lambda p: fa(t, p, *rest), [0, mpmath.pi / 2, mpmath.pi,
                                                              3 * mpmath.pi / 2, 2 * mpmath.pi])
                ib = mpmath.quad(lambda p: fb(t, p, *rest), [0, mpmath.pi / 2, mpmath.pi,
                                                              3 * mpmath.pi / 2, 2 * mpmath.pi])
            except (ZeroDivisionError, ValueError):
                return False
            if not mpmath.isfinite(ia) or abs(ia - ib) > mpmath.mpf(10) ** -15 * max(1, abs(ib)):
                return False
    return True


def stage_equal(line: Line, reference_tp: sp.Expr, reference_t: sp.Expr) -> tuple[bool, str]:
    """Compare a printed line with a derived integrand at the line's stage.

    At the theta-phi stage the integrands are compared pointwise (symbolic and
    numeric); if they differ pointwise they may still agree after the phi integral,
    which is then tested numerically.
    """
    if line.stage == "theta":
        cmp: Comparison = equal(line.integrand, reference_t)
        return cmp.equal, cmp.describe()
    cmp = equal(line.integrand, reference_tp)
    if cmp.equal:
        return True, "pointwise: " + cmp.describe()
    same = _phi_integrated_equal(line.integrand, reference_tp)
    return same, "pointwise: " + cmp.describe() + (
        "; equal after the phi integral" if same else "; different after the phi integral")


def chain_steps(statuses: list[str]) -> list[tuple[bool, bool]]:
    """(step_ok, resumes) for each line of a chain from its status.

    A status is "exact" (the line is what a correct step from the previous printed
    line gives), "paper" (it matches only the paper's own reading of the step) or
    "neither".  The chain starts exact; a "paper" line follows when the line before it
    was "paper" too (the error was made earlier), and is the break otherwise.  A
    "neither" line never follows; for it alone ``resumes`` says whether a later line
    matches again (a typo).  A line that matches a reading does not resume anything.
    """
    out = []
    previous = "exact"
    for i, status in enumerate(statuses):
        if status == "neither":
            out.append((False, any(st != "neither" for st in statuses[i + 1:])))
            continue
        out.append((status == "exact" or previous == "paper", False))
        previous = status
    return out
