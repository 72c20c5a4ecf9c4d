"""The lean certified path (sphsym.api.lean) prints exactly what the general path prints.

value() takes the lean path for dv_x, dv_z of a family in omega; with the lean plan
switched off the same call goes through the engine's Point, the method registry, the
precision loop and Fractions.  Both must give the same value, bound, status and method
for every convention, profile, gamma, digits and omega (near the roots and 1 +- tiny
included), and the batch form must give what value() gives, entry by entry.
"""

from __future__ import annotations

from fractions import Fraction

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from strategies import examples

import sphsym
from sphsym.api import lean, values
from sphsym.evaluation.estimate import render, render_if_unique, render_parts, rounds_uniquely
from tests.strategies import omegas

CONVENTIONS = ("paper", "consistent", "chain-volume-full", "reciprocal-volume-ratio")
PROFILES = ("monaghan-lattanzio", "wendland-c2")


def _general(monkeypatch: pytest.MonkeyPatch, *args, **kwargs) -> sphsym.Result:
    """The same call with the lean plan off: every memo of parsed calls is emptied before and
    after, so no request prepared with a plan is found (the test below checks that it is not)."""
    with monkeypatch.context() as m:
        values.clear()
        m.setattr(values.lean, "plan", lambda *a, **k: None)
        try:
            result = sphsym.value(*args, **kwargs)
        finally:
            values.clear()
    assert isinstance(result.source, sphsym.Estimate), "the general path was not taken"
    return result


def _fields(r: sphsym.Result) -> tuple:
    return r.value, r.error_bound, r.bound, r.method, r.rigorous, r.omega, r.gamma, r.convention


