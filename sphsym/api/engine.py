"""The one evaluation path: a setting at one parameter point, each integral computed once.

Every value a user sees -- ``sphsym.value``, ``table``, ``roots``, a scene's rows, the
report's scene sections -- is an integral of the kernel gradient of a
:class:`~sphsym.model.setting.Setting` at a point of its shape's parameters, or a ratio
of such integrals.  :class:`Point` computes each one once and shares it between the
quantities that need it (S and E_z,corr both need F^zz).

How an integral is evaluated follows from the shape, not from its name:

* a one-parameter family in omega (the paper's ellipsoid, or any shape whose only
  parameter is called omega): the engine's closed form in omega where it finds one,
  certified in arb (``auto``), else ``acb.integral`` of the u-integrand;
* any other axisymmetric shape: the phi integral done symbolically with the
  parameters kept as symbols (SymPy cancels r/h only then), then ``acb.integral`` at
  the point;
* a shape that depends on phi: the 2-D product rule of
  :func:`sphsym.evaluation.quadrature.product_rule_2d`, refined until its error
  estimate is below the requested digits or refused (an estimate, labelled so).

Guard digits: every integral is evaluated at ``digits + GUARD_DIGITS``; ratios of
integrals (S, E_z) combine the balls exactly, so no path adds its own.
"""

from __future__ import annotations

from dataclasses import replace
from fractions import Fraction
from functools import lru_cache

import mpmath
import sympy as sp
from flint import arb, ctx

from sphsym.errors import InputError, Unsupported
from sphsym.evaluation.estimate import Estimate, from_arb, to_arb
from sphsym.evaluation.methods import METHODS
from sphsym.evaluation.precision import GUARD_DIGITS
from sphsym.evaluation.quadrature import product_rule_2d, quad_arb
from sphsym.model import inputs
from sphsym.model.conventions import Convention
from sphsym.model.setting import Setting
from sphsym.model.shape import h0, phi, sphere, theta
from sphsym.model.symbols import omega, u
from sphsym.symbolic import store  # store.derive read at call time (tests spy on it)
from sphsym.symbolic.integrand import Integrand


class NotApplicable(Unsupported):
    """A quantity that is undefined for this setting (E_z of a phi-dependent shape, S at a zero of dv)."""


def _rational(x: Fraction) -> sp.Rational:
    return sp.Rational(x.numerator, x.denominator)


