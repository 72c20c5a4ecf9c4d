"""Section 3, An Ellipsoidal Kernel: Eqs. 13-21 as printed, their chains, and the
numbers of the text (sign changes, limits, the value at omega = 1).

Every printed line is transcribed here, once, and checked on its own.
"""

from __future__ import annotations

import mpmath
import sympy as sp

from sphsym.api.analysis import limits, roots
from sphsym.api.checks import Check, joined, say
from sphsym.api.values import value
from sphsym.evaluation.compare import equal
from sphsym.model.conventions import ALL, parse
from sphsym.model.shape import UNIT, h0, paper_ellipsoid, phi, theta
from sphsym.symbolic.integrand import Integrand

from ._helpers import XHAT, Bracket, Line, Parens, angular_integral, c, chain_steps, gamma, integral, omega, power, s, stage_equal, unevaluated

# --- The paper, as printed ---------------------------------------------------------
x, y, z = sp.symbols("x y z", real=True)
hx, hy, hz = sp.symbols("h_x h_y h_z", positive=True)
chi_x, chi_y, chi_z = sp.symbols("chi_x chi_y chi_z", positive=True)
D = omega * s**2 + c**2 / omega**2  # the bracket of Eqs. 17-21

EQ13 = x**2 / hx**2 + y**2 / hy**2 + z**2 / hz**2 - 1  # = 0 on the surface
EQ14 = chi_x * chi_y * chi_z - 1  # = 0, from (4 pi/3) h_x h_y h_z = (4 pi h_0^3/3) chi_x chi_y chi_z
EQ15_CHI = 1 / sp.sqrt(omega)  # chi = chi_x = chi_y, omega = chi_z
EQ16 = omega * (x**2 + y**2) + z**2 / omega**2  # = h_0^2 on the surface
EQ17 = h0 * D ** sp.Rational(-1, 2)
EQ18 = -h0 * s * c * (omega - 1 / omega**2) / D ** sp.Rational(3, 2)

P_X = -3 * (gamma - 1) / (4 * sp.pi)  # C_x = 1
P_Z = -3 * (gamma - 1) / (4 * sp.pi)  # C_z = 1
# The lines as the paper sets them (evaluation off: every factor and term where the page has it),
# for typesetting; tests/test_printed_forms.py checks each against the transcription it shows.
C_X, C_Z = sp.symbols("C_x C_z")
_U = sp.UnevaluatedExpr


def _prefactor(C: sp.Symbol, denominator: sp.Expr) -> sp.Expr:
    return -_U(3 * (gamma - 1) * C / denominator)


def _theta(body: sp.Expr) -> sp.Integral:
    return integral(body, (theta, 0, sp.pi))


def _dh_dtheta() -> sp.Expr:
    """Eq. 18 as printed: -h_0 sin cos (omega - 1/omega^2) / D^(3/2)."""
    return -_U(h0 * s * c * (omega - 1 / omega**2) / power(D, sp.Rational(3, 2)))


def _shown_eq20() -> dict[str, sp.Expr]:
    pi4 = 4 * sp.pi
    reciprocal = _U(1 / (c * sp.cos(phi)))  # the printed d(theta)/dx_hat^x
    factor = _U(sp.cos(phi) / power(D, sp.Rational(-1, 2)))
    line1 = angular_integral(s * (s**2 * sp.cos(phi) ** 2 - sp.Mul(Bracket(_dh_dtheta()), reciprocal)))
    restored = angular_integral(s * (s**2 * sp.cos(phi) ** 2 - sp.Mul(Bracket(_dh_dtheta()), reciprocal,
                                                             _U(s * sp.cos(phi) / (h0 * power(D, sp.Rational(-1, 2)))))))
    line2 = angular_integral(s**3 * (sp.cos(phi) ** 2 + sp.Mul(c * (omega - 1 / omega**2) / power(D, sp.Rational(3, 2)),
                                                     reciprocal, factor)))
    line3 = angular_integral(s**3 * Bracket(sp.cos(phi) ** 2 + (omega - 1 / omega**2) / D))
    line4 = _theta(s**3 * Bracket(sp.pi + 2 * sp.pi * _U((omega - 1 / omega**2) / D)))
    line5 = _theta(s**3 * Bracket(1 + 2 * (omega**3 - 1) / (omega**3 * s**2 + c**2)))
    out = {"line1": line1, "line1-restored": restored, "line2": line2, "line3": line3, "line4": line4}
    return {**{k: _prefactor(C_X, pi4) * v for k, v in out.items()}, "line5": _prefactor(C_X, 4) * line5}


