"""``value`` (one certified decimal) and ``values`` (double precision over an array).

Options are parsed once, checked against the quantity's registry entry (an option
that does not apply is an error naming what does), and handed to the quantity's
evaluator as a :class:`~sphsym.api.quantities.Request`.
"""

from __future__ import annotations

from dataclasses import replace
from fractions import Fraction
from functools import lru_cache
from typing import NamedTuple

import numpy as np

from sphsym.api import fast, lean
from sphsym.api.quantities import QUANTITIES, Quantity, Request, integral, quantity
from sphsym.api.result import Result, lean_result, result_of, result_template
from sphsym.api.results import Results
from sphsym.errors import InputError, SphsymError, Unsupported
from sphsym.evaluation.double import closed_form_double
from sphsym.evaluation.estimate import Estimate, rounds_uniquely, unique_parts
from sphsym.evaluation.methods import method as lookup_method
from sphsym.model import inputs
from sphsym.model.conventions import Convention, parse
from sphsym.model.profile import monaghan_lattanzio as default_profile
from sphsym.model.setting import DEFAULT_CONVENTION, DEFAULT_GAMMA, Setting, make_setting, profile_of, shape_of
from sphsym.symbolic.store import Derivation


def _convention(q: Quantity, convention: str | Convention | None) -> Convention | None:
    if not q.uses_convention:
        if convention is not None:
            raise Unsupported(f"{q.name} takes no convention (its reading is part of its name); "
                              f"drop the convention or pick another eq32.* reading")
        return None
    return parse(DEFAULT_CONVENTION if convention is None else convention)


def setting_for(q: Quantity, *, setting: Setting | None = None, profile: object = None, shape: object = None,
                convention: str | Convention | None = None, gamma: object = None) -> Setting:
    """The Setting of one request: ``setting`` with any of profile, shape, convention, gamma replacing its parts."""
    if gamma is not None and not q.uses_gamma:
        raise Unsupported(f"{q.name} does not depend on gamma; drop gamma (quantities that take it: "
                          f"{', '.join(n for n, e in QUANTITIES.items() if e.uses_gamma)})")
    conv = _convention(q, convention)
    if setting is None:
        return make_setting(profile=profile, shape=shape, convention=conv, gamma=gamma)
    if not isinstance(setting, Setting):
        raise InputError(f"setting must be a sphsym Setting (sphsym.make_setting), not {type(setting).__name__}")
    return replace(setting,
                   profile=setting.profile if profile is None else profile_of(profile),
                   shape=setting.shape if shape is None else shape_of(shape),
                   convention=setting.convention if conv is None or convention is None else conv,
                   gamma=setting.gamma if gamma is None else inputs.gamma_value(gamma))


def request(name: str, omega: object = None, *, gamma: object = None, digits: object = 30,
            convention: str | Convention | None = None, method: str | None = None, profile: object = None,
            shape: object = None, setting: Setting | None = None,
            parameters: dict | None = None) -> tuple[Quantity, Request]:
    """Parse and check every option of :func:`value` against the quantity's registry entry."""
    q = quantity(name)
    s = setting_for(q, setting=setting, profile=profile, shape=shape, convention=convention, gamma=gamma)
    wanted = s.parameters if q.needs_omega else ()
    if "omega" in wanted and omega is None:
        raise InputError(f"{q.name} needs omega; give omega > 0 (--omega W)")
    if omega is not None and "omega" not in wanted:
        why = ("it does not depend on it" if not q.needs_omega else f"shape {s.shape_name} has no parameter omega")
        raise Unsupported(f"{q.name} takes no omega ({why}); drop omega")
    given = dict(parameters or {})
    unknown = set(given) - set(wanted) - {"omega"}
    if unknown:
        raise InputError(f"unknown shape parameters {', '.join(sorted(unknown))}; shape {s.shape_name} takes "
                         f"{', '.join(wanted) or 'none'}")
    point = {k: inputs.exact(v, k) for k, v in given.items()}
    if "omega" in wanted:
        point["omega"] = inputs.positive(omega, "omega")
    missing = set(wanted) - set(point)
    if missing:
        raise InputError(f"shape {s.shape_name} needs {', '.join(sorted(missing))} (parameters={{...}})")
    name_of_method = "auto" if method is None else method
    if not isinstance(name_of_method, str):
        raise InputError(f"method must be a name (str), not {type(name_of_method).__name__}")
    lookup_method(name_of_method)  # unknown anywhere: InputError listing every method
    if name_of_method not in q.methods:
        raise Unsupported(f"method {name_of_method} does not apply to {q.name}; accepted: {', '.join(q.methods)}")
    return q, Request(s, tuple(sorted(point.items())), inputs.digits_value(digits), name_of_method)


