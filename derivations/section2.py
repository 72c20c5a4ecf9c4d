"""Section 2, The SPH Method: Eqs. 8-12 as printed, and their checks.

The printed forms below are transcriptions of the paper; they are the objects
being checked and are used nowhere else.
"""

from __future__ import annotations

import mpmath
import sympy as sp

from sphsym.api.checks import Check, joined, say
from sphsym.api.values import value
from sphsym.evaluation.compare import equal
from sphsym.evaluation.quadrature import sphere_product_rule
from sphsym.model.conventions import ALL, CONVENTIONS, ConventionError, parse
from sphsym.model.profile import monaghan_lattanzio, q
from sphsym.model.shape import (
    AXES,
    UNIT,
    custom,
    h0,
    paper_ellipsoid,
    phi,
    pythagorean_rotation,
    rotated,
    sphere,
    theta,
    triaxial,
)
from sphsym.symbolic import cartesian
from sphsym.symbolic.integrand import Integrand, r

from ._helpers import XHAT, Notation, angular_integral, gamma, integral, omega, unevaluated

# --- The paper, as printed ---------------------------------------------------------
#: Eq. 8: w = 1/(pi h^3) f(r/h), with the Monaghan & Lattanzio pieces.
EQ8_NORMALISATION = 1 / sp.pi  # the factor multiplying f(r/h)/h^3
EQ8_PIECES = (1 - sp.Rational(3, 2) * q**2 + sp.Rational(3, 4) * q**3, sp.Rational(1, 4) * (2 - q) ** 3)
#: Eq. 11, third to fourth line: int_0^oo dr r^3 dw/d(r/h) = -3 h / (4 pi).
EQ11_RADIAL = -sp.Rational(3, 4) / sp.pi
#: Eq. 5 / text after Eq. 11: for a spherical kernel dv^k/dt = -(gamma - 1) C^k.
SPHERICAL_RESULT = -(gamma - 1)
#: The printed equations by ledger id, for typesetting (the report and ``sphsym show``).
PRINTED = {
    "eq8": sp.Piecewise((EQ8_NORMALISATION * EQ8_PIECES[0], q < 1), (EQ8_NORMALISATION * EQ8_PIECES[1], q < 2),
                        (0, True)),
    "eq11.radial": EQ11_RADIAL,
    "claim.spherical": SPHERICAL_RESULT,
}


# --- The paper's Eqs. 1-7, 9, 11 and 12 as it sets them (typeset only: no check computes with these) ---
_t, _vk, _p, _rho, _u, _w, _h = sp.symbols("t v^k p rho u w h")
_xk, _xl = sp.symbols("x^k x^l")
_xpk = Notation("x'^k", r"{x'}^{k}")
_Ck, _Cl, _rho0, _u0 = sp.symbols("C^k C^l rho_0 u_0")
_U = sp.UnevaluatedExpr
_VOLUME, _VOLUME_PRIME = Notation("oint d^3x", r"\oint d^{3}x\,"), Notation("oint d^3x'", r"\oint d^{3}x'\,")
_R_OVER_H = Notation("(r/h)", r"(r/h)")
#: Eqs. 1 and 3 write a quantity at x'^k or x^k as a subscript.
#: (TeX reads x'^{k} as a double superscript: the primed coordinate is set as {x'}^{k}.)
_PRIMED = {"x'^{k}": "{x'}^{k}", "x^{k}": "x^{k}"}
_AT = {(name, at): Notation(f"{name}({at})", rf"{latex}_{{{shown}}}") for name, latex in
       (("f", "f"), ("p", "p"), ("rho", r"\rho")) for at, shown in _PRIMED.items()}
_KERNEL = Notation("w(x'^k - x^k)", r"w_{{x'}^{k} - x^{k}}")


def _at_origin(f: sp.Symbol, x: sp.Symbol) -> sp.Basic:
    """The derivative of ``f`` by ``x`` at the origin, as Eqs. 6, 7 and 12 write it: df/dx|_0."""
    return sp.Subs(sp.Derivative(f, x), x, 0)


