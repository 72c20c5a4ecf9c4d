"""Does my kernel work, answered right (issue 25): one KernelVerdict for built-in settings and user
code, the det normalisation, the exit codes, the correction matrix, the user-code contract."""

from __future__ import annotations

import subprocess
from fractions import Fraction
from pathlib import Path

import inprocess
import numpy as np
import pytest
import sympy as sp
from hypothesis import given, settings
from hypothesis import strategies as st

from sphsym.api.user_kernel import UserKernel, product_grid
from sphsym.api.verdict import check_kernel, check_setting, check_user_kernel
from sphsym.model.profile import PROFILES, q
from sphsym.model.setting import make_setting
from sphsym.model.shape import from_tensor, triaxial
from sphsym.model.symbols import h0

ROOT = Path(__file__).resolve().parents[1]
FAST = {"lattices": ("sc",), "ratios": (4.0,)}


def _cli(*args: str, cwd: Path = ROOT) -> subprocess.CompletedProcess:
    """The command in this process (tests/inprocess.py): its verdict and exit status are the subject."""
    return inprocess.sphsym(*args, cwd=cwd)


def _profile_functions(name: str):
    """f and f' of a profile as numpy functions, kappa included (the user's code's own f): a
    polynomial piece by Horner's rule on its float coefficients (as an SPH code writes it; a
    lambdified expanded polynomial calls pow for every power), any other piece lambdified."""
    prof = PROFILES[name]()
    kappa = float(prof.normalisation)

    def horner(expr: sp.Expr):
        coefficients = [float(c) for c in sp.Poly(expr, q).all_coeffs()]
        return lambda x: np.polyval(coefficients, x)

    pieces = [(horner(poly), horner(sp.diff(poly, q)), float(end)) if poly.is_polynomial(q) else
              (sp.lambdify(q, poly, "numpy"), sp.lambdify(q, sp.diff(poly, q), "numpy"), float(end))
              for poly, end in prof.pieces]

    def f(x, deriv=False):
        out, lower = np.zeros_like(x), 0.0
        for fn, dfn, end in pieces:
            m = (x >= lower) & (x < end)
            out[m] = (dfn if deriv else fn)(x[m]) * np.ones(int(m.sum()))
            lower = end
        return kappa * out

    return f, float(prof.support)


def _asph(g: np.ndarray, profile: str, *, det: bool = True, chain: bool = True, zero: bool = False) -> UserKernel:
    """W = det G f(|G d|/h0)/h0^3 as an SPH code writes it, optionally broken."""
    f, support = _profile_functions(profile)
    scale = np.linalg.det(g) if det else 1.0

    def w(d, h0):
        s = d @ g.T / h0
        return scale * f(np.sqrt(np.einsum("ij,ij->i", s, s))) / h0**3

    def grad(d, h0):
        if zero:
            return np.zeros_like(d)
        s = d @ g.T / h0
        qq = np.sqrt(np.einsum("ij,ij->i", s, s))
        with np.errstate(all="ignore"):
            factor = np.where(qq > 0, f(qq, deriv=True) / np.where(qq > 0, qq, 1), 0.0) * scale / h0**4
        return factor[:, None] * ((s @ g) if chain else s)

    reach = support / float(np.min(np.linalg.eigvalsh(g)))
    return UserKernel("asph", grad, w, reach * 1.001)


def _meshgrid_rule(extent: float, nr: int, nu: int, nphi: int) -> tuple[np.ndarray, np.ndarray]:
    """The product rule as the verdict built it before product_grid: full (r, u, phi) meshgrids."""
    gr, wr = np.polynomial.legendre.leggauss(nr)
    gu, wu = np.polynomial.legendre.leggauss(nu)
    r = 0.5 * extent * (gr + 1)
    wr = 0.5 * extent * wr
    ph = (np.arange(nphi) + 0.5) * 2 * np.pi / nphi
    R, U, P = np.meshgrid(r, gu, ph, indexing="ij")
    weight = (np.einsum("i,j->ij", wr, wu)[:, :, None] * (2 * np.pi / nphi) * R**2).reshape(-1)
    s = np.sqrt(1 - U**2)
    return np.stack([R * s * np.cos(P), R * s * np.sin(P), R * U], axis=-1).reshape(-1, 3), weight