class Prepared(NamedTuple):
    """One parsed call of :func:`value`: the request and what every evaluation of it reuses."""

    quantity: Quantity
    request: Request
    plan: lean.Plan | None  # the lean path's plan, None where the general path runs
    labels: tuple[str, str, str]  # omega, gamma and convention as the Result prints them
    first: bool  # the paper's kernel, not yet asked in this process: a stored program may answer
    omega: Fraction | None  # the request's omega (read on every call)
    template: dict  # the fields every lean Result of this request shares (result.lean_result)


def prepare(q: Quantity, req: Request) -> Prepared:
    labels = ("-" if req.omega is None else inputs.text(req.omega), "-" if not q.uses_gamma else inputs.text(req.gamma),
              q.name[5:] if not q.uses_convention else req.convention.name)
    first = (q.axis is not None and q.axis[0] == q.axis[1] and req.method == "auto"
             and (q.name, req.convention.code) not in _ASKED and req.setting.family == "paper-ellipsoid"
             and req.setting.profile == default_profile())
    # The lean plan derives (SymPy); a first value of the paper's kernel asks the stored program
    # first (fast.value), so the plan is made only if that does not answer (_first_value).
    plan = None if first else lean.plan(q.name, q.axis, req.setting, req.method)
    return Prepared(q, req, plan, labels, first, req.omega,
                    result_template(q.name, labels[1], labels[2], req.digits, req.setting))


#: (quantity, convention code) of the paper's kernel whose first value this process has asked.
_ASKED: set[tuple[str, str]] = set()


def _first_value(q: Quantity, req: Request, omega: Fraction) -> Result | None:
    """The process's first value of this quantity of the paper's kernel from its stored program
    (:mod:`sphsym.api.fast`: no SymPy reduction; each value confirmed at its own point and
    precision), or None; either way, later calls take the derivation's plan (the parsed calls
    are forgotten, so they are parsed again with it)."""
    _ASKED.add((q.name, req.convention.code))
    _PREPARED.clear()
    _template.cache_clear()
    return fast.value(q.name, omega, gamma=req.setting.gamma, digits=req.digits, convention=req.convention)


class Options(NamedTuple):
    """The options of one :func:`value` call but omega and the shape's parameters, by name: what a
    parsed call is remembered by (they hash; 1, 1.0 and True hash alike but are not accepted
    alike, so the numeric options' types are part of the key)."""

    name: object
    gamma: object
    digits: object
    convention: object
    method: object
    profile: object
    shape: object
    setting: object

    def types(self) -> tuple[type, ...]:
        return tuple(type(x) for x in self)

    def parse(self, omega: object, parameters: dict | None = None) -> Prepared:
        """:func:`request` and :func:`prepare` of these options at ``omega``."""
        return prepare(*request(self.name, omega, gamma=self.gamma, digits=self.digits,  # type: ignore[arg-type]
                                convention=self.convention, method=self.method,  # type: ignore[arg-type]
                                profile=self.profile, shape=self.shape, setting=self.setting,  # type: ignore[arg-type]
                                parameters=parameters))


@lru_cache(maxsize=256)
def _template(options: Options, types: tuple[type, ...]) -> Prepared | None:
    """The parsed options but omega (parsed at omega = 1), for a quantity whose only point
    parameter is omega; None otherwise.  Errors come in :func:`request`'s order: the
    setting's before omega's."""
    prepared = options.parse(1)
    return prepared if tuple(k for k, _ in prepared.request.point) == ("omega",) else None


def _with_omega(t: Prepared, omega: object) -> Prepared:
    """The template at the caller's omega: the one option parsed per call."""
    if omega is None:
        raise InputError(f"{t.quantity.name} needs omega; give omega > 0 (--omega W)")
    w = inputs.positive(omega, "omega")
    r = t.request
    return Prepared(t.quantity, Request(r.setting, (("omega", w),), r.digits, r.method), t.plan,
                    (inputs.text(w), *t.labels[1:]), t.first, w, t.template)


def _parse(options: Options, omega: object) -> Prepared:
    try:
        t = _template(options, options.types())
    except SphsymError:
        t = None  # the full parse below raises the error the options deserve
    if t is not None:
        return _with_omega(t, omega)
    return options.parse(omega)


#: Prepared calls by their options, omega and the types of each; bounded, cleared when full.
_PREPARED: dict[tuple, Prepared] = {}