class Point:
    """The integrals one parameter point of a setting needs, each computed once.

    ``values`` maps the shape's parameter names to exact values (``{"omega": 2}`` for the
    paper's family); ``digits`` is what the caller will print (guard digits are added here).
    """

    def __init__(self, setting: Setting, values: dict[str, Fraction], digits: int, *, method: str = "auto") -> None:
        self.setting, self.values, self.method = setting, dict(values), method
        self.digits = digits + GUARD_DIGITS
        self._memo: dict = {}

    # -- what the shape is -----------------------------------------------------------
    @property
    def family(self) -> bool:
        """True when the closed-form engine in omega applies (a family in omega alone)."""
        return self.setting.parameters == ("omega",)

    @property
    def shape(self):
        return self.setting.shape

    @property
    def axisymmetric(self) -> bool:
        return self._once(("axisymmetric",), lambda: self.shape.is_axisymmetric)

    def _symbols(self) -> dict[sp.Symbol, sp.Rational]:
        if self.setting.family is not None:
            return {omega: _rational(self.values["omega"])}
        return {s: _rational(self.values[s.name]) for s in self.shape.params}

    def _derive_shape(self):
        """What :func:`~sphsym.symbolic.store.derive` is keyed by: a family by name (None)."""
        return None if self.setting.family is not None else self.shape

    def _once(self, key: tuple, build):
        if key not in self._memo:
            self._memo[key] = build()
        return self._memo[key]

    # -- the integrals -----------------------------------------------------------------
    def _complete(self) -> None:
        """Every parameter of the shape has a value (checked where an integral needs the shape:
        Eq. 32 depends on the profile alone and takes no point)."""
        missing = set(self.setting.parameters) - set(self.values)
        if missing:
            raise InputError(f"shape {self.setting.shape_name} needs {', '.join(sorted(missing))}; give "
                             + ", ".join(f"{m} = VALUE" for m in sorted(missing)))

    def integral(self, k: int, l: int | None = None) -> Estimate:
        """F^kl = int x^l dW/dx^k d^3x (gamma - 1 left out) at this point; l = k by default."""
        self._complete()
        l = k if l is None else l
        return self._once(("F", k, l), lambda: self._integral(k, l))

    def gradient_integral(self, k: int) -> Estimate:
        """int dW/dx^k d^3x: zero for a kernel whose gradient integrates to nothing (zeroth order)."""
        self._complete()
        return self._once(("G", k), lambda: self._integral(k, None))

    def normalisation(self) -> Estimate:
        """N = int W d^3x = (1/4 pi) int (h/h_0)^3 dOmega under the volume normalisation, exactly 1
        under the angular one (the radial integral is kappa m_2 = 1/(4 pi) in every direction)."""
        self._complete()
        return self._once(("N",), self._normalisation)

    def _normalisation(self) -> Estimate:
        conv = self.setting.convention
        if conv.normalised_per_direction:
            return Estimate(Fraction(1), Fraction(0), "exact: kappa m_2 = 1/(4 pi) in every direction", True, "exact")
        # (1/4 pi) oint h^3 / cube dOmega: (h/h_0)^3 under volume; under det the quadrature checks the
        # closed form of <h^3> (N = 1 exactly when it is right).
        ratio = (self.shape.h**3 / conv.normalisation_cube(self.shape)).subs(h0, 1) / (4 * sp.pi)
        values = self._symbols()
        if not self.axisymmetric:
            return product_rule_2d(ratio.subs(values), self.digits - GUARD_DIGITS)
        in_u = (2 * sp.pi * sp.expand_trig(ratio)).subs(sp.sin(theta), sp.sqrt(1 - u**2)).subs(sp.cos(theta), u)
        if in_u.has(theta) or in_u.has(phi):
            in_u = in_u.subs(theta, sp.acos(u))
        if self.family:
            return quad_arb(in_u, omega, self.values["omega"], self.digits)
        return quad_arb(in_u.subs(values), omega, Fraction(1), self.digits)

    def _integral(self, k: int, l: int | None) -> Estimate:
        conv, profile = self.setting.convention, self.setting.profile
        if not conv.is_vector_field and l != k:
            raise NotApplicable("not applicable: the reciprocal Jacobian (the printed Eqs. 20-21) gives the diagonal "
                                "F^kk only; its 'gradient' is not a vector field (use a chain convention)")
        if not self.axisymmetric:
            if not conv.is_vector_field:
                raise NotApplicable("not applicable: the reciprocal Jacobian needs an axisymmetric shape (use a chain "
                                    "convention)")
            if self.method != "auto":
                raise Unsupported(f"method {self.method} needs an axisymmetric shape; this one depends on phi (auto)")

            angular = Integrand(self.shape, conv, profile).angular(k, l).subs({**self._symbols(), h0: 1})
            if not _nonzero_somewhere(angular) and sp.simplify(angular) == 0:
                return _exact_zero()
            return product_rule_2d(angular, self.digits - GUARD_DIGITS)
        d = store.derive(k, l, conv, self._derive_shape(), profile)
        if d.integrand == 0 or (l != k and _odd_in_u(d.integrand)):
            return _exact_zero()  # zero by symmetry, exactly (an off-diagonal or odd moment of an even shape)
        if d.integrand.has(h0) or l != k:  # int grad W scales as 1/h_0: the unit kernel (h_0 = 1) is reported
            w = self.values["omega"] if self.family else Fraction(1)
            return quad_arb(d.integrand.subs({**self._symbols(), h0: 1}), omega, w, self.digits, absolute=True)
        if self.family:
            return METHODS[self.method](d, self.values["omega"], self.digits)
        if self.method not in ("auto", "quad-arb"):
            raise Unsupported(f"method {self.method} needs a family in omega; for this shape use auto or quad-arb")
        integrand = d.integrand.subs(self._symbols())
        if not conv.is_vector_field and _pole_at_equator(integrand):
            raise NotApplicable("not applicable: the reciprocal Jacobian's 1/cos(theta) makes the integrand of this "
                                "shape (dh/dtheta not 0 at the equator: h not even in theta -> pi - theta, or with a kink "
                                "there) diverge at theta = pi/2; no finite value")
        return quad_arb(integrand, omega, Fraction(1), self.digits)

    def sphere_integral(self, k: int) -> Estimate:
        """F^kk of the sphere with the same profile and convention (the reference of S and E_z)."""
        return _sphere_integral(self.setting.profile, self.setting.convention, k, self.digits)

    def noise_moment(self) -> Estimate:
        """J = int_0^pi I_z^2 dtheta (Eq. 25) at this point, certified by acb.integral."""
        self._complete()
        if not self.axisymmetric:
            raise NotApplicable("not applicable: E_z (Eq. 25) is defined for an axisymmetric shape")
        return self._once(("J",), self._noise_moment)

    def _noise_moment(self) -> Estimate:
        from sphsym.symbolic import noise  # lazy: 14 ms of SymPy at import (-X importtime); only E_z asks

        iz = noise.contribution(self.shape, self.setting.convention, self.setting.profile)
        if self.family:
            return _theta_integral(iz**2, self.values["omega"], self.digits)
        return _theta_integral((iz**2).subs(self._symbols()), Fraction(1), self.digits)

    # -- the quantities ------------------------------------------------------------------
    def dv(self, k: int) -> Estimate:
        """dv^k/dt = (gamma - 1) C^k F^kk with C^k = 1 (Eqs. 20-21)."""
        return self.integral(k).scaled(self.setting.gamma - 1)

    def S(self, k: int) -> Estimate:
        """S^kk = dv^k|sphere / dv^k (Eq. 22), same profile and convention; gamma cancels."""
        f = self.integral(k)
        if abs(f.mid) <= f.radius:
            raise NotApplicable(f"S is singular here (dv = 0 at {self.where()}); give another point")
        ref = self.sphere_integral(k)
        return ref.times(f.reciprocal(f.method), f"{ref.method} / {f.method}")

    def Ez(self) -> Estimate:
        """E_z = sqrt(J / J_sphere) (Eq. 29)."""
        ref = _sphere_noise_moment(self.setting.profile, self.setting.convention, self.digits)
        return _sqrt_ratio(self.noise_moment(), ref)

    def Ezcorr(self) -> Estimate:
        """|S_zz| E_z (Eq. 28), a magnitude."""
        ez = self.Ez()
        return self.S(2).absolute().times(ez, "|S_zz| E_z: " + ez.method)

    def first(self, k: int, l: int) -> Estimate:
        """F^kl = int x^l dW/dx^k d^3x: -delta_kl for a first-order consistent kernel."""
        return self.integral(k, l)

    def where(self) -> str:
        return ", ".join(f"{k} = {inputs.short(v)}" for k, v in self.values.items()) or "this shape"