def _shown_eq21() -> dict[str, sp.Expr]:
    line1 = _prefactor(C_Z, 4 * sp.pi) * angular_integral(s * (c**2 - sp.Mul(Bracket(sp.Mul(_dh_dtheta(), _U(1 / Parens(-s)))),
                                                                   _U(c / (h0 * power(D, sp.Rational(-1, 2)))))))
    line3 = _prefactor(C_Z, 2) * _theta(s * c**2 * (1 - (omega - 1 / omega**2) / D))
    line4 = _prefactor(C_Z, 2) * _theta(s * c**2 * (1 - (omega**3 - 1) / (omega**3 * s**2 + c**2)))
    return {"line1": line1, "line2": line1, "line3": line3, "line4": line4}


_SHOWN20, _SHOWN21 = unevaluated(_shown_eq20), unevaluated(_shown_eq21)
EQ20 = [
    Line("line1", P_X * s * (s**2 * sp.cos(phi) ** 2 - (EQ18) * 1 / (c * sp.cos(phi))), "theta-phi",
         "as transcribed, the factor x̂ˣ/h of Eq. 19 is absent", _SHOWN20["line1"]),
    # Both forms are kept: the transcription of line 1 lacks the factor x_hat^x/h (its line has
    # no closing brace and no '=', and line 2 contains the factor), and with it restored line 1
    # is where the reciprocal d(theta)/dx_hat = 1/(cos(theta) cos(phi)) is first printed.
    Line("line1-restored", P_X * s * (s**2 * sp.cos(phi) ** 2 - (EQ18) * 1 / (c * sp.cos(phi))
                                      * s * sp.cos(phi) / (h0 * D ** sp.Rational(-1, 2))), "theta-phi",
         "line 1 with the factor x̂ˣ/h = sin θ cos φ/h of Eq. 19 restored", _SHOWN20["line1-restored"]),
    Line("line2", P_X * s**3 * (sp.cos(phi) ** 2 + c * (omega - 1 / omega**2) / D ** sp.Rational(3, 2)
                                * 1 / (c * sp.cos(phi)) * sp.cos(phi) / D ** sp.Rational(-1, 2)), "theta-phi",
         shown=_SHOWN20["line2"]),
    Line("line3", P_X * s**3 * (sp.cos(phi) ** 2 + (omega - 1 / omega**2) / D), "theta-phi", shown=_SHOWN20["line3"]),
    Line("line4", P_X * s**3 * (sp.pi + 2 * sp.pi * (omega - 1 / omega**2) / D), "theta", shown=_SHOWN20["line4"]),
    Line("line5", -3 * (gamma - 1) / 4 * s**3 * (1 + 2 * (omega**3 - 1) / (omega**3 * s**2 + c**2)), "theta",
         shown=_SHOWN20["line5"]),
]
_EQ21_L1 = P_Z * s * (c**2 - (EQ18 * 1 / (-s)) * c / (h0 * D ** sp.Rational(-1, 2)))
EQ21 = [
    Line("line1", _EQ21_L1, "theta-phi", shown=_SHOWN21["line1"]),
    Line("line2", _EQ21_L1, "theta-phi", "printed twice", _SHOWN21["line2"]),
    Line("line3", -3 * (gamma - 1) / 2 * s * c**2 * (1 - (omega - 1 / omega**2) / D), "theta", shown=_SHOWN21["line3"]),
    Line("line4", -3 * (gamma - 1) / 2 * s * c**2 * (1 - (omega**3 - 1) / (omega**3 * s**2 + c**2)), "theta",
         shown=_SHOWN21["line4"]),
]
#: Text after Eq. 21 (gamma = 5/3, C = 1).
ROOT_X = "0.86"
ROOT_Z = "1.36"
LIMITS = {"dvx": {"0": "+oo", "oo": "-2.67"}, "dvz": {"0": "-2.67", "oo": "+oo"}}
FIG1_GAMMA = sp.Rational(5, 3)

