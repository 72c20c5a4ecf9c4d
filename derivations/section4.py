"""Eqs. 22-24 (naive scaling, Section 3's end) and Section 4, Eqs. 25-29, as printed and checked."""

from __future__ import annotations

from fractions import Fraction
from functools import lru_cache

import mpmath
import sympy as sp

from sphsym.api.analysis import roots
from sphsym.api.checks import Check, say
from sphsym.api.values import value
from sphsym.evaluation.backends import compile_expr
from sphsym.evaluation.compare import equal
from sphsym.model.conventions import parse
from sphsym.model.shape import h0, paper_ellipsoid, theta
from sphsym.symbolic.integrand import Integrand
from sphsym.symbolic.noise import derive as derive_noise
from sphsym.symbolic.noise import noise_expression

from ._helpers import XHAT, Notation, Parens, Power, angular_integral, c, chain_steps, gamma, integral, omega, phi, s, unevaluated

# --- The paper, as printed ---------------------------------------------------------
A = omega**3 * s**2 + c**2
D = omega * s**2 + c**2 / omega**2
BRACKET = 1 - (omega**3 - 1) / A
EQ25 = [  # the volume factor, line by line
    -3 * (gamma - 1) / (2 * h0**3) * (paper_ellipsoid().h ** 3 / 3) * 2 * sp.pi * s,  # int dr dphi done
    -sp.pi * (gamma - 1) * paper_ellipsoid().h ** 3 * s / h0**3,
    -sp.pi * omega**3 * (gamma - 1) * s / A ** sp.Rational(3, 2),
]
EQ26 = [
    sp.Rational(3, 2) * (gamma - 1) * s * c**2 * BRACKET * A ** sp.Rational(3, 2) / (sp.pi * omega**3 * (gamma - 1) * s),
    3 * c**2 * A ** sp.Rational(3, 2) / (2 * sp.pi * omega**3) * BRACKET,
]
_B = sp.Integral(s * c**2 * BRACKET, (theta, 0, sp.pi))
_J = sp.Integral(c**4 * A**3 / omega**6 * BRACKET**2, (theta, 0, sp.pi))
EQ28 = [  # E_z,corr, lines 2 to 4 (line 1 is the definition)
    (sp.Integral(s * c**2, (theta, 0, sp.pi)) ** 2
     * sp.Integral(s * (c**2 - h0 * s * c * (omega - 1 / omega**2) / D ** sp.Rational(3, 2) / s
                        * c / (h0 * D ** sp.Rational(-1, 2))), (theta, 0, sp.pi)) ** -2
     * sp.Integral(9 * c**4 * A**3 / (4 * sp.pi**2 * omega**6) * BRACKET**2, (theta, 0, sp.pi))
     * sp.Integral(9 * c**4 / (4 * sp.pi**2), (theta, 0, sp.pi)) ** -1) ** sp.Rational(1, 2),
    4 * sp.pi / 3 * sp.sqrt(8 / (3 * sp.pi)) / _B * sp.sqrt(_J),
    sp.Rational(2, 3) * sp.sqrt(8 / (3 * sp.pi)) / _B * sp.sqrt(_J),
]
EQ29 = [
    sp.sqrt(sp.Integral(9 * c**4 * A**3 / (4 * sp.pi**2 * omega**6) * BRACKET**2, (theta, 0, sp.pi))
            / sp.Integral(9 * c**4 / (4 * sp.pi**2), (theta, 0, sp.pi))),
    sp.sqrt(sp.Integral(9 * c**4 * A**3 / (4 * sp.pi**2 * omega**6) * BRACKET**2, (theta, 0, sp.pi))
            / (sp.Rational(9, 4) / sp.pi**2 * 3 * sp.pi / 8)),
    sp.sqrt(8 / (3 * sp.pi)) * sp.sqrt(_J),
]
#: The printed equations by ledger id, for typesetting (the report and ``sphsym show``).
PRINTED = {
    **{f"eq25.line{i}": e for i, e in enumerate(EQ25, 1)},
    **{f"eq26.line{i}": e for i, e in enumerate(EQ26, 1)},
    **{f"eq28.line{i}": e for i, e in enumerate(EQ28, 2)},
    **{f"eq29.line{i}": e for i, e in enumerate(EQ29, 2)},
}

_U = sp.UnevaluatedExpr
_h, _Cl = sp.Symbol("h"), sp.Symbol("C^l")


def _acceleration_at(where: str, latex: str) -> Notation:
    return Notation(f"dv^k/dt|_{where}", rf"\left. \frac{{dv^{{k}}}}{{dt}} \right|_{{{latex}}}")


