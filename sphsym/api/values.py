"""``value`` (one certified decimal) and ``values`` (double precision over an array).

Options are parsed once, checked against the quantity's registry entry (an option
that does not apply is an error naming what does), and handed to the quantity's
evaluator as a :class:`~sphsym.api.quantities.Request`.
"""

from __future__ import annotations

import numpy as np

from sphsym.api import fast
from sphsym.api.fast import DEFAULT_CONVENTION, DEFAULT_GAMMA
from sphsym.api.quantities import QUANTITIES, Quantity, Request, integral, quantity
from sphsym.api.result import Result, result_of
from sphsym.errors import InputError, Unsupported
from sphsym.evaluation.double import closed_form_double
from sphsym.evaluation.estimate import Estimate
from sphsym.evaluation.methods import method as lookup_method
from sphsym.model import inputs
from sphsym.model.conventions import Convention, parse


def _convention(q: Quantity, convention: str | Convention | None) -> Convention | None:
    if not q.uses_convention:
        if convention is not None:
            raise Unsupported(f"{q.name} takes no convention (its reading is part of its name); "
                              f"drop the convention or pick another eq32.* reading")
        return None
    return parse(DEFAULT_CONVENTION if convention is None else convention)


def request(name: str, omega: object = None, *, gamma: object = None, digits: object = 30,
            convention: str | Convention | None = None, method: str | None = None) -> tuple[Quantity, Request]:
    """Parse and check every option of :func:`value` against the quantity's registry entry."""
    q = quantity(name)
    if q.needs_omega and omega is None:
        raise InputError(f"{q.name} needs omega; give omega > 0 (--omega W)")
    if not q.needs_omega and omega is not None:
        raise Unsupported(f"{q.name} takes no omega (it does not depend on it); drop omega")
    if gamma is not None and not q.uses_gamma:
        raise Unsupported(f"{q.name} does not depend on gamma; drop gamma (quantities that take it: "
                          f"{', '.join(n for n, e in QUANTITIES.items() if e.uses_gamma)})")
    name_of_method = "auto" if method is None else method
    if not isinstance(name_of_method, str):
        raise InputError(f"method must be a name (str), not {type(name_of_method).__name__}")
    lookup_method(name_of_method)  # unknown anywhere: InputError listing every method
    if name_of_method not in q.methods:
        raise Unsupported(f"method {name_of_method} does not apply to {q.name}; accepted: {', '.join(q.methods)}")
    w = inputs.positive(omega, "omega") if q.needs_omega else None
    g = inputs.gamma_value(DEFAULT_GAMMA if gamma is None else gamma) if q.uses_gamma else None
    return q, Request(w, g, inputs.digits_value(digits), _convention(q, convention), name_of_method)


def value(quantity_name: str, omega: object = None, *, gamma: object = None, digits: object = 30,
          convention: str | Convention | None = None, method: str | None = None) -> Result:
    """A certified value of ``quantity_name`` at ``omega``.

    Parameters
    ----------
    quantity_name : str
        A name in :data:`sphsym.QUANTITIES`: ``dvx``, ``dvz``, ``Sxx``, ``Szz``, ``Ez``,
        ``Ezcorr`` or ``eq32.VARIANT`` (the first-order coefficient of Eq. 32 under a
        reading; it takes no omega and no convention).
    omega : str, int, float, Fraction, Decimal or mpmath.mpf
        The axis ratio; the string "0.7" is the decimal 0.7 exactly.
    gamma : same types, > 1
        Adiabatic index, for dvx and dvz only; default exactly 5/3.
    digits : int
        Significant digits to print (an absolute bound of 10**-digits at a zero).
    convention : str
        ``paper`` (default), ``consistent`` or ``JACOBIAN-NORMALISATION-GRADIENT``.
    method : str
        ``auto`` (default; certified) or, for dvx and dvz, a name in
        :data:`sphsym.evaluation.methods.METHODS`; the mpmath ones carry mpmath's
        own error estimate (``rigorous=False``), not a bound.

    Raises
    ------
    InputError
        A malformed option; the message names what is accepted.
    Unsupported
        An option that does not apply to this quantity, or a singular point.
    NotCertified
        The requested accuracy was not reached within the precision cap.

    Examples
    --------
    At omega = 1 the kernel is a sphere and dv_z/dt = -(gamma - 1) = -2/3 exactly:

    >>> value("dvz", "1", digits=12).value
    '-0.666666666667'
    """
    q, req = request(quantity_name, omega, gamma=gamma, digits=digits, convention=convention, method=method)
    est = q.evaluate(req)
    if q.axis is not None and req.method == "auto" and not fast.remembered(q.name, req.convention):
        fast.remember(q.name, req.convention, integral(q.name, req.convention))  # for the command line's next start
    return result_of(q.name, "-" if req.omega is None else inputs.text(req.omega),
                     "-" if req.gamma is None else inputs.text(req.gamma),
                     q.name[5:] if req.convention is None else req.convention.name, req.digits, est)