@settings(max_examples=examples(60), deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(name=st.sampled_from(("dvx", "dvz")), omega=omegas(), convention=st.sampled_from(CONVENTIONS),
       profile=st.sampled_from(PROFILES), digits=st.integers(1, 60),
       gamma=st.sampled_from((None, "2", "1.4", Fraction(7, 5), "1.000001")))
def test_lean_prints_what_the_general_path_prints(monkeypatch, name, omega, convention, profile, digits, gamma):
    kwargs = dict(digits=digits, convention=convention, profile=profile, gamma=gamma)
    fast = sphsym.value(name, omega, **kwargs)
    slow = _general(monkeypatch, name, omega, **kwargs)
    assert _fields(fast) == _fields(slow)
    assert fast.estimate == slow.estimate  # the same exact midpoint and radius


@pytest.mark.parametrize("digits", [15, 50, 1000])
def test_lean_at_high_precision(monkeypatch, digits):
    for w in ("2", "0.5", "1e-9", "1e9"):
        assert _fields(sphsym.value("dvz", w, digits=digits)) == _fields(_general(monkeypatch, "dvz", w, digits=digits))


def test_the_lean_path_is_taken_and_the_estimate_is_made_only_when_read():
    first = sphsym.value("dvz", "2", digits=20)  # a process's first may be the stored program's
    r = sphsym.value("dvz", "2", digits=20)
    assert r == first
    assert not isinstance(r.source, sphsym.Estimate)  # the lean path left a maker, not Fractions
    est = r.estimate
    assert isinstance(est.mid, Fraction) and r.estimate is est  # made once
    assert rounds_uniquely(est, 20) and render(est, 20)[:2] == (r.value, r.error_bound)


def test_a_ball_that_does_not_round_uniquely_gives_none_and_render_parts_agrees():
    # 0.125 +- 1e-9 at 2 digits straddles 0.12 | 0.13; 0.125001 does not.
    assert render_if_unique(125, 1000, 1, 10**9, 2) is None
    got = render_if_unique(125001, 1000000, 1, 10**9, 2)
    assert got == render_parts(125001, 1000000, 1, 10**9, "relative", 2)[:2]
    assert render_if_unique(0, 1, 1, 10**9, 3) is None  # zero inside
    assert render_if_unique(1, 1, 1, 10, 5) is None  # the radius certifies fewer than 5 digits


@given(n=st.integers(-10**40, 10**40).filter(bool), d=st.integers(1, 10**30), rn=st.integers(0, 10**6),
       rd=st.integers(1, 10**45), digits=st.integers(1, 30))
def test_render_if_unique_is_render_parts_when_it_answers(n, d, rn, rd, digits):
    got = render_if_unique(n, d, rn, rd, digits)
    if got is not None:
        assert got == render_parts(n, d, rn, rd, "relative", digits)[:2]


def test_no_plan_where_the_general_path_must_run():
    s = sphsym.make_setting()
    assert lean.plan("dvz", (2, 2), s, "closed-arb") is None  # another method
    assert lean.plan("Sxx", None, s, "auto") is None  # not an integral quantity
    assert lean.plan("dvz", (2, 2), s, "auto") is not None


@settings(max_examples=examples(15), deadline=None)
@given(ws=st.lists(omegas(), min_size=1, max_size=12), convention=st.sampled_from(CONVENTIONS),
       digits=st.integers(1, 60), name=st.sampled_from(("dvx", "dvz", "Szz")))
def test_the_batch_gives_what_value_gives(ws, convention, digits, name):
    batch = sphsym.values(name, ws, digits=digits, convention=convention)
    assert [_fields(r) for r in batch] == [_fields(sphsym.value(name, w, digits=digits, convention=convention))
                                           for w in ws]


def test_the_batch_refuses_a_bad_omega_before_any_work():
    from sphsym.errors import InputError

    with pytest.raises(InputError, match="omega"):
        sphsym.values("dvz", ["2", "-1"], digits=10)
    with pytest.raises(InputError, match="drop them"):
        sphsym.values("dvz", ["2"], digits=10, path="direct")


@given(a=st.integers(1, 10**40), rn=st.integers(1, 10**8), den=st.integers(1, 10**45), sign=st.sampled_from((1, -1)),
       digits=st.integers(1, 30))
def test_the_common_denominator_renderer_is_render_parts(a, rn, den, sign, digits):
    """The lean path's own rounding (one denominator) answers only what render_parts prints, and
    declines only a ball that is not unique, certifies fewer digits, or carries at its lower end."""
    from sphsym.evaluation.estimate import _floor_log10, _round_half_even, unique_parts

    got = render_if_unique(sign * a, den, rn, den, digits)
    if got is not None:
        assert got == render_parts(sign * a, den, rn, den, "relative", digits)[:2]
        return
    if a - rn <= 0 or a < 2 * rn * 10 ** (digits - 1) or not unique_parts(sign * a, den, rn, den, "relative", digits):
        return
    k = _floor_log10(a - rn, den) - digits + 1
    n = _round_half_even((a - rn) * 10**-k, den) if k < 0 else _round_half_even(a - rn, den * 10**k)
    assert n >= 10**digits  # the one case left: rounding the lower end carried into a new digit


@pytest.mark.parametrize("name, omega, digits", [("dvz", "2", 1), ("dvz", "2", 2), ("dvx", "0.5", 1)])
def test_a_rounding_that_carries_into_a_new_digit_is_taken_as_the_general_path_takes_it(monkeypatch, name, omega,
                                                                                       digits):
    # 0.968... at 1 digit is "1": the one-pass renderer declines the carry; the ball is unique all the same
    fast, slow = sphsym.value(name, omega, digits=digits), _general(monkeypatch, name, omega, digits=digits)
    assert _fields(fast) == _fields(slow) and fast.estimate == slow.estimate


@given(num=st.integers(1, 10**80), den=st.integers(1, 10**80), digits=st.integers(1, 4))
def test_the_bound_is_the_exact_ceiling_to_its_digits(num, den, digits):
    """round_up (every path's bound; its scale is guessed from bit lengths) is the least decimal of
    ``digits`` significant digits at or above num/den."""
    from decimal import Decimal

    from sphsym.evaluation.estimate import round_up

    text = round_up(Fraction(num, den), digits)
    mantissa, _, exponent = text.partition("E")
    assert len(mantissa.replace(".", "")) == digits and mantissa[0] != "0"
    up = Fraction(Decimal(text))
    step = Fraction(10) ** (int(exponent) - digits + 1)
    below = up - (step / 10 if mantissa.replace(".", "") == "1" + "0" * (digits - 1) else step)  # the next one down
    assert below < Fraction(num, den) <= up


@given(n=st.integers(1, 10**20), k=st.integers(-30, 5), half=st.sampled_from((0, 1, -1)), r=st.integers(1, 5),
       digits=st.integers(1, 20), twos=st.integers(0, 40), wide=st.booleans())
def test_balls_on_the_edges_of_a_rounding_cell_are_rendered_as_render_parts_renders_them(n, k, half, r, digits, twos,
                                                                                          wide):
    """Midpoints on a tie (n + 1/2) 10**k and ends exactly on a cell's edge: the one-pass renderer
    answers only what render_parts prints of a ball unique_parts calls unique (half-even ties)."""
    from sphsym.evaluation.estimate import unique_parts

    den = 2 * 10 ** max(0, -k) * 2**twos
    a = (2 * n + half) * 10 ** max(0, k) * 2**twos  # a / den = (n + half / 2) 10**k
    rn = r * 2**twos * 10 ** max(0, -k) if wide else r
    got = render_if_unique(a, den, rn, den, digits)
    if got is not None:
        assert unique_parts(a, den, rn, den, "relative", digits)
        assert got == render_parts(a, den, rn, den, "relative", digits)[:2]


@settings(max_examples=examples(60), deadline=None)
@given(a=st.integers(10**600, 10**1100), rn=st.integers(1, 10**12), den=st.integers(10**600, 10**1100),
       digits=st.integers(1, 400), long=st.booleans(), sign=st.sampled_from((1, -1)))
def test_long_balls_render_as_render_parts(a, rn, den, digits, long, sign):
    """Past SMALL_BITS (the 1000-digit values) the scale is guessed from the leading bits and the
    integers may be fmpz: the renderer still answers only what render_parts prints of a unique ball."""
    from flint import fmpz

    from sphsym.evaluation.estimate import unique_parts

    parts = (sign * a, den, rn, den)
    if long:
        parts = tuple(fmpz(x) for x in parts)
    got = render_if_unique(*parts, digits)
    if got is not None:
        assert unique_parts(*parts, "relative", digits)
        assert got == render_parts(*parts, "relative", digits)[:2]
