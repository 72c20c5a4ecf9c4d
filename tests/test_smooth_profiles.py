"""A profile piece must be analytic on its closed interval, and no expression may hold a
singular constant: a kink or jump inside a piece drops the delta term of f' (a wrong number
certified as rigorous), and zoo/oo/nan crash the backends.  Both are refused at load time
with one line naming the piece or expression and what is accepted."""

from __future__ import annotations

import time

import pytest
import sympy as sp
from hypothesis import given
from hypothesis import strategies as st

from sphsym.apps.cli import main
from sphsym.errors import InputError
from sphsym.model import profile
from sphsym.model.expressions import parse
from sphsym.model.profile import PROFILES, from_pieces
from sphsym.model.symbols import q

SPHERE = 'conventions = ["consistent"]\ncomponents = ["z"]\ndigits = 8\n[shape]\npreset = "sphere"\nparameters = {}\n'
JUMP = '[["(1-q)*(1.5 + (q-0.5)/abs(q-0.5))", "1"]]'


def _refused(text: str, fragments: tuple[str, ...], tmp_path, capsys) -> str:
    """``sphsym run`` on ``text`` exits 2 with exactly one line holding every fragment, no traceback."""
    path = tmp_path / "scene.toml"
    path.write_text(text)
    assert main(["run", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err and "internal error" not in err, err
    for fragment in fragments:
        assert fragment in err, err
    return err


def _one_line_refusal(pieces: list[tuple[str, str]], fragment: str) -> str:
    with pytest.raises(InputError) as info:
        from_pieces("p", pieces)
    message = str(info.value)
    assert "\n" not in message and fragment in message, message
    return message


def test_the_jump_profile_of_the_issue_is_refused_through_the_cli(tmp_path, capsys):
    """The issue's profile was certified as dv = -0.8444 (truth -2/3): now refused before any work."""
    err = _refused(SPHERE + f'[profile]\nname = "jump"\npieces = {JUMP}\n',
                   ("profile jump piece 1: abs(q - 1/2) is not smooth on [0, 1]", "accepted: polynomials in q"),
                   tmp_path, capsys)
    assert "rigorous" not in err


@pytest.mark.parametrize("text, fragment", [
    ("(1-q)*abs(q-0.5)", "abs(q - 1/2) is not smooth"),
    ("(1-q)*sign(q-0.5)", "unknown function 'sign'"),
    ("(1-q)*floor(2*q)", "unknown function 'floor'"),
    ("(1-q)*Max(q, 0.5)", "unknown function 'Max'"),
    ("(1-q)*min(q, 0.5)", "unknown function 'min'"),
    ("(1-q)*Heaviside(q-0.5)", "unknown function 'Heaviside'"),
    ("(1-q)*Piecewise(q)", "unknown function 'Piecewise'"),
    ("(1-q)*ceiling(q)", "unknown function 'ceiling'"),
    ("(1-q)*frac(q)", "unknown function 'frac'"),
])
def test_kinked_functions_are_refused_in_one_line(text, fragment):
    _one_line_refusal([(text, "1")], fragment)


@pytest.mark.parametrize("expr", [
    sp.Abs(q - sp.Rational(1, 2)), sp.sign(q - sp.Rational(1, 2)), sp.floor(2 * q), sp.ceiling(2 * q),
    sp.Max(q, sp.Rational(1, 2)), sp.Min(q, sp.Rational(1, 2)), sp.Heaviside(q - sp.Rational(1, 2)),
    sp.Piecewise((q, q < sp.Rational(1, 2)), (1 - q, True)), sp.frac(2 * q),
])
def test_the_smoothness_walk_refuses_every_kinked_sympy_function(expr):
    """The parser cannot build these, but SymPy may (sqrt(x^2) is Abs(x)): the walk refuses them itself."""
    why = profile.smoothness_problem((1 - q) * expr, sp.Integer(0), sp.Integer(1))
    assert why is not None and "is not smooth on [0, 1]" in why, why


def test_a_division_by_a_factor_vanishing_inside_the_piece_is_refused(tmp_path, capsys):
    _one_line_refusal([("(1 - q)/(q - 0.5)", "1")], "1/(q - 1/2) is not smooth on [0, 1]: q - 1/2 vanishes at q = 1/2")
    _refused(SPHERE + '[profile]\nname = "pole"\npieces = [["(1 - q)/(q - 0.5)", "1"]]\n',
             ("profile pole piece 1", "vanishes at q = 1/2"), tmp_path, capsys)


@pytest.mark.parametrize("text, fragment", [
    ("(1 - q)*sqrt(q)", "sqrt(q) is not smooth on [0, 1]: q vanishes at q = 0"),
    ("(1 - q)*log(q)", "q vanishes at q = 0"),
    ("(1 - q)*q^(1/3)", "q vanishes at q = 0"),
    ("(1 - q)/(q^2 - 0.5)", "vanishes at q = 0.707107"),
    ("(1 - q)/(q - exp(-1))", "cannot be shown nonzero"),
    ("(1 - q)*tan(2*q)", "tan(2*q) is not smooth"),
    ("(1 - q)*asin(q)", "1 - q**2 vanishes at q = 1"),
    ("(1 - q)*sqrt(0 - 1)", "I is not a real number"),
])
def test_roots_and_branch_points_on_the_interval_are_refused(text, fragment):
    _one_line_refusal([(text, "1")], fragment)


def test_a_division_by_a_factor_that_never_vanishes_is_accepted():
    prof = from_pieces("rational", [("(1 - q)/(q + 1)", "1")])
    assert sp.simplify(prof.moment(2) - (sp.log(4) - sp.Rational(4, 3))) == 0


@pytest.mark.parametrize("text", ["(1 - q)*sqrt(q + 1)", "(1 - q)*exp(q)*log(2 - q)", "(1 - q)*asin(q/2)",
                                  "(1 - q)/(q - exp(1))*(q - 3)"])
def test_smooth_non_polynomial_pieces_pass_the_smoothness_proof(text):
    assert profile.smoothness_problem(parse(text, parameters={"q": q}), sp.Integer(0), sp.Integer(1)) is None


def test_a_branch_point_outside_the_piece_is_accepted():
    """sqrt(q) is analytic on [1, 2] (its branch point 0 is in the first piece's interval, not its own)."""
    prof = from_pieces("late", [("2 - q", "1"), ("sqrt(q)*(2 - q)", "2")])
    assert prof.moment(2) > 0


@pytest.mark.parametrize("name", sorted(PROFILES))
def test_the_shipped_profiles_are_accepted(name):
    """Every shipped profile (the truncated Gaussian with exp included) passes the smoothness
    proof, and typed back in as a user's pieces gives the same normalisation."""
    prof = PROFILES[name]()
    lower = sp.Integer(0)
    for expr, upper in prof.pieces:
        assert profile.smoothness_problem(expr, lower, upper) is None, (name, expr)
        lower = upper
    typed = from_pieces(name, [(sp.sstr(e), sp.sstr(b)) for e, b in prof.pieces])
    assert sp.simplify(typed.moment(2) - prof.moment(2)) == 0


@pytest.mark.parametrize("h, part", [("h0*log(0)", "log(0) = zoo"), ("h0*(1/0)", "1/0 = zoo"),
                                     ("h0*tan(pi/2)", "tan(pi/2) = zoo"), ("h0*(1 + 0*log(0))", "log(0) = zoo")])
def test_singular_shapes_are_refused_with_exit_2(h, part, tmp_path, capsys):
    _refused(f'conventions = ["consistent"]\ncomponents = ["z"]\n[shape]\nh = "{h}"\n',
             (f"shape.h: {h} contains a singular constant ({part})", "accepted: an expression finite"),
             tmp_path, capsys)


def test_a_singular_constant_in_a_profile_is_refused(tmp_path, capsys):
    _refused(SPHERE + '[profile]\nname = "s"\npieces = [["(1 - q)*(1 + log(0))", "1"]]\n',
             ("profile s piece 1: (1 - q)*(1 + log(0)) contains a singular constant (log(0) = zoo)",),
             tmp_path, capsys)


@pytest.mark.parametrize("text, fragment", [
    ("h0*((((((((9^64)^64)^64)^64)^64)^64)^64)", "digits"),
    ("P8(P8(P8(q)))*(1-q)", "polynomial degree up to 513"),
    ("P8(" * 20 + "q" + ")" * 20, "polynomial degree"),
    ("(1 + q)^64*(1 - q)", "polynomial degree up to 65"),
])
def test_compounding_blow_ups_are_refused_before_any_expansion(text, fragment):
    start = time.process_time()
    with pytest.raises(InputError, match=fragment):
        parse(text, parameters={"q": q})
    assert time.process_time() - start < 1.0


def _poly(coefficients: list[int]) -> str:
    return "(" + " + ".join(f"{c}*q^{k}" for k, c in enumerate(coefficients)) + ")"


_coefficients = st.lists(st.integers(0, 9), min_size=1, max_size=4).map(lambda c: [c[0] + 1, *c[1:]])


@given(_coefficients, _coefficients, st.fractions(min_value=0, max_value=1, max_denominator=50).filter(lambda a: 0 < a < 1))
def test_continuous_polynomial_pieces_pass_and_a_kink_does_not(b, c, a):
    """Random pieces A on [0, 1], (2 - q) B on [1, 2] with B, C of positive coefficients and
    A = B(1) + (1 - q) C (continuous at 1, zero at 2, positive moment): accepted.  The same
    with the first piece times abs(q - a), a factor changing sign inside [0, 1]: refused."""
    b1 = sum(b)
    first, second = f"{b1} + (1 - q)*{_poly(c)}", f"(2 - q)*{_poly(b)}"
    prof = from_pieces("random", [(first, "1"), (second, "2")])
    assert prof.is_continuous() and prof.moment(2) > 0
    kinked = f"abs(q - {a.numerator}/{a.denominator})*(1 - q)*{_poly(c)}"
    _one_line_refusal([(kinked, "1"), ("0*q", "2")], "is not smooth on [0, 1]")