def _eq19_bracket(k: str, l: str) -> sp.Expr:
    """(x_hat^k x_hat^l - dh/dtheta dtheta/dx_hat^k x_hat^l/h), the bracket of Eqs. 19, 22 and 23."""
    return XHAT[k] * XHAT[l] - sp.Derivative(_h, theta) * sp.Derivative(theta, XHAT[k]) * _U(XHAT[l] / _h)


def _eq22(axis: str) -> sp.Expr:
    return unevaluated(lambda: sp.Eq(sp.Symbol(f"S^{axis}{axis}"), _acceleration_at("1", r"\omega=1")
                                     * Power(_acceleration_at("omega", r"\omega"), -1)))


_C_K, _C_Z = sp.symbols("C^k C_z")


def _shown_eq25_26() -> dict[str, sp.Expr]:
    """Eqs. 25-26 as the paper sets them (evaluation off); a test checks each against EQ25/EQ26 with
    the integrals done, C = 1 and h the ellipsoid's."""
    r = sp.Symbol("r", positive=True)
    volume = 3 * (gamma - 1) * _C_K / (2 * h0**3)
    a = omega**3 * s**2 + c**2
    bracket = 1 - (omega**3 - 1) / a
    return {
        "eq25.line1": -_U(volume) * integral(r**2 * s, (phi, 0, 2 * sp.pi), (r, 0, _h)),
        "eq25.line2": -_U(sp.pi * (gamma - 1) * _h**3 * _C_K / h0**3) * s,
        "eq25.line3": -_U(sp.pi * omega**3 * (gamma - 1) * _C_K * s / Power(a, sp.Rational(3, 2))),
        "eq26.line1": _U(3 * (gamma - 1) * _C_Z / 2) * s * c**2 * Parens(bracket)
        * _U(Power(a, sp.Rational(3, 2)) / (sp.pi * omega**3 * (gamma - 1) * _C_Z * s)),
        "eq26.line2": _U(3 * c**2 * Power(a, sp.Rational(3, 2)) / (2 * sp.pi * omega**3)) * Parens(bracket),
    }


SHOWN = unevaluated(_shown_eq25_26)
PRINTED.update(SHOWN)
#: Eqs. 22-24 as the paper sets them (typeset only).
PRINTED.update({
    "eq22.Sxx": _eq22("x"), "eq22.Szz": _eq22("z"),
    "eq23": unevaluated(lambda: sp.Eq(Notation("dv^k/dt_corr", r"\frac{dv^{k}}{dt}_{\mathrm{corr}}"), -_U(
        3 * (gamma - 1) * _Cl * sp.Symbol("S^pq") * sp.Symbol("delta_kpqr") / (4 * sp.pi))
        * angular_integral(sp.sin(theta) * _eq19_bracket("r", "l")))),
    "eq24": sp.Eq(sp.Symbol("delta_kpqr"), sp.Piecewise(
        (1, sp.And(*(sp.Eq(a, b) for a, b in zip(sp.symbols("k p q"), sp.symbols("p q r"), strict=True)))),
        (0, True))),
})

EZCORR_INDEFINITE_AT = "1.36"


@lru_cache(maxsize=4096)
def _numeric(expr: sp.Expr, w: str, t: str = "0.7") -> mpmath.mpf:
    """Value at omega = w (and theta = t where theta is free), gamma = 5/3, h_0 = 1, 30 digits.
    Kept per process: a chain compares each line with the same derived target at the same
    points, and its evidence prints both again.

    Each printed Integral is done by mpmath tanh-sinh on the compiled integrand (SymPy's
    own N() of an Integral re-evaluates the expression tree at every node: minutes).
    """
    subs = {omega: sp.Rational(w), gamma: sp.Rational(5, 3), h0: 1}
    e = expr.subs(subs)
    if theta in e.free_symbols - {sym for i in e.atoms(sp.Integral) for sym in i.variables}:
        e = e.subs(theta, sp.Rational(t))
    with mpmath.workdps(30):
        done = {}
        for one in e.atoms(sp.Integral):
            (var, lo, hi), = one.limits
            f = compile_expr(one.function, (var,), "mpmath")
            a, b = (mpmath.mpf(sp.N(x, 40)) for x in (lo, hi))
            done[one] = sp.Float(mpmath.quad(f, [a, (a + b) / 2, b]), 35)
        return mpmath.mpf(sp.N(e.xreplace(done), 30))


