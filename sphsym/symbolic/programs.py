"""The command line's stored programs: a derivation's A + B L(s) kept as plain data.

``sphsym value dvz --omega 2`` as a whole process should not wait for SymPy's reduction.
So when this process has derived (or derived again and confirmed) the paper's kernel's
dv_x, dv_y or dv_z under a convention, its elementary form and the u-integrand it came
from are kept in the disk cache under :data:`PROGRAM`; :mod:`sphsym.api.fast` reads them
back, builds them over arb, and confirms each value it gives (see there).  The write is
the cache's, made where a derivation is made (:mod:`sphsym.symbolic.store`), not a side
effect of a value.

This module imports no SymPy: the fast path reads :func:`parts` before it knows whether it
will need SymPy at all.
"""

from __future__ import annotations

from typing import Any

from sphsym.model.conventions import Convention
from sphsym.symbolic.cache import store, stored, vouch

#: The cache namespace of programs and the layout of an entry (part of its key, so an entry
#: written in another layout is a miss, never misread).
PROGRAM = "program"
LAYOUT = 2
#: The quantity of each diagonal axis (int x^k dw/dx^k: the quantities a program is kept for).
NAMES = ("dvx", "dvy", "dvz")

_KEPT: set[tuple[str, str]] = set()


def parts(name: str, conv: Convention) -> tuple:
    """The key parts of quantity ``name``'s program under ``conv``."""
    return (LAYOUT, name, conv.code)


def keep(derivation: Any) -> None:
    """Keep ``derivation`` (made or confirmed in this process; the paper's ellipsoid and profile,
    k = l) as a program, if its A + B L(s) has no pole; looked at once per process and
    quantity.  A stored entry that is not exactly this one (stale, forged) is replaced; an equal
    one is vouched for (this process derived what it holds)."""
    if derivation.k != derivation.l:
        return
    name, conv = NAMES[derivation.k], derivation.convention
    if (name, conv.code) in _KEPT:
        return
    _KEPT.add((name, conv.code))
    ef = derivation.elementary
    if ef is None or ef.pole:
        return
    from sphsym.model.symbols import u  # -X importtime); the command line's stored programs are read without it
    from sphsym.symbolic.serial import Unencodable, encode  # lazy: serial and symbols import SymPy (1.5 s,

    try:
        data = {"tree": encode(ef.expr)["sympy"], "parameter": ef.param.name, "kind": ef.basis.kind,
                "integrand": encode(derivation.integrand)["sympy"], "variable": u.name}
    except Unencodable:
        return
    if stored(PROGRAM, parts(name, conv)) != data:
        store(PROGRAM, parts(name, conv), data)
    else:
        vouch(PROGRAM, parts(name, conv))


def clear() -> None:
    """Forget which programs this process has looked at (the next derivation looks again)."""
    _KEPT.clear()


__all__ = ["LAYOUT", "NAMES", "PROGRAM", "clear", "keep", "parts"]
