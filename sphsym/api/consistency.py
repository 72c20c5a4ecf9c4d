"""Does the kernel work?  The consistency verdict of one setting at one point, from its moments.

A kernel W with gradient dW/dx^k (the convention's) is

* *normalised* when N = int W d^3x = 1;
* *zeroth-order consistent* when int dW/dx^k d^3x = 0 for every k;
* *first-order consistent* when F^kl = int x^k dW/dx^l d^3x = -delta_kl, which is what
  makes the SPH momentum equation exact for a linear pressure field (Eq. 5, 11).

When F != -I the defect is named: the divergence theorem gives F = -N I for the full
gradient of any kernel, so F = -N I with N != 1 is a *normalisation* defect (renormalise
and it is gone); anything else is a *gradient* defect (the r/h-only and reciprocal
readings).  Each test allows the value's own bound (ten times an estimated error).
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction

from sphsym.api.engine import Point
from sphsym.errors import NotCertified, Unsupported
from sphsym.evaluation.estimate import Estimate
from sphsym.model.shape import AXES, AXIS_INDEX


def within(est: Estimate, target: Fraction) -> bool:
    """Whether ``est`` is ``target`` to its own bound (ten times an estimated error): the one slack rule of
    every verdict, the scenes' "momentum satisfied" included."""
    slack = 1 if est.rigorous else 10
    return abs(Fraction(est.mid) - target) <= slack * Fraction(est.radius)


@dataclass(frozen=True)
class Verdict:
    """The consistency of one setting at one point, with the moments behind it."""

    normalisation: Estimate
    zeroth: dict[str, Estimate]
    first: dict[str, Estimate]

    @property
    def normalised(self) -> bool:
        return within(self.normalisation, Fraction(1))

    @property
    def zeroth_order(self) -> bool | None:
        """None where the convention defines no int grad W (the reciprocal Jacobian)."""
        if not self.zeroth:
            return None
        return all(within(e, Fraction(0)) for e in self.zeroth.values())

    @property
    def first_order(self) -> bool:
        return all(within(e, Fraction(-1 if c[0] == c[1] else 0)) for c, e in self.first.items())

    @property
    def defect(self) -> str:
        """none, normalisation (F = -N I, N != 1) or gradient (anything else)."""
        if self.first_order:
            return "none"
        n = Fraction(self.normalisation.mid)
        scaled = all(within(e, -n if c[0] == c[1] else Fraction(0)) or _close(e, -n if c[0] == c[1] else Fraction(0),
                                                                                 self.normalisation)
                     for c, e in self.first.items())
        return "normalisation" if scaled else "gradient"


def _close(e: Estimate, target: Fraction, n: Estimate) -> bool:
    """Within both bounds: F's and N's (the target -N carries N's error)."""
    slack = 1 if e.rigorous and n.rigorous else 10
    return abs(Fraction(e.mid) - target) <= slack * (Fraction(e.radius) + Fraction(n.radius))


def verdict(point: Point, components: tuple[str, ...] | str = AXES) -> Verdict:
    """N, int grad W and F^kl over ``components`` at ``point``, each computed once (Point's memo).

    Under the reciprocal Jacobian only the diagonal F^kk exist (its 'gradient' is no vector
    field): the verdict is then made on those, and the zeroth order is not applicable."""
    diagonal_only = not point.setting.convention.is_vector_field
    zeroth = {} if diagonal_only else {a: point.gradient_integral(AXIS_INDEX[a]) for a in components}
    pairs = [(a, b) for a in components for b in components if a == b or not diagonal_only]
    # F^kl = int x^k dW/dx^l, component "kl": Point.first takes (gradient axis, position axis).
    return Verdict(point.normalisation(), zeroth, {a + b: point.first(AXIS_INDEX[b], AXIS_INDEX[a]) for a, b in pairs})


def summary_row(v: Verdict) -> dict[str, str]:
    """The verdict in words (the writers render the values)."""
    def yes(flag: bool | None) -> str:
        return "n/a" if flag is None else "yes" if flag else "no"

    return {"normalised": yes(v.normalised), "zeroth_order": yes(v.zeroth_order), "first_order": yes(v.first_order),
            "defect": v.defect}


__all__ = ["NotCertified", "Unsupported", "Verdict", "summary_row", "verdict"]