@pytest.mark.parametrize("extent", [2.0, 2.0 * 1.7, 4.004004, 0.7])
def test_the_product_grid_is_the_meshgrid_rule_bit_for_bit_and_integrates_exactly(extent):
    """The broadcast grid gives every node and weight the meshgrid construction gives, bit for bit, at
    the verdict's three rule sizes (so a verdict's printed moments did not change), and the rule
    integrates 1, z^2 and x^2 y^2 over the ball exactly (to rounding)."""
    for n in ((256, 64, 64), (192, 48, 48), (128, 32, 32), (5, 3, 7)):
        d, weight = product_grid(extent, *n)
        ref_d, ref_weight = _meshgrid_rule(extent, *n)
        assert np.array_equal(d, ref_d) and np.array_equal(weight, ref_weight), n
    d, weight = product_grid(extent, 16, 8, 8)
    volume = 4 * np.pi * extent**3 / 3
    assert np.sum(weight) == pytest.approx(volume, rel=1e-14)
    assert np.sum(weight * d[:, 2] ** 2) == pytest.approx(volume * extent**2 / 5, rel=1e-14)
    assert np.sum(weight * d[:, 0] ** 2 * d[:, 1] ** 2) == pytest.approx(volume * extent**4 / 35, rel=1e-13)


@st.composite
def tensors(draw) -> np.ndarray:
    """Symmetric positive-definite G with condition number <= 10 (rational, exact for the built-in)."""
    eig = sorted(draw(st.sampled_from([Fraction(1, 2), Fraction(2, 3), Fraction(1), Fraction(3, 2), Fraction(2),
                                       Fraction(5, 2)])) for _ in range(3))
    if eig[-1] / eig[0] > 10:
        eig[-1] = eig[0] * 10
    a, b = draw(st.sampled_from([(3, 4, 5), (5, 12, 13), (8, 15, 17)])), draw(st.sampled_from([(3, 4, 5), (7, 24, 25)]))
    ca, sa, cb, sb = Fraction(a[0], a[2]), Fraction(a[1], a[2]), Fraction(b[0], b[2]), Fraction(b[1], b[2])
    ry = sp.Matrix([[ca, 0, sa], [0, 1, 0], [-sa, 0, ca]])
    rz = sp.Matrix([[cb, -sb, 0], [sb, cb, 0], [0, 0, 1]])
    r = rz * ry
    return r * sp.diag(*eig) * r.T


@settings(max_examples=6, deadline=None)
@given(g=tensors(), profile=st.sampled_from(sorted(PROFILES)))
def test_asph_user_code_works_and_each_break_names_its_defect(g, profile):
    """The ASPH kernel as user code: ok, N = 1, int grad W = 0, F = -I; det G dropped is a normalisation
    defect alone; one G missing from the chain rule a gradient defect; a zero gradient is named so."""
    gn = np.array(g.tolist(), dtype=float)
    v = check_user_kernel(_asph(gn, profile), **FAST)
    assert v.ok and v.exit_status == 0, v.defects
    assert abs(float(v.continuum["normalisation"][0]) - 1) < 1e-6
    assert all(abs(float(v.continuum[f"zeroth.{a}"][0])) < 1e-6 for a in "xyz")
    # F = -I to the quadrature's own stated error (an estimate, so twice it): a truncated Gaussian's
    # kink leaves a few 1e-5 (one hypothesis draw found first.yy 1.75e-5 off, stated 4.45e-5).
    for a in "xyz":
        for b in "xyz":
            got, error = v.continuum[f"first.{a}{b}"][:2]
            assert abs(float(got) + (a == b)) <= max(1e-5, 2 * float(error)), (a, b, got, error)
    assert [n.name for n in v.notes] in ([], ["angular momentum"])
    if abs(np.linalg.det(gn) - 1) > 1e-3:  # each broken kernel judged where its break shows (not computed else)
        no_det = check_user_kernel(_asph(gn, profile, det=False), **FAST)
        assert no_det.names == ("normalisation",) and no_det.renormalise == pytest.approx(np.linalg.det(gn), rel=1e-5)
    if not np.allclose(gn, np.eye(3) * gn[0, 0]):
        one_g = check_user_kernel(_asph(gn, profile, chain=False), **FAST)
        assert not one_g.ok and "gradient" in one_g.names and "first-order consistency" in one_g.names
        assert "normalisation" not in one_g.names
    zero = check_user_kernel(_asph(gn, profile, zero=True), **FAST)
    assert zero.names == ("zero gradient",) and zero.exit_status == 1


def test_a_working_kernel_with_a_kink_is_not_failed_by_a_lucky_error_estimate():
    """A truncated Gaussian on a turned G: the product rule's error oscillates with its node count
    (the truncation is a kink on an ellipsoid), and the half-size rule once agreed with the fine one
    to 7e-8 while first.zz was off by 3.5e-6, so a working kernel was failed (first-order
    consistency). The estimate now takes two coarser rules."""
    ry = sp.Matrix([[Fraction(3, 5), 0, Fraction(4, 5)], [0, 1, 0], [-Fraction(4, 5), 0, Fraction(3, 5)]])
    rz = sp.Matrix([[Fraction(3, 5), -Fraction(4, 5), 0], [Fraction(4, 5), Fraction(3, 5), 0], [0, 0, 1]])
    r = rz * ry
    g = np.array((r * sp.diag(Fraction(1, 2), Fraction(2, 3), Fraction(2, 3)) * r.T).tolist(), dtype=float)
    v = check_user_kernel(_asph(g, "gaussian-truncated"), lattices=(), ratios=())
    assert v.ok, v.defects


