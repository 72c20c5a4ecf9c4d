"""sphsym.export_kernel: the generated C, Fortran and numba agree with an independent reference.

The reference is mpmath at 30 digits, evaluated at the very doubles the compiled code gets:
for a fixed shape SymPy's Cartesian gradient (:mod:`sphsym.symbolic.cartesian`) with the
profile's pieces as the profile stores them (expanded: harmless at 30 digits), for the tensor
form the ASPH formula det G kappa f'(|G d|) G^T G d / |G d| written here from the brief.  The
compiled code must agree to 4 ulp of |grad W| per component wherever |grad W| is at least
1e-3 of its 90th percentile over the sample (below that the support's edge, where f' -> 0,
makes any q rounding a large relative change; the absolute error there is still tiny).
"""

from __future__ import annotations

import ctypes
import os
import re
import shutil
import subprocess
import sys
from fractions import Fraction
from functools import cache
from pathlib import Path

import mpmath
import numpy as np
import pytest
import sympy as sp
from hypothesis import given, settings
from hypothesis import strategies as st
from strategies import thorough

from sphsym.api import export
from sphsym.api.export import export_body, export_kernel
from sphsym.api.particles import APPLICABLE
from sphsym.errors import InputError
from sphsym.model.profile import PROFILES, q
from sphsym.model.setting import make_setting
from sphsym.model.shape import from_tensor, pythagorean_rotation
from sphsym.model.symbols import X, h0
from sphsym.symbolic.cartesian import gradient, h_cartesian

N_OFFSETS = 2000
#: The rotated shape's 30-digit reference costs ~4 ms an offset (its gradient is 10x longer): fewer offsets.
N_ROTATED = 500
ULP = 2.0**-52
TOLERANCE = 4 * ULP
#: A rotated, triaxial tensor shape with exact entries: R diag(1, 3/2, 2/3) R^T.
_R = pythagorean_rotation()
ROTATED = from_tensor(_R * sp.diag(1, sp.Rational(3, 2), sp.Rational(2, 3)) * _R.T, "rotated-tensor")
SHAPES = {"sphere": ("sphere", None), "paper-ellipsoid-2": ("paper-ellipsoid", {"omega": 2}),
          "rotated-tensor": (ROTATED, None)}
# Every chain convention but chain-det-ratio: under det the normalisation is constant in direction,
# so its ratio and full gradients are one expression (chain-det-full is exported and tested).
CONVENTIONS = [c.code for c in APPLICABLE if c.code != "chain-det-ratio"]
G_TEST = np.array([1.25, 0.125, -0.25, 0.875, 0.0625, 1.5])


@pytest.fixture(autouse=True)
def _no_verdict(monkeypatch, request):
    """The accuracy cases need the code, not the verdict (its own test computes it)."""
    if "verdict" not in request.node.name:
        monkeypatch.setattr(export, "_verdict_lines", lambda setting, values=None: ["verdict: not computed"])


def _setting(profile: str, shape: str, conv: str):
    obj, values = SHAPES[shape]
    if isinstance(obj, str) and obj == "sphere":
        from sphsym.model.shape import sphere

        obj = sphere()
    return make_setting(profile=profile, shape=obj, convention=conv), values or {}


def _build_c(src: str, tmp: Path, name: str = "k") -> ctypes.CDLL:
    path = tmp / f"{name}.c"
    path.write_text(src)
    subprocess.run(["cc", "-O2", "-std=c99", "-Wall", "-Werror", "-shared", "-fPIC", "-o", str(tmp / f"{name}.so"),
                    str(path), "-lm"], check=True)
    return _typed(ctypes.CDLL(str(tmp / f"{name}.so")))


def _typed(lib: ctypes.CDLL) -> ctypes.CDLL:
    p = ctypes.POINTER(ctypes.c_double)
    for name, second in (("sphsym_w", ctypes.c_double), ("sphsym_grad_w", ctypes.c_double),
                         ("sphsym_w_tensor", p), ("sphsym_grad_w_tensor", p)):
        fn = getattr(lib, name, None)
        if fn is None:
            continue
        fn.argtypes = [p, second] + ([p] if "grad" in name else [])
        fn.restype = None if "grad" in name else ctypes.c_double
    return lib