def _line_checks(eq: str, lines: list[sp.Expr], derived: sp.Expr, what: str,
                 points=(("0.5", "0.4"), ("0.8", "1.3"), ("2", "2.6")), first: int = 1,
                 magnitude: bool = False, exact: sp.Expr | None = None) -> list[Check]:
    """Each printed line against the derived expression, by value at several (omega, theta).

    ``derived`` is what the previous printed lines give (the step); ``exact`` is the same
    quantity under exact calculus (consistent), or None where no gradient enters and the
    two coincide.  ``magnitude`` compares |line| (a printed square root carried as a
    signed factor).
    """
    def close(expr: sp.Expr, target: sp.Expr) -> bool:
        # SymPy's N() of a printed Integral is good to about 15 digits.
        return all(abs((abs(_numeric(expr, w, t)) if magnitude else _numeric(expr, w, t))
                       - _numeric(target, w, t)) < mpmath.mpf(10) ** -12 for w, t in points)

    ok_lines = [close(expr, derived) for expr in lines]
    exact_lines = ok_lines if exact is None else [close(expr, exact) for expr in lines]
    steps = chain_steps(["exact" if ok else "neither" for ok in ok_lines])
    out = []
    for i, (expr, (step_ok, resumes), exact_ok) in enumerate(zip(lines, steps, exact_lines), 1):
        label = i + first - 1
        against = f"against {what} at (ω, θ) = {', '.join(f'({w}, {t})' for w, t in points)}: " + ", ".join(
            f"{mpmath.nstr(_numeric(expr, w, t), 12)} vs {mpmath.nstr(_numeric(derived, w, t), 12)}"
            for w, t in points)
        if exact is not None:
            against += "; exact calculus (consistent) gives " + ", ".join(
                mpmath.nstr(_numeric(exact, w, t), 12) for w, t in points)
        out.append(Check(
            id=f"{eq}.line{label}", equation=f"Eq. {eq[2:]}, line {label}", paper=str(expr)[:200],
            derived={"paper": "equal" if step_ok else "different",
                     "consistent": "equal" if exact_ok else "different"},
            step_ok=step_ok, exact_ok=exact_ok, resumes=resumes, evidence=against,
        ))
    return out


def check_eq22_24():
    out = []
    consistent_roots = {}
    for q, axis in (("Sxx", "x"), ("Szz", "z")):
        found = {n: roots("dv" + axis, parse(n), 20) for n in ("paper", "consistent")}
        consistent_roots[axis] = found["consistent"]
        singular = {n: ", ".join(r.value[:12] for r in rs) or "none" for n, rs in found.items()}
        v = {n: value(q, "2", convention=n, digits=15) for n in ("paper", "consistent")}
        # Independent: the printed ratio of Eq. 22, (4 pi/3) / int int sin(...), by quadrature.
        k = 0 if axis == "x" else 2
        integ = Integrand(paper_ellipsoid(), parse("paper")).reduced(k, k)
        f = sp.lambdify((theta,), (integ / (-sp.Rational(3, 4) / sp.pi)).subs(omega, 2), "mpmath")
        with mpmath.workdps(30):
            printed_ratio = (4 * mpmath.pi / 3) / mpmath.quad(f, [0, mpmath.pi / 2, mpmath.pi])
        cross = abs(printed_ratio - mpmath.mpf(v["paper"].value)) < 1e-13
        out.append(Check(
            id=f"eq22.{q}", equation="Eq. 22", paper=f"S^{axis}{axis} = dv|_1 (dv|_omega)^-1",
            derived={n: f"S(2) = {v[n].value}; singular at {singular[n]}" for n in v},
            # Step: the printed ratio is dv|_1/dv|_omega of the printed Eqs. 20-21; exact: it is
            # the S of exact calculus (which is 1).
            step_ok=cross, exact_ok=abs(printed_ratio - mpmath.mpf(v["consistent"].value)) < 1e-13,
            evidence=(f"arb closed form reciprocal against the printed ratio (4 π/3)/int int by mpmath: "
                      f"{mpmath.nstr(printed_ratio, 16)}. Under consistent S = {v['consistent'].value} "
                      "(1 identically): the printed ratio inherits Eq. 19's error."),
            crosscheck=bool(cross),
        ))
    # Eq. 23: S dv|_omega = dv|_1 wherever S is finite, under either reading.
    corrected = {}
    for n in ("paper", "consistent"):
        sv = Fraction(value("Szz", "2", convention=n, digits=20).value)
        dv = Fraction(value("dvz", "2", convention=n, digits=20).value)
        one = Fraction(value("dvz", "1", convention=n, digits=20).value)
        corrected[n] = abs(sv * dv - one) < Fraction(1, 10**15)
    out.append(Check(
        id="eq23", equation="Eq. 23", paper="dv_corr = S dv: the scaled acceleration",
        derived={"paper": "-(γ−1)Cᵏ wherever S is finite", "consistent": "-(γ−1)Cᵏ (S = 1)"},
        step_ok=corrected["paper"], exact_ok=corrected["consistent"],
        evidence="By construction S dv|_ω = dv|_1 (arb at ω = 2, z component: "
                 + "; ".join(f"{n} {'holds' if ok else 'fails'}" for n, ok in corrected.items())
                 + "); undefined at the roots of dv (claim.S_singular).",
    ))
    out.append(Check(
        id="eq24", equation="Eq. 24", paper="delta_kpqr = 1 if k = p = q = r else 0",
        derived={"all": "definition"}, step_ok=None, exact_ok=None,
        evidence="A definition; it selects the diagonal Sᵏᵏ.",
    ))
    paper_roots = {a: roots("dv" + a, parse("paper"), 20) for a in "xz"}
    out.append(Check(
        id="claim.S_singular", equation="text after Eq. 24", paper="S^pq goes to infinity for a particular ω",
        derived={"paper": f"at {paper_roots['x'][0].value[:14]} (x), {paper_roots['z'][0].value[:14]} (z)",
                 "consistent": "never: S = 1"},
        # S = dv|_1/dv|_omega is infinite exactly where dv|_omega has a root.
        step_ok=bool(paper_roots["x"] and paper_roots["z"]),
        exact_ok=bool(consistent_roots["x"] or consistent_roots["z"]),
        evidence="S = dv|_1/dv|_omega is infinite exactly at the certified roots of the printed Eqs. 20-21; "
                 "under exact calculus dv|_omega = dv|_1 has no root on 1e-6..1e6.",
    ))
    return out