def _eq11_bracket(k: str, l: str) -> sp.Basic:
    return XHAT[k] * XHAT[l] - sp.Derivative(_h, XHAT[k]) * _U(XHAT[l] / _h)


#: Eqs. 1-7, 9, 11 and 12 as the paper sets them, for typesetting (joined to PRINTED below).
SHOWN = {
    "eq1": unevaluated(lambda: sp.Eq(Notation("<f>", r"\langle f_{x^{k}} \rangle"),
                                     _VOLUME_PRIME * _AT["f", "x'^{k}"] * _KERNEL)),
    "eq2": unevaluated(lambda: sp.Eq(sp.Derivative(_vk, _t), -_U(1 / _rho) * sp.Derivative(_p, _xk))),
    "eq3": unevaluated(lambda: sp.Eq(sp.Derivative(_vk, _t), _VOLUME_PRIME * (
        _AT["p", "x'^{k}"] / _AT["rho", "x'^{k}"] + _U(_AT["p", "x^{k}"] / _AT["rho", "x^{k}"] ** 2)
        * _AT["rho", "x'^{k}"]) * sp.Derivative(_KERNEL, _xpk))),
    "eq4": unevaluated(lambda: sp.Eq(_VOLUME, integral(r**2 * sp.sin(theta), (phi, 0, 2 * sp.pi), (theta, 0, sp.pi),
                                                        (r, 0, sp.oo)))),
    "eq5": unevaluated(lambda: sp.Eq(sp.Derivative(_vk, _t), -(gamma - 1) * (
        sp.Derivative(_u, _xk) + _U(_u / _rho) * sp.Derivative(_rho, _xk)))),
    "eq6": unevaluated(lambda: sp.Tuple(sp.Eq(_rho, _rho0 + _at_origin(_rho, _xl) * _xl),
                                        sp.Eq(_u, _u0 + _at_origin(_u, _xl) * _xl))),
    "eq7": unevaluated(lambda: sp.Eq(sp.Derivative(_vk, _t), (gamma - 1) * (
        _at_origin(_u, _xl) + _U(_u0 / _rho0) * _at_origin(_rho, _xl)) * _VOLUME * _xl * sp.Derivative(_w, _xk))),
    "eq9": unevaluated(lambda: sp.Eq(sp.Derivative(_w, _xk), (XHAT["k"] / _h - _U(1 / _h**2) * sp.Derivative(
        _h, XHAT["k"])) * sp.Derivative(_w, _R_OVER_H))),
    "eq11": unevaluated(lambda: sp.Eq(sp.Derivative(_vk, _t), -_U(3 * (gamma - 1) * _Cl / (4 * sp.pi)) * angular_integral(
        sp.sin(theta) * _eq11_bracket("k", "l")))),
    "eq12": unevaluated(lambda: sp.Eq(_Cl, _at_origin(_u, _xl) + _U(_u0 / _rho0) * _at_origin(_rho, _xl))),
    "claim.spherical": unevaluated(lambda: sp.Eq(sp.Derivative(_vk, _t), -(gamma - 1) * _Ck)),
}
PRINTED.update(SHOWN)


def printed_eq9(h: sp.Expr, dh_dxhat: sp.Expr, k: int, dw_dq: sp.Expr) -> sp.Expr:
    """Eq. 9, last form: (x_hat^k / h - (1/h^2) dh/dx_hat^k) dw/d(r/h)."""
    return (UNIT[k] / h - dh_dxhat / h**2) * dw_dq


def printed_eq11(h: sp.Expr, dh_dxhat: sp.Expr, k: int, l: int) -> sp.Expr:
    """Eq. 11, last line, integrand after sin(theta): -3/(4 pi) (x^k x^l - dh/dx^k x^l / h)."""
    return EQ11_RADIAL * (UNIT[k] * UNIT[l] - dh_dxhat * UNIT[l] / h)


# --- Shapes used for the general-h checks -----------------------------------------
def _test_shapes():
    half = sp.Rational(1, 2)
    return [
        paper_ellipsoid(sp.Rational(1, 2)),
        rotated((half, sp.Integer(1), sp.Integer(2)), pythagorean_rotation()),
    ]


