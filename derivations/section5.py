"""Section 5, The Two Body Interaction: Eqs. 30-35 as printed, Eq. 32 under each reading,
and the claims of Sections 2, 5 and 6 about evenness and the tensor H."""

from __future__ import annotations

import mpmath
import sympy as sp

from sphsym.api.checks import Check, say
from sphsym.evaluation.compare import equal
from sphsym.model.conventions import parse
from sphsym.model.profile import PROFILES
from sphsym.model.shape import custom, h0, pythagorean_rotation, rotated, theta
from sphsym.symbolic import cartesian
from sphsym.symbolic.integrand import Integrand, phi_integral
from sphsym.symbolic.twobody import VARIANTS, cartesian_check, coefficient

from ._helpers import gamma

# --- The paper, as printed ---------------------------------------------------------
m, ui, uj, rhoi, rhoj = sp.symbols("m u_i u_j rho_i rho_j", positive=True)
EQ30_FACTOR = [  # the prefactor of dw/dx^k in Eq. 30, line by line
    m / rhoj * ((gamma - 1) * ui * rhoi / rhoi**2 * rhoj + (gamma - 1) * uj * rhoj / rhoj),
    m * (gamma - 1) * (ui / rhoi + uj / rhoj),
]
EQ32_COEFFICIENT = sp.Rational(56, 15)
EQ32_RADIAL = -sp.Rational(7, 10) / sp.pi


_F, _FP = sp.symbols("f f'")  # f(r/h) and f'(r/h): equal for (i, j) and (j, i) since r is
#: The printed equations by ledger id, for typesetting (the report and ``sphsym show``).
PRINTED = {
    "eq30": EQ30_FACTOR[-1],
    "eq32": EQ32_COEFFICIENT * (gamma - 1) * sp.Symbol("u") * sp.Symbol(r"\partial h/\partial \hat{x}^k") / h0**2,
    "eq32.radial": EQ32_RADIAL,
}


def _pair_term(xi, xj, hi, hj, dhi, dhj, averaged: bool, full: bool = False):
    """Eq. 30 (or Eq. 33) gradient of w_ij, component z, over the common 1/(pi h^3).

    ``full`` adds the derivative of the normalisation, -3 f dh/dx^k / h (Eq. 9 drops it).
    """
    d = [a - b for a, b in zip(xi, xj)]
    rr = sp.sqrt(sum(c**2 for c in d))
    H, dH = (hi + hj, dhi + dhj) if averaged else (hi, dhi)
    term = (d[2] / (H * rr) - rr * dH / H**2) * _FP
    return term - 3 * _F * dH / H if full else term


def _eq9_is_exact() -> tuple[bool, sp.Expr]:
    """Whether Eq. 9's gradient is the derivative of Eq. 8's w = f(r/h)/(pi h^3) for a
    position-dependent h, and the residual (derivative minus Eq. 9)."""
    xs = sp.symbols("x y z", real=True)
    h = sp.Function("h", positive=True)(*xs)
    f = sp.Function("f")
    rr = sp.sqrt(sum(v**2 for v in xs))
    w = f(rr / h) / (sp.pi * h**3)
    eq9 = (xs[2] / (h * rr) - rr * sp.diff(h, xs[2]) / h**2) * sp.Subs(
        sp.Derivative(f(sp.Symbol("u")), sp.Symbol("u")), sp.Symbol("u"), rr / h) / (sp.pi * h**3)
    residual = sp.simplify((sp.diff(w, xs[2]) - eq9).doit())
    return residual == 0, residual


