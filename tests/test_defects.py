"""The defects of issue 8, each reproduced on the old main and fixed here.

References are independent of the path under test: mpmath (its own hypergeometric
and elementary functions, at about twice the precision) evaluating the 2F1 closed
form or the noise expression, and exact rationals.
"""

from __future__ import annotations

from fractions import Fraction

import mpmath
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from strategies import examples

from sphsym.api.analysis import roots
from sphsym.api.quantities import QUANTITIES, integral
from sphsym.api.values import value
from sphsym.apps.cli import main
from sphsym.errors import InputError, NotCertified, SphsymError, Unsupported
from sphsym.evaluation import estimate as estimate_module
from sphsym.evaluation.backends import compile_expr, to_mpf
from sphsym.evaluation.estimate import Estimate, exact, render
from sphsym.model.conventions import ALL, parse
from sphsym.model.symbols import omega
from sphsym.symbolic.noise import noise_expression

# --- 1. A rigorous bound must contain the truth near omega = 1, at any digits ------------


def _reference(name: str, w: Fraction, dps: int) -> mpmath.mpf:
    """mpmath at ``dps`` digits: the 2F1 form for the integrals, the noise expression for E_z."""
    conv = parse("paper")
    with mpmath.workdps(dps):
        x = to_mpf(w)
        if name in ("dvx", "dvz", "Sxx", "Szz", "Ezcorr"):
            base = "dvz" if name in ("Szz", "Ezcorr") else name.replace("S", "dv").replace("xx", "x")
            f = compile_expr(integral(base, conv).closed_form.expr, (omega,), "mpmath")(x)
            if name in ("dvx", "dvz"):
                return f * mpmath.mpf(2) / 3
            s = -1 / f
            if name != "Ezcorr":
                return s
            return abs(s) * compile_expr(noise_expression(conv), (omega,), "mpmath")(x)
        return compile_expr(noise_expression(conv), (omega,), "mpmath")(x)


near_one = st.builds(lambda k, sign, m: 1 + sign * Fraction(m, 10 ** k),
                     st.integers(2, 40), st.sampled_from([-1, 1]), st.integers(1, 9))


@settings(max_examples=examples(30))
@given(w=near_one, name=st.sampled_from(["dvx", "dvz", "Sxx", "Szz", "Ez", "Ezcorr"]),
       digits=st.sampled_from([15, 30, 60, 200, 1000]))
def test_bound_contains_an_independent_reference_near_one(w, name, digits):
    r = value(name, w, digits=digits)
    assert r.rigorous
    # The noise expression cancels like (omega - 1)^-k near 1: mpmath needs the lost digits back.
    ref = exact(_reference(name, w, 2 * digits + 400))
    assert abs(Fraction(r.value) - ref) <= Fraction(r.error_bound), (r.value, r.error_bound)


def test_the_reported_ez_case():
    """Old main: claimed 2.0E-45 while the true error was 5.3e-37 (an arb midpoint rounded to mpmath's precision)."""
    w = Fraction("0.9999999999999999999999999999999999999")
    r = value("Ez", w, digits=15)
    ref = exact(_reference("Ez", w, 600))
    assert abs(Fraction(r.value) - ref) <= Fraction(r.error_bound)


def test_no_global_precision_leaks_into_a_value():
    """The caller's mpmath precision must not change a value or its bound."""
    results = []
    for dps in (5, 15, 300):
        with mpmath.workdps(dps):
            results.append(value("dvx", "0.9999999999", digits=50))
    assert len({(r.value, r.error_bound) for r in results}) == 1


def test_arb_midpoint_is_converted_exactly():
    from flint import arb, ctx

    with ctx.workprec(400):
        ball = arb(1) / 3
    with mpmath.workdps(5):  # a low ambient precision must not round the midpoint
        est = estimate_module.from_arb(ball, "test")
    assert abs(est.mid - Fraction(1, 3)) <= est.radius


# --- 2. Roots under every convention --------------------------------------------------------