def _cartesian_dh_dxhat(shape, k: int) -> sp.Expr:
    """r dh/dx^k computed in Cartesian coordinates, then written in theta, phi.

    This is what Eq. 9's middle step calls dh/dx_hat^k: (r/h^2) dh/dx^k = (1/h^2) dh/dx_hat^k.
    """
    X = cartesian.X
    hc = cartesian.h_cartesian(shape)
    grad = sp.diff(hc, X[k])
    point = {X[0]: r * UNIT[0], X[1]: r * UNIT[1], X[2]: r * UNIT[2]}
    return r * grad.subs(point)


def _polynomial_profile_value(expr: sp.Expr, f: sp.Function, piece: sp.Expr) -> sp.Expr:
    return expr.replace(f, sp.Lambda(q, piece)).doit()


# --- Checks ------------------------------------------------------------------------
def check_eq8():
    profile = monaghan_lattanzio()
    derived = profile.normalisation
    sym = sp.simplify(derived - EQ8_NORMALISATION) == 0
    pieces_ok = all(sp.expand(a - b) == 0 for (a, _), b in zip(profile.pieces, EQ8_PIECES))
    # Independent: the printed kernel integrated over a unit sphere by mpmath.
    with mpmath.workdps(30):
        f1 = sp.lambdify(q, EQ8_PIECES[0], "mpmath")
        f2 = sp.lambdify(q, EQ8_PIECES[1], "mpmath")
        kappa = sp.lambdify((), EQ8_NORMALISATION, "mpmath")()
        total = 4 * mpmath.pi * kappa * (mpmath.quad(lambda x: x**2 * f1(x), [0, 1])
                                         + mpmath.quad(lambda x: x**2 * f2(x), [1, 2]))
        numeric = abs(total - 1) < mpmath.mpf(10) ** -25
    ok = sym and numeric and pieces_ok
    return [Check(
        id="eq8", equation="Eq. 8", paper="w = f(r/h)/(π h³), f the M&L cubic spline",
        derived={"all": say("κ = 1/(4π m₂) = ", derived)},
        step_ok=ok, exact_ok=ok,
        evidence=say("SymPy: 1/(4π ∫ q² f dq) = ", derived, f"; mpmath: 4π ∫ q² w dq = {mpmath.nstr(total, 25)} "
                     f"for h = 1; profile continuous: {'yes' if profile.is_continuous() else 'no'}"),
        crosscheck=sym == numeric,
    )]


def check_eq9():
    """Eq. 9 against the gradient taken in Cartesian coordinates, for a rotated ellipsoid."""
    out = []
    f = sp.Function("f")
    piece = monaghan_lattanzio().pieces[0][0]
    details, ok_ratio, differs_full = [], True, True
    for shape in _test_shapes():
        for k in (0, 2):
            dh = _cartesian_dh_dxhat(shape, k)
            ratio = Integrand(shape, parse("chain-angular-ratio")).gradient(k)
            full = Integrand(shape, parse("consistent")).gradient(k)
            norm = 1 / (sp.pi * shape.h**3)
            dw_dq = norm * sp.Subs(sp.Derivative(f(q), q), q, r / shape.h)
            printed = printed_eq9(shape.h, dh, k, dw_dq)
            # Cartesian gradient, written in r, theta, phi.
            cart = cartesian.gradient(shape, parse("chain-angular-ratio"), k)
            point = {cartesian.X[i]: r * UNIT[i] for i in range(3)}
            cart = cart.subs(point)
            ranges = {"r": (0.05, 0.4)}  # inside the first piece for every test shape
            a = equal(_polynomial_profile_value(printed, f, piece),
                      _polynomial_profile_value(cart, f, piece), symbolic=False, ranges=ranges, samples=8)
            b = equal(_polynomial_profile_value(printed, f, piece),
                      _polynomial_profile_value(ratio, f, piece), symbolic=False, ranges=ranges, samples=8)
            d = equal(_polynomial_profile_value(printed, f, piece),
                      _polynomial_profile_value(full, f, piece), symbolic=False, ranges=ranges, samples=8)
            ok_ratio &= a.equal and b.equal
            differs_full &= not d.equal
            details.append(f"{shape.name} k={AXES[k]}: printed vs Cartesian {a.describe()}; "
                           f"vs full gradient {'equal' if d.equal else 'different'}")
    out.append(Check(
        id="eq9", equation="Eq. 9",
        paper="∂w/∂xᵏ = (x̂ᵏ/h - (1/h²) ∂h/∂x̂ᵏ) ∂w/∂(r/h)",
        derived={"paper": "equal to the gradient through r/h (Cartesian and spherical)",
                 "consistent": "adds f(r/h) d(1/(π h³))/dxᵏ = -3 f/(π h⁴) ∂h/∂xᵏ"},
        # Eq. 8's w is N(h) f(r/h): its derivative is the full gradient, as printed and exactly.
        step_ok=not differs_full, exact_ok=not differs_full,
        evidence=("Eq. 9 differentiates only r/h; with h = h(θ, φ) the normalisation "
                  "1/(π h³) depends on direction too and its derivative is dropped. " + "; ".join(details)),
        crosscheck=ok_ratio,
    ))
    return out


