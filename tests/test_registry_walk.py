"""Every quantity x convention pair of the registry returns or refuses, in seconds (issue 17)."""

from __future__ import annotations

import time

import pytest

import sphsym
from sphsym.api.engine import NotApplicable
from sphsym.api.quantities import QUANTITIES
from sphsym.errors import SphsymError
from sphsym.model.conventions import ALL

PER_POINT = [n for n, q in QUANTITIES.items() if q.per_point]


@pytest.mark.parametrize("conv", [c.code for c in ALL])
def test_every_quantity_returns_or_refuses_in_seconds(conv):
    got = {}
    for name in PER_POINT:
        start = time.monotonic()
        try:
            got[name] = sphsym.value(name, "2", digits=12, convention=conv)
        except SphsymError as exc:  # a clear refusal is an answer; any other exception fails the test
            got[name] = exc
        assert time.monotonic() - start < 120, (name, conv)  # seconds, not the 10 minutes of the old E_z path
    # The paper's ellipsoid is axisymmetric: y and x are the same axis, derived separately.
    assert got["dvy"].value == got["dvx"].value and got["Syy"].value == got["Sxx"].value
    refused = {k for k, v in got.items() if isinstance(v, SphsymError)}
    if conv.startswith("reciprocal"):  # its "gradient" is no vector field: only the diagonal F^kk exist
        assert refused == {k for k in got if k.startswith("zeroth.") or (k.startswith("first.") and k[6] != k[7])}
        assert all(isinstance(got[k], NotApplicable) for k in refused)
    else:
        assert not refused, {k: got[k] for k in refused}
