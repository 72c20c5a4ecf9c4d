"""The command line's fast path for an integral quantity: a certified value without SymPy.

``sphsym value dvz --omega 2`` should take well under half a second as a whole process,
and SymPy's import alone is 0.25-0.45 s here.  When :func:`sphsym.api.values.value`
derives an integral quantity (dvx, dvz) with an elementary form A + B L(s) (no
cancelling pole), the derivation store keeps that form as a plain-data program in the cache
(:mod:`sphsym.symbolic.programs`); :func:`value` reads it back, builds it over arb
(:mod:`sphsym.evaluation.program`) and runs the same certification, scaling and
rendering as the SymPy path: the same operations in the same order, so the same ball
and the same digits (tested against the SymPy path).  Anything else -- another
quantity or method, no stored program -- returns None and the caller takes the SymPy path.

The stored program is a hint, not an authority (:mod:`sphsym.symbolic.cache`): the
entry also holds the u-integrand the form was reduced from, and before the form gives its
first value in a process it must agree with a certified ``acb.integral`` of that integrand
at omega = 1 and at two omega drawn at random (:func:`sphsym.evaluation.program.disagreement`,
about 10 ms): a first filter at about 20 digits.  Then each value is confirmed at its own
omega and precision (:func:`_confirmed`): ``acb.integral`` of the u-integrand *derived in
this process by SymPy* (a writer of the cache could change the entry's integrand with its
form) at 10 more digits must lie inside the value's ball.  That costs SymPy's import and
the integrand's derivation (about 1 s) -- the price of the cache being no authority --
and saves the reduction.  Beyond :data:`QUAD_CHECK_DIGITS`, or when the balls only
overlap, the SymPy path answers; a program whose ball misses the integral's is discarded
with one line on stderr.  An entry this process wrote or found equal to its own
derivation (:func:`sphsym.symbolic.cache.derived_here`) is used at every precision.
"""

from __future__ import annotations

from fractions import Fraction
from typing import Any

from flint import ctx

from sphsym.api.result import Result, result_of
from sphsym.evaluation.estimate import to_arb
from sphsym.evaluation.precision import GUARD_DIGITS, certified_form
from sphsym.evaluation.program import Node, ProgramError, build, build_integrand, disagreement
from sphsym.model import inputs
from sphsym.model.conventions import Convention, parse
from sphsym.model.setting import DEFAULT_CONVENTION, DEFAULT_GAMMA
from sphsym.symbolic.cache import derived_here, discard_entry, stored
from sphsym.symbolic.programs import LAYOUT, PROGRAM, parts

#: The confirming integral (:func:`_confirmed`): up to these digits, and with these more (the
#: values of :mod:`sphsym.evaluation.methods`, repeated here so this module needs no SymPy to load).
QUAD_CHECK_DIGITS = 300
CHECK_GUARD_DIGITS = 10

#: The u-integrand's integral at omega = 1 (the sphere) under every convention, without gamma - 1.
AT_ONE = Fraction(-1)

#: Programs checked in this process: (form, kind) by (quantity, convention code).
_PROGRAMS: dict[tuple[str, str], tuple[Node, str]] = {}
_parts = parts


def _decoded(entry: Any) -> tuple[Node, str, Any]:
    """(form, kind, integrand) of a stored entry; LookupError when it is malformed (a miss)."""
    try:
        if not isinstance(entry, dict):
            raise ProgramError("not a program entry")
        return (build(entry["tree"], entry["parameter"]), str(entry["kind"]),
                build_integrand(entry["integrand"], entry["variable"], entry["parameter"]))
    except (ProgramError, KeyError, TypeError, ValueError, IndexError, RecursionError):
        raise LookupError from None


def _program(name: str, conv: Convention) -> tuple[Node, str] | None:
    """The stored program of this quantity, checked once per process; None when there is
    none or it failed its check (discarded and warned about by the cache)."""
    known = _PROGRAMS.get((name, conv.code))
    if known is not None:
        return known

    def verify(entry: Any) -> str | None:
        f, _, integrand = _decoded(entry)
        return disagreement([(f, True)], integrand, exact_at_one=AT_ONE, even=True)  # the paper's ellipsoid

    entry = stored(PROGRAM, _parts(name, conv), verify=verify)
    if entry is None:
        return None
    try:
        f, kind, _ = _decoded(entry)
    except LookupError:
        return None
    _PROGRAMS[(name, conv.code)] = (f, kind)
    return f, kind