def check_eq10():
    """Oddness of dw/dx^k for even shapes, and its failure for an odd one."""
    f = sp.Function("f")
    piece = monaghan_lattanzio().pieces[0][0]
    rows, ok = [], True
    odd_shape = custom("egg", h0 * (1 + sp.cos(theta) / 3))
    for shape, expect in [(s, True) for s in _test_shapes()] + [(odd_shape, False)]:
        for name in ("chain-angular-ratio", "consistent"):
            g = Integrand(shape, parse(name)).gradient(2)
            flipped = g.subs({theta: sp.pi - theta, phi: phi + sp.pi}, simultaneous=True)
            cmp = equal(_polynomial_profile_value(flipped, f, piece), -_polynomial_profile_value(g, f, piece),
                        symbolic=False, ranges={"r": (0.05, 0.4)}, samples=8)
            even = shape.is_even()
            ok &= (cmp.equal == expect) and (even == expect)
            rows.append(f"{shape.name} ({name}): h even {even}, dw/dz odd {cmp.equal}")
    return [Check(
        id="eq10", equation="Eq. 10", paper="∂w/∂xᵏ is odd if h(x) = h(-x)",
        derived={"paper": "odd for even h", "consistent": "odd for even h"},
        step_ok=ok, exact_ok=ok,
        evidence="; ".join(rows), crosscheck=True,
    )]


def _profile_independence() -> tuple[str, bool]:
    """kappa m'_3 for every profile of the registry (SymPy), each against mpmath quadrature of
    kappa int q^3 f'(q) dq: integration by parts makes it -3/(4 pi) for any normalised profile
    that vanishes at its edge, so Eq. 11 and everything built on it do not depend on the profile."""
    from sphsym.model.profile import PROFILES

    rows, all_agree = [], True
    for name, make in PROFILES.items():
        prof = make()
        value_ = sp.simplify(prof.normalisation * prof.derivative_moment(3))
        with mpmath.workdps(30):
            total, lower = mpmath.mpf(0), 0
            for piece, upper in prof.pieces:
                g = sp.lambdify(q, q**3 * sp.diff(piece, q), "mpmath")
                total += mpmath.quad(g, [lower, int(upper)])
                lower = int(upper)
            numeric = total * mpmath.mpf(sp.N(prof.normalisation, 40))
            agree = abs(numeric - mpmath.mpf(sp.N(value_, 40))) < mpmath.mpf(10) ** -25
        rows.append(say(f"{name}: ", value_))
        all_agree = all_agree and agree
    return say("κ m'₃ = ", joined("; ", rows), f" (mpmath quadrature of each: {'agrees' if all_agree else 'DIFFERS'} "
               "to 1e-25)"), all_agree