def clear() -> None:
    """Forget every parsed call and every lean plan (a test that swaps derivations, or a
    profile's pieces, calls this; the next call parses and plans again)."""
    _PREPARED.clear()
    _template.cache_clear()
    _ASKED.clear()
    lean.clear()


def _request(name: object, omega: object, gamma: object, digits: object, convention: object, method: object,
             profile: object, shape: object, setting: object, parameters: dict | None) -> Prepared:
    """:func:`request` and :func:`prepare`, remembered for options that hash (a repeated call
    parses nothing); an unhashable option (a dict of parameters, a list) is parsed each time."""
    if parameters is None:
        # The options, omega and all their types (Options.types), as one flat tuple: the hot path of a
        # repeated call builds nothing else.
        key = (name, gamma, digits, convention, method, profile, shape, setting, omega, type(omega), type(name),
               type(gamma), type(digits), type(convention), type(method), type(profile), type(shape), type(setting))
        try:
            return _PREPARED[key]
        except KeyError:
            if len(_PREPARED) >= 4096:
                _PREPARED.clear()
            options = Options(name, gamma, digits, convention, method, profile, shape, setting)
            _PREPARED[key] = prepared = _parse(options, omega)
            return prepared
        except TypeError:
            pass
    options = Options(name, gamma, digits, convention, method, profile, shape, setting)
    return options.parse(omega, parameters)


#: Extra guard digits tried, in turn, when the ball straddles a rounding boundary of the printed digits.
ROUNDING_GUARDS = (0, 8, 24)


def value(quantity_name: str, omega: object = None, *, gamma: object = None, digits: object = 30,
          convention: str | Convention | None = None, method: str | None = None, profile: object = None,
          shape: object = None, setting: Setting | None = None, parameters: dict | None = None) -> Result:
    """A certified value of ``quantity_name`` at ``omega``, correctly rounded.

    Parameters
    ----------
    quantity_name : str
        A name in :data:`sphsym.QUANTITIES`: ``dvx``, ``dvy``, ``dvz``, ``Sxx``, ``Syy``,
        ``Szz``, ``Ez``, ``Ezcorr`` or ``eq32.VARIANT`` (the first-order coefficient of
        Eq. 32 under a reading; it takes no omega and no convention).
    omega : str, int, float, Fraction, Decimal or mpmath.mpf
        The axis ratio of the paper's family; the string "0.7" is the decimal 0.7 exactly, a
        float (Python's or numpy's) its exact binary value (0.7 is
        0.6999999999999999555910790149937383830547332763671875), as on :func:`values`'s
        double path, so a float gives the same number on every path.
    gamma : same types, > 1
        Adiabatic index, for dvx, dvy and dvz only; default exactly 5/3 (a float, as omega:
        its binary value).
    digits : int
        Significant digits to print (an absolute bound of 10**-digits at a zero).
    convention : str or Convention
        ``paper`` (default), ``consistent`` or ``JACOBIAN-NORMALISATION-GRADIENT``.
    method : str
        ``auto`` (default; certified) or, for dvx and dvz, a name in
        :data:`sphsym.evaluation.methods.METHODS`; the mpmath ones carry mpmath's
        own error estimate (``rigorous=False``), not a bound.
    profile : str or KernelProfile
        The radial profile (default ``monaghan-lattanzio``; see :data:`sphsym.PROFILES`).
    shape : str or Shape
        ``paper-ellipsoid`` (default, the family in omega) or a Shape.
    setting : Setting
        All of the above at once (:func:`sphsym.make_setting`); the keywords replace its parts.
    parameters : dict
        Values of a Shape's own parameters, other than omega.

    Raises
    ------
    InputError
        A malformed option; the message names what is accepted.
    Unsupported
        An option that does not apply to this quantity, or a singular point.
    NotCertified
        The requested accuracy was not reached within the precision cap.

    Notes
    -----
    The printed value is the correctly rounded decimal of the true value whenever the
    whole enclosure rounds to one decimal; the evaluation is repeated with more guard
    digits (:data:`ROUNDING_GUARDS`) when the ball straddles a rounding boundary, and
    only if it still does is the midpoint printed with a bound (``error_bound``).

    Examples
    --------
    At omega = 1 the kernel is a sphere and dv_z/dt = -(gamma - 1) = -2/3 exactly:

    >>> value("dvz", "1", digits=12).value
    '-0.666666666667'

    The result does not depend on the profile (Eq. 11's radial factor is -3/(4 pi) for
    every normalised profile):

    >>> value("dvx", "2", digits=12, profile="wendland-c2").value
    '-2.21231127511'
    """
    q, req, p, labels, first, w, template = _request(quantity_name, omega, gamma, digits, convention, method, profile,
                                                     shape, setting, parameters)
    if first:  # one route, three plans: the stored program, the lean plan, the general engine
        answer = _first_value(q, req, w)
        if answer is not None:
            return answer
        p = lean.plan(q.name, q.axis, req.setting, req.method)
    est: Estimate | lean.Ball | None = None
    if p is not None:  # the lean path; None from it (a ball too wide) hands the request to the general one
        printed = req.digits
        for guard in ROUNDING_GUARDS:
            got = lean.rendered(p, w, printed + guard, printed)
            if got is None:
                est = None
                break
            est, text = got
            if text is not None:  # every point rounds to this decimal: the Result at once
                return lean_result(template, labels[0], text[0], text[1], est)
            if unique_parts(*est.parts, "relative", printed):
                break  # (a carry into a new digit, which the one-pass renderer leaves to render_parts)
    if est is None:
        for guard in ROUNDING_GUARDS:
            est = q.evaluate(replace(req, digits=req.digits + guard))
            if rounds_uniquely(est, req.digits):
                break
    return result_of(q.name, *labels, req.digits, est, setting=req.setting)