def _pole_at_equator(integrand: sp.Expr) -> bool:
    """True when the u-integrand grows like 1/u at u = 0 (seen: the reciprocal reading of a shape
    with an odd term); then acb.integral would search for minutes before giving up."""
    f = sp.lambdify(u, integrand, "mpmath")
    with mpmath.workdps(80):
        try:
            near, nearer = abs(f(mpmath.mpf("1e-20"))), abs(f(mpmath.mpf("1e-40")))
        except (ZeroDivisionError, ValueError, TypeError):
            return True
    return not mpmath.isfinite(nearer) or nearer > 1e10 * max(near, 1)


#: Directions (theta, phi) away from the poles, the equator and the symmetry planes, where a
#: phi-dependent integrand is tried before SymPy is asked whether it vanishes identically.
_PROBES = ((sp.Rational(5, 7), sp.Rational(3, 11)), (sp.Rational(19, 13), sp.Rational(41, 9)))


def _nonzero_somewhere(angular: sp.Expr) -> bool:
    """True when ``angular`` (in theta and phi) is shown not to vanish identically: its value at a
    probe direction, evaluated by evalf with strict error control to 30 digits, is clearly not 0.
    One nonzero value proves it, so ``sp.simplify`` (0.1-0.3 s at every point of a phi-dependent
    scene) is asked only when every probe is zero or undecided; the answer is the same."""
    for t, p in _PROBES:
        try:
            v = angular.subs({theta: t, phi: p}).evalf(30, strict=True)
        except (ArithmeticError, ValueError, TypeError, sp.PrecisionExhausted):
            continue
        if v.is_Number and v.is_finite and abs(v) > sp.Float("1e-20"):
            return True
    return False


def _odd_in_u(integrand: sp.Expr) -> bool:
    """g(-u) = -g(u) symbolically: its integral over [-1, 1] is exactly zero."""
    return sp.simplify(integrand.subs(u, -u) + integrand) == 0


def _exact_zero() -> Estimate:
    return Estimate(Fraction(0), Fraction(0), "exact zero (SymPy: the integrand vanishes identically)", True, "exact")


@lru_cache(maxsize=64)
def _sphere_integral(profile, conv: Convention, k: int, digits: int) -> Estimate:
    return METHODS["auto"](store.derive(k, k, conv, sphere(), profile), Fraction(1), digits)


@lru_cache(maxsize=64)
def _sphere_noise_moment(profile, conv: Convention, digits: int) -> Estimate:
    from sphsym.symbolic import noise  # lazy: as in Point._noise_moment

    return _theta_integral(noise.contribution(sphere(), conv, profile) ** 2, Fraction(1), digits)


def _theta_integral(expr: sp.Expr, w: Fraction, digits: int) -> Estimate:
    return quad_arb(expr.subs(h0, 1), omega, w, digits, var=theta, interval=(sp.Integer(0), sp.pi))


def _sqrt_ratio(a: Estimate, b: Estimate) -> Estimate:
    """sqrt(a/b) as an arb ball from the two balls (rigorous when both are)."""
    def ball(e: Estimate) -> arb:
        return to_arb(Fraction(e.mid)) + arb(0, to_arb(Fraction(e.radius)))

    with ctx.workprec(max(128, int((a.mid.denominator.bit_length() + b.mid.denominator.bit_length()) // 2) + 64)):
        result = from_arb((ball(a) / ball(b)).sqrt(), f"sqrt(J/J_sphere), J by {a.method}")
    return replace(result, rigorous=a.rigorous and b.rigorous)


__all__ = ["NotApplicable", "Point"]
