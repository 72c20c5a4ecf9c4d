"""lattice.json is the same bytes on every run (issue 27): the fitted order and its residual are
solved exactly and rounded to the decimals they mean, so no summation order can move a digit."""

from __future__ import annotations

from hypothesis import given
from hypothesis import strategies as st

from sphsym.api.particles import FIT_DECIMALS, order_fit

_RATIOS = st.lists(st.sampled_from([1.0, 1.5, 2.0, 3.0, 4.0, 6.0, 8.0, 11.0, 16.0]), min_size=3, max_size=9, unique=True)


@given(ratios=_RATIOS, errors=st.lists(st.floats(1e-15, 1.0), min_size=9, max_size=9), data=st.data())
def test_the_fit_does_not_depend_on_the_order_of_the_rows(ratios, errors, data):
    rows = [{"h0_dx": h, "error": e} for h, e in zip(ratios, errors)]
    shuffled = data.draw(st.permutations(rows))
    fit = order_fit(rows)
    assert order_fit(shuffled) == fit or fit["points"] < 2
    if fit["points"] >= 2:
        assert round(fit["order"], FIT_DECIMALS) == fit["order"] and round(fit["residual"], FIT_DECIMALS) == fit["residual"]


def test_an_exact_power_law_gives_its_order_and_no_residual():
    fit = order_fit([{"h0_dx": h, "error": 3.0 * h ** -2.5} for h in (2.0, 4.0, 8.0, 16.0)])
    assert fit == {"order": 2.5, "points": 4, "residual": 0.0, "meaningful": True}
