"""One sphsym.clear_caches() empties every in-memory cache (issue 26), counted, and the answers after
it are the answers before."""

from __future__ import annotations

from fractions import Fraction

import numpy as np

import sphsym
from sphsym.caches import _cached_functions


def test_clear_caches_empties_every_cache_and_changes_no_answer():
    before = sphsym.value("dvz", "2", digits=20, profile="wendland-c2", convention="consistent")
    grad = sphsym.kernel_gradient(shape="sphere")(np.array([[0.4, 0.1, -0.2]]))
    verdict = sphsym.check_kernel(sphsym.make_setting(convention="chain-det-full"), {"omega": Fraction(2)},
                                  lattices=())
    assert sphsym.cache_entries() > 0
    freed = sphsym.clear_caches()
    assert freed > 0 and sphsym.cache_entries() == 0
    assert all(fn.cache_info().currsize == 0 for fn in _cached_functions())
    assert sphsym.value("dvz", "2", digits=20, profile="wendland-c2", convention="consistent") == before
    assert np.array_equal(sphsym.kernel_gradient(shape="sphere")(np.array([[0.4, 0.1, -0.2]])), grad)
    assert sphsym.check_kernel(sphsym.make_setting(convention="chain-det-full"), {"omega": Fraction(2)},
                               lattices=()).summary == verdict.summary