def check_eq30():
    cmp = equal(EQ30_FACTOR[0], EQ30_FACTOR[1])
    eq9_exact, residual = _eq9_is_exact()
    out = [Check(
        id="eq30", equation="Eq. 30", paper="m(γ−1)(u_i/rho_i + u_j/rho_j)(x_ij/(h_i r) - r dh/dx|_i/h_i²) ∂w/∂(r/h)",
        derived={"paper": "prefactor " + cmp.describe(), "consistent": "adds -3 f ∂h/∂xᵏ/(π h⁴) (Eq. 9)"},
        # Step: Eqs. 3 and 9 as printed give it; exact: only if Eq. 9 is the derivative of Eq. 8's w.
        step_ok=cmp.equal, exact_ok=cmp.equal and eq9_exact,
        evidence=say("p = (γ−1) u ρ gives the prefactor; the gradient is Eq. 9's (its last factor inherits "
                     "the dropped normalisation derivative: ∂w/∂z − Eq. 9 = ", residual, "). The text cites “Eqs. 3 "
                     "and 18” for it and calls it “Eq. 22” after: Eq. 9 and Eq. 30 are meant."),
    )]
    xi = sp.symbols("x_i y_i z_i", real=True)
    xj = sp.symbols("x_j y_j z_j", real=True)
    hh, dh = sp.symbols("h g", positive=True)
    for averaged, cid, what in ((False, "claim.pair_symmetric", "Eq. 30 with h_i = h_j, dh_i = dh_j"),
                                (True, "claim.eq33_conserves.position", "Eq. 33 (h and dh/dx averaged), dh/dx read "
                                 "as a gradient in position (Eq. 31: the same at both ends of the pair)")):
        hi, hj, dhi, dhj = (hh, hh, dh, dh) if not averaged else sp.symbols("h_i h_j g_i g_j", positive=True)
        a = _pair_term(xi, xj, hi, hj, dhi, dhj, averaged)
        b = _pair_term(xj, xi, hj, hi, dhj, dhi, averaged)
        # Momentum: m dv_ij + m dv_ji = 0 needs the factor to be odd under i <-> j.
        antisym = equal(a + b, sp.Integer(0), symbolic=True)
        residual = sp.simplify(a + b)
        exact_sum = sp.simplify(_pair_term(xi, xj, hi, hj, dhi, dhj, averaged, full=True)
                                + _pair_term(xj, xi, hj, hi, dhj, dhi, averaged, full=True))
        out.append(Check(
            id=cid, equation="text after Eq. 30" if not averaged else "Eq. 33",
            paper=("symmetric in i and j (momentum conserved) if h_i = h_j and dh/dx|_i = dh/dx|_j"
                   if not averaged else "averaging h and dh/dx conserves the momentum"),
            derived={"paper": say("dv_ij + dv_ji factor = ", residual), "consistent": say("dv_ij + dv_ji factor = ", exact_sum)},
            # Step: with Eq. 9's gradient as printed; exact: with the normalisation's derivative too.
            step_ok=antisym.equal, exact_ok=exact_sum == 0,
            evidence=(f"{what}: x_ij/r is odd under i ↔ j but r ∂h/∂xᵏ is even, so the pair forces do not "
                      f"cancel unless ∂h/∂xᵏ = 0 ({antisym.describe()}). The paper's 'dv_ij = dv_ji' is "
                      f"the wrong condition: conservation needs dv_ij = -dv_ji."),
        ))
    out.append(_eq33_directional(xi, xj))
    return out


def _eq33_directional(xi, xj) -> Check:
    """Eq. 33 with dh/dx read as Eq. 9 reads it: h = h_0 s(x_hat) a function of the pair's direction
    (here the paper's ellipsoid, each particle with its own h_0), differentiated along x_i for the
    force on i and along x_j for the force on j.  Then h is even and dh/dx odd under i <-> j."""
    w, a0, b0 = sp.symbols("omega h_0i h_0j", positive=True)

    def h_of(d, scale):  # the paper's ellipsoid (Eqs. 13-15) in the direction of d
        r2 = sum(c**2 for c in d)
        return scale / sp.sqrt((w * (d[0]**2 + d[1]**2) + d[2]**2 / w**2) / r2)

    def term(x, y, full=False):  # the force on the particle at x from the one at y
        d = [p - q for p, q in zip(x, y)]
        hx, hy = h_of(d, a0 if x is xi else b0), h_of(d, b0 if x is xi else a0)
        return _pair_term(x, y, hx, hy, sp.diff(hx, x[2]), sp.diff(hy, x[2]), True, full=full)

    step, exact = equal(term(xi, xj) + term(xj, xi), sp.Integer(0)), equal(
        term(xi, xj, True) + term(xj, xi, True), sp.Integer(0))
    return Check(
        id="claim.eq33_conserves.direction", equation="Eq. 33",
        paper="averaging h and dh/dx conserves the momentum",
        derived={"paper": "dv_ij + dv_ji factor: " + step.describe(),
                 "consistent": "dv_ij + dv_ji factor, with the normalisation's derivative: " + exact.describe()},
        step_ok=step.equal, exact_ok=exact.equal,
        evidence=("Eq. 33 (h and dh/dx averaged), dh/dx read as Eq. 9 reads it: h = h₀ s(x̂) of the pair's "
                  "direction (the paper's ellipsoid, h₀ per particle), differentiated along the particle's own "
                  "position. s is even and ds/dx odd under i ↔ j, so every term of the pair factor is odd and "
                  f"the forces cancel ({step.describe()}; with the normalisation's derivative {exact.describe()}). "
                  "The verdict depends on the reading: as a gradient in position (claim.eq33_conserves.position) "
                  "r dh/dx is even and they do not."),
    )


