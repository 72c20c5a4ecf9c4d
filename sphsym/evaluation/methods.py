"""The registry of numeric methods: each entry says what it needs, whether it is rigorous, and how to run it.

A method takes a :class:`~sphsym.symbolic.store.Derivation`, an exact omega and a
number of digits and returns an :class:`~sphsym.evaluation.estimate.Estimate`.
Adding a method is one entry in :data:`METHODS`; ``value``, the command line's
``--method`` choices and the benchmark read this table.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from fractions import Fraction

from sphsym.errors import InputError, NotCertified, Unsupported
from sphsym.evaluation.closed import closed_form_arb, closed_form_mpmath
from sphsym.evaluation.estimate import Estimate
from sphsym.evaluation.quadrature import quad_arb, quad_mpmath
from sphsym.evaluation.verify import disagreement_of_derivation  # noqa: F401 - registers the cache check
from sphsym.model.symbols import omega as _omega
from sphsym.symbolic.store import Derivation, discard, from_disk, trusted

#: What a method needs from the derivation.
NEEDS = ("closed form", "integrand")


@dataclass(frozen=True)
class Method:
    """A way to evaluate a derived integral.

    ``rigorous`` methods return enclosures; the others return an estimate of their
    own error (labelled as such), not a bound.
    """

    name: str
    description: str
    rigorous: bool
    needs: str
    run: Callable[[Derivation, Fraction, int], Estimate]

    def applies(self, d: Derivation) -> bool:
        return self.needs == "integrand" or d.closed_form is not None

    def __call__(self, d: Derivation, omega: Fraction, digits: int) -> Estimate:
        if not self.applies(d):
            raise Unsupported(f"method {self.name} needs a closed form, and under {d.convention.name} there is none; "
                              "use quad-arb or quad-mpmath")
        return self.run(d, omega, digits)


#: Up to this many digits a value from a derivation read from disk is confirmed by acb.integral
#: at its own point and precision (0.06 s at 200 digits, 2 s at 1000); beyond, the derivation is
#: made again (about 0.7 s for the paper's integrals) and the value taken from that.
QUAD_CHECK_DIGITS = 300
#: Digits beyond the value's that the confirming integral is asked for (its ball is then far
#: inside a right value's ball).
CHECK_GUARD_DIGITS = 10


def contains(outer: Estimate, inner: Estimate) -> bool:
    """Whether ``inner``'s interval lies in ``outer``'s (exact Fractions)."""
    return (outer.mid - outer.radius <= inner.mid - inner.radius
            and inner.mid + inner.radius <= outer.mid + outer.radius)


def disjoint(a: Estimate, b: Estimate) -> bool:
    """Whether the two intervals have no point in common (then at most one holds the truth)."""
    return a.mid - a.radius > b.mid + b.radius or b.mid - b.radius > a.mid + a.radius


def confirmed(run: Callable[[Derivation, Fraction, int], Estimate]) -> Callable[[Derivation, Fraction, int], Estimate]:
    """``run`` with the cache's rule: a certified value from a derivation read from disk
    (:func:`sphsym.symbolic.store.from_disk`) is given only when acb.integral of its
    integrand (which equals the one derived in this process) at the same point, asked for
    :data:`CHECK_GUARD_DIGITS` more digits, lies inside the value's ball; the truth is in the
    integral's ball, so it is then in the value's.  Otherwise, or beyond
    :data:`QUAD_CHECK_DIGITS`, the value comes from the derivation made now (a stored one
    that differs is discarded and named on stderr)."""
    def go(d: Derivation, w: Fraction, digits: int) -> Estimate:
        if not from_disk(d) or d.closed_form is None:  # no stored form: auto integrates the integrand,
            return run(d, w, digits)  # which equals the one derived now (checked when it was read)
        if digits <= QUAD_CHECK_DIGITS:
            est = run(d, w, digits)
            try:
                check = quad_arb(d.integrand, _omega, w, digits + CHECK_GUARD_DIGITS)
            except NotCertified:  # no confirming ball: the value comes from the derivation made now
                return run(trusted(d), w, digits)
            if contains(est, check):
                return est
            if disjoint(est, check):
                discard(d, f"its value at omega = {float(w):.6g} misses acb.integral's at {digits} digits")
        return run(trusted(d), w, digits)
    return go


def _auto(d: Derivation, w: Fraction, digits: int) -> Estimate:
    if d.closed_form is not None:
        return closed_form_arb(d.closed_form, w, digits, elementary=d.elementary)
    return quad_arb(d.integrand, _omega, w, digits)


_ENTRIES = (
    Method("auto", "certified: the arb closed form (A + B L(s) where it exists), else acb.integral", True,
           "integrand", confirmed(_auto)),
    Method("closed-arb", "closed form in arb, A + B L(s) where it exists", True, "closed form",
           confirmed(lambda d, w, n: closed_form_arb(d.closed_form, w, n, elementary=d.elementary))),
    Method("closed-arb-2f1", "closed form in arb, always the 2F1 sum", True, "closed form",
           confirmed(lambda d, w, n: closed_form_arb(d.closed_form, w, n))),
    Method("closed-mpmath", "closed form in mpmath, A + B L(s) where it exists", False, "closed form",
           lambda d, w, n: closed_form_mpmath(trusted(d).closed_form, w, n, elementary=trusted(d).elementary)),
    Method("closed-mpmath-2f1", "closed form in mpmath, always the 2F1 sum", False, "closed form",
           lambda d, w, n: closed_form_mpmath(trusted(d).closed_form, w, n)),
    Method("quad-arb", "acb.integral of the u-integrand", True, "integrand",
           lambda d, w, n: quad_arb(d.integrand, _omega, w, n)),
    Method("quad-mpmath", "mpmath tanh-sinh of the u-integrand on fitted panels", False, "integrand",
           lambda d, w, n: quad_mpmath(d.integrand, _omega, w, n)),
    Method("quad-mpmath-gl", "mpmath Gauss-Legendre of the u-integrand on fitted panels", False, "integrand",
           lambda d, w, n: quad_mpmath(d.integrand, _omega, w, n, method="gauss-legendre")),
)
METHODS: dict[str, Method] = {m.name: m for m in _ENTRIES}


def method(name: str) -> Method:
    try:
        return METHODS[name]
    except KeyError:
        raise InputError(f"unknown method {name!r}; accepted: {', '.join(METHODS)}") from None


__all__ = ["CHECK_GUARD_DIGITS", "METHODS", "QUAD_CHECK_DIGITS", "Method", "confirmed", "contains", "disjoint", "method"]
