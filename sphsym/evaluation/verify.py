"""The independent check of a derivation read back from the disk cache (registered with
:func:`sphsym.symbolic.store.set_verifier` on import: the derivation stage cannot evaluate)."""

from __future__ import annotations

from collections.abc import Callable
from fractions import Fraction

import sympy as sp

from sphsym.evaluation.closed import compiled
from sphsym.evaluation.program import ProgramError, build_integrand, disagreement
from sphsym.model.symbols import omega, u
from sphsym.symbolic.closedform import ClosedForm, ElementaryForm
from sphsym.symbolic.serial import Unencodable, encode
from sphsym.symbolic.store import set_verifier


def disagreement_of_derivation(value: object, *, paper: bool, unit: bool) -> str | None:
    """None when a stored (integrand, closed form, elementary form) agrees with acb.integral
    of the integrand (:func:`sphsym.evaluation.program.disagreement`), else why not.

    The hypergeometric reduction is what the cache saves (seconds of SymPy) and what the
    integration does not share.  For the paper's ellipsoid (``paper``) and k = l (``unit``)
    omega = 1 is the sphere, where the integral is exactly -1 under every convention and
    normalised profile (int x^k dw/dx^k d^3x = -int w d^3x), which also checks the stored
    integrand there; that integrand is even in u, so [0, 1] is integrated and doubled.
    A value of the wrong shape is a miss.
    """
    if not (isinstance(value, tuple) and len(value) == 3 and isinstance(value[0], sp.Expr)
            and isinstance(value[1], ClosedForm | None) and isinstance(value[2], ElementaryForm | None)
            and (value[1] is not None or value[2] is None)):
        raise LookupError("not a derivation")
    integrand, cf, ef = value
    if not integrand.free_symbols <= {u, omega} or any(f.param != omega for f in (cf, ef) if f is not None):
        raise LookupError("an integrand or form in other symbols")
    forms = []
    if cf is not None:
        forms.append((compiled(cf.expr, (cf.param,), "arb"), True))
    if ef is not None:  # a form with a pole is not evaluated at omega = 1 (A and B cancel there)
        forms.append((compiled(ef.expr, (ef.param,), "arb"), not ef.pole))
    return disagreement(forms, _integrand_program(integrand),
                        exact_at_one=Fraction(-1) if paper and unit else None, even=paper and unit)


def _integrand_program(integrand: sp.Expr) -> Callable:
    """The integrand for acb.integral: the plain-data program the command line's path also
    integrates (u-free parts evaluated once per omega: 5-10x faster than the backends'
    compiled expression), else, for what that program does not know, the compiled expression."""
    try:
        return build_integrand(encode(integrand)["sympy"], u.name, omega.name)
    except (Unencodable, ProgramError):
        f = compiled(integrand, (u, omega), "acb")
        return lambda w: lambda x, analytic: f(x, w, analytic=analytic)


set_verifier(disagreement_of_derivation)

__all__ = ["disagreement_of_derivation"]
