"""``sphsym.values``: one return type on the double path and the certified batch, one reading of a float.

Issue 26: the double path returned an Estimate of arrays and ``digits=D`` a list of Results,
and a float omega was read as its binary double by one and as its shortest repr by the
other (next to a root of dv_x the two differ by a factor of 5).  Here both return a
:class:`~sphsym.api.results.Results` and read a float as its binary value.
"""

from decimal import Decimal
from fractions import Fraction

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import sphsym
from sphsym.api.results import COLUMNS, Results
from sphsym.errors import InputError
from sphsym.model import inputs
from tests.strategies import NEAR, examples, omegas

#: The issue's float: a double next to dv_x's root under the paper's convention.
NEAR_ROOT = 0.8641983782503758


def _gap(a: sphsym.Result, b: sphsym.Result) -> Fraction:
    return abs(Fraction(a.value) - Fraction(b.value))


def _within(double: sphsym.Result, certified: sphsym.Result) -> bool:
    """The double entry lies within its stated bound (plus the certified one's) of the certified entry."""
    return _gap(double, certified) <= Fraction(double.error_bound) + Fraction(certified.error_bound)


def test_the_issues_float_next_to_a_root_gives_one_number_on_every_path():
    """The float 0.8641983782503758 is read as its binary value by value, the certified batch and
    the double path alike: one omega label, values within their bounds (3.37E-17); the string of
    the same digits is another number, whose value is another (1.56E-16)."""
    double = sphsym.values("dvx", [NEAR_ROOT])[0]
    batch = sphsym.values("dvx", [NEAR_ROOT], digits=12)[0]
    single = sphsym.value("dvx", NEAR_ROOT, digits=12)
    assert double.omega == batch.omega == single.omega == inputs.text(Fraction(NEAR_ROOT))
    assert batch == single
    assert _within(double, batch)
    assert batch.value.startswith("3.3675732") and batch.value.endswith("E-17")
    text = sphsym.value("dvx", "0.8641983782503758", digits=12)
    assert text.omega == "0.8641983782503758" and text.value.startswith("1.5633211") and text.value.endswith("E-16")


def test_both_paths_return_a_results_with_the_old_attributes():
    w = [0.5, 1.0, 2.0]
    for r in (sphsym.values("dvz", w), sphsym.values("dvz", w, path="direct"), sphsym.values("dvz", w, digits=8)):
        assert isinstance(r, Results) and len(r) == 3
        assert r.value.dtype == r.error.dtype == r.omega.dtype == np.float64
        assert isinstance(r.method, str) and r.method
        assert np.array_equal(np.asarray(r), r.value)
        assert [x.omega for x in r] == ["0.5", "1", "2"]
        assert r[-1] == r[2] and isinstance(r[1:], Results) and list(r[1:]) == list(r)[1:]
    assert sphsym.values("dvz", w, path="direct").condition.shape == (3,)
    assert sphsym.values("dvz", w).condition is None and sphsym.values("dvz", w, digits=8).condition is None


def test_double_entries_are_labelled_estimates_and_print_only_supported_digits():
    r = sphsym.values("dvz", [2.0], path="direct", extended=False)
    entry = r[0]
    assert not r.rigorous and not entry.rigorous and entry.method == r.method
    # the printed digits stop where the bound does: half a unit in the last place covers the radius
    last_place = Fraction(10) ** Decimal(entry.value).as_tuple().exponent
    assert Fraction(float(r.error[0])) <= last_place / 2
    assert Fraction(entry.error_bound) >= Fraction(float(r.error[0]))
    assert sphsym.values("dvz", [2.0], digits=8).rigorous


def test_shapes_index_in_c_order_and_bad_indices_are_refused():
    w = np.array([[0.5, 1.0], [2.0, 4.0]])
    r = sphsym.values("dvx", w)
    assert r.value.shape == (2, 2) and len(r) == 4
    assert [x.omega for x in r] == ["0.5", "1", "2", "4"]
    assert float(r[3].value) == pytest.approx(r.value[1, 1], rel=1e-15)
    with pytest.raises(IndexError):
        r[4]
    with pytest.raises(InputError, match="int or a slice"):
        r["0"]
    with pytest.raises(InputError, match="int or a slice"):
        r[True]
    assert len(sphsym.values("dvx", [])) == 0 and list(sphsym.values("dvx", [], digits=5)) == []


def test_displays_escape_and_say_estimate_or_rigorous():
    r = sphsym.values("dvz", np.linspace(0.5, 2, 30))
    page = r._repr_html_()
    assert "<table" in page and "estimate" in page and "rigorous" not in page and "10 more" in page
    assert "rigorous" in sphsym.values("dvz", ["2"], digits=6)._repr_html_()

    class Printer:
        def __init__(self) -> None:
            self.out = ""

        def text(self, s: str) -> None:
            self.out += s

    p = Printer()
    r._repr_pretty_(p, False)
    assert p.out.startswith("<Results dvz: 30 values") and "estimate" in p.out and "... 10 more" in p.out


def _omega_inputs() -> st.SearchStrategy[object]:
    """Floats (biased: the roots' neighbourhoods, 1 +- tiny, the ends) and exact decimal strings."""
    near_root = st.builds(lambda r, k: float(np.nextafter(float(r), np.inf if k > 0 else 0.0)) if k else float(r),
                          st.sampled_from(NEAR), st.integers(-1, 1))
    return st.one_of(omegas(low=-6, high=6).map(float), near_root, omegas(low=-6, high=6).map(inputs.text))


@settings(max_examples=examples(20), deadline=None)
@given(ws=st.lists(_omega_inputs(), min_size=1, max_size=6), name=st.sampled_from(("dvx", "dvz")),
       convention=st.sampled_from(sorted(sphsym.CONVENTIONS)), path=st.sampled_from(("pieces", "direct")))
def test_the_double_path_and_the_certified_batch_cross(ws, name, convention, path):
    """Both paths return a Results with one entry per omega; a float omega has one reading (its
    binary value: the same omega label on both); every double entry lies within its stated error
    of the certified entry at its omega; ``to_pandas`` has one row per omega and the same columns."""
    doubles = sphsym.values(name, ws, convention=convention, path=path)
    certified = sphsym.values(name, ws, convention=convention, digits=20)
    assert type(doubles) is type(certified) is Results and len(doubles) == len(certified) == len(ws)
    at_double = sphsym.values(name, [d.omega for d in doubles], convention=convention, digits=20)
    for w, d, c, cd in zip(ws, doubles, certified, at_double):
        assert d.omega == inputs.text(Fraction(float(Fraction(w) if isinstance(w, str) else w)))
        if isinstance(w, float):
            assert c.omega == d.omega and c == cd  # one reading of a float
        else:
            assert Fraction(c.omega) == Fraction(w)  # a string exactly as written
        assert not d.rigorous and c.rigorous
        assert _within(d, cd), (w, d.value, d.error_bound, cd.value)
    frames = doubles.to_pandas(), certified.to_pandas()
    for frame in frames:
        assert len(frame) == len(ws) and list(frame.columns) == list(COLUMNS)
    assert list(frames[0]["omega"]) == [d.omega for d in doubles]