def _call(lib: ctypes.CDLL, d: np.ndarray, second, tensor: bool) -> tuple[np.ndarray, np.ndarray]:
    p = ctypes.POINTER(ctypes.c_double)
    grad = lib.sphsym_grad_w_tensor if tensor else lib.sphsym_grad_w
    w_fn = lib.sphsym_w_tensor if tensor else lib.sphsym_w
    arg = second.ctypes.data_as(p) if tensor else float(second)
    out, w, g = np.empty((len(d), 3)), np.empty(len(d)), np.empty(3)
    for i in range(len(d)):
        row = np.ascontiguousarray(d[i])
        grad(row.ctypes.data_as(p), arg, g.ctypes.data_as(p))
        out[i] = g
        w[i] = w_fn(row.ctypes.data_as(p), arg)
    return w, out


@cache
def _reference_pieces(profile: str, shape: str, conv: str):
    setting, values = _setting(profile, shape, conv)
    from sphsym.api.particles import kernel_for

    fixed = kernel_for(setting, {k: Fraction(v) for k, v in values.items()}).setting
    f = sp.Function("f")
    grads = [gradient(fixed.shape, fixed.convention, k, fixed.profile) for k in range(3)]
    pieces = [sp.lambdify((*X, h0), [g.replace(f, sp.Lambda(q, poly)).doit() for g in grads], "mpmath", cse=True)
              for poly, _ in fixed.profile.pieces]
    argument = sp.lambdify((*X, h0), sp.sqrt(sum(c**2 for c in X)) / h_cartesian(fixed.shape), "mpmath")
    return pieces, argument, [sp.Rational(u) for _, u in fixed.profile.pieces]


def _four_ulp(ref: np.ndarray) -> np.ndarray:
    """4 ulp of |grad W| per offset (N, 1): what :func:`_assert_close` allows before the change of q."""
    return TOLERANCE * np.linalg.norm(ref, axis=1)[:, None]


def _at_30_digits(grad_at, d: np.ndarray, got: np.ndarray | None, allowance=_four_ulp) -> tuple[np.ndarray, np.ndarray]:
    """grad W at d (``grad_at`` of an offset's three mpf) and its change when d is scaled by 1 + 2^-52
    (q by one ulp), at 30 digits.  The change only widens the allowance beyond ``allowance(ref)``, so it
    is computed only where ``got`` (the compiled code's values) is further off than that, and is 0
    where it cannot change the verdict (the second 30-digit evaluation was half of the reference's
    cost; issue 28); with ``got`` None, everywhere."""
    out, change = np.zeros((len(d), 3)), np.zeros((len(d), 3))
    with mpmath.workdps(30):
        exact = []
        for i, row in enumerate(d):
            exact.append(grad_at([mpmath.mpf(float(c)) for c in row]))
            out[i] = [float(c) for c in exact[-1]]
        need = np.ones(len(d), bool) if got is None else np.any(np.abs(got - out) > allowance(out), axis=1)
        scale = 1 + mpmath.mpf(2) ** -52
        for i in np.flatnonzero(need):
            moved = grad_at([mpmath.mpf(float(c)) * scale for c in d[i]])
            change[i] = [float(abs(b - a)) for a, b in zip(exact[i], moved)]
    return out, change