def check_eq11():
    profile = monaghan_lattanzio()
    radial = sp.simplify(profile.normalisation * profile.derivative_moment(3))
    with mpmath.workdps(30):
        f1 = sp.lambdify(q, sp.diff(EQ8_PIECES[0], q), "mpmath")
        f2 = sp.lambdify(q, sp.diff(EQ8_PIECES[1], q), "mpmath")
        num = (mpmath.quad(lambda x: x**3 * f1(x), [0, 1]) + mpmath.quad(lambda x: x**3 * f2(x), [1, 2])) / mpmath.pi
        printed_num = sp.lambdify((), EQ11_RADIAL, "mpmath")()
        rad_num = abs(num - printed_num) < mpmath.mpf(10) ** -25
    rad_ok = sp.simplify(radial - EQ11_RADIAL) == 0
    independence, independent_numerically = _profile_independence()
    checks = [Check(
        id="eq11.radial", equation="Eq. 11, radial integral",
        paper="int_0^∞ dr r³ ∂w/∂(r/h) = -3h/(4 π)",
        derived={"all": say("κ m'₃ h = ", radial * sp.Symbol("h"))},
        step_ok=rad_ok, exact_ok=rad_ok,
        evidence=say("SymPy moment ", radial, f"; mpmath quadrature {mpmath.nstr(num, 20)}. Not specific to the "
                     "spline: ", independence),
        crosscheck=rad_ok == rad_num and independent_numerically,
    )]
    rows, ratio_ok, consistent_differs = [], True, True
    for shape in _test_shapes():
        for k, l in ((0, 0), (2, 2), (0, 2)):
            dh = _cartesian_dh_dxhat(shape, k).subs(r, 1)
            printed = printed_eq11(shape.h, dh, k, l)
            a = equal(printed, Integrand(shape, parse("chain-angular-ratio")).angular(k, l), symbolic=False)
            b = equal(printed, Integrand(shape, parse("consistent")).angular(k, l), symbolic=False)
            ratio_ok &= a.equal
            consistent_differs &= not b.equal
            rows.append(f"{shape.name} A_{AXES[k]}{AXES[l]}: ratio-gradient {a.describe()}; "
                        f"full gradient {'equal' if b.equal else 'different'}")
    vx = value("dvx", "2", convention="consistent", digits=20)
    vz = value("dvz", "1/2", convention="consistent", digits=20)
    checks.append(Check(
        id="eq11", equation="Eq. 11",
        paper="dvᵏ/dt = -3(γ−1)Cˡ/(4 π) int int sin(θ) (xᵏ xˡ - ∂h/∂xᵏ xˡ/h)",
        derived={"paper": "the same (gradient through r/h only)",
                 "consistent": "-3(γ−1)Cˡ/(4 π) int int sin(θ) xᵏ xˡ = -(γ−1) Cᵏ for every shape"},
        # Step: Eq. 9 as printed substituted; exact: the full gradient of Eq. 8's kernel.
        step_ok=ratio_ok, exact_ok=not consistent_differs,
        evidence=("Follows from Eq. 9 as printed; inherits its dropped derivative. With the full gradient "
                  "the ∂h/∂x̂ term is cancelled pointwise by the derivative "
                  "of 1/(π h³): integral of xˡ ∂w/∂xᵏ = -δₖₗ int w = -δₖₗ. "
                  f"Ellipsoid, consistent: dvx(2) = {vx.value} +/- {vx.error_bound}, "
                  f"dvz(1/2) = {vz.value} +/- {vz.error_bound}. " + "; ".join(rows)),
        crosscheck=ratio_ok,
    ))
    return checks


def check_spherical_and_iff():
    """The spherical result under every convention, and the 'if and only if' claim."""
    rows, ok = [], True
    for conv in ALL:
        I = Integrand(sphere(), conv)
        for k in (0, 2):
            v = sp.integrate(sp.integrate(I.angular(k, k) * sp.sin(theta), (phi, 0, 2 * sp.pi)), (theta, 0, sp.pi))
            ok &= sp.simplify(v + 1) == 0
        rows.append(conv.code)
    checks = [Check(
        id="claim.spherical", equation="text after Eq. 11",
        paper="spherical kernel: dvᵏ/dt = -(γ−1) Cᵏ",
        derived={c: "-(γ−1) Cᵏ" for c in CONVENTIONS},
        step_ok=ok, exact_ok=ok,
        evidence="SymPy double integral equals -1 for k = x, z under " + ", ".join(rows)
                 + "; the paper ellipsoid at ω = 1 is checked numerically in claim.omega1",
        crosscheck=True,
    )]
    checks.append(_check_iff())
    return checks


