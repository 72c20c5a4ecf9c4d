"""abs() in a user's shape: the u-integrand cut at its kinks into smooth pieces (sphsym.evaluation.kinks).

Before: h = h0 (1 + a |cos theta|) reached acb.integral as a Piecewise in u (SymPy's phi
integral rewrote |cos theta|), which had no translation: the value was written blank with an
internal message (exit 3).  Now each value is certified and checked here against methods that
share nothing with the cut: SymPy's own exact integral of the uncut integrand, the Cartesian
route (no spherical Jacobian) and exact identities of the chain conventions."""

from __future__ import annotations

import csv
from fractions import Fraction

import pytest
import sympy as sp
from hypothesis import given
from hypothesis import strategies as st

from sphsym.apps.cli import main
from sphsym.errors import BudgetExceeded, Unsupported
from sphsym.evaluation.kinks import kink_problem, smooth_pieces
from sphsym.evaluation.quadrature import quad_arb, quad_mpmath
from sphsym.model.conventions import parse
from sphsym.model.shape import custom, h0, theta
from sphsym.model.symbols import omega, u
from sphsym.symbolic import cartesian
from sphsym.symbolic.integrand import Integrand

A = sp.Symbol("a", positive=True)


def _ball_holds(estimate, exact: sp.Expr) -> bool:
    return abs(sp.Rational(estimate.mid.numerator, estimate.mid.denominator) - exact).evalf(60) <= estimate.radius


def _kinked_shape(h: sp.Expr):
    return custom("kinked", h, {A: "a"})


@pytest.mark.parametrize("a", ["3/10", "1/7", "2"])
@pytest.mark.parametrize("conv", ["paper", "consistent", "chain-volume-full"])
def test_abs_cos_theta_is_certified_and_within_its_bound_of_sympys_exact_integral(a, conv):
    """F^zz of h0 (1 + a |cos theta|): acb.integral over the pieces [-1, 0], [0, 1] against SymPy's
    exact integral of the uncut integrand (SymPy turns Abs(u), sign(u) into its own Piecewise)."""
    g = Integrand(_kinked_shape(h0 * (1 + A * sp.Abs(sp.cos(theta)))), parse(conv)).in_u(2, 2)
    # the kink reached the u-integrand (under the consistent convention it cancels: -3 u^2 / 2)
    assert g.has(sp.Abs) or g.has(sp.sign) or conv == "consistent"
    g = g.subs(A, sp.Rational(a))
    exact = sp.integrate(sp.Piecewise((g.subs({sp.Abs(u): -u, sp.sign(u): -1}), u < 0),
                                      (g.subs({sp.Abs(u): u, sp.sign(u): 1}), True)), (u, -1, 1))
    assert exact == sp.integrate(g, (u, -1, 1)) or sp.simplify(exact - sp.integrate(g, (u, -1, 1))) == 0
    got = quad_arb(g, omega, Fraction(1), 40)
    assert got.rigorous and got.radius < Fraction(1, 10**38) * abs(got.mid)
    assert _ball_holds(got, exact), (got, sp.N(exact, 45))
    est = quad_mpmath(g, omega, Fraction(1), 30)  # the package's estimate method, on the same pieces
    assert abs(sp.Rational(est.mid.numerator, est.mid.denominator) - exact).evalf(40) < 1e-28


@given(st.fractions(min_value=Fraction(1, 20), max_value=Fraction(3), max_denominator=50))
def test_chain_conventions_give_their_exact_identities_at_any_a(a):
    """Under chain-volume-full F^zz = -<(h/h0)^3> = -((1 + a)^4 - 1) / (4 a), under the consistent
    convention -1: identities the cut must reproduce inside the certified bound at every a."""
    shape = _kinked_shape(h0 * (1 + A * sp.Abs(sp.cos(theta))))
    ar = sp.Rational(a.numerator, a.denominator)
    for conv, exact in (("chain-volume-full", -((1 + ar) ** 4 - 1) / (4 * ar)), ("consistent", sp.Integer(-1))):
        g = Integrand(shape, parse(conv)).in_u(2, 2).subs(A, ar)
        got = quad_arb(g, omega, Fraction(1), 30)
        assert got.rigorous and _ball_holds(got, exact), (conv, a, got)