def _reference_fixed(profile: str, shape: str, conv: str, d: np.ndarray,
                     got: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """grad W at d and its change under one ulp of q, both at 30 digits (:func:`_at_30_digits`)."""
    pieces, argument, uppers = _reference_pieces(profile, shape, conv)

    def grad_at(x: list) -> list:
        qq = argument(*x, 1)
        j = next((j for j, u in enumerate(uppers) if qq < u), None)
        return [mpmath.mpf(0)] * 3 if j is None else list(pieces[j](*x, 1))

    return _at_30_digits(grad_at, d, got)


def _reference_tensor(profile: str, d: np.ndarray, gvec: np.ndarray, got: np.ndarray | None = None,
                      allowance=_four_ulp) -> tuple[np.ndarray, np.ndarray]:
    """As :func:`_reference_fixed`, from the ASPH formula."""
    prof = PROFILES[profile]()
    derivatives = [sp.lambdify(q, sp.diff(poly, q), "mpmath") for poly, _ in prof.pieces]
    uppers = [sp.Rational(u) for _, u in prof.pieces]
    with mpmath.workdps(30):
        kappa = mpmath.mpf(sp.N(prof.normalisation, 35))
        xx, xy, xz, yy, yz, zz = (mpmath.mpf(float(c)) for c in gvec)
        g = mpmath.matrix([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])
        det = mpmath.det(g)

    def grad_at(x: list) -> list:
        u = g * mpmath.matrix(x)
        s = mpmath.sqrt(sum(c**2 for c in u))
        j = next((j for j, v in enumerate(uppers) if s < v), None)
        return list(g.T * u * (det * kappa * derivatives[j](s) / s)) if j is not None and s > 0 else [mpmath.mpf(0)] * 3

    return _at_30_digits(grad_at, d, got, allowance)


def _matrix(g: np.ndarray) -> np.ndarray:
    return np.array([[g[0], g[1], g[2]], [g[1], g[3], g[4]], [g[2], g[4], g[5]]])


def _offsets(reach: float, seed: int) -> np.ndarray:
    """Directions uniform on the sphere, |d| uniform in [0, 1.05 reach]: the centre, the bulk,
    the pieces' joins and the support's edge all sampled."""
    rng = np.random.default_rng(seed)
    v = rng.normal(size=(N_OFFSETS, 3))
    return v / np.linalg.norm(v, axis=1)[:, None] * rng.uniform(0, 1.05 * reach, size=(N_OFFSETS, 1))


def _assert_close(got: np.ndarray, reference: tuple[np.ndarray, np.ndarray], what: str) -> None:
    """Per component: |got - exact| <= 4 ulp of |grad W| + 4 times the change of grad W under
    one ulp of q (what the rounding of q = |G d| costs any double code: near the support's edge
    f' is ill-conditioned in q).  Offsets where |grad W| < 1e-3 of its 90th percentile are not
    scored in ulp (the brief's 'not tiny'); outside the support the code must give exactly 0."""
    ref, change = reference
    norm = np.linalg.norm(ref, axis=1)
    # "not tiny": against the 90th percentile, not the largest (kappa/h(d_hat)^3 has a 1/r gradient at d = 0)
    big = norm >= 1e-3 * np.percentile(norm[norm > 0], 90)
    assert big.sum() > 100, f"{what}: too few offsets inside the support"
    err = np.abs(got - ref)[big]
    allowed = TOLERANCE * norm[big, None] + 4 * change[big]
    ratio = (err / allowed).max(axis=1)
    worst = int(ratio.argmax())
    plain = err.max(axis=1) / norm[big]
    assert ratio[worst] <= 1, (f"{what}: error {plain[worst] / ULP:.1f} ulp of |grad W| where q's ulp costs "
                               f"{change[big][worst].max() / norm[big][worst] / ULP:.1f} ulp")
    outside = norm == 0
    assert np.all(got[outside] == 0.0), f"{what}: nonzero gradient outside the support"


def _fixed_cases() -> list[tuple[str, str, str]]:
    """(profile, shape, convention) for the fixed-shape C test. Under the "thorough" hypothesis
    profile every one of the 6 x 3 x 5; in the suite a covering design of 30 in which every
    profile meets every convention once and every pair of the three factors occurs: the rotated
    tensor (its export costs 3-4 s of SymPy, the others 1-2 s; issue 28) once per profile, in
    convention profile mod 5 (so every convention at least once), and in the other cells the
    sphere or the paper's ellipsoid by the parity of profile + convention (each row and column
    then holds both)."""
    profiles, shapes = list(PROFILES), list(SHAPES)
    if thorough():
        return [(p, s, c) for p in profiles for s in shapes for c in CONVENTIONS]
    sphere, ellipsoid, rotated = shapes
    return [(p, rotated if j == i % len(CONVENTIONS) else (sphere, ellipsoid)[(i + j) % 2], c)
            for i, p in enumerate(profiles) for j, c in enumerate(CONVENTIONS)]


def test_the_covering_design_covers_every_pair() -> None:
    cases = _fixed_cases()
    for a, b in ((0, 1), (0, 2), (1, 2)):
        pairs = {(c[a], c[b]) for c in cases}
        first, second = ([list(PROFILES), list(SHAPES), list(CONVENTIONS)][i] for i in (a, b))
        assert pairs == {(x, y) for x in first for y in second}, (a, b)


@pytest.mark.parametrize("profile, shape, conv", _fixed_cases())
def test_c_fixed_shape_agrees_with_reference(profile: str, shape: str, conv: str, tmp_path: Path) -> None:
    setting, values = _setting(profile, shape, conv)
    lib = _build_c(export_body(setting, "c", values=values), tmp_path)  # the code (the header: tests below)
    from sphsym.api.particles import kernel_for

    reach = kernel_for(setting, {k: Fraction(v) for k, v in values.items()}).reach
    d = _offsets(reach, seed=sum(map(ord, profile + shape + conv)))[:N_ROTATED if shape == "rotated-tensor" else None]
    _, got = _call(lib, d, 1.0, tensor=False)
    _assert_close(got, _reference_fixed(profile, shape, conv, d, got), f"{profile} {shape} {conv}")


@pytest.mark.parametrize("profile", list(PROFILES))
def test_c_tensor_form_agrees_with_reference(profile: str, tmp_path: Path) -> None:
    setting = make_setting(profile=profile)
    lib = _build_c(export_body(setting, "c", tensor=True), tmp_path)
    reach = float(setting.profile.support) / float(np.linalg.eigvalsh(_matrix(G_TEST)).min())
    d = _offsets(reach, seed=7)
    _, got = _call(lib, d, G_TEST, tensor=True)
    _assert_close(got, _reference_tensor(profile, d, G_TEST, got), f"{profile} tensor")


# --- Fortran, numba, the harness ---------------------------------------------------------------

GFORTRAN = shutil.which("gfortran")
CASES = [("wendland-c2", "paper-ellipsoid-2", "chain-volume-full", False),
         ("quintic-spline", "sphere", "chain-angular-full", False),
         ("gaussian-truncated", "rotated-tensor", "chain-angular-ratio", False),
         ("monaghan-lattanzio", "sphere", "chain-det-full", True),
         ("wendland-c6", "sphere", "chain-det-full", True)]


def _export(profile: str, shape: str, conv: str, tensor: bool, lang: str, *, header: bool = False, **kw) -> str:
    """The exported code (export_body); with ``header`` the whole file export_kernel writes, whose
    verdict costs seconds per setting and is tested on its own (test_header_names_the_setting_and_the_verdict)."""
    export = export_kernel if header else export_body
    if tensor:
        return export(make_setting(profile=profile), lang, tensor=True, **kw)
    setting, values = _setting(profile, shape, conv)
    return export(setting, lang, values=values, **kw)


def _sample(profile: str, shape: str, conv: str, tensor: bool) -> np.ndarray:
    return _offsets(2.2 * float(PROFILES[profile]().support), seed=11)[:500]


@pytest.mark.skipif(GFORTRAN is None, reason="gfortran is not installed (apt-get install gfortran)")
@pytest.mark.parametrize("profile, shape, conv, tensor", CASES)
def test_fortran_agrees_with_c(profile: str, shape: str, conv: str, tensor: bool, tmp_path: Path) -> None:
    """The Fortran module, bound to C (bind(C)), gives what the C gives to 2 ulp of |grad W|."""
    c = _build_c(_export(profile, shape, conv, tensor, "c"), tmp_path, "kc")
    src = tmp_path / "k.f90"
    src.write_text(_export(profile, shape, conv, tensor, "fortran"))
    subprocess.run([GFORTRAN, "-O2", "-std=f2008", "-Wall", "-Werror", "-shared", "-fPIC", "-J", str(tmp_path),
                    "-o", str(tmp_path / "kf.so"), str(src)], check=True)
    f = _typed(ctypes.CDLL(str(tmp_path / "kf.so")))
    d = _sample(profile, shape, conv, tensor)
    second = G_TEST if tensor else 1.0
    (wc, gc), (wf, gf) = _call(c, d, second, tensor), _call(f, d, second, tensor)
    scale = np.linalg.norm(gc, axis=1).max()
    assert np.max(np.abs(gc - gf)) <= 2 * ULP * scale
    assert np.max(np.abs(wc - wf)) <= 2 * ULP * np.abs(wc).max()
    assert np.count_nonzero(gc) > 100


@pytest.mark.skipif(GFORTRAN is None, reason="gfortran is not installed (apt-get install gfortran)")
def test_fortran_harness_program_runs(tmp_path: Path) -> None:
    src = tmp_path / "k.f90"
    src.write_text(_export("wendland-c2", "sphere", "chain-volume-full", False, "fortran", with_test=True))
    subprocess.run([GFORTRAN, "-O2", "-J", str(tmp_path), "-o", str(tmp_path / "kt"), str(src)], check=True)
    lines = subprocess.run([str(tmp_path / "kt")], capture_output=True, text=True, check=True).stdout.split("\n")
    c_src = tmp_path / "k.c"
    c_src.write_text(_export("wendland-c2", "sphere", "chain-volume-full", False, "c", with_test=True))
    subprocess.run(["cc", "-O2", "-DSPHSYM_TEST_MAIN", "-o", str(tmp_path / "ct"), str(c_src), "-lm"], check=True)
    c_lines = subprocess.run([str(tmp_path / "ct")], capture_output=True, text=True, check=True).stdout.split("\n")
    f_values = np.array([[float(v) for v in line.split()] for line in lines if line.strip()])
    c_values = np.array([[float(v) for v in line.split()] for line in c_lines if line.strip()])
    assert f_values.shape == c_values.shape == (len(export.OFFSETS), 4)
    assert np.allclose(f_values, c_values, rtol=1e-15, atol=1e-17)


def test_c_harness_prints_the_reference(tmp_path: Path) -> None:
    """The generated main prints w and grad w at export.OFFSETS: grad w as the reference has it."""
    src = tmp_path / "k.c"
    src.write_text(_export("monaghan-lattanzio", "paper-ellipsoid-2", "consistent", False, "c", with_test=True))
    subprocess.run(["cc", "-O2", "-std=c99", "-DSPHSYM_TEST_MAIN", "-o", str(tmp_path / "kt"), str(src), "-lm"],
                   check=True)
    out = subprocess.run([str(tmp_path / "kt")], capture_output=True, text=True, check=True).stdout
    got = np.array([[float(v) for v in line.split()] for line in out.splitlines()])
    ref, _ = _reference_fixed("monaghan-lattanzio", "paper-ellipsoid-2", "chain-angular-full",
                              np.array(export.OFFSETS))
    assert np.allclose(got[:, 1:], ref, rtol=1e-14, atol=1e-16)


def _bare_python() -> list[str]:
    """This interpreter with no site (no .pth, so no editable sphsym) and only numpy's and numba's folders."""
    import numba

    roots = sorted({str(Path(m.__file__).resolve().parents[1]) for m in (np, numba)})
    return [sys.executable, "-I", "-S", "-c",
            f"import sys; sys.path[:0] = {roots!r}; import importlib.util; "
            "assert importlib.util.find_spec('sphsym') is None, 'sphsym importable'; "
            "sys.argv = [sys.argv[1]]; exec(compile(open(sys.argv[0]).read(), sys.argv[0], 'exec'))"]


@pytest.mark.parametrize("profile, shape, conv, tensor", [CASES[0], CASES[3]])
def test_numba_module_runs_without_sphsym(profile: str, shape: str, conv: str, tensor: bool, tmp_path: Path) -> None:
    """The numba source imports only numpy and numba; run where sphsym cannot be imported, its
    __main__ prints what the C harness prints."""
    py = tmp_path / "kernel.py"
    py.write_text(_export(profile, shape, conv, tensor, "numba", with_test=True))
    run = subprocess.run([*_bare_python(), str(py)], capture_output=True, text=True, timeout=300,
                         cwd=tmp_path, env={k: v for k, v in os.environ.items() if k != "PYTHONPATH"})
    assert run.returncode == 0, run.stderr[-2000:]
    got = np.array([[float(v) for v in line.split()] for line in run.stdout.splitlines()])
    c_src = tmp_path / "k.c"
    c_src.write_text(_export(profile, shape, conv, tensor, "c", with_test=True))
    subprocess.run(["cc", "-O2", "-DSPHSYM_TEST_MAIN", "-o", str(tmp_path / "ct"), str(c_src), "-lm"], check=True)
    c_out = subprocess.run([str(tmp_path / "ct")], capture_output=True, text=True, check=True).stdout
    want = np.array([[float(v) for v in line.split()] for line in c_out.splitlines()])
    assert np.allclose(got, want, rtol=4e-16 * 4, atol=1e-300)
    imports = {line.split()[1] for line in py.read_text().splitlines() if line.startswith(("import ", "from "))}
    assert imports <= {"math", "numba", "numpy"}


# --- the file itself -------------------------------------------------------------------------------

@pytest.mark.parametrize("lang", export.LANGUAGES)
@pytest.mark.parametrize("tensor", [False, True])
def test_same_setting_same_bytes_and_body_hash(lang: str, tensor: bool) -> None:
    import hashlib

    a = _export("wendland-c4", "paper-ellipsoid-2", "chain-volume-ratio", tensor, lang, header=True, with_test=True)
    # The routines are computed once per setting and process: the second export derives them afresh,
    # so the SymPy work is shown deterministic too, not only the lowering and the printing.
    export.fixed_routines.cache_clear()
    export.tensor_routines.cache_clear()
    b = _export("wendland-c4", "paper-ellipsoid-2", "chain-volume-ratio", tensor, lang, header=True, with_test=True)
    assert a == b
    header, body = a.split("\n\n", 1)
    # The file is the header over export_body's code: what the other tests compile is what a user gets.
    assert body == _export("wendland-c4", "paper-ellipsoid-2", "chain-volume-ratio", tensor, lang, with_test=True)
    digest = hashlib.sha256(body.encode()).hexdigest()
    assert f"sha256 of the body below: {digest}" in header
    assert "pow(" not in body and "**" not in body  # products and sqrt, never a power call


def test_header_names_the_setting_and_the_verdict() -> None:
    """(Runs the real verdict.)  The header holds profile, shape, convention in words, version, commit, verdict."""
    setting, values = _setting("wendland-c2", "paper-ellipsoid-2", "chain-angular-ratio")
    text = export_kernel(setting, "c", values=values, scene="a */ scene\nwith newline é")
    header = text.split("*/\n", 1)[0]
    for part in ("wendland-c2", "paper-ellipsoid at omega = 2", "chain-angular-ratio", "gradient through r/h only",
                 "sphsym 0.1.0", "commit", "verdict:", "sha256"):
        assert part in header, part
    assert "verdict: fails: gradient, first-order consistency" in header  # the ratio reading is not consistent
    assert header.count("*/") == 0 and "\\x2a\\x2f" in header and "\\x0a" in header
    assert "scene" not in text.split("*/\n", 1)[1]
    tensor = export_kernel(setting, "c", tensor=True)
    assert "chain-det-full" in tensor and "verdict: works" in tensor


def test_normalisation_printed_to_round_trip() -> None:
    text = _export("monaghan-lattanzio", "sphere", "chain-volume-full", False, "c")
    constants = dict(re.findall(r"static const double (sphsym_k\d+) = ([-+0-9.e]+);", text))
    assert constants, "no named constant"
    values = [float(v) for v in constants.values()]
    with mpmath.workdps(40):  # the cubic spline's constants are rationals over pi: each the double nearest
        for v in values:
            exact = mpmath.mpf(Fraction(v * np.pi).limit_denominator(4096).numerator) / \
                Fraction(v * np.pi).limit_denominator(4096).denominator / mpmath.pi
            assert abs(mpmath.mpf(v) - exact) <= np.spacing(abs(v)) / 2
    for v, text_value in zip(values, constants.values()):
        assert len(text_value.split("e")[0].replace("-", "").replace(".", "")) == 17
        assert float(text_value) == v


def test_refusals() -> None:
    setting, values = _setting("monaghan-lattanzio", "paper-ellipsoid-2", "paper")
    with pytest.raises(InputError, match="accepted: chain-angular-ratio"):
        export_kernel(setting, "c", values=values)
    with pytest.raises(InputError, match="needs omega"):
        export_kernel(make_setting(convention="consistent"), "c")
    with pytest.raises(InputError, match="accepted: c, fortran, numba"):
        export_kernel(make_setting(convention="consistent"), "rust", values={"omega": 2})



# --- the command -----------------------------------------------------------------------------------

def test_cli_writes_a_file_that_compiles(tmp_path: Path) -> None:
    from sphsym.apps.cli import main

    out = tmp_path / "k.c"
    assert main(["export-kernel", "--profile", "wendland-c2", "--tensor", "--lang", "c", "--out", str(out)]) == 0
    lib = _build_c(out.read_text(), tmp_path, "cli")
    w, g = _call(lib, np.array([[0.3, 0.2, 0.1]]), G_TEST, tensor=True)
    assert w[0] > 0 and np.all(np.isfinite(g))


@pytest.mark.parametrize("argv, message", [
    (["--convention", "paper", "--shape", "paper-ellipsoid", "--omega", "2"], "accepted: chain-angular-ratio"),
    (["--shape", "paper-ellipsoid"], "needs omega"),
    (["--shape", "egg"], "accepted sphere, paper-ellipsoid"),
    (["--shape", "sphere", "--tensor"], "exclude each other"),
    (["--shape", "sphere", "--profile", "nope"], "unknown profile"),
    (["--shape", "paper-ellipsoid", "--omega", "-1"], "not positive"),
])
def test_cli_refuses_bad_input_in_one_line(argv: list[str], message: str, tmp_path: Path, capsys) -> None:
    from sphsym.apps.cli import main

    out = tmp_path / "k.c"
    assert main(["export-kernel", *argv, "--lang", "c", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1
    assert not out.exists()


@pytest.fixture(scope="module")
def wendland_tensor_lib(tmp_path_factory) -> ctypes.CDLL:
    return _build_c(export_kernel(make_setting(profile="wendland-c4"), "c", tensor=True),
                    tmp_path_factory.mktemp("tensor"), "wt")


@settings(max_examples=40, deadline=None)
@given(eigen=st.tuples(*[st.floats(0.2, 5.0)] * 3), angles=st.tuples(*[st.floats(-3.1, 3.1)] * 3),
       seed=st.integers(0, 2**16))
def test_tensor_form_for_any_tensor(wendland_tensor_lib, eigen, angles, seed) -> None:
    """G = R diag(eigen) R^T of any orientation and anisotropy up to 25: the same criterion, 50 offsets."""
    a, b, c = angles
    rz = lambda t: np.array([[np.cos(t), -np.sin(t), 0], [np.sin(t), np.cos(t), 0], [0, 0, 1]])  # noqa: E731
    ry = np.array([[np.cos(b), 0, np.sin(b)], [0, 1, 0], [-np.sin(b), 0, np.cos(b)]])
    r = rz(a) @ ry @ rz(c)
    g = r @ np.diag(eigen) @ r.T
    gvec = np.array([g[0, 0], g[0, 1], g[0, 2], g[1, 1], g[1, 2], g[2, 2]])
    d = _offsets(2.0 / min(eigen), seed)[:50]
    _, got = _call(wendland_tensor_lib, d, gvec, tensor=True)
    # A component of grad W = c G^T G d is a sum of products: its rounding is eps times the sum of
    # their magnitudes, c (|G|^T |G| |d|)_k, which exceeds eps |grad W| where the sum cancels (an
    # anisotropic G at an angle). First order, G d and then G^T (G d) round by up to 3 eps each of
    # that sum, and c = det G kappa f'(s)/s by a few eps more: 8 ulp of the sum (4 ulp, the
    # criterion of |grad W|, was once exceeded: 4.1 ulp at eigen (1.98, 2.70, 0.86), seed 94).
    gg = g.T @ g @ d.T

    def four_ulp(ref: np.ndarray) -> np.ndarray:
        norm = np.linalg.norm(ref, axis=1)
        scale = norm / np.maximum(np.linalg.norm(gg, axis=0), 1e-300)
        terms = scale[:, None] * (np.abs(g).T @ np.abs(g) @ np.abs(d).T).T
        return TOLERANCE * np.maximum(norm[:, None], 2 * terms)

    ref, change = _reference_tensor("wendland-c4", d, gvec, got, four_ulp)
    norm = np.linalg.norm(ref, axis=1)
    big = norm > 1e-3 * np.percentile(norm[norm > 0], 90) if np.any(norm > 0) else norm > 0
    allowed = four_ulp(ref) + 4 * change
    assert np.all(np.abs(got - ref)[big] <= allowed[big])
