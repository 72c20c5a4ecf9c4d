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


#: The check of a derivation read back from the disk cache.  It needs arb evaluation, a later
#: stage, which registers it on import (:mod:`sphsym.evaluation.verify`, imported by
#: :mod:`sphsym.evaluation.methods`); until then a stored derivation is not used (a miss).
_VERIFIERS: list[Callable[..., str | None]] = []


def set_verifier(check: Callable[..., str | None]) -> None:
    """Register ``check(value, *, paper, unit) -> None | reason`` (raises LookupError: malformed)."""
    _VERIFIERS[:] = [check]


def _disagreement(value: object, *, paper: bool, unit: bool) -> str | None:
    if not _VERIFIERS:
        raise LookupError("no verifier loaded: a stored derivation is a miss")
    return _VERIFIERS[0](value, paper=paper, unit=unit)


__all__ = ["Derivation", "derive", "set_verifier"]
