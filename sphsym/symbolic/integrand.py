"""From shape, profile and convention to the integrand of Eq. 11, symbolically.

The kernel is w = N(h) f(r/h).  Its gradient is taken in spherical coordinates with
the Jacobian of the chosen convention (Eq. 9), the radial integral of Eq. 11 is done
on the profile's moments, and what is left is an angular integrand A_kl(theta, phi):

    integral of x^l dw/dx^k d^3x  =  int_0^pi dtheta int_0^2pi dphi sin(theta) A_kl.

For axisymmetric shapes phi is integrated out symbolically and theta is changed to
u = cos(theta), which leaves a function of u on [-1, 1].
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property, lru_cache

import sympy as sp

from sphsym.errors import InputError, Unsupported
from sphsym.model.conventions import Convention, ConventionError
from sphsym.model.profile import KernelProfile, monaghan_lattanzio
from sphsym.model.shape import AXES, UNIT, Shape, phi, theta
from sphsym.model.symbols import q as _q
from sphsym.model.symbols import r, u

_f = sp.Function("f")
_F0, _F1 = sp.symbols("F_0 F_1")


def axis_index(k: int | str) -> int:
    if isinstance(k, str):
        if k not in AXES:
            raise InputError(f"axis {k!r} is not one of x, y, z")
        return AXES.index(k)
    if k not in (0, 1, 2):
        raise InputError(f"axis {k!r} is not one of 0, 1, 2")
    return k


#: Derived forms by (Integrand, method, arguments): a cold check builds the same Integrand
#: in several sections (the sphere, the paper's ellipsoid under every convention) and asks for
#: the same gradients and moments; SymPy's work is done once per process.
_DERIVED: dict[tuple, sp.Expr] = {}


def _memoised(method):
    """Cache a derivation step by (instance, arguments); an unhashable shape is not cached."""

    def wrapper(self, *args):
        try:
            key = (self, method.__name__, args)
            return _DERIVED[key]
        except TypeError:
            return method(self, *args)
        except KeyError:
            pass
        out = method(self, *args)
        if len(_DERIVED) >= 4096:  # a long session of many shapes: start again rather than grow
            _DERIVED.clear()
        _DERIVED[key] = out
        return out

    wrapper.__name__, wrapper.__qualname__, wrapper.__doc__ = method.__name__, method.__qualname__, method.__doc__
    wrapper.__wrapped__ = method
    return wrapper


def clear() -> None:
    """Forget every derived form, by Integrand and by tree (tests that swap a profile's pieces in
    place call this)."""
    _DERIVED.clear()
    for step in (_phi_step, simplify_once, _u_step):
        step.cache_clear()


@lru_cache(maxsize=256)
def _phi_integral_of_factor(factor: sp.Expr) -> sp.Expr:
    """int_0^2pi factor dphi of one phi-dependent factor (cos(phi)**2, sin(phi)**2 ...), by SymPy."""
    return sp.integrate(factor, (phi, 0, 2 * sp.pi))


def phi_integral(expanded: sp.Expr, what: str = "an integrand") -> sp.Expr:
    """int_0^2pi dphi of an expanded sum, term by term: each term's phi-dependent factor is
    integrated by SymPy once per process (three such factors for every shape and convention of
    the ledger), its phi-free coefficient multiplied back.  The same tree as
    ``sp.integrate(expanded, (phi, 0, 2 pi))`` (SymPy too splits the sum and pulls out the
    coefficients; tests/test_integrand_route.py compares the two over shapes and conventions)
    at a fiftieth of the cost: SymPy's integrate re-derives the same antiderivative per term.
    Where SymPy fails (its heurisch can divide by a zero polynomial: seen on the reciprocal
    Jacobian's off-diagonal x-z moment of the paper's ellipsoid, which the engine refuses before),
    the refusal is an Unsupported naming ``what``, not a traceback."""
    try:
        return _phi_integral(expanded)
    except ZeroDivisionError as e:
        raise _phi_failure(what, e) from e


def _phi_failure(what: str, error: ZeroDivisionError) -> Unsupported:
    return Unsupported(f"SymPy could not integrate over phi {what} ({error})")


def _phi_integral(expanded: sp.Expr) -> sp.Expr:
    others = expanded.atoms(sp.Function) - expanded.atoms(sp.sin, sp.cos)
    kinks = {f for f in expanded.atoms(sp.Abs, sp.sign) if not f.has(phi)}
    if (others and not kinks) or expanded.has(sp.Piecewise) or any(f.has(phi) for f in others - kinks):
        # exp, Piecewise ...: SymPy's integrate is asked, so the tree is its tree.
        return sp.integrate(expanded, (phi, 0, 2 * sp.pi))
    # |cos theta| and sign(cos theta) (an abs() in the shape) do not depend on phi: they are
    # coefficients here.  SymPy's integrate would rewrite them into a Piecewise in theta whose
    # conditions no quadrature reads; kept, the u-integrand holds Abs(u) and sign(u), which
    # sphsym.evaluation.kinks cuts into smooth pieces at u = 0.
    if not expanded.has(phi):
        return 2 * sp.pi * expanded  # as SymPy gives it: the constant times the interval, not expanded
    return sp.Add(*(coeff * _phi_integral_of_factor(factor)
                    for coeff, factor in (term.as_independent(phi, as_Add=False)
                                          for term in sp.Add.make_args(expanded))))


def simplified(expr: sp.Expr) -> sp.Expr:
    """``sp.simplify(expr)``, unless simplify brings in a Piecewise: of |cos theta| / sign(cos theta)
    it makes Piecewise((..., Eq(cos(theta), 0)), (..., True)), a case of measure zero that no
    quadrature reads (sphsym.evaluation.kinks cuts at Abs and sign); ``expr`` is then kept."""
    out = sp.simplify(expr)
    return expr if out.has(sp.Piecewise) and not expr.has(sp.Piecewise) else out


# -- SymPy's heavy steps, by the tree they are given ------------------------------------------
# Each is a function of its input expression alone, so it is remembered by that tree, not by the
# Integrand: Integrands that reach the same tree share the work.  The six profiles of the registry
# reach two angular integrands and one u-integrand per shape and convention (their moments
# times their normalisation are the same numbers), so a sweep over profiles derives each once.
# Failures are not remembered: the caller names its own shape in the refusal.

@lru_cache(maxsize=512)
def _phi_step(angular: sp.Expr) -> sp.Expr:
    """sin(theta) int_0^2pi A dphi of an angular integrand A (ZeroDivisionError: SymPy failed)."""
    return sp.sin(theta) * _phi_integral(sp.expand(sp.cancel(sp.expand_trig(angular))))


@lru_cache(maxsize=512)
def simplify_once(expr: sp.Expr) -> sp.Expr:
    """:func:`simplified` of ``expr``, once per tree and process (the theta-integrand
    :meth:`Integrand.reduced` prints; section 4's I_z)."""
    return simplified(expr)


@lru_cache(maxsize=512)
def _u_step(phi_integrated: sp.Expr) -> sp.Expr | None:
    """g(theta)/sin(theta) in u = cos(theta) of sin(theta) int A dphi; None where theta is left."""
    # From the phi integral as integrated, not from ``reduced``: the steps below (expand,
    # cancel, factor) bring it to the same rational form in u without ``simplify`` (the same
    # tree for every convention, shape and profile tried; tests/test_integrand_route.py
    # compares the two routes). Measured: the 24 derivations dvx, dvz x 12 conventions
    # 17.8 -> 13.0 s CPU, a cold ledger run 79 -> 70 s, its evidence unchanged.
    # expand_trig first: cos(2 theta) and the like are not matched by the substitution below,
    # and a theta left behind would reach the quadrature as an unbound variable.
    g = sp.expand(sp.cancel(sp.expand_trig(phi_integrated) / sp.sin(theta)))
    g = g.subs(sp.sin(theta), sp.sqrt(1 - u**2)).subs(sp.cos(theta), u)
    if g.has(theta):
        g = sp.expand_trig(g.subs(theta, sp.acos(u)))
    if g.has(theta):
        return None
    return sp.factor(sp.cancel(sp.radsimp(g)))


@dataclass(frozen=True)
class Integrand:
    """The symbolic chain of Eqs. 9-11 for one shape, profile and convention."""

    shape: Shape
    convention: Convention
    profile: KernelProfile = monaghan_lattanzio()

    # -- Eq. 9 -----------------------------------------------------------------
    @cached_property
    def _normalisation(self) -> sp.Expr:
        return self.profile.normalisation / self.convention.normalisation_cube(self.shape)

    def inverse_jacobian(self, k: int) -> tuple[sp.Expr, sp.Expr | None]:
        """(r dtheta/dx^k, r dphi/dx^k) under the convention; None where a term drops.

        The reciprocal reading writes d(alpha)/d x_hat^k = 1/(d x_hat^k/d alpha); a
        phi-term is dropped where h does not depend on phi, and is undefined where
        d x_hat^k / d phi vanishes identically (k = z) while h depends on phi.
        """
        dtheta = sp.diff(UNIT[k], theta)
        dphi = sp.diff(UNIT[k], phi)
        if self.convention.is_vector_field:
            return dtheta, dphi / sp.sin(theta) ** 2
        if self.shape.is_axisymmetric:
            return 1 / dtheta, None
        if dphi == 0:
            raise ConventionError(
                f"the reciprocal Jacobian is undefined for axis {AXES[k]} of shape "
                f"{self.shape.name!r}: d x_hat^{AXES[k]}/d phi = 0 while h depends on phi; "
                "use jacobian=chain"
            )
        return 1 / dtheta, 1 / dphi

    @_memoised
    def gradient(self, k: int | str) -> sp.Expr:
        """dw/dx^k as a function of (r, theta, phi), with f left abstract (Eq. 9)."""
        k = axis_index(k)
        h = self.shape.h
        n_sym = sp.Symbol("N")
        norm = self._normalisation if self.convention.differentiates_normalisation else n_sym
        w = norm * _f(r / h)
        jt, jp = self.inverse_jacobian(k)
        grad = sp.diff(w, r) * UNIT[k] + sp.diff(w, theta) * jt / r
        if jp is not None:
            grad += sp.diff(w, phi) * jp / r
        return grad.subs(n_sym, self._normalisation)

    # -- Eq. 11 ----------------------------------------------------------------
    @_memoised
    def angular(self, k: int | str, l: int | str | None) -> sp.Expr:
        """A_kl(theta, phi): the radial integral of r^2 x^l dw/dx^k done exactly.

        ``l=None`` gives the zeroth moment, the radial integral of r^2 dw/dx^k.
        """
        k = axis_index(k)
        if l is None:
            return self._radial_integral(r**2 * self.gradient(k))
        return self._radial_integral(r**3 * UNIT[axis_index(l)] * self.gradient(k))

    @_memoised
    def first_moment_weight(self, k: int | str) -> sp.Expr:
        """B_k(theta, phi), the radial integral of r^3 dw/dx^k: A_kl = x_hat^l B_k, one derivation
        for the three l (what a moment matrix evaluated numerically needs; the sections' symbolic
        forms use :meth:`angular`, whose tree is its own)."""
        return self._radial_integral(r**3 * self.gradient(axis_index(k)))

    def _radial_integral(self, radial: sp.Expr) -> sp.Expr:
        """int_0^oo dr of ``radial`` (r, theta, phi; f abstract) on the profile's moments."""
        h = self.shape.h
        # r = q h, dr = h dq; f and f' at q become the placeholders F0, F1.
        radial = (radial.subs(r, _q * h) * h).doit()
        radial = radial.subs(sp.Derivative(_f(_q), _q), _F1).subs(_f(_q), _F0)
        if radial.has(_f):  # r/h did not reduce to q: a silent 0 would follow
            raise Unsupported(f"the radial integral of shape {self.shape.name!r} could not be separated "
                              "(r/h does not cancel symbolically); keep its parameters symbolic")
        total = sp.Integer(0)
        # The integrand is linear in f and f'; each coefficient is a sum of q**n times angles.
        for placeholder, moment in ((_F1, self.profile.derivative_moment), (_F0, self.profile.moment)):
            coeff = sp.diff(radial, placeholder)
            if coeff.has(_F0) or coeff.has(_F1):
                raise AssertionError("radial integrand is not linear in f and f'")
            for term in sp.Add.make_args(sp.factor_terms(coeff)):
                rest, qpart = term.as_independent(_q, as_Add=False)
                if qpart.has(_q) and not (qpart == _q or (qpart.is_Pow and qpart.base == _q)):
                    for sub in sp.Add.make_args(sp.expand(term)):
                        r2, q2 = sub.as_independent(_q, as_Add=False)
                        total += r2 * moment(int(sp.degree(q2, _q)) if q2 != 1 else 0)
                    continue
                n = 0 if qpart == 1 else int(qpart.as_base_exp()[1])
                total += rest * moment(n)
        return total

    def total(self, k: int | str, l: int | str) -> sp.Expr:
        """A_kl simplified; the integrand of Eq. 11 with (gamma - 1) C^l taken out."""
        return sp.simplify(self.angular(k, l))

    # -- phi reduced, then u = cos(theta) -------------------------------------------
    @_memoised
    def _phi_integrated(self, k: int | str, l: int | str) -> sp.Expr:
        """sin(theta) int_0^2pi A_kl dphi for an axisymmetric shape, as integrated (not simplified)."""
        if not self.shape.is_axisymmetric:
            raise Unsupported(f"shape {self.shape.name!r} depends on phi; use 2-D quadrature")
        try:
            return _phi_step(self.angular(k, l))
        except ZeroDivisionError as e:
            moment = f"({AXES[axis_index(k)]}, {AXES[axis_index(l)]})" if l is not None else f"zeroth {AXES[axis_index(k)]}"
            raise _phi_failure(f"the {moment} moment of shape {self.shape.name!r} under {self.convention.code}", e) from e

    @_memoised
    def reduced(self, k: int | str, l: int | str) -> sp.Expr:
        """For axisymmetric shapes: g(theta) with result = int_0^pi g dtheta, simplified (the
        form the sections print and compare)."""
        return simplify_once(self._phi_integrated(k, l))

    @_memoised
    def in_u(self, k: int | str, l: int | str) -> sp.Expr:
        """g(theta)/sin(theta) in u = cos(theta): result = int_{-1}^{1} (this) du."""
        g = _u_step(self._phi_integrated(k, l))
        if g is None:
            raise Unsupported(f"the theta-integrand of shape {self.shape.name!r} could not be written in "
                              "u = cos(theta); give h as an expression in cos(theta) and sin(theta)")
        return g