def certified_values(quantity_name: str, omegas: object, *, digits: object = 30, gamma: object = None,
                     convention: str | Convention | None = None, profile: object = None, shape: object = None,
                     setting: Setting | None = None) -> list[Result]:
    """:func:`value` at every omega of a sequence, as a list of Results equal to ``value``'s
    (a float omega its exact binary value, a string the decimal as written: :func:`value`'s reading).

    The options are parsed once; for dv_x and dv_z of a family in omega (the lean path,
    :mod:`sphsym.api.lean`) the whole batch is evaluated at one working precision, and
    only the entries whose ball straddles a rounding boundary are evaluated again with
    more guard digits (:data:`ROUNDING_GUARDS`); an entry whose ball is too wide, and
    every other quantity, goes through :func:`value` one at a time.

    Examples
    --------
    >>> [r.value for r in certified_values("dvz", ["1", "2"], digits=6)]
    ['-0.666667', '0.968176']
    """
    items = list(omegas) if not isinstance(omegas, str) else [omegas]
    if not items:
        return []
    options = dict(digits=digits, gamma=gamma, convention=convention, profile=profile, shape=shape, setting=setting)
    q, req, p, labels, first, _, template = _request(quantity_name, items[0], gamma, digits, convention, None, profile,
                                                     shape, setting, None)
    if first:  # a batch takes the derivation's plan at once (a stored program confirms value by value)
        _ASKED.add((q.name, req.convention.code))
        p = lean.plan(q.name, q.axis, req.setting, req.method)
    if p is None:
        return [value(quantity_name, w, **options) for w in items]
    ws = [inputs.positive(w, "omega") for w in items]  # every omega checked before any work
    out: list[Result | None] = [None] * len(ws)
    todo, general = list(range(len(ws))), []
    printed, omega_text, last = req.digits, inputs.text, ROUNDING_GUARDS[-1]
    for guard in ROUNDING_GUARDS:
        again = []
        for i, got in zip(todo, lean.renders(p, [ws[i] for i in todo], printed + guard, printed)):
            if got is None:
                general.append(i)
                continue
            ball, text = got
            if text is not None:
                out[i] = lean_result(template, omega_text(ws[i]), text[0], text[1], ball)
            elif guard != last and not unique_parts(*ball.parts, "relative", printed):
                again.append(i)
            else:
                out[i] = result_of(q.name, omega_text(ws[i]), *labels[1:], printed, ball, setting=req.setting)
        todo = again
    for i in general:
        out[i] = value(quantity_name, ws[i], **options)
    return out  # type: ignore[return-value]


#: The double paths of :func:`values`.
PATHS = ("pieces", "direct")