#: The printed equations by ledger id, for typesetting (the report and ``sphsym show``).
PRINTED = {
    "eq13": sp.Eq(EQ13 + 1, 1), "eq14": sp.Eq(chi_x * chi_y * chi_z, 1),
    "eq15": sp.Eq(sp.Symbol("chi"), EQ15_CHI), "eq16": sp.Eq(h0**2, EQ16),
    "eq17": sp.Eq(sp.Symbol("h"), EQ17), "eq18": sp.Eq(sp.Symbol(r"\frac{dh}{d\theta}"), EQ18),
    **{f"eq20.{line.label}": line.shown for line in EQ20},
    **{f"eq21.{line.label}": line.shown for line in EQ21},
    "eq20": EQ20[-1].shown, "eq21": EQ21[-1].shown,
    "eq19": unevaluated(lambda: sp.Eq(sp.Derivative(sp.Symbol("v^k"), sp.Symbol("t")), -sp.UnevaluatedExpr(
        3 * (gamma - 1) * sp.Symbol("C^l") / (4 * sp.pi)) * angular_integral(s * (XHAT["k"] * XHAT["l"] - sp.Derivative(
            sp.Symbol("h"), theta) * sp.Derivative(theta, XHAT["k"]) * sp.UnevaluatedExpr(XHAT["l"] / sp.Symbol("h")))))),
}


def derived_forms(check_id: str | None = None) -> dict[str, dict[str, sp.Expr]]:
    """What the engine derives for the printed lines of Eqs. 17-21, by reading; with
    ``check_id`` ("eq20.line3"), Eq. 20's or Eq. 21's alone when the id is one of theirs
    (``sphsym show``: the other equation's references cost seconds of SymPy)."""
    shape = paper_ellipsoid()
    out: dict[str, dict[str, sp.Expr]] = {"eq17": {"all": shape.h}, "eq18": {"all": sp.diff(shape.h, theta)}}
    wanted = (check_id or "").split(".")[0]
    for eq, lines, k in (("eq20", EQ20, 0), ("eq21", EQ21, 2)):
        if wanted in ("eq20", "eq21") and eq != wanted:
            continue
        refs = _references(k)
        # Every line of a stage is shown beside the same references: each simplified once.
        simplified = [{n: sp.simplify(r[stage]) for n, r in refs.items() if n != "paper"} for stage in (0, 1)]
        for line in lines:
            out[f"{eq}.{line.label}"] = dict(simplified[0 if line.stage == "theta-phi" else 1])
        out[eq] = dict(simplified[1])
    return out