@pytest.mark.parametrize("a", [sp.Rational(3, 10), sp.Rational(3, 5)])
def test_the_cartesian_route_agrees_with_the_cut_integral(a):
    """The Cartesian route (SymPy's gradient in x, y, z, no Jacobian; double precision, a Gauss rule
    across the kink, so about 1e-6) against the certified value for the chain conventions."""
    h = h0 * (1 + a * sp.Abs(sp.cos(theta)))
    shape = custom("kinked", h)
    for conv in ("chain-volume-full", "chain-angular-ratio"):
        g = Integrand(shape, parse(conv)).in_u(2, 2)
        got = float(quad_arb(g, omega, Fraction(1), 20).mid)
        assert abs(cartesian.moment(shape, parse(conv), 2, 2, n_u=1600) - got) < 5e-6, conv


def test_an_abs_with_a_zero_off_the_equator_and_one_of_cos_2_theta():
    """|cos theta - 1/2| (zero at u = 1/2) and |cos 2 theta| (zeros at u = +-1/sqrt 2): the pieces
    are cut there, each with its branch, and sum to SymPy's exact integral."""
    for h, cuts in ((1 + sp.Abs(sp.cos(theta) - sp.Rational(1, 2)), [sp.Rational(1, 2)]),
                    (2 + sp.Abs(sp.cos(2 * theta)), [-sp.sqrt(2) / 2, sp.sqrt(2) / 2])):
        g = Integrand(custom("k", h0 * h), parse("chain-volume-full")).in_u(2, 2)
        pieces = smooth_pieces(g, u, (-1, 1))
        assert [p.hi for p in pieces[:-1]] == cuts
        assert not any(p.expr.has(sp.Abs) or p.expr.has(sp.sign) for p in pieces)
        exact = sum(sp.integrate(p.expr, (u, p.lo, p.hi)) for p in pieces)
        mean_cube = sp.integrate(sp.expand_trig(h ** 3).subs(sp.cos(theta), u), (u, -1, 1)) / 2
        assert sp.simplify(exact + mean_cube) == 0  # chain-volume-full: F^zz = -<(h/h0)^3>
        assert _ball_holds(quad_arb(g, omega, Fraction(1), 30), exact)


def test_the_scene_of_the_issue_is_computed_and_certified(tmp_path, capsys):
    scene = tmp_path / "pooled.toml"
    scene.write_text('name = "pooled"\nconventions = ["paper"]\ncomponents = ["z"]\nquantities = ["dv"]\n'
                     'digits = 30\n[shape]\nh = "h0*(1+a*abs(cos(theta)))"\nparameters = { a = ["0.3"] }\n')
    assert main(["run", str(scene), "--out", str(tmp_path / "x.csv")]) == 0, capsys.readouterr().err
    lines = (tmp_path / "x.csv").read_text().strip().splitlines()
    row = next(csv.DictReader(line for line in lines if not line.startswith("#")))
    g = Integrand(_kinked_shape(h0 * (1 + A * sp.Abs(sp.cos(theta)))), parse("paper")).in_u(2, 2)
    exact = sp.Rational(2, 3) * sp.integrate(g.subs(A, sp.Rational(3, 10)), (u, -1, 1))
    assert row["value"] and abs(sp.Rational(row["value"]) - exact) <= sp.Rational(row["error_bound"]), row
    assert row["rigorous"] == "True"


@pytest.mark.parametrize("h", ["h0*(2 + abs(cos(theta) - exp(cos(theta))/3))",
                               "h0*(2 + abs(cos(theta)**5 - cos(theta)/3 + 1/7))"])
def test_an_abs_whose_zeros_are_not_found_exactly_is_refused_at_the_door(tmp_path, capsys, h):
    scene = tmp_path / "h.toml"
    scene.write_text(f'name = "h"\nconventions = ["consistent"]\ncomponents = ["z"]\ndigits = 5\n[shape]\nh = "{h}"\n')
    got = main(["run", str(scene), "--out", str(tmp_path / "h.csv")])
    err = capsys.readouterr().err
    assert got == 2 and err.count("\n") == 1 and "Traceback" not in err, (got, err)
    assert "abs()" in err and "accepted" in err, err
    assert not (tmp_path / "h.csv").exists()