def value(name: str, omega: object, *, gamma: object = None, digits: object = 30,
          convention: str | Convention | None = None, method: str | None = None) -> Result | None:
    """The Result :func:`sphsym.api.values.value` gives, from a stored program; None when there is none."""
    if method not in (None, "auto") or not isinstance(name, str) or omega is None:
        return None
    conv = parse(DEFAULT_CONVENTION if convention is None else convention)
    program = _program(name, conv)
    if program is None:
        return None
    f, kind = program
    w = inputs.positive(omega, "omega")
    g = inputs.gamma_value(DEFAULT_GAMMA if gamma is None else gamma)
    d = inputs.digits_value(digits)
    x = Fraction(w)

    def at(prec: int) -> Any:
        with ctx.workprec(prec):
            return f(to_arb(x))

    here = derived_here(PROGRAM, _parts(name, conv))
    if not here and d + GUARD_DIGITS > QUAD_CHECK_DIGITS:
        return None  # no confirming integral at this precision here: the SymPy path derives it again
    est = certified_form(at, kind, w, d + GUARD_DIGITS)
    if not here:
        verdict = _confirmed(name, conv, est, x, d + GUARD_DIGITS)
        if verdict == "apart":
            discard_entry(PROGRAM, _parts(name, conv), f"its value at omega = {float(x):.6g} misses acb.integral's "
                          f"at {d + GUARD_DIGITS} digits")
            _PROGRAMS.pop((name, conv.code), None)
        if verdict != "inside":
            return None  # not confirmed (an exact value, a ball next to the integral's): the SymPy path
    from sphsym.model.setting import make_setting  # a Result carries its setting (the paper's kernel)

    return result_of(name, inputs.text(w), inputs.text(g), conv.name, d, est.scaled(g - 1),
                     setting=make_setting(convention=conv, gamma=g))


def _confirmed(name: str, conv: Convention, est: Any, omega: Fraction, digits: int) -> str:
    """"inside" when acb.integral of the u-integrand derived in this process (SymPy: the stored
    program carries its own integrand, which a writer of the cache could change with the form),
    at ``omega`` and :data:`CHECK_GUARD_DIGITS` more digits, lies inside ``est`` (then the truth
    is in ``est``), "apart" when the two balls are disjoint (the entry is wrong), else
    "unknown".  This is the check at the precision of the answer the cache's rule asks for."""
    from sphsym.errors import NotCertified
    from sphsym.evaluation.methods import contains, disjoint
    from sphsym.evaluation.quadrature import quad_arb
    from sphsym.model.profile import monaghan_lattanzio
    from sphsym.model.shape import paper_ellipsoid
    from sphsym.model.symbols import omega as omega_symbol
    from sphsym.symbolic.integrand import Integrand, axis_index

    if name not in ("dvx", "dvy", "dvz"):  # the quantities a program is stored for: int x^k dw/dx^k
        return "unknown"
    axis = (axis_index(name[2]),) * 2
    integrand = _integrand(axis, conv, Integrand, paper_ellipsoid, monaghan_lattanzio)
    try:
        check = quad_arb(integrand, omega_symbol, omega, digits + CHECK_GUARD_DIGITS)
    except NotCertified:
        return "unknown"
    if contains(est, check):
        return "inside"
    return "apart" if disjoint(est, check) else "unknown"


_INTEGRANDS: dict[tuple, Any] = {}


def _integrand(axis: tuple[int, int], conv: Convention, integrand: Any, shape: Any, profile: Any) -> Any:
    """The u-integrand of ``axis`` under ``conv`` for the paper's kernel, derived now (once per process)."""
    known = _INTEGRANDS.get((axis, conv.code))
    if known is None:
        known = _INTEGRANDS[(axis, conv.code)] = integrand(shape(), conv, profile()).in_u(*axis)
    return known


__all__ = ["AT_ONE", "DEFAULT_CONVENTION", "DEFAULT_GAMMA", "GUARD_DIGITS", "LAYOUT", "PROGRAM", "value"]