#: The amplitude of the Legendre-P4 shape of claim.iff, kept symbolic while the engine
#: derives (SymPy does not cancel exp(a) exp(-a) for a sum a, so h = h0 exp(0.2 P4) with
#: the number inside would leave r/h uncancelled); its value is put in afterwards.
_EPS = sp.Symbol("epsilon", positive=True)
IFF_EPS = sp.Rational(1, 5)
_PAIRS = ((0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2))


def _iff_shapes():
    """Shapes with dh/dx^k != 0: the paper's ellipsoid, a triaxial and a rotated one, and
    h = h0 exp(eps P4(cos theta)), even, axisymmetric and not an ellipsoid."""
    half = sp.Rational(1, 2)
    p4 = sp.legendre(4, sp.cos(theta))
    return [
        paper_ellipsoid(sp.Integer(2)),
        triaxial(half, sp.Integer(1), sp.Integer(2)),
        rotated((half, sp.Integer(1), sp.Integer(2)), pythagorean_rotation()),
        custom("exp-P4", h0 * sp.exp(_EPS * p4), {_EPS: "amplitude"}),
    ]


def _sphereintegral(expr: sp.Expr, grid) -> float:
    """int over the unit sphere of expr(theta, phi) (h_0 = 1, eps = IFF_EPS)."""
    import numpy as np

    return float(np.sum(grid[2] * _on_grid(expr, grid)))


def _on_grid(expr: sp.Expr, grid):
    """expr(theta, phi) at the rule's nodes (h_0 = 1, eps = IFF_EPS), as a float array."""
    import numpy as np

    T, P, _ = grid
    f = sp.lambdify((theta, phi), expr.subs({h0: 1, _EPS: IFF_EPS}), "numpy")
    with np.errstate(all="ignore"):
        return f(T, P) * np.ones_like(T)


def _moment_matrix(shape, conv, grid, units) -> dict[tuple[int, int], float] | None:
    """M_kl = int x^l dw/dx^k d^3x = int sin(theta) A_kl; None where the convention is
    undefined for the shape (the reciprocal Jacobian of a phi-dependent h).  The
    reciprocal reading is singular off the diagonal, so only M_kk is formed there.  ``units``:
    x_hat^l on the rule's nodes (:func:`_on_grid`)."""
    import numpy as np

    if not conv.is_vector_field and shape.h.has(phi):
        return None  # the engine raises ConventionError for axis z, after a slow symmetry test
    integ = Integrand(shape, conv)
    pairs = _PAIRS if conv.is_vector_field else _PAIRS[:3]
    try:  # A_kl = x_hat^l B_k: the engine's radial integral once per k, not once per (k, l)
        weights = {k: _on_grid(integ.first_moment_weight(k), grid) for k in sorted({k for k, _ in pairs})}
        # B_k on the nodes once per k (SymPy's printing of a rotated shape's B_k is most of the cost), times x_hat^l
        return {(k, l): float(np.sum(grid[2] * (units[l] * weights[k]))) for k, l in pairs}
    except ConventionError:
        return None