@pytest.mark.parametrize("conv", ALL, ids=lambda c: c.code)
def test_roots_under_every_convention(conv):
    for name in ("dvx", "dvz"):
        found = roots(name, conv, 15)
        f = compile_expr(integral(name, conv).closed_form.expr, (omega,), "mpmath")
        for root in found:  # each bracket: mpmath's 2F1 sees opposite signs at its ends
            lo, hi = root.estimate.mid - root.estimate.radius, root.estimate.mid + root.estimate.radius
            with mpmath.workdps(60):
                assert f(to_mpf(lo)) * f(to_mpf(hi)) < 0
        # Between (and without) roots, mpmath sees one sign per interval: as many sign changes on a
        # fine log grid of 1e-6..1e6 as roots found (an empty list is a claim, tested too).
        with mpmath.workdps(40):
            grid = [mpmath.mpf(10) ** (mpmath.mpf(e) / 50) for e in range(-300, 301)]
            signs = [mpmath.sign(f(w)) for w in grid]
        assert sum(a * b < 0 for a, b in zip(signs, signs[1:])) == len(found), (name, conv.code)


def test_reciprocal_volume_roots_exist():
    """Old main: a traceback.  The sign changes exist (seen by a scan outside the package)."""
    conv = parse("reciprocal-volume-ratio")
    (x,) = roots("dvx", conv, 15)
    (z,) = roots("dvz", conv, 15)
    assert abs(float(x.value) - 0.8656) < 1e-3 and abs(float(z.value) - 1.3309) < 1e-3
    assert main(["roots", "--convention", "reciprocal-volume-full", "--digits", "15"]) == 0


# --- 3. Options that do not apply are errors naming what does ---------------------------------


@pytest.mark.parametrize("call, error, fragment", [
    (lambda: value("Sxx", "2", method="nope"), InputError, "accepted: auto"),
    (lambda: value("Sxx", "2", method="quad-arb"), Unsupported, "accepted: auto"),
    (lambda: value("eq32.position-full", omega="banana"), Unsupported, "takes no omega"),
    (lambda: value("eq32.position-full", convention="paper"), Unsupported, "takes no convention"),
    (lambda: value("Ez", "2", gamma="7/5"), Unsupported, "does not depend on gamma"),
    (lambda: value("dvx"), InputError, "needs omega"),
    (lambda: value(None, "0.5"), InputError, "accepted"),
    (lambda: value(123, "0.5"), InputError, "accepted"),
])
def test_options_that_do_not_apply(call, error, fragment):
    with pytest.raises(error, match=fragment):
        call()


def test_registry_drives_the_options():
    for name, q in QUANTITIES.items():
        assert q.methods[0] == "auto"
        if q.axis is None:
            assert q.methods == ("auto",), name


# --- 4. Decimal conversion without a full-precision logarithm --------------------------------


def test_render_needs_no_multiprecision_log(monkeypatch):
    """Old main called mpmath.log10 at the working precision for every value (3/4 of a 1000-digit call)."""
    def refuse(*args, **kwargs):
        raise AssertionError("mpmath.log10 called")

    monkeypatch.setattr(mpmath, "log10", refuse)
    mid = Fraction(2, 3) + Fraction(1, 10**1010)
    text, bound, status = render(Estimate(mid, Fraction(1, 10**1040), "test", True), 1000)
    assert text == "0." + "6" * 999 + "7" and status == "relative"
    assert Fraction(bound) >= abs(Fraction(text) - mid)


@pytest.mark.parametrize("mid, digits, text", [
    (Fraction(-999999, 10**6), 3, "-1.00"),       # rounding carries into a new digit
    (Fraction(1, 3) / 10**400, 3, "3.33E-401"),   # far below double range
    (Fraction(10**400, 3), 3, "3.33E+399"),
    (Fraction(5, 2), 1, "2"),                     # ties to even
])
def test_render_rounds_exactly(mid, digits, text):
    assert render(Estimate(mid, Fraction(0), "test", True), digits)[0] == text


# --- The error family reaches the command line as one line --------------------------------


def test_every_error_is_a_sphsym_error():
    assert issubclass(InputError, SphsymError) and issubclass(Unsupported, SphsymError)
    assert issubclass(NotCertified, SphsymError) and NotCertified.exit_status != InputError.exit_status


def test_not_certified_is_one_line_with_its_own_status(capsys):
    status = main(["value", "dvx", "--omega", "1e400", "--method", "quad-arb"])
    err = capsys.readouterr().err
    assert status == NotCertified.exit_status and err.count("\n") == 1 and "Traceback" not in err
