"""The compiled kernel gradient (issue 21): generated from the symbolic source, equal to the
numpy path for every profile, shape and chain-rule convention, and public."""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp
from hypothesis import given, settings
from hypothesis import strategies as st
from strategies import examples

import sphsym
from sphsym.api.compiled_kernel import _source, gradients
from sphsym.api.particles import _compiled, kernel, kernel_for
from sphsym.model.conventions import ALL
from sphsym.model.setting import make_setting
from sphsym.model.shape import from_tensor

CHAIN = [c.name for c in ALL if c.jacobian == "chain"]
PROFILES = ["monaghan-lattanzio", "wendland-c2", "wendland-c4", "gaussian-truncated"]


def _numpy(ker, d: np.ndarray, h: float) -> np.ndarray:
    return np.stack([_compiled(ker.setting, k)(d, h) for k in range(3)], axis=1)


def _agree(ker, h: float = 1.3, n: int = 4000, seed: int = 0) -> float:
    rng = np.random.default_rng(seed)
    d = rng.uniform(-1.1 * h * ker.reach, 1.1 * h * ker.reach, size=(n, 3))
    a, b = gradients(ker.setting, d, h), _numpy(ker, d, h)
    ok = np.isfinite(b)
    assert ok.mean() > 0.99
    return float(np.max(np.abs(a[ok] - b[ok])) / np.max(np.abs(b[ok])))


@settings(max_examples=examples(12), deadline=None)
@given(st.sampled_from(CHAIN), st.sampled_from(PROFILES), st.sampled_from(["0.5", "1", "2", "3/2"]))
def test_compiled_equals_numpy_on_the_paper_family(conv, profile, omega):
    from sphsym.model.profile import PROFILES as REGISTRY

    if profile not in REGISTRY:
        pytest.skip(f"{profile} is not a registered profile here")
    assert _agree(kernel(omega, conv, profile)) < 1e-12


@pytest.mark.parametrize("conv", CHAIN)
def test_compiled_equals_numpy_for_a_smoothing_tensor(conv):
    G = [[sp.Rational(3, 2), sp.Rational(1, 5), 0], [sp.Rational(1, 5), 1, 0], [0, 0, sp.Rational(2, 3)]]
    setting = make_setting(shape=from_tensor(G), convention=conv)
    assert _agree(kernel_for(setting, {})) < 1e-12


def test_the_public_callable_and_its_refusals():
    grad = sphsym.kernel_gradient(omega="2", convention="chain-volume-full")
    d = np.array([[0.2, -0.1, 0.3], [5.0, 5.0, 5.0], [0.0, 0.0, 0.0]])
    g = grad(d)
    assert g.shape == (3, 3) and np.all(g[1] == 0) and np.all(g[2] == 0)
    # Odd: the gradient of an even kernel changes sign with the offset.
    assert np.allclose(grad(-d[:1]), -g[:1], rtol=1e-14)
    with pytest.raises(ValueError):
        grad(np.zeros((4, 2)))
    with pytest.raises(sphsym.InputError):
        sphsym.kernel_gradient(omega="2", convention="reciprocal-angular-ratio")


def test_only_sympys_printer_writes_the_source():
    """The generated loop has nothing but arithmetic, math.* and the loop's own names."""
    import re

    src = _source(kernel("2", "consistent").setting)
    names = set(re.findall(r"[A-Za-z_][A-Za-z0-9_]*", src))
    allowed = {"def", "for", "in", "range", "if", "elif", "else", "not", "continue", "math", "sqrt", "pi", "d", "shape", "out", "i",
               "x", "y", "z", "h0", "h_value", "qq", "_grad_all", "exp", "e"}
    assert names - allowed <= {n for n in names if re.fullmatch(r"t[0-9]+", n)}, names - allowed


@pytest.mark.parametrize("conv", CHAIN)
@pytest.mark.parametrize("profile", ["monaghan-lattanzio", "wendland-c2"])
def test_the_fused_moment_sum_is_the_sum_of_the_gradients(conv, profile):
    from sphsym.api.compiled_kernel import gradients, moment_sums

    ker = kernel("2", conv, profile)
    d = np.random.default_rng(5).uniform(-2.5, 2.5, size=(20_000, 3))
    d[0] = 0.0  # the particle itself adds nothing
    m = moment_sums(ker.setting, d, 1.3)
    g = gradients(ker.setting, d, 1.3)
    expect = np.einsum("il,ik->lk", d, np.nan_to_num(g))
    assert np.allclose(m, expect, rtol=1e-12, atol=1e-12 * np.abs(expect).max())
    assert abs(expect[2, 2]) > 0  # not a comparison of zeros


def test_code_that_is_exec_d_or_sympified_never_comes_from_text():
    """The compiled loop is exec'd from SymPy's printer: a function it cannot translate is refused,
    not written out by name; the export's sympify calls take SymPy objects only (a string would be
    parsed as Python by sympify without strict)."""
    import sympy as sp

    from sphsym.api import export
    from sphsym.api.compiled_kernel import _Printer

    with pytest.raises(ValueError, match="no translation"):
        _Printer({"fully_qualified_modules": True}).doprint(sp.Function("evil")(sp.Symbol("x")))
    with pytest.raises(sp.SympifyError):
        export._edge_form("__import__('os').getcwd()")


def test_settings_that_write_the_same_loop_share_one_compilation():
    """gamma does not reach the gradient: two settings that differ only there write the same
    source, and numba compiles it once (a dispatcher per source text, not per setting)."""
    from sphsym.api.compiled_kernel import compiled_loop

    pytest.importorskip("numba")
    a = make_setting(shape=from_tensor(sp.diag(2, 1, sp.Rational(1, 2))), convention="chain-volume-full", gamma="5/3")
    b = make_setting(shape=from_tensor(sp.diag(2, 1, sp.Rational(1, 2))), convention="chain-volume-full", gamma="7/5")
    assert a != b and _source(a) == _source(b)
    assert compiled_loop(a) is compiled_loop(b)
    assert compiled_loop(a) is not compiled_loop(a, "sum")
