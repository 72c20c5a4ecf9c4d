"""The double-precision path against arb, with a bias towards the hard points."""

import doctest
from fractions import Fraction

import mpmath
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from strategies import examples, omegas

import sphsym
import sphsym.api.values
from sphsym.api.quantities import integral
from sphsym.api.values import values
from sphsym.evaluation.closed import closed_form_arb
from sphsym.model.conventions import parse
from sphsym.model.inputs import InputError

U = 2.0**-53


def _reference(quantity: str, convention: str, w: float) -> mpmath.mpf:
    """arb at the double w itself (exactly), by the 2F1 form: not the path under test."""
    d = integral(quantity, parse(convention))
    with mpmath.workdps(60):
        est = closed_form_arb(d.closed_form, Fraction(w), 30, max_bits=40_000)
        return est.mid * Fraction(2, 3)


@settings(max_examples=examples(60))
@given(w=omegas(low=-6, high=6), quantity=st.sampled_from(["dvx", "dvz"]),
       convention=st.sampled_from(["paper", "chain-angular-ratio", "reciprocal-volume-ratio", "chain-volume-full"]))
def test_double_within_its_error_estimate(w, quantity, convention):
    x = float(w)
    r = values(quantity, np.array([x]), convention=convention)
    ref = _reference(quantity, convention, x)
    assert abs(Fraction(float(r.value[0])) - ref) <= r.error[0]


@settings(max_examples=examples(10))
@given(w=omegas(near_one=False, near_roots=False, low=-12, high=12), quantity=st.sampled_from(["dvx", "dvz"]))
def test_double_at_the_ends(w, quantity):
    x = float(w)
    r = values(quantity, np.array([x]))
    with mpmath.workdps(60):
        d = integral(quantity, parse("paper"))
        ref = closed_form_arb(d.closed_form, Fraction(x), 30, elementary=d.elementary).mid * Fraction(2, 3)
        assert abs(Fraction(float(r.value[0])) - ref) <= r.error[0]
        assert abs(Fraction(float(r.value[0])) - ref) <= 8 * U * abs(ref)


@pytest.mark.parametrize("quantity", ["dvx", "dvz"])
def test_four_ulp_up_to_condition_1000(quantity):
    """The README's claim: <= 4 ulp wherever the condition of the final sum is <= 1000.

    Half the points are on 0.5 <= omega <= 2, where dv_z's sum -4 + 3L cancels everywhere.
    """
    rng = np.random.default_rng(11)
    w = np.concatenate([10 ** rng.uniform(-6, 6, 100), rng.uniform(0.5, 2, 100),
                        1 + rng.uniform(-1, 1, 50) * 10.0 ** rng.integers(-15, -1, 50)])
    r = values(quantity, w, path="direct")
    assert np.sum(r.condition <= 1000) > 200
    worst = 0.0
    for x, v, c in zip(w, r.value, r.condition):
        ref = _reference(quantity, "paper", float(x))
        if c <= 1000:
            worst = max(worst, float(abs(Fraction(float(v)) - ref)) / np.spacing(abs(float(ref))))
    assert worst <= 4


@settings(max_examples=examples(30))
@given(w=omegas(low=-6, high=6), quantity=st.sampled_from(["dvx", "dvz"]))
def test_double_without_extended_within_its_estimate(w, quantity):
    x = float(w)
    r = values(quantity, np.array([x]), path="direct", extended=False)
    assert abs(Fraction(float(r.value[0])) - _reference(quantity, "paper", x)) <= r.error[0]


def test_overflowing_terms_fall_back_to_arb():
    # A has omega^6 under reciprocal-volume-ratio: beyond 1e51 it overflows in double.
    r = values("dvx", [1e60, 1e100], convention="reciprocal-volume-ratio", path="direct")
    assert np.all(np.isfinite(r.value)) and np.all(np.isfinite(r.error))
    assert r.value[1] == pytest.approx(-4 / 3, rel=1e-15)


def test_rejects_bad_arrays():
    for bad in ([0.5, -1.0], [np.nan], [1e-200], "abc"):
        with pytest.raises(InputError):
            values("dvx", bad)
    with pytest.raises(InputError, match="accepted: pieces, direct"):
        values("dvx", [1.0], path="fast")


def test_docstring_examples():
    for module in (sphsym, sphsym.api.values):
        failures, tried = doctest.testmod(module)
        assert tried > 0 and failures == 0


@settings(max_examples=examples(12))
@given(w=omegas(), quantity=st.sampled_from(["dvx", "dvz"]),
       method=st.sampled_from(["closed-mpmath", "closed-mpmath-2f1", "quad-mpmath"]))
def test_mpmath_paths_within_their_estimates(w, quantity, method):
    """The estimate-only paths (mpmath) against an arb enclosure, biased to the hard points."""
    from sphsym.evaluation.methods import METHODS

    if method == "quad-mpmath" and not Fraction(1, 10**6) <= w <= 10**6:
        w = min(max(w, Fraction(1, 10**6)), Fraction(10**6))  # tanh-sinh panels take seconds beyond
    conv = parse("paper")
    d = integral(quantity, conv)
    with mpmath.workdps(60):
        got = METHODS[method](d, w, 30)
        ref = closed_form_arb(d.closed_form, w, 40, elementary=d.elementary)
        assert abs(got.mid - ref.mid) <= got.radius + ref.radius + abs(ref.mid) * Fraction(1, 10**30)


@pytest.mark.parametrize("convention", ["paper", "chain-angular-ratio", "reciprocal-volume-ratio"])
def test_shapes_are_kept(convention):
    for inp in (1.0, [1.0, 2.0], np.array([[0.5, 1.0], [2.0, 1e12]]), []):
        r = values("dvz", inp, convention=convention, path="direct")
        assert r.value.shape == r.error.shape == r.condition.shape == np.shape(inp)
        r = values("dvz", inp, convention=convention)
        assert r.value.shape == r.error.shape == np.shape(inp) and r.condition is None
    assert float(values("dvz", 1.0, convention=convention).value) == pytest.approx(-2 / 3, rel=1e-15)