def _check_iff() -> Check:
    """'Eq. 11 satisfies the momentum equation if and only if dh/dx^k = 0': the 'only if'
    against four non-spherical shapes under every convention.

    Under Eq. 11 as printed (chain Jacobian, r/h-only gradient) the sphere-surface
    integration by parts gives int (dh/dx_hat^k) x_hat^l / h dOmega
    = int ln(h) (3 x_hat^k x_hat^l - delta_kl) dOmega, so dv^k/dt = -(gamma-1)C^k exactly
    when ln h has no l = 2 spherical harmonic; h0 exp(eps P4) is such a shape.
    """
    grid = sphere_product_rule()
    units = [_on_grid(UNIT[l], grid) for l in range(3)]
    shapes = _iff_shapes()
    hits: dict[str, list[str]] = {}
    rows, identity_ok = [], True
    for conv in ALL:
        hits[conv.code] = []
        for shape in shapes:
            m = _moment_matrix(shape, conv, grid, units)
            if m is None:
                rows.append(f"{shape.name} {conv.code}: undefined")
                continue
            dev = max(abs(v + (1 if k == l else 0)) for (k, l), v in m.items())
            if dev < 1e-10:
                hits[conv.code].append(shape.name)
            rows.append(f"{shape.name} {conv.code}: max|M + delta| " + ("< 1e-10" if dev < 1e-10 else f"= {dev:.1e}"))
            if conv.code == "chain-angular-ratio":  # independent: the ln h identity above
                for (k, l), v in m.items():
                    delta = int(k == l)
                    rhs = -delta + 3 / (4 * float(sp.pi)) * _sphereintegral(
                        sp.log(shape.h) * (3 * UNIT[k] * UNIT[l] - delta), grid)
                    identity_ok &= abs(v - rhs) < 1e-9
    # Exact for every eps: SymPy integrates the P4 shape's printed Eq. 11 to -1.
    p4 = shapes[-1]
    integ = Integrand(p4, parse("chain-angular-ratio"))
    exact_p4 = [sp.simplify(sp.integrate(sp.integrate(sp.expand(integ.angular(k, k)) * sp.sin(theta),
                                                      (phi, 0, 2 * sp.pi)), (theta, 0, sp.pi)))
                for k in (0, 2)]
    printed, full = hits["chain-angular-ratio"], hits[CONVENTIONS["consistent"].code]
    return Check(
        id="claim.iff", equation="text after Eq. 11",
        paper="Eq. 11 satisfies the momentum equation if and only if ∂h/∂xᵏ = 0",
        derived={conv: "-(γ−1)Cᵏ for " + (", ".join(found) or "none of the non-spherical shapes")
                 for conv, found in hits.items()} | {name: ", ".join(hits[c.code]) or "none"
                                                     for name, c in CONVENTIONS.items()},
        # 'Only if' holds when no shape with dh/dx^k != 0 gives -(gamma-1)C^k.
        step_ok=not printed, exact_ok=not full,
        evidence=(f"Counterexamples to 'only if' (∂h/∂xᵏ ≠ 0, M_kl = -δₖₗ to 1e-10): Eq. 11 as printed "
                  f"(chain-angular-ratio): {', '.join(printed) or 'none'}; consistent: {', '.join(full) or 'none'}. "
                  f"h = h0 exp(eps P4(cos θ)), eps = {IFF_EPS}, is even, axisymmetric and not an ellipsoid, and "
                  f"Eq. 11 as printed gives M_xx, M_zz = {exact_p4[0]}, {exact_p4[1]} for every eps (SymPy): "
                  "int (∂h/∂x̂ᵏ) x̂ˡ/h dΩ = int ln h (3 x̂ᵏ x̂ˡ - δₖₗ) dΩ vanishes "
                  "whenever ln h has no l = 2 harmonic (checked against the quadrature for every shape: "
                  f"{identity_ok}). Ellipsoids have one, so the r/h-only gradient misses -(γ−1)Cᵏ for them; "
                  "the full gradient gives it for every normalised shape (divergence theorem). "
                  "Product-grid quadrature (96 Gauss-Legendre u x 64 φ) of the engine's A_kl: " + "; ".join(rows)),
        crosscheck=identity_ok and all(sp.simplify(v + 1) == 0 for v in exact_p4) == ("exp-P4" in printed),
    )


def _definition(id_: str, eq: str, paper: str, why: str) -> Check:
    return Check(id=id_, equation=eq, paper=paper, derived={"all": "-"}, evidence=why,
                 step_ok=None, exact_ok=None)


