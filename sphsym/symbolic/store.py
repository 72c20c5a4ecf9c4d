"""Derived integrals, computed once and kept: the one place quantity derivations meet the disk cache.

``derive(k, l, convention)`` is the u-integrand of int x^l dw/dx^k d^3x (without
gamma - 1) for the paper's ellipsoid and the Monaghan & Lattanzio profile, its
closed form and the elementary form A + B L(s) of that.  Memory first
(``lru_cache``), then disk (:mod:`sphsym.symbolic.cache`), then SymPy.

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

from sphsym.model.conventions import Convention
from sphsym.model.profile import KernelProfile, monaghan_lattanzio
from sphsym.model.shape import Shape, paper_ellipsoid
from sphsym.model.symbols import omega
from sphsym.symbolic import programs
from sphsym.symbolic.cache import cached, derived_here, discard_entry, vouch
from sphsym.symbolic.closedform import (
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
from sphsym.symbolic.integrand import Integrand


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


# 512, not 64: a session that crosses profiles x conventions x shapes (a notebook, the test suite)
# asks for a few hundred; with 64 the oldest were evicted and derived again (measured: 360 misses
# for about 250 distinct derivations in the suite's two workers).  Each holds a few SymPy trees.
@lru_cache(maxsize=512)
def derive(k: int, l: int, conv: Convention, shape: Shape | None = None,
           profile: KernelProfile | None = None) -> Derivation:
    """The derivation of int x^l dw/dx^k d^3x under ``conv`` (memory, then disk cache, then SymPy).

    One read from disk is a hint: its integrand must equal the one derived now (exactly;
    the integrand is cheap, the reduction is what the cache saves), its forms must agree
    with acb.integral of it at about 20 digits (:func:`_disagreement`), and it is marked
    (:func:`from_disk`) so every certified value it feeds is confirmed at that value's own
    point and precision (:mod:`sphsym.evaluation.methods`) or taken from :func:`trusted`.
    """
    profile = profile or monaghan_lattanzio()
    # The paper's ellipsoid is keyed by name: building it (a trigsimp, 0.27 s) only on a miss.
    # The cache key includes the engine's source, so a change to the ellipsoid is a miss too.
    key_shape = "paper-ellipsoid" if shape is None else shape.h
    built: list[bool] = []

    def build() -> tuple:
        built.append(True)
        return _build(k, l, conv, shape, profile)

    def verify(value: object) -> str | None:
        if isinstance(value, tuple) and len(value) == 3 and isinstance(value[0], sp.Expr):
            fresh = Integrand(shape or paper_ellipsoid(), conv, profile).in_u(k, l)
            if fresh != value[0] and sp.cancel(fresh - value[0]) != 0:
                return "its integrand is not the one derived now"
        return _disagreement(value, paper=shape is None, unit=k == l)

    parts = (k, l, conv.code, key_shape, profile.pieces)
    integrand, cf, ef = cached("derive", parts, build,
                               types=(Term, ClosedForm, ElementaryForm, Moment, AtanRatio, AsinhRatio), verify=verify)
    d = Derivation(k, l, conv, integrand, cf, ef)
    if not built and not derived_here("derive", parts):
        _DISK[id(d)] = (d, (k, l, conv, shape, profile), parts)
    elif _paper_kernel(shape, profile):
        programs.keep(d)  # made here: the command line's next start may read it as a program
    return d


def _paper_kernel(shape: Shape | None, profile: KernelProfile) -> bool:
    """The kernel the command line's stored programs are of: the paper's family and profile."""
    return shape is None and profile == monaghan_lattanzio()


def _build(k: int, l: int, conv: Convention, shape: Shape | None, profile: KernelProfile) -> tuple:
    integrand = Integrand(shape or paper_ellipsoid(), conv, profile).in_u(k, l)
    return (integrand, *_forms(integrand))


@lru_cache(maxsize=256)
def _forms(integrand: sp.Expr) -> tuple[ClosedForm | None, ElementaryForm | None]:
    """(closed form, A + B L(s)) of a u-integrand, once per tree and process: a function of the
    tree alone, and the registry's profiles reach one u-integrand per shape and convention."""
    try:
        cf = reduce(integrand, omega)
    except NoClosedForm:
        return None, None
    try:
        ef = elementary_form(cf)
    except NoElementaryForm:
        ef = None
    return cf, ef


#: Derivations read from the disk cache in this process and not re-derived since: by id, with
#: the object itself (so the id stays its own), how to derive it again and its cache key parts.
_DISK: dict[int, tuple[Derivation, tuple, tuple]] = {}
#: What :func:`trusted` derived again for a derivation read from disk, by the disk one's id.
_REDERIVED: dict[int, Derivation] = {}


def from_disk(d: Derivation) -> bool:
    """Whether ``d`` was read from the disk cache and is not yet confirmed by derivation."""
    entry = _DISK.get(id(d))
    return entry is not None and entry[0] is d


def trusted(d: Derivation) -> Derivation:
    """``d`` itself when this process derived it (or derived it again and found it equal), else
    the derivation computed now without the cache: what a certified value is taken from where
    no cheaper check at its own precision is made (roots, limits, tables, high digits).  A
    stored derivation that differs is discarded and named on stderr once."""
    if not from_disk(d):
        return d
    known = _REDERIVED.get(id(d))
    if known is not None:
        return known
    _, (k, l, conv, shape, profile), parts = _DISK[id(d)]
    integrand, cf, ef = _build(k, l, conv, shape, profile)
    fresh = Derivation(k, l, conv, integrand, cf, ef)
    if (fresh.integrand, fresh.closed_form, fresh.elementary) == (d.integrand, d.closed_form, d.elementary):
        del _DISK[id(d)]
        vouch("derive", parts)
        fresh = d
    else:
        discard(d, "it differs from the derivation made now")
        _REDERIVED[id(d)] = fresh
    if _paper_kernel(shape, profile):
        programs.keep(fresh)
    return fresh


def discard(d: Derivation, reason: str) -> None:
    """Remove the disk entry ``d`` was read from (it failed a check), naming it on stderr once."""
    entry = _DISK.get(id(d))
    if entry is not None and entry[0] is d:
        discard_entry("derive", entry[2], reason)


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


__all__ = ["Derivation", "derive", "discard", "from_disk", "set_verifier", "trusted"]
