"""The default double path (piecewise fits, sphsym.evaluation.pieces) within 1 ulp of arb.

The claim in the README -- at most 1 ulp at every double 1e-100 <= omega <= 1e100 -- is
measured here, not proved: binades (their two ends and a random point; every binade under
the "thorough" hypothesis profile, those where the form changes and every fifth otherwise), a stride
through the window where the final sum cancels, the roots and 1 +- k ulp, and hypothesis
points under every convention with an A + B L form.  The reference is the same closed
form evaluated by arb at 300 bits at the double itself, with no fit and no rounding.
"""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest
from flint import arb, ctx
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from strategies import examples, omegas, thorough

from sphsym.api.analysis import roots
from sphsym.api.quantities import integral
from sphsym.api.values import values
from sphsym.evaluation.backends import compile_expr
from sphsym.evaluation.estimate import exact, to_arb
from sphsym.evaluation.pieces import E_MAX, E_MIN, ulp_error
from sphsym.model.conventions import ALL, parse

GAMMA_1 = Fraction(2, 3)


def _reference(name: str, convention: str):
    d = integral(name, parse(convention))
    fe = compile_expr(d.elementary.expr, (d.elementary.param,), "arb")
    f2 = compile_expr(d.closed_form.expr, (d.closed_form.param,), "arb")

    def ref(x: float) -> Fraction:
        with ctx.workprec(300):
            f = f2 if d.elementary.pole and abs(x - 1) < 0.2 else fe  # A + B L cancels at the pole: 2F1 there
            return exact(f(to_arb(Fraction(x))) * arb(2) / 3)
    return ref


def _worst(name: str, convention: str, w: np.ndarray) -> tuple[float, float]:
    got = values(name, w, convention=convention)
    ref = _reference(name, convention)
    errors = [ulp_error(float(v), ref(float(x))) for x, v in zip(w, got.value)]
    i = int(np.argmax(errors))
    return errors[i], float(w[i])


def _binades() -> np.ndarray:
    """The binades whose two ends and a random point are measured: under the "thorough" profile
    every one of 1e-100 .. 1e100; in the suite the ones where the form changes (the first and
    last three, 2^-12 .. 2^12 around the cancelling window, the roots and the pole at 1) and
    every fifth one between them, from an offset drawn per run so that runs do not share one
    blind spot (a failure prints the omega)."""
    if thorough():
        return np.arange(E_MIN, E_MAX + 1)
    offset = int(np.random.default_rng().integers(5))
    picked = set(range(E_MIN, E_MIN + 3)) | set(range(E_MAX - 2, E_MAX + 1)) | set(range(-12, 13))
    picked |= set(range(E_MIN + offset, E_MAX + 1, 5))
    return np.array(sorted(picked))


@pytest.mark.parametrize("name", ["dvx", "dvz"])
def test_every_binade_within_one_ulp(name):
    rng = np.random.default_rng(7)
    e = _binades()
    w = np.concatenate([np.ldexp(1.0, e), np.nextafter(np.ldexp(1.0, e + 1), 0), np.ldexp(rng.uniform(1, 2, e.size), e)])
    w = w[(w >= 1e-100) & (w <= 1e100)]
    worst, where = _worst(name, "paper", w)
    assert worst <= 1.0, (worst, where)


@pytest.mark.parametrize("name, low, high", [("dvz", 0.489, 9.05), ("dvx", 0.475, 1.477)])
def test_the_cancelling_window_at_a_stride(name, low, high):
    """Where -4 + 3L (dvz) or -4 + 3 s L (dvx) cancels: 3000 evenly spaced doubles."""
    worst, where = _worst(name, "paper", np.linspace(low, high, 3000))
    assert worst <= 1.0, (worst, where)


@pytest.mark.parametrize("name", ["dvx", "dvz"])
def test_next_to_the_roots_and_one(name):
    """k ulp either side of the certified root and of omega = 1, k up to 300: relative error
    stays meaningful because the zero is factored out."""
    root = float(exact(roots(name, parse("paper"), digits=20)[0].estimate.mid))
    k = np.arange(-300, 301)
    w = np.concatenate([root + k * np.spacing(root), 1.0 + k * np.spacing(1.0) / 2])
    worst, where = _worst(name, "paper", w)
    assert worst <= 1.0, (worst, where)


@settings(max_examples=examples(80), deadline=None)
@given(w=st.one_of(omegas(low=-99, high=99), omegas(low=-6, high=6)), name=st.sampled_from(["dvx", "dvz"]),
       convention=st.sampled_from([c.name for c in ALL]))
def test_any_convention_within_one_ulp(w, name, convention):
    # Every convention with an A + B L form (today all of them, tests/test_elementary.py): asked
    # here, not at import, so that collecting the module (on every xdist worker) derives nothing.
    assume(integral(name, parse(convention)).elementary is not None)
    x = float(w)
    got = values(name, np.array([x]), convention=convention)
    assert ulp_error(float(got.value[0]), _reference(name, convention)(x)) <= 1.0
    assert got.error[0] == np.spacing(abs(got.value[0]))


def test_the_numpy_fallback_gives_the_compiled_loop_values(monkeypatch):
    """Without numba the same arithmetic runs in numpy: within 1 ulp of the compiled loop's values
    (an FMA contraction may differ), on the mixed range, the cancelling window and the roots."""
    from sphsym.evaluation import pieces

    d = integral("dvz", parse("paper"))
    fit = pieces.for_form(d.closed_form, d.elementary)
    root = float(exact(roots("dvz", parse("paper"), digits=20)[0].estimate.mid))
    w = np.concatenate([10 ** np.linspace(-12, 12, 500), np.linspace(0.5, 2, 500),
                        root + np.arange(-50, 51) * np.spacing(root)])
    compiled = fit(w, GAMMA_1)
    monkeypatch.setattr(pieces, "_kernels", lambda: None)
    fallback = fit(w, GAMMA_1)
    assert np.all(np.abs(compiled - fallback) <= np.spacing(np.abs(compiled)))