@settings(max_examples=1, deadline=None)
@given(g=tensors(), profile=st.sampled_from(["monaghan-lattanzio", "wendland-c2"]))
def test_asph_built_in_under_det_works_and_volume_names_normalisation(g, profile):
    """The same kernel built in (the tensor shape, chain-det-full): certified N = 1 and F = -I; under
    chain-volume-full N = 1/det G (a normalisation defect wherever det G != 1)."""
    shape = from_tensor(g)
    v = check_setting(make_setting(profile=profile, shape=shape, convention="chain-det-full"), {}, digits=5,
                      lattices=())
    assert v.ok, v.defects
    assert abs(float(v.continuum["normalisation"][0]) - 1) < 1e-4
    if abs(g.det() - 1) > Fraction(1, 100):
        vol = check_setting(make_setting(profile=profile, shape=shape, convention="chain-volume-full"), {}, digits=5,
                            lattices=())
        assert vol.names == ("normalisation",)
        assert float(vol.continuum["normalisation"][0]) == pytest.approx(float(1 / g.det()), rel=1e-4)


def test_det_normalises_every_ellipsoid_exactly():
    """<h^3> is the product of the semi-axes: N = 1 certified for chi = (1, 1, 2), volume gives 2."""
    shape = triaxial(1, 1, 2)
    assert sp.simplify(shape.mean_cube - 2 * h0**3) == 0
    det = check_setting(make_setting(shape=shape, convention="chain-det-full"), {}, digits=12, lattices=())
    vol = check_setting(make_setting(shape=shape, convention="chain-volume-full"), {}, digits=12, lattices=())
    assert det.ok and Fraction(det.continuum["normalisation"][0]) == 1
    assert vol.names == ("normalisation",) and Fraction(vol.continuum["normalisation"][0]) == 2
    assert vol.renormalise == pytest.approx(0.5)


def test_correction_matrix_restores_first_order_on_every_lattice():
    """The paper's ellipsoid under chain-angular-ratio fails first order; L = -(F^T)^-1 of each lattice's
    own sums gives F = -I to rounding on sc, bcc and fcc at h0/dx = 4 and 8; so for a broken user kernel."""
    v = check_setting(make_setting(convention="chain-angular-ratio"), {"omega": Fraction(2)}, digits=8,
                      lattices=("sc", "bcc", "fcc"), ratios=(4.0, 8.0))
    assert not v.ok and "first-order consistency" in v.names and v.correction is not None
    assert len(v.lattices) == 6 and all(r.error > 0.1 and r.corrected_error < 1e-12 for r in v.lattices)
    g = np.diag([1.0, 1.0, 0.5])
    broken = check_user_kernel(_asph(g, "monaghan-lattanzio", chain=False), lattices=("sc", "bcc", "fcc"),
                               ratios=(4.0, 8.0))
    assert not broken.ok and all(r.error > 0.1 and r.corrected_error < 1e-12 for r in broken.lattices)


def test_reach_that_truncates_the_kernel_is_named():
    kernel = _asph(np.eye(3), "monaghan-lattanzio")
    short = UserKernel("short", kernel.grad_w, kernel.w, 1.0)
    v = check_user_kernel(short, **FAST)
    assert "truncated" in v.names and not v.ok


def test_a_wrong_power_of_h0_fails_in_the_continuum():
    kernel = _asph(np.diag([1.0, 1.0, 0.5]), "wendland-c2")
    wrong = UserKernel("wrong-h0", lambda d, h: kernel.grad_w(d, h) * h, kernel.w, kernel.reach)
    v = check_user_kernel(wrong, **FAST)
    assert not v.ok and "gradient" in v.names
    assert any("h0 = 1.7" in d.where for d in v.defects)


def test_an_odd_shape_breaks_linear_momentum():
    """The egg h = h0 (1 + 0.3 cos theta) is not even: pair forces along its gradient do not cancel."""
    from sphsym.model.expressions import parse
    from sphsym.model.shape import custom

    egg = custom("egg", parse("h0*(1+3/10*cos(theta))", what="h"))
    v = check_setting(make_setting(shape=egg, convention="chain-det-full"), {}, digits=6, lattices=())
    assert "linear momentum" in v.names and "normalisation" not in v.names


def test_check_kernel_dispatches_and_refuses_values_for_user_code():
    kernel = _asph(np.eye(3), "monaghan-lattanzio")
    assert check_kernel(kernel, **FAST).ok
    with pytest.raises(TypeError):
        check_kernel(kernel, {"omega": Fraction(2)})
    v = check_kernel(make_setting(convention="paper"), {"omega": Fraction(2)}, lattices=())
    assert not v.ok and "<b>" in v._repr_html_() and v.to_dict()["summary"].startswith("fails")