#: The double paths of :func:`values`.
PATHS = ("pieces", "direct")


def values(quantity_name: str, omega: object, *, gamma: object = None,
           convention: str | Convention | None = None, path: str = "pieces", extended: bool = True) -> Estimate:
    """dvx or dvz at every omega of an array, in double precision.

    ``path="pieces"`` (default): the closed form as piecewise polynomials fitted to arb
    (:mod:`sphsym.evaluation.pieces`), zeros factored out, summed in double-double and
    rounded once.  Within 1 ulp of the true value at every double 1e-100 <= omega <= 1e100
    (measured against arb over every binade, the roots, 1 +- tiny and the cancelling window;
    not a proof), so ``error`` is one ulp of each value; ``condition`` is None.  Each binade
    of omega is fitted on first use (about 10-20 ms; the first call also compiles the loop).

    ``path="direct"``: A + B L(s) in numpy; ``error`` is an a-priori rounding estimate and
    ``condition`` says how much the final sum cancels.  Entries with a condition above 2
    are recomputed in ``np.longdouble`` (``extended=False`` skips that: faster, but the
    error then grows with the condition).  Use :func:`value` for certified digits.

    Examples
    --------
    The sphere (omega = 1) gives -(gamma - 1) = -2/3 under every convention:

    >>> r = values("dvz", [1.0, 1.0])
    >>> [bool(abs(v + 2 / 3) < 1e-15) for v in r.value]
    [True, True]
    """
    q = quantity(quantity_name)
    if not q.vectorised:
        vectorised = [n for n, e in QUANTITIES.items() if e.vectorised]
        raise Unsupported(f"{q.name} has no double-precision array path; accepted: {', '.join(vectorised)}")
    if path not in PATHS:
        raise InputError(f"path = {path!r}; accepted: {', '.join(PATHS)}")
    conv = _convention(q, convention)
    g = inputs.gamma_value(DEFAULT_GAMMA if gamma is None else gamma)
    w = _omega_array(omega)
    d = integral(q.name, conv)
    if d.elementary is None:
        raise Unsupported(f"no double-precision path under {conv.name} (no A + B L form); use value()")
    if path == "pieces":
        from sphsym.evaluation.pieces import for_form

        flat = w.reshape(-1)
        out = for_form(d.closed_form, d.elementary)(flat, g - 1) if flat.size else flat.copy()
        missing = ~np.isfinite(out)
        if missing.any():  # where no fit could be made: the direct path for those entries
            out[missing] = values(quantity_name, flat[missing], gamma=gamma, convention=conv, path="direct").value
        out = out.reshape(w.shape)
        return Estimate(out, np.spacing(np.abs(out)), "piecewise fit to arb, double-double sum (<= 1 ulp, measured)",
                        False, omega=w)
    est = closed_form_double(d.elementary, w, extended=extended)
    p, den = (g - 1).numerator, (g - 1).denominator
    factor = p / den
    if p & (p - 1) == 0 and abs(p) < 2**52:  # p a power of two: value * p is exact, / den rounds once
        scaled = est.value * float(p) / float(den)
        roundings = 1
    else:  # the rounding of gamma - 1 and of the product
        scaled = est.value * factor
        roundings = 2
    error = est.error * abs(factor) + roundings * 2.0**-53 * np.abs(scaled)
    return Estimate(scaled, error, est.method, False, omega=est.omega, condition=est.condition)


def _omega_array(omega: object) -> np.ndarray:
    raw = np.asarray(omega, dtype=object) if not isinstance(omega, np.ndarray) else omega
    if raw.dtype == bool or (raw.dtype == object and any(isinstance(x, bool | np.bool_) for x in raw.reshape(-1))):
        raise InputError("omega must be an array of numbers > 0, not of bools")
    try:
        with np.errstate(over="raise"):
            w = np.asarray(omega, dtype=float)
    except (TypeError, ValueError, OverflowError, FloatingPointError):
        raise InputError("omega must be an array of finite numbers > 0 within double range") from None
    if w.size and not (np.all(np.isfinite(w)) and np.all(w > 0)):
        raise InputError("omega must be finite and > 0 everywhere; got a value outside (0, inf)")
    if w.size and (w.min() < 1e-100 or w.max() > 1e100):
        raise InputError("the double-precision path accepts 1e-100 <= omega <= 1e100; use value() beyond")
    return w


__all__ = ["request", "value", "values"]