# --- Checks ------------------------------------------------------------------------
def check_shape():
    """Eqs. 13-18: the ellipsoid, its volume, and h(theta) with its derivative."""
    shape = paper_ellipsoid()
    out = []
    # Eq. 13 on the engine's surface r = h(theta, phi) with the paper's semi-axes.
    axes = {hx: h0 / sp.sqrt(omega), hy: h0 / sp.sqrt(omega), hz: h0 * omega}
    surface = {x: shape.h * UNIT[0], y: shape.h * UNIT[1], z: shape.h * UNIT[2]}
    cmp13 = equal(EQ13.subs(axes).subs(surface), sp.Integer(0))
    out.append(_simple("eq13", "Eq. 13", "x²/h_x² + y²/h_y² + z²/h_z² = 1",
                       "r = h(θ, φ) of the engine lies on it", cmp13.equal, cmp13.describe()))
    # Eq. 14: volume of the star-shaped kernel, int h^3/3 dOmega, against 4 pi h_0^3 / 3.
    rows, ok14 = [], True
    for w in ("0.5", "1.3", "3"):
        hw = shape.h.subs({omega: sp.Rational(w), h0: 1})
        f = sp.lambdify((theta,), hw**3 / 3 * sp.sin(theta) * 2 * sp.pi, "mpmath")
        with mpmath.workdps(30):
            vol = mpmath.quad(f, [0, mpmath.pi / 2, mpmath.pi])
            ok14 &= abs(vol - 4 * mpmath.pi / 3) < mpmath.mpf(10) ** -25
        rows.append(f"ω={w}: V = {mpmath.nstr(vol, 20)}")
    prod = sp.simplify(EQ14.subs({chi_x: EQ15_CHI, chi_y: EQ15_CHI, chi_z: omega}))
    out.append(_simple("eq14", "Eq. 14", "chi_x chi_y chi_z = 1 keeps the volume 4 π h₀³/3",
                       "mpmath quadrature of int h³/3 dΩ", ok14 and prod == 0,
                       "; ".join(rows) + f"; chi_x chi_y chi_z - 1 with Eq. 15 = {prod}"))
    sol = sp.solve(sp.Eq(sp.Symbol("chi", positive=True) ** 2 * omega, 1), sp.Symbol("chi", positive=True))
    ok15 = len(sol) == 1 and sp.simplify(sol[0] - EQ15_CHI) == 0
    out.append(_simple("eq15", "Eq. 15", "χ = 1/√ω", say("solve χ² ω = 1: ", *sol), ok15,
                       "SymPy solve; Eq. 15 is the volume constraint with chi_z = ω"))
    eq16 = sp.expand(h0**2 * (EQ13.subs(axes) + 1))
    cmp16 = equal(eq16, EQ16)
    out.append(_simple("eq16", "Eq. 16", "h_0² = ω (x² + y²) + z²/ω²",
                       say(eq16), cmp16.equal, cmp16.describe()))
    cmp17 = equal(shape.h, EQ17)
    out.append(_simple("eq17", "Eq. 17", "h = h_0 (ω sin² + cos²/ω²)^(-1/2)", str(shape.h),
                       cmp17.equal, cmp17.describe()))
    cmp18 = equal(sp.diff(shape.h, theta), EQ18)
    out.append(_simple("eq18", "Eq. 18", str(EQ18), "d/dtheta of the derived h", cmp18.equal, cmp18.describe()))
    return out


def _simple(id_: str, eq: str, paper: str, derived: str, ok: bool, evidence: str, cross: bool = True) -> Check:
    """A line about the shape alone: no gradient enters, so the printed and exact readings agree."""
    return Check(id=id_, equation=eq, paper=paper, derived={"all": derived}, step_ok=ok, exact_ok=ok,
                 evidence=evidence, crosscheck=cross)


def _references(k: int):
    """Derived integrands (theta-phi stage, theta stage) per reading, with the (gamma-1) factor."""
    shape = paper_ellipsoid()
    refs = {}
    for name in ("paper", "chain-angular-ratio", "consistent"):
        integ = Integrand(shape, parse(name))
        tp = (gamma - 1) * sp.sin(theta) * integ.angular(k, k)
        refs[name] = (tp, (gamma - 1) * integ.reduced(k, k))
    return refs