def values(quantity_name: str, omega: object, *, gamma: object = None,
           convention: str | Convention | None = None, path: str = "pieces", extended: bool = True,
           profile: object = None, digits: int | None = None, setting: Setting | None = None) -> Results:
    """dvx or dvz at every omega of an array: a :class:`~sphsym.api.results.Results` on every path.

    The Results is a sequence of :class:`Result` (one per omega, in C order: ``len``,
    indexing, iteration, ``.to_pandas()``) with float array views ``.value`` and ``.error``
    (and ``.omega``, ``.condition``, ``.method``) in the shape of ``omega``.

    Reading of omega: a Python or numpy float is its exact binary value, on this path and on
    :func:`value` alike (``values("dvz", [0.7])[0].omega`` is
    ``0.6999999999999999555910790149937383830547332763671875``); a string, int, Fraction or
    Decimal is exact as written.  ``digits=D`` evaluates that exact reading; the double paths
    evaluate the nearest double to it (a string "0.7" is computed at the double 0.7, and its
    entry's ``omega`` says so).

    ``digits=D``: certified entries, each what :func:`value` gives at the same omega
    (:func:`certified_values`: one working precision for the batch, more only for the
    entries that need it), ``rigorous=True``.  Without it, doubles, ``rigorous=False``: each
    entry's bound is the path's estimate below, and an entry prints only the digits that
    estimate supports:

    ``path="pieces"`` (default): the closed form as piecewise polynomials fitted to arb
    (:mod:`sphsym.evaluation.pieces`), zeros factored out, summed in double-double and
    rounded once.  Within 1 ulp of the true value at every double 1e-100 <= omega <= 1e100
    (measured against arb over every binade, the roots, 1 +- tiny and the cancelling window;
    not a proof), so ``error`` is one ulp of each value; ``condition`` is None.  Each binade
    of omega is fitted on first use (about 10-20 ms; the first call also compiles the loop).

    ``path="direct"``: A + B L(s) in numpy; ``error`` is an a-priori rounding estimate and
    ``condition`` says how much the final sum cancels.  Entries with a condition above 2
    are recomputed in ``np.longdouble`` (``extended=False`` skips that: faster, but the
    error then grows with the condition).  Use ``digits=D`` or :func:`value` for certified digits.

    The arrays are held as computed; an entry's Result is made only when it is read, so
    the double path costs what its arrays cost.

    Examples
    --------
    The sphere (omega = 1) gives -(gamma - 1) = -2/3 under every convention:

    >>> r = values("dvz", [1.0, 1.0])
    >>> [bool(abs(v + 2 / 3) < 1e-15) for v in r.value]
    [True, True]
    >>> r[0].rigorous, values("dvz", ["1"], digits=6)[0].value
    (False, '-0.666667')
    """
    if digits is not None:
        if path != "pieces" or not extended:
            raise InputError("path and extended choose a double-precision path; drop them with digits")
        return Results.of(certified_values(quantity_name, omega, digits=digits, gamma=gamma, convention=convention,
                                           profile=profile, setting=setting))
    if setting is not None:  # the setting's parts, never a default beside them
        if convention is not None or profile is not None or gamma is not None:
            raise InputError("give setting= or convention/profile/gamma, not both (the setting carries them)")
        if setting.family != "paper-ellipsoid":
            raise Unsupported(f"the double-precision path is the closed form in omega of the paper's family; shape "
                              f"{setting.shape_name} takes sphsym.value or values(..., digits=D)")
        convention, profile, gamma = setting.convention, setting.profile, setting.gamma
    q = quantity(quantity_name)
    if not q.vectorised:
        vectorised = [n for n, e in QUANTITIES.items() if e.vectorised]
        raise Unsupported(f"{q.name} has no double-precision array path; accepted: {', '.join(vectorised)}")
    if path not in PATHS:
        raise InputError(f"path = {path!r}; accepted: {', '.join(PATHS)}")
    conv = _convention(q, convention)
    g = inputs.gamma_value(DEFAULT_GAMMA if gamma is None else gamma)
    w = _omega_array(omega)
    s = make_setting(profile=profile, convention=conv)
    d = integral(q.name, conv, s)
    if d.elementary is None:
        raise Unsupported(f"no double-precision path under {conv.name} (no A + B L form); use value()")
    est = _pieces(d, w, g) if path == "pieces" else _direct(d, w, g, extended)
    return Results.doubles(est, q.name, conv.name, g, replace(s, gamma=g))


def _pieces(d: Derivation, w: np.ndarray, g: Fraction) -> Estimate:
    """The default double path: the fitted pieces; the direct path where no fit could be made."""
    from sphsym.evaluation.pieces import for_form  # lazy: the fits' machinery, only for this path

    flat = w.reshape(-1)
    out = for_form(d.closed_form, d.elementary)(flat, g - 1) if flat.size else flat.copy()
    missing = ~np.isfinite(out)
    if missing.any():
        out[missing] = _direct(d, flat[missing], g, True).mid
    out = out.reshape(w.shape)
    return Estimate(out, np.spacing(np.abs(out)), "piecewise fit to arb, double-double sum (<= 1 ulp, measured)",
                    False, omega=w)


def _direct(d: Derivation, w: np.ndarray, g: Fraction, extended: bool) -> Estimate:
    """A + B L(s) in numpy, scaled by gamma - 1, with the a-priori rounding estimate."""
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


__all__ = ["Results", "certified_values", "clear", "request", "setting_for", "value", "values"]