def check_eq1_7():
    """Eqs. 1-7: definitions and premises, and the steps that can be checked."""
    out = [
        _definition("eq1", "Eq. 1", "<f> = int d³x' f w", "The SPH smoothing, a definition."),
        _definition("eq2", "Eq. 2", "dv/dt = -(1/ρ) dp/dx", "The momentum equation, a premise."),
        _definition("eq3", "Eq. 3", "SPH momentum equation",
                    "Takes p/ρ² outside the smoothing integral: an approximation of standard SPH, not an "
                    "identity; its last line (integration by parts) holds for any compact w."),
    ]
    rr, th, ph = sp.symbols("r theta phi", positive=True)
    cart = sp.Matrix([rr * sp.sin(th) * sp.cos(ph), rr * sp.sin(th) * sp.sin(ph), rr * sp.cos(th)])
    jac = sp.simplify(cart.jacobian([rr, th, ph]).det())
    ok4 = sp.simplify(jac - rr**2 * sp.sin(th)) == 0
    out.append(Check(id="eq4", equation="Eq. 4", paper="d³x = r² sin(θ) dr dtheta dphi",
                     derived={"all": say(jac)}, step_ok=ok4, exact_ok=ok4,
                     evidence="Jacobian determinant of (r, θ, φ) -> x by SymPy."))
    x = sp.Symbol("x")
    u, rho = sp.Function("u")(x), sp.Function("rho")(x)
    lhs = -sp.diff((gamma - 1) * u * rho, x) / rho
    rhs = -(gamma - 1) * (sp.diff(u, x) + u / rho * sp.diff(rho, x))
    cmp5 = equal(sp.simplify(lhs - rhs), sp.Integer(0), symbolic=True, samples=1)
    ok5 = sp.simplify(lhs - rhs) == 0
    out.append(Check(id="eq5", equation="Eq. 5", paper="dv/dt = -(γ−1)(du/dx + (u/ρ) drho/dx)",
                     derived={"all": "p = (γ−1) u ρ in Eq. 2"}, step_ok=ok5, exact_ok=ok5,
                     evidence="SymPy: difference simplifies to 0. " + cmp5.describe()))
    out.append(_definition("eq6", "Eq. 6", "ρ, u linear about the origin", "The linear-expansion premise."))
    # Eq. 7: the constant terms drop when int dw/dx^k = 0 (even h, Eq. 10).
    shape = paper_ellipsoid(sp.Rational(1, 2))
    zeroth = []
    for name in ("chain-angular-ratio", "consistent"):
        a = sp.integrate(sp.expand(Integrand(shape, parse(name)).angular(2, None)), (phi, 0, 2 * sp.pi))
        f = sp.lambdify(theta, (a * sp.sin(theta)).subs(h0, 1), "mpmath")
        with mpmath.workdps(20):
            zeroth.append(mpmath.quad(f, [0, mpmath.pi / 2, mpmath.pi]))
    ok7 = all(abs(z) < 1e-15 for z in zeroth)
    out.append(Check(id="eq7", equation="Eq. 7",
                     paper="(γ−1)(du/dxˡ + (u/ρ) drho/dxˡ) int xˡ ∂w/∂xᵏ (odd terms dropped)",
                     derived={"all": f"int dw/dz d³x = {mpmath.nstr(zeroth[0], 3)}, {mpmath.nstr(zeroth[1], 3)}"},
                     step_ok=ok7, exact_ok=ok7,
                     evidence="The constant 2u_0 multiplies int ∂w/∂xᵏ, zero for the even ellipsoid (engine "
                              "integrand, mpmath) under both gradients; the rest is Eq. 6 substituted."))
    out.append(_definition("eq12", "Eq. 12", "Cˡ = du/dxˡ + (u/ρ) drho/dxˡ", "A definition."))
    return out


CHECKS = [
    ("eq1-7", check_eq1_7),
    ("eq8", check_eq8),
    ("eq9", check_eq9),
    ("eq10", check_eq10),
    ("eq11", check_eq11),
    ("spherical", check_spherical_and_iff),
]

__all__ = ["CHECKS", "omega"]