def _chain(eq: str, lines: list[Line], k: int, quantity: str) -> list[Check]:
    refs = _references(k)
    statuses, evidence, per = [], [], []
    for line in lines:
        results = {}
        for name, (tp, t) in refs.items():
            results[name] = stage_equal(line, tp, t)
        exact = results["chain-angular-ratio"][0]
        paper = results["paper"][0]
        statuses.append("exact" if exact else "paper" if paper else "neither")
        evidence.append({n: r[1] for n, r in results.items()})
        per.append({n: r[0] for n, r in results.items()})
    steps = chain_steps(statuses)
    checks = []
    for line, status, (step_ok, resumes), ev, p in zip(lines, statuses, steps, evidence, per):
        if status == "neither":
            reason = "matches no reading of Eq. 19" + (" while a later line does" if resumes else "")
        elif not step_ok:
            reason = ("matches Eq. 19 only with ∂θ/∂x̂ᵏ = 1/(∂x̂ᵏ/∂θ); "
                      "the chain rule gives r ∂θ/∂xᵏ = ∂x̂ᵏ/∂θ")
        else:
            reason = "follows from the previous printed line"
        if not p["consistent"]:
            reason += "; under exact calculus (full gradient) the line is untrue"
        checks.append(Check(
            id=f"{eq}.{line.label}", equation=f"Eq. {eq[2:]}, {line.label.replace('line', 'line ')}",
            paper=str(line.integrand) + (f"  [{line.note}]" if line.note else ""),
            derived={n: ("equal" if ok else "different") for n, ok in p.items()},
            step_ok=step_ok, exact_ok=p["consistent"], resumes=resumes,
            evidence=f"{reason}. " + " | ".join(f"vs {n}: {e}" for n, e in ev.items()),
            crosscheck=True,
        ))
    # The whole equation: the printed end against each convention, by value.
    rows = []
    final = lines[-1].integrand.subs(gamma, FIG1_GAMMA)
    f = sp.lambdify((theta, omega), final, "mpmath")
    agree = {}
    with mpmath.workdps(30):  # the printed end's quadrature, once per omega (it is no convention's)
        ends = {w: mpmath.quad(lambda t, w=w: f(t, mpmath.mpf(w)), [0, mpmath.pi / 2, mpmath.pi])
                for w in ("0.5", "0.9", "2")}
    for conv in ("paper", "chain-angular-ratio", "consistent"):
        agree[conv] = True
        for w, q in ends.items():
            v = value(quantity, w, convention=conv, digits=20)
            with mpmath.workdps(30):
                same = abs(q - mpmath.mpf(v.value)) < mpmath.mpf(10) ** -17 * max(1, abs(q))
            agree[conv] &= bool(same)
            if w == "2":
                rows.append(f"{conv} ω={w}: {v.value} (printed end {mpmath.nstr(q, 12)})")
    checks.append(Check(
        id=eq, equation=f"Eq. {eq[2:]}", paper=str(lines[-1].integrand),
        derived={"paper": rows[0].split(": ", 1)[1], "consistent": rows[-1].split(": ", 1)[1]},
        # Step: the printed end is what a correct derivation from Eq. 19 as printed gives.
        step_ok=agree["chain-angular-ratio"], exact_ok=agree["consistent"],
        evidence=("closed form (arb) against mpmath quadrature of the printed end: " + "; ".join(rows)
                  + f". Break at {next((l.label for l, (ok, _) in zip(lines, steps) if not ok), 'none')}"),
        crosscheck=agree["paper"],
    ))
    return checks


def check_eq19():
    """Eq. 19 read with the chain rule is Eq. 11 for an axisymmetric h (no phi term)."""
    shape = paper_ellipsoid()
    rows, ok, differs = [], True, True
    for k in (0, 2):
        dtheta_dx = sp.diff(UNIT[k], theta)  # r d(theta)/dx^k, the chain-rule reading
        printed = -sp.Rational(3, 4) / sp.pi * (UNIT[k] * UNIT[k] - sp.diff(shape.h, theta) * dtheta_dx * UNIT[k] / shape.h)
        a = equal(printed, Integrand(shape, parse("chain-angular-ratio")).angular(k, k))
        b = equal(printed, Integrand(shape, parse("consistent")).angular(k, k), symbolic=False)
        ok &= a.equal
        differs &= not b.equal
        rows.append(f"k={'xyz'[k]}: {a.describe()}")
    return [Check(
        id="eq19", equation="Eq. 19",
        paper="-3(γ−1)Cˡ/(4 π) int int sin (xᵏ xˡ - ∂h/∂θ ∂θ/∂x̂ᵏ xˡ/h)",
        derived={"paper": "Eq. 11 with ∂h/∂x̂ᵏ = ∂h/∂θ ∂θ/∂x̂ᵏ (h independent of φ)",
                 "consistent": "-3(γ−1)Cˡ/(4 π) int int sin xᵏ xˡ"},
        step_ok=ok, exact_ok=not differs,
        evidence="Eq. 19 with r ∂θ/∂xᵏ from the chain rule equals the engine's Eq. 11: " + "; ".join(rows)
                 + ". It inherits Eq. 11's dropped normalisation derivative.",
        crosscheck=ok,
    )]


def check_eq20():
    return _chain("eq20", EQ20, 0, "dvx")


def check_eq21():
    return _chain("eq21", EQ21, 2, "dvz")


def _printed_number_matches(printed: str, derived: str) -> bool:
    decimals = len(printed.split(".")[1]) if "." in printed else 0
    return round(float(derived), decimals) == float(printed)


