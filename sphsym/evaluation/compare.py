"""Comparing two expressions by two independent methods.

``equal`` asks SymPy whether the difference simplifies to zero and, separately,
evaluates both sides at random points in mpmath.  SymPy's ``simplify`` can fail to
prove a true identity (and, rarely, mis-simplify); the numeric test can only
refute.  The result records both, and a disagreement between them is reported
rather than resolved.
"""

from __future__ import annotations

import random
from collections.abc import Iterable
from dataclasses import dataclass
from functools import lru_cache

import mpmath
import sympy as sp

from sphsym.evaluation.backends import compile_expr
from sphsym.symbolic.cache import cached


@dataclass(frozen=True)
class Comparison:
    symbolic: bool | None  # True: difference simplified to 0; None: not attempted or inconclusive
    numeric: bool  # agreement at every sample point
    samples: int
    max_difference: float
    witness: dict[str, float] | None  # a point where they differ
    attempted: bool = True  # False: simplify was not asked (not wanted, or a numeric witness refuted)
    rtol: float = 1e-20  # the relative difference allowed at each sample

    @property
    def equal(self) -> bool:
        return self.numeric and self.symbolic is not False

    @property
    def consistent(self) -> bool:
        """The two methods do not contradict each other."""
        return not (self.symbolic is True and not self.numeric)

    def describe(self) -> str:
        sym = {True: "simplifies to 0", None: "simplify inconclusive", False: "simplifies to nonzero"}
        head = sym[self.symbolic] if self.attempted else "simplify not asked"
        text = f"{head}; numerically {'equal' if self.numeric else 'different'} at "
        # Below the tolerance the residue is rounding noise: printed as the bound it meets, so
        # the evidence is the same on every machine.
        residue = (f"relative |diff| <= {self.rtol:.0e} at each" if self.numeric
                   else f"max relative |diff| {self.max_difference:.1e}")
        text += f"{self.samples} random points ({residue})"
        if self.witness and not self.numeric:
            point = ", ".join(f"{k}={v:.3g}" for k, v in self.witness.items())
            text += f", e.g. at {point}"
        return text


DEFAULT_RANGES: dict[str, tuple[float, float]] = {
    "theta": (0.05, 3.09), "phi": (0.05, 6.23), "omega": (0.3, 3.0), "h_0": (0.5, 2.0),
    "gamma": (1.1, 2.5), "u": (-0.98, 0.98),
}


def equal(lhs: sp.Expr, rhs: sp.Expr, *, samples: int = 12, seed: int = 7,
          ranges: dict[str, tuple[float, float]] | None = None, symbolic: bool = True,
          rtol: float = 1e-20) -> Comparison:
    """Compare ``lhs`` and ``rhs`` symbolically and at ``samples`` random points."""
    diff = lhs - rhs
    symbols = tuple(sorted(diff.free_symbols | lhs.free_symbols | rhs.free_symbols, key=str))
    rng = random.Random(seed)
    limits = {**DEFAULT_RANGES, **(ranges or {})}
    points = [{s.name: rng.uniform(*limits.get(s.name, (0.3, 3.0))) for s in symbols} for _ in range(samples)]
    worst = 0.0
    witness = None
    ok = True
    with mpmath.workdps(40):
        for point in points:
            at = tuple(point[s.name] for s in symbols)
            a, b = _value_at(lhs, symbols, at), _value_at(rhs, symbols, at)
            if a is None or b is None:
                continue
            scale = max(abs(a), abs(b), mpmath.mpf(1))
            d = float(abs(a - b) / scale)
            if d > worst:
                worst = d
                witness = point
            if d > rtol:
                ok = False
    sym: bool | None = None
    # A numeric witness at 40 digits already refutes equality; simplify (the slow half, a
    # minute of a cold check) is asked only to confirm an equality the samples suggest.
    if symbolic and ok:
        sym = cached("simplify", (diff,), lambda: _simplifies_to_zero(diff))
    return Comparison(sym, ok, samples, worst, witness if not ok else None, attempted=symbolic and ok, rtol=rtol)


@lru_cache(maxsize=256)
def _compiled(expr: sp.Expr, symbols: tuple[sp.Symbol, ...]):
    return compile_expr(expr, symbols, "mpmath")


@lru_cache(maxsize=16384)
def _value_at(expr: sp.Expr, symbols: tuple[sp.Symbol, ...], at: tuple[float, ...]) -> mpmath.mpf | None:
    """``expr`` at the point ``at`` (40 digits, mpmath); None where it cannot be evaluated there.
    Kept per process: a chain compares each printed line with three readings, and each reading
    with every line, at the same seeded points (the same symbols give the same points)."""
    f = _compiled(expr, symbols)  # an expression no backend evaluates is an error, not a skipped point
    with mpmath.workdps(40):
        try:
            return f(*(mpmath.mpf(x) for x in at))
        except (ZeroDivisionError, ValueError):
            return None


def _simplifies_to_zero(diff: sp.Expr) -> bool | None:
    """True if SymPy simplifies ``diff`` to 0, False if to a nonzero number, else None."""
    try:
        expanded = sp.expand(diff)
        if expanded == 0:  # most true identities here need no more than this
            return True
        simplified = sp.simplify(expanded)
        if simplified == 0:
            return True
        if not simplified.free_symbols and simplified.is_number:
            return bool(abs(complex(simplified)) < 1e-30)
    except Exception:  # noqa: BLE001 - simplify raising is "inconclusive"
        return None
    return None


def phi_average(expr: sp.Expr, phi: sp.Symbol) -> sp.Expr:
    """int_0^2pi expr dphi, after cancelling (the reciprocal Jacobian puts cos(phi) below)."""
    return sp.integrate(sp.expand(sp.cancel(expr)), (phi, 0, 2 * sp.pi))


def all_equal(comparisons: Iterable[Comparison]) -> bool:
    return all(c.equal for c in comparisons)
