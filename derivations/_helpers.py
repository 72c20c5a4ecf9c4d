"""Shared pieces of the derivation chains: symbols and a line-by-line chain checker."""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from typing import ClassVar

import mpmath
import sympy as sp

from sphsym.evaluation.backends import compile_expr
from sphsym.evaluation.compare import Comparison, equal
from sphsym.model.shape import h0, omega, phi, theta
from sphsym.model.symbols import gamma

s, c = sp.sin(theta), sp.cos(theta)

__all__ = ["XHAT", "Bracket", "Line", "Notation", "Parens", "Power", "angular_integral", "c", "chain_steps", "evaluated",
           "gamma", "h0", "integral", "omega", "phi", "power", "s", "stage_equal", "theta", "unevaluated"]


class Notation(sp.Symbol):
    """A symbol of the paper's notation that no SymPy name spells for the printer (the angle
    brackets of Eq. 1, the volume element, an evaluated derivative): its LaTeX is given once.
    It is used only in the typeset forms of the printed equations, never in a computation."""

    _latex_of: ClassVar[dict[str, str]] = {}

    def __new__(cls, name: str, latex: str | None = None, **assumptions):
        obj = super().__new__(cls, name, **assumptions)
        if latex is not None:
            cls._latex_of[name] = latex
        return obj

    def _latex(self, printer) -> str:
        return self._latex_of.get(self.name, self.name)


#: x-hat^k, x-hat^l ... of Eq. 9 (the unit vector r/|r|), printed by SymPy as \hat{x}^{k}.
XHAT = {k: sp.Symbol(f"xhat^{k}", real=True) for k in "klmnpqrxz"}


class Bracket(sp.Function):
    """Square brackets the paper sets around a factor (Eqs. 20-21: ``- [-h_0 ...] x 1/cos``); SymPy
    would print ``- - h_0``.  Typeset only; :func:`evaluated` removes it."""

    nargs = 1

    def _latex(self, printer) -> str:
        return r"\left[" + printer._print(self.args[0]) + r"\right]"

    def _sympystr(self, printer) -> str:
        return "[" + printer._print(self.args[0]) + "]"


class Parens(Bracket):
    """Round brackets kept where the paper has them (Eq. 21's ``1/(-sin theta)``)."""

    def _latex(self, printer) -> str:
        return r"\left(" + printer._print(self.args[0]) + r"\right)"

    def _sympystr(self, printer) -> str:
        return "(" + printer._print(self.args[0]) + ")"


class Power(sp.Function):
    """``base**exponent`` set as the paper sets it, ``(...)^{-1/2}`` and ``1/(...)^{3/2}``, where
    SymPy would print ``1/sqrt(...)`` or fold the exponent.  Typeset only; :func:`evaluated`
    makes it a ``Pow``."""

    nargs = 2

    def _latex(self, printer) -> str:
        base, exponent = self.args
        return r"\left(" + printer._print(base) + r"\right)^{" + printer._print(exponent) + "}"

    def _sympystr(self, printer) -> str:
        base, exponent = self.args
        return "(" + printer._print(base) + ")**(" + printer._print(exponent) + ")"


def power(base: sp.Expr, exponent: sp.Rational) -> sp.Expr:
    """``base**exponent`` as printed (:class:`Power`)."""
    return Power(base, exponent)


def unevaluated(build) -> sp.Basic:
    """``build()`` with SymPy's automatic simplification off, so a printed line keeps its terms
    and their order as the paper sets them (print with ``order="none"``)."""
    with sp.evaluate(False):
        return build()


def evaluated(expr: sp.Basic) -> sp.Basic:
    """An :func:`unevaluated` form rebuilt with evaluation on: the plain expression it denotes
    (every Integral and Derivative left as it is)."""
    if isinstance(expr, sp.UnevaluatedExpr | Bracket):
        return evaluated(expr.args[0])
    if isinstance(expr, Power):
        return sp.Pow(*(evaluated(a) for a in expr.args))
    if not expr.args or isinstance(expr, sp.Symbol):
        return expr
    return expr.func(*(evaluated(a) for a in expr.args))


def integral(body: sp.Basic, *limits: tuple) -> sp.Integral:
    """An integral of an unevaluated body (built with evaluation on: off, SymPy writes a factor 1)."""
    with sp.evaluate(True):
        return sp.Integral(body, *limits)


def angular_integral(body: sp.Basic) -> sp.Integral:
    """The angular integral of Eqs. 11 and 19-23: dtheta outside, dphi inside."""
    return integral(body, (phi, 0, 2 * sp.pi), (theta, 0, sp.pi))


@dataclass(frozen=True)
class Line:
    """One printed line of a chain: an integrand over ``stage`` ("theta-phi" or "theta")."""

    label: str
    integrand: sp.Expr
    stage: str
    note: str = ""
    #: The line as the paper sets it (:func:`unevaluated`, integral signs and prefactor included),
    #: for typesetting; a test checks that its integrand is ``integrand``.
    shown: sp.Basic | None = None


_PHI_SYMBOLS = (theta, phi, omega, gamma, h0)


@lru_cache(maxsize=64)
def _phi_points(samples: int) -> tuple[tuple[float, tuple[float, float, float]], ...]:
    """The random (theta, (omega, gamma, h0)) points of :func:`_phi_integrated_equal` (seed 11):
    the same for every pair compared, so each side's integrals are done once per process."""
    import random

    rng = random.Random(11)
    points = []
    for _ in range(samples):
        t = rng.uniform(0.1, 3.0)
        points.append((t, tuple(rng.uniform(0.4, 2.5) for _ in range(3))))
    return tuple(points)


@lru_cache(maxsize=256)
def _mpmath_of(expr: sp.Expr):
    return compile_expr(expr, _PHI_SYMBOLS, "mpmath")


@lru_cache(maxsize=4096)
def _phi_integral(expr: sp.Expr, point: tuple[float, tuple[float, float, float]]) -> mpmath.mpf | None:
    """int_0^2pi expr dphi at ``point`` (30 digits, mpmath tanh-sinh on four quarters); None
    where the integrand cannot be evaluated there.  A printed line is compared with three
    readings and a reading with every line of its stage: each integral is done once."""
    f = _mpmath_of(expr)
    with mpmath.workdps(30):
        t = mpmath.mpf(point[0])
        rest = [mpmath.mpf(x) for x in point[1]]
        try:
            return mpmath.quad(lambda p: f(t, p, *rest), [0, mpmath.pi / 2, mpmath.pi,
                                                          3 * mpmath.pi / 2, 2 * mpmath.pi])
        except (ZeroDivisionError, ValueError):
            return None


def _phi_integrated_equal(a: sp.Expr, b: sp.Expr, samples: int = 4) -> bool:
    """int_0^2pi a dphi == int_0^2pi b dphi numerically at random theta, omega, gamma, h0."""
    with mpmath.workdps(30):
        for point in _phi_points(samples):
            ia = _phi_integral(a, point)
            if ia is None:
                return False
            ib = _phi_integral(b, point)
            if ib is None:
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