def test_kink_problem_and_smooth_pieces_refuse_what_they_cannot_cut():
    assert kink_problem(1 + sp.Abs(sp.cos(theta))) is None
    assert kink_problem(2 + sp.sin(theta)) is None
    assert "accepted" in kink_problem(2 + sp.Abs(sp.cos(theta) - sp.exp(sp.cos(theta)) / 3))
    with pytest.raises(Unsupported, match="accepted"):
        smooth_pieces(sp.Abs(u - sp.exp(u) / 3), u, (-1, 1))
    assert len(smooth_pieces(u**2, u, (-1, 1))) == 1  # no kink: the integrand itself, one piece


@pytest.mark.parametrize("stop", [BudgetExceeded("budget exceeded after 1 s"), KeyboardInterrupt()],
                         ids=["budget", "ctrl-c"])
def test_a_stop_inside_acb_integral_comes_out_as_itself(monkeypatch, stop):
    """python-flint's acb.integral does not pass on an exception raised in its callback; it ended in a
    SystemError (an internal error, exit 70, where the budget's exit 4 or Ctrl-C's 130 was due)."""
    from sphsym.evaluation import quadrature

    calls = []

    def check():
        calls.append(1)
        if len(calls) > 50:
            raise stop

    monkeypatch.setattr(quadrature.deadline, "check", check)
    with pytest.raises(type(stop)):
        quad_arb(1 / (sp.Rational(1, 1000) + u**2), omega, Fraction(1), 200)
    assert len(calls) > 50


def test_e_z_of_a_kinked_shape_is_certified_and_agrees_with_mpmath_over_the_two_halves():
    """E_z's J = int_0^pi I_z^2 dtheta: sp.simplify made a Piecewise of |cos theta| (Eq(cos theta, 0));
    it is kept unsimplified now.  Checked against mpmath's quadrature on [0, pi/2] and [pi/2, pi]."""
    import mpmath

    from sphsym.api.engine import Point
    from sphsym.model.profile import monaghan_lattanzio
    from sphsym.model.setting import Setting
    from sphsym.model.symbols import theta as th
    from sphsym.symbolic import noise

    shape = _kinked_shape(h0 * (1 + A * sp.Abs(sp.cos(theta))))
    for conv in ("paper", "chain-volume-full"):
        setting = Setting(monaghan_lattanzio(), shape, parse(conv))
        got = Point(setting, {"a": Fraction(3, 10)}, 25).noise_moment()
        iz = noise.contribution(shape, parse(conv), setting.profile).subs({A: sp.Rational(3, 10), h0: 1})
        f = sp.lambdify(th, iz**2, "mpmath")
        with mpmath.workdps(40):
            ref = mpmath.quad(f, [0, mpmath.pi / 2, mpmath.pi])
        assert got.rigorous and abs(float(got.mid) - float(ref)) < 1e-14, (conv, got, ref)
        assert abs(sp.Rational(got.mid.numerator, got.mid.denominator) - sp.Float(ref, 40)) <= got.radius + sp.Float(10) ** -35


def test_the_reciprocal_reading_of_a_kink_at_the_equator_is_not_applicable_and_says_why():
    """h0 (1 + a |cos theta|) has dh/dtheta = -+a at theta = pi/2 from either side: the reciprocal
    Jacobian's 1/cos(theta) makes F^xx diverge like 1/|u| (no finite value, not a number)."""
    from sphsym.api.engine import NotApplicable, Point
    from sphsym.model.profile import monaghan_lattanzio
    from sphsym.model.setting import Setting

    shape = _kinked_shape(h0 * (1 + A * sp.Abs(sp.cos(theta))))
    with pytest.raises(NotApplicable, match="kink"):
        Point(Setting(monaghan_lattanzio(), shape, parse("paper")), {"a": Fraction(3, 10)}, 20).dv(0)