def check_eq31_35():
    out = [Check(id="eq31", equation="Eq. 31", paper="h = h_0 + dh/dxˡ|_0 xˡ", derived={"all": "definition"},
                 step_ok=None, exact_ok=None,
                 evidence="The premise of Eq. 32; its readings are the Eq. 32 variants.")]
    from sphsym.model.profile import monaghan_lattanzio

    prof = monaghan_lattanzio()
    radial = prof.normalisation * prof.derivative_moment(2)
    with mpmath.workdps(30):
        num = sum(mpmath.quad(sp.lambdify(sp.Symbol("q", nonnegative=True), sp.Symbol("q", nonnegative=True) ** 2
                                          * sp.diff(p, sp.Symbol("q", nonnegative=True)), "mpmath"), [lo, int(hi)])
                  for (p, hi), lo in zip(prof.pieces, (0, 1))) / mpmath.pi
        ok_num = abs(num - mpmath.mpf(-7) / (10 * mpmath.pi)) < 1e-25
    out.append(Check(
        id="eq32.radial", equation="Eq. 32, third line", paper="int_0^∞ dr r² ∂w/∂(r/h) = -7/(10 π)",
        # A radial moment of the profile: no gradient reading enters, so the two verdicts agree.
        derived={"all": str(radial)}, step_ok=radial == EQ32_RADIAL, exact_ok=radial == EQ32_RADIAL,
        evidence=(f"kappa m'_2 = {radial} (SymPy); mpmath quadrature {mpmath.nstr(num, 20)}. Specific to the spline: "
                  + "; ".join(f"{n}: {sp.N(f().normalisation * f().derivative_moment(2), 12)}"
                              if f().pieces[0][0].has(sp.exp) else f"{n}: {f().normalisation * f().derivative_moment(2)}"
                              for n, f in PROFILES.items())),
        crosscheck=bool(ok_num),
    ))
    coeffs = {v: coefficient(v) for v in VARIANTS}
    checks = {}
    for v in VARIANTS:
        try:
            checks[v] = cartesian_check(v)
        except ValueError:
            checks[v] = None
    cross = all(abs(checks[v] - float(coeffs[v].value)) < 1e-4 for v in VARIANTS if checks[v] is not None)
    # Step: the paper's own definitions.  Eq. 9 defines d/dx_hat^k as r d/dx^k, so
    # d x_hat^n/d x_hat^k = delta^nk - x_hat^n x_hat^k (direction-ratio-true-xhat, 14/5), and
    # line 2 takes h out of the r-integral, which holds only for a direction-only h (Eq. 31's
    # h_0 + g.x gives 3: position-ratio).  56/15 needs d x_hat^n/d x_hat^k = delta, the x_hat^k
    # treated as free variables (direction-ratio-delta-xhat).
    # Exact: Eq. 31's h = h_0 + g.x with the full gradient of Eq. 8's kernel.
    by_definition = coeffs["direction-ratio-true-xhat"].value
    delta = coeffs["direction-ratio-delta-xhat"].value
    paper_ok = by_definition == EQ32_COEFFICIENT
    exact_ok = coeffs["position-full"].value == EQ32_COEFFICIENT
    others = ", ".join(f"{coeffs[v].value} ({v})" for v in VARIANTS
                       if v not in ("direction-ratio-true-xhat", "direction-ratio-delta-xhat"))
    rows = [f"{v}: {coeffs[v].value}" + (f" (Cartesian {checks[v]:.6f})" if checks[v] is not None else
                                         " (isotropic sphere moments; no Cartesian counterpart)") for v in VARIANTS]
    out.append(Check(
        id="eq32", equation="Eq. 32", paper=f"dvᵏ/dt = {EQ32_COEFFICIENT} (γ−1) u (∂h/∂x̂ᵏ)/h_0²",
        derived={"paper": f"{by_definition}", "consistent": f"{coeffs['position-full'].value}",
                 **{v: str(coeffs[v].value) for v in VARIANTS}},
        step_ok=paper_ok, exact_ok=exact_ok,
        evidence=(f"Line 5 sets ∂x̂ⁿ/∂x̂ᵏ = delta; with Eq. 9's own ∂/∂x̂ᵏ = r ∂/∂xᵏ it is "
                  f"delta - x̂ⁿ x̂ᵏ and the coefficient is {by_definition} (direction-ratio-true-xhat), "
                  f"not the printed {EQ32_COEFFICIENT}, which only the free-variable reading gives ({delta}, "
                  "direction-ratio-delta-xhat). Line 2 takes h out of the r-integral, valid only for an h that "
                  f"varies with direction alone; Eq. 31's h = h_0 + g.x gives {coeffs['position-ratio'].value} "
                  f"(position-ratio). Other readings: {others}; exact calculus (position-full, divergence theorem) "
                  f"gives {coeffs['position-full'].value}. The coefficient depends on the profile (through kappa "
                  "m'_2): "
                  + "; ".join(f"{n} {sp.nsimplify(coefficient('direction-ratio-true-xhat', f()).value)}"
                              if not f().pieces[0][0].has(sp.exp) else
                              f"{n} {sp.N(coefficient('direction-ratio-true-xhat', f()).value, 8)}"
                              for n, f in PROFILES.items()) + ". "
                  + "; ".join(rows)),
        crosscheck=bool(cross),
    ))
    xs = sp.symbols("x y z", real=True)
    Hs = sp.Function("h_i")(*xs) + sp.Function("h_j")(*xs)
    rr = sp.sqrt(sum(v**2 for v in xs))
    printed33 = xs[2] / (rr * Hs) - rr * sp.diff(Hs, xs[2]) / Hs**2
    step33 = sp.simplify(sp.diff(rr / Hs, xs[2]) - printed33) == 0
    eq9_exact, _ = _eq9_is_exact()
    out.append(Check(
        id="eq33", equation="Eq. 33", paper="[x/(r (h_i+h_j)) - r (dh_i+dh_j)/(h_i+h_j)²] dw/d[r/(h_i+h_j)]",
        derived={"all": "the Eq. 9 gradient of r/H with H = h_i + h_j"},
        # Step: the printed bracket is d(r/H)/dx^k (SymPy); exact: Eq. 9's gradient is not the
        # derivative of the kernel, here with H in place of h (as in eq30).
        step_ok=step33, exact_ok=step33 and eq9_exact,
        evidence="d(r/H)/dxᵏ = xᵏ/(r H) - r dH/dxᵏ / H² with H = h_i + h_j, dH = dh_i + dh_j: as printed. "
                 "H is the sum, not the mean (h_i + h_j)/2, so the support is doubled unless f is rescaled; "
                 "under consistent the normalisation's derivative is missing as in Eq. 9.",
    ))
    for cid, eq, text in (("eq34", "Eq. 34", "S_ij^pq with h averaged (the subscripts i, j are lost in print)"),
                          ("eq35", "Eq. 35", "dv_i = m(γ−1)u delta_kpqr/ρ sum_j S_ij^pq dw/dx^r_j")):
        out.append(Check(id=cid, equation=eq, paper=text, derived={"all": "-"}, step_ok=None, exact_ok=None,
                         evidence="The paper gives no result to check (“The expression is not analysed”); "
                                  "it is Eq. 22's scaling with h -> h_i + h_j."))
    out.append(Check(
        id="claim.varying_h_errors", equation="text after Eq. 32",
        paper="with constant pressure the acceleration is not zero if h varies over the kernel",
        derived={"paper": f"{coeffs['direction-ratio-true-xhat'].value} (γ−1)u G/h0²",
                 "consistent": "0 for every reading with the full gradient"},
        step_ok=coeffs["direction-ratio-true-xhat"].value != 0, exact_ok=coeffs["position-full"].value != 0,
        evidence="Nonzero only for the r/h-only gradient (Eq. 9); the exact gradient integrates to 0. "
                 + "; ".join(rows),
        crosscheck=bool(cross),
    ))
    return out


