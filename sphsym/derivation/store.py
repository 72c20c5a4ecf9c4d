"""Derived integrals, computed once and kept: the one place quantity derivations meet the disk cache.

``derive(k, l, convention)`` is the u-integrand of int x^l dw/dx^k d^3x (without
gamma - 1) for the paper's ellipsoid and the Monaghan & Lattanzio profile, its
closed form and the elementary form A + B L(s) of that.  Memory first
(``lru_cache``), then disk (:mod:`sphsym.derivation.cache`), then SymPy.

A derivation read from disk is a hint: before it is used in a process, its closed form
and its A + B L(s) must agree with a certified acb.integral of its integrand at omega = 1
and at two omega drawn at random (:func:`_disagreement`); one that does not is
discarded, warned about once and derived again.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import lru_cache

import sympy as sp

from sphsym.derivation.cache import cached
from sphsym.derivation.closedform import (
    AsinhRatio,
    AtanRatio,
    ClosedForm,
    ElementaryForm,
    Moment,
    NoClosedForm,
    NoElementaryForm,
    Term,
    elementary_form,
    reduce,
)
from sphsym.derivation.integrand import Integrand
from sphsym.model.conventions import Convention
from sphsym.model.profile import KernelProfile, monaghan_lattanzio
from sphsym.model.shape import Shape, paper_ellipsoid
from sphsym.model.symbols import omega


@dataclass(frozen=True)
class Derivation:
    """The u-integrand (without gamma - 1), its closed form and the form A + B L(s) of it.

    ``closed_form`` is None where the integrand has no hypergeometric reduction;
    ``elementary`` is None where the reduction has no single elementary basis.
    """

    k: int
    l: int
    convention: Convention
    integrand: sp.Expr
    closed_form: ClosedForm | None
    elementary: ElementaryForm | None = None


@lru_cache(maxsize=64)
def derive(k: int, l: int, conv: Convention, shape: Shape | None = None,
           profile: KernelProfile | None = None) -> Derivation:
    """The derivation of int x^l dw/dx^k d^3x under ``conv`` (memory, then disk cache, then SymPy)."""
    profile = profile or monaghan_lattanzio()
    # The paper's ellipsoid is keyed by name: building it (a trigsimp, 0.27 s) only on a miss.
    # The cache key includes the engine's source, so a change to the ellipsoid is a miss too.
    key_shape = "paper-ellipsoid" if shape is None else shape.h

    def build() -> tuple:
        integrand = Integrand(shape or paper_ellipsoid(), conv, profile).in_u(k, l)
        try:
            cf = reduce(integrand, omega)
        except NoClosedForm:
            return integrand, None, None
        try:
            ef = elementary_form(cf)
        except NoElementaryForm:
            ef = None
        return integrand, cf, ef

    integrand, cf, ef = cached("derive", (k, l, conv.code, key_shape, profile.pieces), build,
                               types=(Term, ClosedForm, ElementaryForm, Moment, AtanRatio, AsinhRatio),
                               verify=lambda v: _disagreement(v, paper=shape is None, unit=k == l))
    return Derivation(k, l, conv, integrand, cf, ef)


def _disagreement(value: object, *, paper: bool, unit: bool) -> str | None:
    """None when a stored (integrand, closed form, elementary form) agrees with acb.integral
    of the integrand (:func:`sphsym.evaluation.program.disagreement`), else why not.

    The hypergeometric reduction is what the cache saves (seconds of SymPy) and what the
    integration does not share.  For the paper's ellipsoid (``paper``) and k = l (``unit``)
    omega = 1 is the sphere, where the integral is exactly -1 under every convention and
    normalised profile (int x^k dw/dx^k d^3x = -int w d^3x), which also checks the stored
    integrand there; that integrand is even in u, so [0, 1] is integrated and doubled.
    A value of the wrong shape is a miss.
    """
    from fractions import Fraction

    from sphsym.evaluation.closed import compiled
    from sphsym.evaluation.program import disagreement
    from sphsym.model.symbols import u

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
    from sphsym.derivation.serial import Unencodable, encode
    from sphsym.evaluation.closed import compiled
    from sphsym.evaluation.program import ProgramError, build_integrand
    from sphsym.model.symbols import u

    try:
        return build_integrand(encode(integrand)["sympy"], u.name, omega.name)
    except (Unencodable, ProgramError):
        f = compiled(integrand, (u, omega), "acb")
        return lambda w: lambda x, analytic: f(x, w, analytic=analytic)


__all__ = ["Derivation", "derive"]