@pytest.mark.parametrize("a, cuts", [("1/2", 1), ("-1/3", 1), ("3/2", 0)])
def test_an_abs_whose_zero_moves_with_a_parameter_is_cut_where_it_is_at_that_point(a, cuts):
    """h0 (2 + |cos theta - a|), a kept symbolic through the derivation: the zero u = a is found at
    the point (outside [-1, 1] at a = 3/2: no cut), and F^zz under chain-volume-full is -<(h/h0)^3>."""
    shape = _kinked_shape(h0 * (2 + sp.Abs(sp.cos(theta) - A)))
    g = Integrand(shape, parse("chain-volume-full")).in_u(2, 2).subs(A, sp.Rational(a))
    assert len(smooth_pieces(g, u, (-1, 1))) == cuts + 1
    h = 2 + sp.Abs(u - sp.Rational(a))
    mean_cube = sum(sp.integrate(p.expr, (u, p.lo, p.hi)) for p in smooth_pieces(h**3, u, (-1, 1))) / 2
    assert _ball_holds(quad_arb(g, omega, Fraction(1), 30), -mean_cube)


def test_a_kinked_integrand_read_back_from_the_disk_cache_gives_the_same_rows(tmp_path):
    """The u-integrand with Abs(u) and sign(u) is stored (serial's allowlist has both), read back by
    a second process, verified against the one derived again and gives the very same rows."""
    import os
    import subprocess
    import sys

    scene = tmp_path / "k.toml"
    scene.write_text('name = "k"\nconventions = ["paper"]\ncomponents = ["z"]\nquantities = ["dv"]\n'
                     'digits = 25\n[shape]\nh = "h0*(1+a*abs(cos(theta)))"\nparameters = { a = ["0.3"] }\n')
    cache = tmp_path / "cache"
    cache.mkdir(mode=0o700)
    env = {**os.environ, "SPHSYM_CACHE_DIR": str(cache), "SPHSYM_SCHEDULER": ""}
    rows = []
    for run in ("cold", "warm"):
        out = tmp_path / f"{run}.csv"
        done = subprocess.run([sys.executable, "-m", "sphsym", "run", str(scene), "--out", str(out)], env=env,
                              capture_output=True, text=True, timeout=300)
        assert done.returncode == 0, done.stderr
        rows.append([line for line in out.read_text().splitlines() if not line.startswith("#")])
        if run == "cold":
            assert any(cache.rglob("*")), "nothing was cached"
    assert rows[0] == rows[1] and rows[0][1].split(",")[4], rows


def test_abs_with_phi_goes_to_the_2d_rule_an_estimate_that_holds_or_says_how_far_it_reaches():
    """|sin theta cos phi| = |x_hat| is not cut (the 2-D product rule takes a shape with phi): at 3
    digits its estimate holds the exact F^xx = -<(2 + |x|)^3> = -(8 + 6 + 2 + 1/4) under
    chain-volume-full (<|x|> = 1/2, <x^2> = 1/3, <|x|^3> = 1/4); at 6 digits, across the kink, it
    refuses, saying how many digits it reaches -- never a blank with an internal message."""
    from sphsym.api.engine import Point
    from sphsym.errors import NotCertified
    from sphsym.model.profile import monaghan_lattanzio
    from sphsym.model.setting import Setting
    from sphsym.model.shape import phi

    shape = custom("x-kink", h0 * (2 + sp.Abs(sp.sin(theta) * sp.cos(phi))))
    setting = Setting(monaghan_lattanzio(), shape, parse("chain-volume-full"))
    got = Point(setting, {}, 1).integral(0)
    assert not got.rigorous and "estimate" in got.method
    assert abs(got.mid - Fraction(-65, 4)) <= got.radius, got
    with pytest.raises(NotCertified, match="reaches about"):
        Point(setting, {}, 6).integral(0)


def test_the_interval_is_never_parsed_from_text():
    """smooth_pieces takes numbers and SymPy objects for the ends; a string is refused, never sympified."""
    import sympy

    with pytest.raises(sympy.SympifyError):
        smooth_pieces(u**2, u, ("-1", "1"))
    assert smooth_pieces(u**2, u, (-1, sp.Integer(1)))[0].lo == -1