def check_eq25_27():
    shape = paper_ellipsoid()
    volume_derived = -sp.pi * (gamma - 1) * shape.h**3 * sp.sin(theta) / h0**3
    out = _line_checks("eq25", EQ25, volume_derived, "-π (γ−1) h³ sin/h₀³ (engine shape)")
    # Also the radial/phi integral itself, symbolically.
    r = sp.Symbol("r", positive=True)
    hh = sp.Symbol("H", positive=True)
    inner = sp.integrate(sp.integrate(r**2, (r, 0, hh)) * 2 * sp.pi, (sp.Symbol("p"), 0, 1))
    ok_inner = sp.simplify(inner - 2 * sp.pi * hh**3 / 3) == 0
    out[0].evidence = say(out[0].evidence, "; ∫₀ʰ r² dr ∫ dφ = ", inner, f" ({'ok' if ok_inner else 'differs'})")
    noise = derive_noise(parse("paper"))
    out += _line_checks("eq26", EQ26, noise.contribution, "I_z derived (engine Eq. 21 integrand / Eq. 25)",
                        exact=derive_noise(parse("consistent")).contribution)
    out.append(Check(
        id="eq27", equation="Eq. 27", paper="I_z,corr = S_zz I_z", derived={"all": "definition"},
        step_ok=None, exact_ok=None, evidence="A definition of the corrected contribution.",
    ))
    return out


def check_eq28_29():
    ez = noise_expression(parse("paper"))
    ez_exact = noise_expression(parse("consistent"))  # S_zz = 1 there, so E_z,corr = E_z
    szz_abs = sp.Abs(sp.Rational(2, 3) / _B)  # |S_zz| = (2/3)/|int sin cos^2 (...)|
    derived_corr = szz_abs * ez
    pts = (("0.5", "0"), ("2", "0"))
    out = _line_checks("eq28", EQ28, derived_corr, "|S_zz| E_z derived, compared in magnitude", pts,
                       first=2, magnitude=True, exact=ez_exact)
    out += _line_checks("eq29", EQ29, ez, "E_z from the closed form of int I_z²", pts, first=2, exact=ez_exact)
    # Signs: lines 3-4 of Eq. 28 carry the sign of 1/int(...), that of S_zz.
    line4 = {w: _numeric(EQ28[-1], w) for w in ("0.5", "2")}
    szz = {n: {w: float(value("Szz", w, convention=n, digits=10).value) for w in line4} for n in ("paper", "consistent")}
    signs = {n: all((line4[w] > 0) == (szz[n][w] > 0) for w in line4) for n in szz}
    out.append(Check(
        id="eq28.sign", equation="Eq. 28", paper="E_z,corr written with [int ...]⁻¹ (lines 3-4)",
        derived={"paper": f"printed line 4 at ω = 0.5, 2: {mpmath.nstr(line4['0.5'], 10)}, "
                          f"{mpmath.nstr(line4['2'], 10)}; S_zz: {szz['paper']['0.5']:.6g}, {szz['paper']['2']:.6g}",
                 "consistent": f"S_zz: {szz['consistent']['0.5']:.6g}, {szz['consistent']['2']:.6g}"},
        step_ok=signs["paper"], exact_ok=signs["consistent"],
        evidence="The square root of line 1 makes E_z,corr a magnitude; the printed lines 3-4 carry the sign of "
                 "S_zz (positive below the root of dv_z, negative above). sphsym reports E_z,corr >= 0 "
                 "(Ezcorr) and the sign through Szz. Under exact calculus S_zz = 1 > 0 and the sign change "
                 "is the printed Eq. 21's.",
    ))
    return out