def _zeroth_and_first(shape, name):
    """(int dw/dz d^3x, int z dw/dz d^3x) for an axisymmetric shape, by mpmath on the engine's integrand."""
    integ = Integrand(shape, parse(name))
    out = []
    for l in (None, 2):
        a = phi_integral(sp.expand(integ.angular(2, l)))  # sp.integrate over phi, term by term
        f = sp.lambdify(theta, (a * sp.sin(theta)).subs(h0, 1), "mpmath")
        with mpmath.workdps(20):
            out.append(mpmath.quad(f, [0, mpmath.pi / 2, mpmath.pi]))
    return out


def check_evenness_and_H():
    egg = custom("egg", h0 * (1 + sp.cos(theta) / 4))
    ratio = _zeroth_and_first(egg, "chain-angular-ratio")
    full = _zeroth_and_first(egg, "consistent")
    # Independent: Cartesian-gradient quadrature of the same moments.
    cart = cartesian.moment(egg, parse("consistent"), 2, 2, n_u=200)
    ok_full = abs(full[0]) < 1e-15 and abs(full[1] + 1) < 1e-15
    out = [Check(
        id="claim.even_kernel", equation="Sect. 2 end, Sect. 6",
        paper="for the SPH approximations to be valid w has to be an even function (h even)",
        derived={"paper": f"egg h = h0(1 + cos/4): int dw/dz = {mpmath.nstr(ratio[0], 8)}, int z dw/dz = {mpmath.nstr(ratio[1], 8)}",
                 "consistent": "egg: |int dw/dz| " + ("< 1e-15" if abs(full[0]) < 1e-15 else f"= {mpmath.nstr(full[0], 3)}")
                               + f", int z dw/dz = {mpmath.nstr(full[1], 15)}"},
        # The claim holds where an odd shape breaks the approximation: under Eq. 9 (step), not exactly.
        step_ok=abs(ratio[0]) > 1e-6, exact_ok=not ok_full,
        evidence=("With Eq. 9's gradient an odd shape leaves a constant term (int ∂w/∂xᵏ ≠ 0). With the exact "
                  "gradient int ∂w/∂xᵏ = 0 and int xˡ ∂w/∂xᵏ = -δₖₗ for any normalised kernel, even or "
                  f"not (divergence theorem); Cartesian quadrature for the egg: {cart:.10f}."),
        crosscheck=abs(cart - float(full[1])) < 1e-8,
    )]
    half = sp.Rational(1, 2)
    rot = rotated((half, sp.Integer(1), sp.Integer(2)), pythagorean_rotation())
    vals = [cartesian.moment(rot, parse("consistent"), k, k, n_u=300, n_phi=128) for k in (0, 2)]
    off = cartesian.moment(rot, parse("consistent"), 0, 2, n_u=300, n_phi=128)
    ok = rot.is_even() and all(abs(v + 1) < 1e-6 for v in vals) and abs(off) < 1e-6
    out.append(Check(
        id="claim.H_diagonal", equation="Sect. 6", paper="the tensor H has to be diagonal",
        derived={"paper": "a rotated ellipsoid (H not diagonal in the lab frame) is even",
                 "consistent": f"rotated ellipsoid: A_xx = {vals[0]:.8f}, A_zz = {vals[1]:.8f}, A_xz = {off:.1e}"},
        # Step: the paper's argument needs only evenness, which a rotated ellipsoid has;
        # exact: the rotated ellipsoid gives -delta_kl under the full gradient.
        step_ok=not rot.is_even(), exact_ok=not ok,
        evidence="Any ellipsoid xᵀ H⁻² x = 1 with symmetric H is even, which is all the paper's argument uses; "
                 "H is diagonal only in its own frame. Cartesian-gradient quadrature (consistent) gives -δₖₗ.",
        crosscheck=True,
    ))
    return out


CHECKS = [
    ("eq30", check_eq30),
    ("eq31-35", check_eq31_35),
    ("evenness", check_evenness_and_H),
]