def _scene(tmp_path: Path, body: str, module: str | None = None, name: str = "k") -> Path:
    if module is not None:
        (tmp_path / "userk.py").write_text(module)
    path = tmp_path / f"{name}.toml"
    path.write_text(body)
    return path


USER_SCENE = 'name = "k"\n[kernel]\npython = "userk:grad_w"\nreach = 2\n[particles]\nlattices = ["sc"]\nh_ratios = [2]\n'


@pytest.mark.parametrize("body,status,words", [
    ("import numpy as np\ndef grad_w(d, h0):\n    return np.zeros_like(d)\n", 1, "zero gradient"),
    ("def grad_w(d):\n    return d\n", 2, "grad_w(d, h0) raised TypeError"),
    ("def grad_w(d, h0):\n    raise SystemExit(0)\n", 2, "raised SystemExit"),
    ("def grad_w(d, h0):\n    return 1/0\n", 2, "raised ZeroDivisionError"),
])
def test_user_code_exit_codes(tmp_path, body, status, words):
    done = _cli("check-kernel", str(_scene(tmp_path, USER_SCENE, body)), "--allow-code")
    assert done.returncode == status, (done.stdout, done.stderr)
    assert words in done.stdout + done.stderr and "Traceback" not in done.stderr


def test_built_in_exit_codes_and_floats_in_the_tensor(tmp_path):
    """0 when every kernel works, 1 when one does not; TOML floats are read as the decimals typed."""
    works = _scene(tmp_path, 'name = "t"\nconventions = ["chain-det-full"]\ndigits = 6\n[shape]\n'
                             'tensor = [[1, 0, 0], [0, 1, 0], [0, 0, 0.5]]\n', name="works")
    done = _cli("check-kernel", str(works))
    assert done.returncode == 0 and "works" in done.stdout, done.stderr
    fails = _scene(tmp_path, 'name = "t"\nconventions = ["chain-volume-full"]\ndigits = 6\n[shape]\n'
                             'tensor = [[1, 0, 0], [0, 1, 0], [0, 0, 0.5]]\n', name="fails")
    done = _cli("check-kernel", str(fails))
    assert done.returncode == 1 and "fails: normalisation" in done.stdout, done.stderr
    bad = _scene(tmp_path, 'name = "t"\n[shape]\ntensor = [[1, 0, 0], [0, 1, 0], [0, 0, nan]]\n', name="bad")
    done = _cli("check-kernel", str(bad))
    assert done.returncode == 2 and "Traceback" not in done.stderr


def test_module_in_a_package_path(tmp_path):
    (tmp_path / "pkg").mkdir()
    (tmp_path / "pkg" / "asph.py").write_text((ROOT / "examples" / "asph" / "kernels.py").read_text())
    for ref in ("pkg.asph", "pkg/asph.py"):
        scene = _scene(tmp_path, f'name = "p"\n[kernel]\npython = "{ref}:grad_w"\nw = "{ref}:w"\nreach = 4\n'
                                 '[particles]\nlattices = ["sc"]\nh_ratios = [2]\n', name="p")
        done = _cli("check-kernel", str(scene), "--allow-code")
        assert done.returncode == 0 and "verdict: works" in done.stdout, done.stderr
    scene = _scene(tmp_path, 'name = "p"\n[kernel]\npython = "../x:grad_w"\n', name="q")
    assert _cli("check-kernel", str(scene), "--allow-code").returncode == 2


def test_roots_take_the_settings_convention():
    import sphsym

    assert sphsym.roots("dvx", setting=make_setting(convention="consistent")) == []
    (r,) = sphsym.roots("dvx", setting=make_setting(convention="paper"), digits=6)
    assert r.convention == "paper"
    with pytest.raises(sphsym.InputError):
        sphsym.roots("dvx", "paper", setting=make_setting(convention="consistent"))


def test_kernel_gradient_takes_every_shape_preset():
    import sphsym

    g = sphsym.kernel_gradient(shape="sphere")(np.array([[0.5, 0.0, 0.0]]))
    assert g[0, 0] < 0 and g[0, 1] == 0
    with pytest.raises(sphsym.InputError, match="needs omega"):
        sphsym.kernel_gradient()
    with pytest.raises(sphsym.InputError, match="takes parameters"):
        sphsym.kernel_gradient(shape="triaxial")


def test_value_with_a_scene_and_a_profile(tmp_path):
    done = _cli("value", "dvx", "--scene", str(ROOT / "scenes" / "kernel-egg.toml"), "--profile", "wendland-c2", "--json")
    assert done.returncode == 0, done.stderr
    assert '"profile": "wendland-c2"' in done.stdout