def _finite(estimate) -> bool:
    return mpmath.isfinite(mpmath.mpf(estimate.value))


def check_section4_claims():
    out = []
    paper_root = roots("dvz", parse("paper"), 20)[0].value
    near = {k: float(value("Ezcorr", str(sp.Rational(paper_root) * (1 + sp.Rational(1, 10**k))), digits=5).value)
            for k in (4, 8)}
    # A simple pole: shrinking the distance by 1e4 multiplies E_z,corr by about 1e4.
    blew_up = near[8] / near[4] > 1e3
    cons = value("Ezcorr", "1.36", convention="consistent", digits=10)
    out.append(Check(
        id="claim.Ezcorr_indefinite", equation="text after Eq. 29",
        paper=f"E_z,ω,corr is indefinite at ω = {EZCORR_INDEFINITE_AT} where dv_z/dt = 0",
        derived={"paper": f"pole at {paper_root[:14]}: {near[4]:.4g} at root*(1+1e-4), {near[8]:.4g} at root*(1+1e-8)",
                 "consistent": f"finite: {cons.value} at 1.36"},
        # Step: the printed E_z,corr has a pole at the printed root; exact: S_zz = 1, no pole.
        step_ok=blew_up, exact_ok=not _finite(cons),
        evidence="S_zz is singular at the root of the printed Eq. 21 (arb detects dv_z's enclosure containing 0); "
                 "under consistent S = 1.",
    ))
    vals = {n: [float(value("Ez", w, convention=n, digits=10).value) for w in ("0.5", "0.7", "1", "1.4", "2")]
            for n in ("paper", "consistent")}
    f = sp.lambdify((theta,), (derive_noise(parse("paper")).contribution ** 2).subs(omega, sp.Rational(1, 2)), "mpmath")
    with mpmath.workdps(20):
        q = mpmath.sqrt(mpmath.quad(f, [0, mpmath.pi / 2, mpmath.pi])
                        / (mpmath.quad(lambda t: (3 * mpmath.cos(t) ** 2 / (2 * mpmath.pi)) ** 2, [0, mpmath.pi])))
    # "Grows fast for omega < 1": decreasing on [0.5, 1] and at least 5x the spherical value at 0.5.
    grows = {n: v[0] > v[1] > v[2] and v[0] > 5 * v[2] for n, v in vals.items()}
    out.append(Check(
        id="claim.Ez_grows", equation="text after Eq. 29", paper="E_z grows fast when ω is smaller than one",
        derived={n: "E_z(0.5, 0.7, 1, 1.4, 2) = " + ", ".join(f"{x:.4g}" for x in v) for n, v in vals.items()},
        step_ok=grows["paper"], exact_ok=grows["consistent"],
        evidence=f"closed form of int I_z² (SymPy) in arb; mpmath quadrature at ω = 0.5: {mpmath.nstr(q, 12)}",
        crosscheck=abs(q - vals["paper"][0]) < 1e-8,
    ))
    e1 = equal(noise_expression(parse("paper")).subs(omega, 1), sp.Integer(1))
    e1_exact = equal(noise_expression(parse("consistent")).subs(omega, 1), sp.Integer(1))
    out.append(Check(
        id="claim.Ez_one", equation="Eqs. 28-29 at ω = 1", paper="E_z,1 = E_z,1,corr = 1 (relative to a sphere)",
        derived={"all": "1"}, step_ok=e1.equal, exact_ok=e1_exact.equal,
        evidence=e1.describe() + "; exact calculus (consistent): " + e1_exact.describe(),
    ))
    return out


CHECKS = [
    ("eq22-24", check_eq22_24),
    ("eq25-27", check_eq25_27),
    ("eq28-29", check_eq28_29),
    ("section4-claims", check_section4_claims),
]