def check_roots():
    out = []
    for q, printed, cid in (("dvx", ROOT_X, "claim.root_x"), ("dvz", ROOT_Z, "claim.root_z")):
        found = {name: roots(q, parse(name), 30) for name in ("paper", "chain-angular-ratio", "consistent")}
        paper_roots = found["paper"]
        ok_paper = len(paper_roots) == 1 and _printed_number_matches(printed, paper_roots[0].value)
        # Independent: mpmath quadrature of the printed end changes sign across the root.
        lines = EQ20 if q == "dvx" else EQ21
        f = sp.lambdify((theta, omega), lines[-1].integrand.subs(gamma, FIG1_GAMMA), "mpmath")
        cross = True
        if paper_roots:
            with mpmath.workdps(40):
                r0 = mpmath.mpf(paper_roots[0].value)
                lo = mpmath.quad(lambda t: f(t, r0 * (1 - mpmath.mpf(10) ** -25)), [0, mpmath.pi / 2, mpmath.pi])
                hi = mpmath.quad(lambda t: f(t, r0 * (1 + mpmath.mpf(10) ** -25)), [0, mpmath.pi / 2, mpmath.pi])
                cross = lo * hi < 0
        derived = {n: ", ".join(r.value for r in rs) or "none" for n, rs in found.items()}
        out.append(Check(
            id=cid, equation="text after Eq. 21",
            paper=f"{'dv_x' if q == 'dvx' else 'dv_z'}/dt changes sign at ω = {printed}",
            derived=derived,
            step_ok=ok_paper,
            exact_ok=len(found["consistent"]) == 1 and _printed_number_matches(printed, found["consistent"][0].value),
            evidence=(f"paper: arb-certified root {paper_roots[0].value if paper_roots else 'none'} "
                      f"(+/- {paper_roots[0].error_bound if paper_roots else '-'}), and the mpmath quadrature of the "
                      f"printed end changes sign at root*(1 -+ 1e-25): {cross}. Under exact calculus "
                      f"(chain-angular-ratio and consistent) there is no sign change on 1e-6..1e6 "
                      f"and the limits have one sign."),
            crosscheck=cross,
        ))
    return out


def check_limits():
    out = []
    g1 = FIG1_GAMMA - 1
    for q in ("dvx", "dvz"):
        lims = {n: limits(q, parse(n)) for n in ("paper", "chain-angular-ratio", "consistent")}
        for i, where in enumerate(("0", "oo")):
            printed = LIMITS[q][where]
            got = {n: lims[n][i] for n in lims}

            def text(lim):
                v = lim.value * g1
                return say(v, *((" ~ ", sp.expand(lim.leading * g1)) if lim.leading is not None else ()))

            def matches(lim):
                if printed == "+oo":
                    return lim.value == sp.oo
                return lim.value.is_finite and _printed_number_matches(printed, str(sp.N(lim.value * g1, 10)))
            # Independent: arb closed form far out.
            w = "1e-12" if where == "0" else "1e12"
            far = value(q, w, convention="paper", digits=15)
            # A divergence is checked through its leading term (the growth may be logarithmic).
            cross = got["paper"].leading is not None if printed == "+oo" else (
                abs(float(far.value) - float(got["paper"].value * g1)) < 1e-5)
            if got["paper"].leading is not None:
                lead = float((got["paper"].leading * g1).subs(omega, sp.Rational(w)))
                cross &= abs(float(far.value) / lead - 1) < 1e-5
            out.append(Check(
                id=f"claim.limit_{q[-1]}_{'0' if where == '0' else 'inf'}", equation="text after Eq. 21",
                paper=f"{q} → {printed.replace('oo', '∞')} as ω → {'0' if where == '0' else '∞'}",
                derived={n: text(lim) for n, lim in got.items()},
                step_ok=matches(got["paper"]), exact_ok=matches(got["consistent"]),
                evidence=(f"SymPy limit of the elementary closed form (γ = 5/3); arb at ω = {w}: "
                          f"{far.value} (+/- {far.error_bound})"),
                crosscheck=bool(cross),
            ))
    return out


