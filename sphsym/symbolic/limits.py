"""Limits as omega -> 0 and omega -> oo of a derived integral, with the leading term of a divergence.

Taken by SymPy on the elementary closed form written for the side of omega = 1 the
limit is on, once per process (memory only).  Not kept in the disk cache (issue 29): a
limit is an exact answer, and no check cheaper than taking it again confirms a stored one
exactly (arb far out agrees with -4 + 10^-30 as well as with -4); it costs about 2.5 s
for dvx under the paper's convention.  The numeric check far out is in
:mod:`sphsym.api.analysis`.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import sympy as sp

from sphsym.model.symbols import omega
from sphsym.symbolic.store import Derivation


@dataclass(frozen=True)
class Limit:
    where: str  # "0" or "oo"
    value: sp.Expr  # the limit of the integral (without gamma - 1): a number or +-oo
    leading: sp.Expr | None  # leading term when divergent, in omega


@lru_cache(maxsize=32)
def limits_of(d: Derivation) -> tuple[Limit, Limit]:
    """Limits as omega -> 0 and omega -> oo of ``d``'s closed form (it must have one)."""

    out = []
    for where in (sp.Integer(0), sp.oo):
        expr = _near(d, where)
        value = sp.limit(expr, omega, where)
        leading = _leading(expr, where) if value in (sp.oo, -sp.oo) else None
        out.append(Limit("0" if where == 0 else "oo", value, leading))
    return out[0], out[1]


def _near(d: Derivation, where: sp.Expr) -> sp.Expr:
    """The closed form in elementary functions, written for the side of omega = 1 that ``where`` is on.

    With A + B L(s): L = atan(x)/x, x = sqrt(s - 1), where s > 1, and atanh(x)/x,
    x = sqrt(1 - s), where s < 1 (asinh and asin for K); SymPy takes limits of these
    far faster than of the simplified hyperexpansion, and no branch of sqrt(s - 1) is
    involved.
    """
    ef = d.elementary
    if ef is None or ef.b == 0:
        return d.closed_form.elementary() if ef is None else ef.a
    above = bool(sp.limit(ef.s, omega, where) > 1)
    return ef.a + ef.b * ef.basis.real_form(ef.s, above)


def _leading(expr: sp.Expr, where: sp.Expr) -> sp.Expr | None:
    """The first power omega**p (p in halves) or log(omega) with a finite nonzero ratio."""
    candidates = []
    for twice in range(1, 13):
        p = sp.Rational(twice, 2)
        candidates.append(omega ** (-p) if where == 0 else omega**p)
    candidates.append(sp.log(omega) if where == sp.oo else -sp.log(omega))
    for c in sorted(candidates, key=lambda c: 0 if c.has(sp.log) else 1):
        ratio = sp.limit(expr / c, omega, where)
        if ratio.is_finite and ratio != 0:
            lead = ratio * c
            rest = sp.limit(expr - lead, omega, where)
            return lead + rest if rest.is_finite else lead
    return None


__all__ = ["Limit", "limits_of"]