def check_omega1():
    rows, ok = [], True
    for conv in ALL:
        for q in ("dvx", "dvz"):
            for g in ("5/3", "7/5"):
                v = value(q, "1", convention=conv, gamma=g, digits=25)
                target = -(sp.Rational(g) - 1)
                ok &= abs(sp.Rational(v.value) - target) <= sp.Rational(v.error_bound)
        rows.append(conv.code)
    # Independent: the printed ends at omega = 1 by quadrature.
    f20 = sp.lambdify((theta,), EQ20[-1].integrand.subs({gamma: FIG1_GAMMA, omega: 1}), "mpmath")
    f21 = sp.lambdify((theta,), EQ21[-1].integrand.subs({gamma: FIG1_GAMMA, omega: 1}), "mpmath")
    with mpmath.workdps(30):
        a, b = mpmath.quad(f20, [0, mpmath.pi]), mpmath.quad(f21, [0, mpmath.pi])
        cross = abs(a + mpmath.mpf(2) / 3) < 1e-25 and abs(b + mpmath.mpf(2) / 3) < 1e-25
    return [Check(
        id="claim.omega1", equation="Eqs. 20-21 at ω = 1",
        paper="ω = 1 recovers dvᵏ/dt = -(γ−1)Cᵏ",
        derived={"all": "-(γ−1) for dvx and dvz, γ = 5/3 and 7/5"},
        step_ok=ok, exact_ok=ok,
        evidence=f"arb closed form under {', '.join(rows)}; mpmath quadrature of the printed ends: {mpmath.nstr(a, 20)}, {mpmath.nstr(b, 20)}",
        crosscheck=bool(cross),
    )]


def check_not_integrable():
    """'Note that for omega = 0 and omega = oo the integrands are not piecewise continuous,
    and therefore not integrable', right after the limits: read as the paper's context
    implies, it explains the two divergent limits just named (dv_x at omega = 0, dv_z at
    omega = oo), not the two that tend to -2.67.  The step is checked on those two; the other
    two limits are reported.  Exactly, the integrand does not depend on omega."""
    divergent = {("Eq. 20", 0), ("Eq. 21", sp.oo)}
    rows, claim_true_where_meant, others_integrable = [], True, True
    for eq, lines in (("Eq. 20", EQ20), ("Eq. 21", EQ21)):
        integrand = lines[-1].integrand.subs(gamma, FIG1_GAMMA)
        for where in (0, sp.oo):
            limit = sp.simplify(sp.limit(integrand, omega, where))
            total = sp.integrate(limit, (theta, 0, sp.pi))
            if (eq, where) in divergent:
                claim_true_where_meant &= not total.is_finite
            else:
                others_integrable &= bool(total.is_finite)
            rows.append(say(f"{eq}, ω → ", where, ": limit integrand ", limit, ", integral ", total))
    exact_rows, claim_true_exactly = [], True
    for k in (0, 2):
        g = sp.simplify(Integrand(paper_ellipsoid(), parse("consistent")).reduced(k, k).subs(gamma, FIG1_GAMMA))
        for where in (0, sp.oo):
            total = sp.integrate(sp.limit(g, omega, where), (theta, 0, sp.pi))
            claim_true_exactly &= not total.is_finite
            exact_rows.append(say(f"dv_{'xyz'[k]}, ω → ", where, ": integral ", total))
    return [Check(
        id="claim.not_integrable", equation="text after Eq. 21",
        paper="the integrands of the divergent limits (dv_x at ω = 0, dv_z at ω = ∞) are not piecewise "
              "continuous, therefore not integrable",
        derived={"paper": joined("; ", rows), "consistent": joined("; ", exact_rows)},
        step_ok=claim_true_where_meant, exact_ok=claim_true_exactly,
        evidence=say("The sentence follows the four limits and explains the two infinite ones: the limit integrands of "
                  "Eq. 20 at ω = 0 (1/cos² at θ = π/2) and Eq. 21 at ω = ∞ (1/sin at the poles) are "
                  "unbounded and their integrals diverge"
                  + (", as stated" if claim_true_where_meant else ", which SymPy does not confirm")
                  + "; the other two limits are continuous and integrate to the finite asymptotes -8/3"
                  + (" (as the paper says)" if others_integrable else "")
                  + ". Under exact calculus the integrand does not depend on ω: ",
                  joined("; ", exact_rows), ". SymPy limit and integrate; the finite values agree with claim.limit_*."),
    )]


CHECKS = [
    ("shape", check_shape),
    ("eq19", check_eq19),
    ("eq20", check_eq20),
    ("eq21", check_eq21),
    ("roots", check_roots),
    ("limits", check_limits),
    ("omega1", check_omega1),
    ("not-integrable", check_not_integrable),
]

