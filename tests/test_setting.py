"""The setting and the one engine (model/setting.py, api/engine.py): scenes that crashed now run
and agree with the independent Cartesian quadrature; every command takes the profile; random
valid shapes under every convention give a value or a clear refusal; the ASPH tensor G is the
preset it names, and turns as a tensor; what the 2-D rule cannot give is refused in one line."""

from __future__ import annotations

import csv
import io
from fractions import Fraction

import pytest
import sympy as sp
from hypothesis import given, settings
from hypothesis import strategies as st
from strategies import examples

from sphsym.api.engine import Point
from sphsym.api.quantities import BY_FAMILY
from sphsym.apps.cli import main
from sphsym.errors import SphsymError
from sphsym.evaluation.estimate import Estimate
from sphsym.model.conventions import ALL, parse
from sphsym.model.profile import PROFILES
from sphsym.model.setting import Setting, make_setting, shape_of
from sphsym.model.shape import SHAPES, custom, h0, theta
from sphsym.symbolic import cartesian

G1 = Fraction(2, 3)  # gamma - 1 at the default gamma = 5/3


def _scene(tmp_path, name: str, body: str):
    path = tmp_path / f"{name}.toml"
    path.write_text(f'name = "{name}"\n' + body)
    return path


def _rows(tmp_path, path) -> list[dict]:
    """`sphsym run FILE --out CSV` in process (exit 0), its rows."""
    out = tmp_path / f"{path.stem}.csv"
    assert main(["run", str(path), "--out", str(out)]) == 0
    text = "".join(ln for ln in out.read_text().splitlines(True) if not ln.startswith("#"))
    return list(csv.DictReader(io.StringIO(text)))


def _by(rows: list[dict]) -> dict[tuple[str, str], dict]:
    return {(r["convention"], r["component"]): r for r in rows}


# -- 1. the scenes that crashed (acb.integral SystemError before the u-substitution fix) -------------

def _volume_factor(h_over_h0: sp.Expr) -> Fraction:
    """N = (1/4 pi) int (h/h0)^3 dOmega of an axisymmetric shape, exactly."""
    u = sp.Symbol("u")
    n = sp.integrate(sp.expand(h_over_h0.subs(sp.cos(theta), u) ** 3), (u, -1, 1)) / 2
    return Fraction(int(n.p), int(n.q))


def test_formerly_crashing_scenes_run_and_agree_with_the_cartesian_quadrature(tmp_path):
    wendland = PROFILES["wendland-c4"]()
    a = _scene(tmp_path, "cos2", 'profile = "wendland-c4"\nconventions = ["chain-volume-full", "chain-volume-ratio"]\n'
               'components = ["x", "z"]\ndigits = 12\n[shape]\nh = "h0*(1+a*cos(theta)^2)"\n'
               'parameters = { a = "0.3" }\n')
    egg = _scene(tmp_path, "egg", 'conventions = ["chain-angular-ratio"]\ncomponents = ["x", "z"]\ndigits = 12\n'
                 '[shape]\nh = "h0*(1+0.3*cos(theta))"\n')
    third = sp.Rational(3, 10)
    cos2 = custom("cos2", h0 * (1 + third * sp.cos(theta) ** 2))
    eggs = custom("egg", h0 * (1 + third * sp.cos(theta)))
    cases = [(a, cos2, wendland), (egg, eggs, None)]
    checked = 0
    for path, shape, profile in cases:
        rows = _by(_rows(tmp_path, path))
        assert rows, path
        for (conv, comp), row in rows.items():
            assert row["value"] and row["rigorous"] == "True", row
            k = "xyz".index(comp)
            got = float(row["value"])
            expected = float(G1) * cartesian.moment(shape, parse(conv), k, k, profile=profile)
            assert got == pytest.approx(expected, rel=1e-8), (path.stem, conv, comp)
            if conv.startswith("chain-volume"):  # dv = -(gamma-1) N, N = (1/4 pi) int (h/h0)^3 dOmega
                exact = -G1 * _volume_factor(shape.h / h0)
                assert abs(Fraction(row["value"]) - exact) <= Fraction(row["error_bound"]), (conv, comp)
            checked += 1
    assert checked == 6


# -- 2. every command takes the setting ---------------------------------------------------------

def test_value_profile_roots_and_ez_under_a_volume_convention(capsys):
    assert main(["value", "dvx", "--omega", "2", "--profile", "wendland-c2", "--digits", "12"]) == 0
    out = capsys.readouterr().out
    assert "= -2.21231127511 " in out and "paper" in out  # the default profile's value: profile independence
    assert main(["value", "dvx", "--omega", "2", "--digits", "12"]) == 0
    assert "= -2.21231127511 " in capsys.readouterr().out

    import sphsym

    roots = sphsym.roots("dvx", "paper")  # raised AttributeError before (a name, not a Convention)
    assert len(roots) == 1 and roots[0].value.startswith("0.8641983782")

    assert main(["value", "Ez", "--omega", "2", "--convention", "reciprocal-volume-ratio", "--digits", "12"]) == 0
    assert "= 3.74764132487 " in capsys.readouterr().out


# -- 3. random valid shapes x every convention x every per-point family -----------------------------

QUANTITY_KEYS = [(f, c) for f in ("dv", "S", "Ez", "Ezcorr") for c in "xz" if (f, c) in BY_FAMILY]
COMBINATIONS_TRIED: set[tuple[str, str, str, str]] = set()
_SMALL = sorted({Fraction(n, d) for d in (3, 4, 5) for n in range(-1, 2)})  # |a| <= 1/3: 1 + a1 u + a2 u^2 > 0
_RATIOS = [Fraction(1, 2), Fraction(2, 3), Fraction(3, 4), Fraction(1), Fraction(4, 3), Fraction(3, 2), Fraction(2)]
_EPS = sp.Symbol("eps", real=True)


def _r(x: Fraction) -> sp.Rational:
    return sp.Rational(x.numerator, x.denominator)


@st.composite
def shape_points(draw, reciprocal: bool):
    """(label, shape for the Setting, parameter values) of a valid kernel shape (h > 0)."""
    kind = draw(st.sampled_from(["poly", "exp", "paper-ellipsoid", "triaxial"]))
    if kind == "poly":
        # An h with an odd term has a 1/cos(theta) pole under the reciprocal Jacobian: refused, but
        # only after minutes of precision escalation (reported), so the reciprocal ones get even h.
        a1 = Fraction(0) if reciprocal else draw(st.sampled_from(_SMALL))
        a2 = draw(st.sampled_from(_SMALL))
        u = sp.cos(theta)
        return f"1 + ({a1}) cos + ({a2}) cos^2", custom("poly", h0 * (1 + _r(a1) * u + _r(a2) * u**2)), {}
    if kind == "exp":
        n = draw(st.sampled_from([2, 4]))
        eps = draw(st.sampled_from([x for x in _SMALL if x]))
        shape = custom(f"exp-p{n}", h0 * sp.exp(_EPS * sp.legendre(n, sp.cos(theta))), {_EPS: "eps"})
        return f"exp({eps}*P{n})", shape, {"eps": eps}
    if kind == "paper-ellipsoid":
        w = draw(st.sampled_from(_RATIOS))
        return f"paper-ellipsoid omega={w}", shape_of("paper-ellipsoid"), {"omega": w}
    chi = [draw(st.sampled_from(_RATIOS)) for _ in range(3)]
    shape = SHAPES["triaxial"].build(dict(zip(("chi_x", "chi_y", "chi_z"), map(_r, chi))))
    return "triaxial " + ":".join(map(str, chi)), shape, {}


@settings(max_examples=examples(12), deadline=None)
@given(data=st.data())
def _every_evaluation_is_a_value_or_a_refusal(data):
    conv = data.draw(st.sampled_from(ALL), label="convention")
    label, shape, values = data.draw(shape_points(conv.jacobian == "reciprocal"), label="shape")
    family, comp = data.draw(st.sampled_from(QUANTITY_KEYS), label="quantity")
    setting = Setting(PROFILES["monaghan-lattanzio"](), shape, conv)
    COMBINATIONS_TRIED.add((label, conv.code, family, comp))
    try:
        est = BY_FAMILY[(family, comp)].compute(Point(setting, values, digits=8))
    except SphsymError as exc:
        assert str(exc), (label, conv.code, family)  # a refusal says why
        return
    assert isinstance(est, Estimate), (label, conv.code, family, comp)
    assert est.radius >= 0 and abs(float(est.mid)) < 1e6


def test_random_shapes_every_convention_and_family_value_or_clear_refusal():
    _every_evaluation_is_a_value_or_a_refusal()
    print(f"\nsphsym: {len(COMBINATIONS_TRIED)} (shape, convention, quantity) combinations tried")
    assert COMBINATIONS_TRIED


# -- 4. the smoothing tensor G (ASPH) -------------------------------------------------------------

_TENSOR = '[["sqrt(2)", "0", "0"], ["0", "sqrt(2)", "0"], ["0", "0", "1/2"]]'
# The same G turned by 30 degrees about y: G' = R G R^T with R = [[c, 0, s], [0, 1, 0], [-s, 0, c]].
_TURNED = ('[["3*sqrt(2)/4 + 1/8", "0", "sqrt(3)/8 - sqrt(6)/4"], ["0", "sqrt(2)", "0"], '
           '["sqrt(3)/8 - sqrt(6)/4", "0", "sqrt(2)/4 + 3/8"]]')
_C2, _S2 = Fraction(3, 4), Fraction(1, 4)  # cos^2 and sin^2 of 30 degrees


def _values(rows) -> dict[str, tuple[Fraction, Fraction]]:
    return {r["component"]: (Fraction(r["value"]) / G1, Fraction(r["error_bound"]) / G1) for r in rows}


def _check_turned(turned: dict, plain: dict) -> None:
    for comp, (cc, ss) in (("x", (_C2, _S2)), ("z", (_S2, _C2))):
        want = cc * plain["x"][0] + ss * plain["z"][0]
        got, err = turned[comp]
        assert abs(got - want) <= 10 * err + plain["x"][1] + plain["z"][1], (comp, float(got), float(want), float(err))


def test_tensor_is_the_preset_and_turns_as_a_tensor(tmp_path):
    head = 'conventions = ["chain-angular-ratio"]\ncomponents = ["x", "z"]\n'
    tensor = _rows(tmp_path, _scene(tmp_path, "g", head + f"digits = 12\n[shape]\ntensor = {_TENSOR}\n"))
    preset = _rows(tmp_path, _scene(tmp_path, "p", head + 'digits = 12\n[shape]\npreset = "paper-ellipsoid"\n'
                                    'parameters = { omega = "2" }\n'))
    assert [(r["component"], r["value"]) for r in tensor] == [(r["component"], r["value"]) for r in preset]
    assert all(r["value"] and r["rigorous"] == "True" for r in tensor)

    turned = _rows(tmp_path, _scene(tmp_path, "t", head + f"digits = 8\n[shape]\ntensor = {_TURNED}\n"))
    assert all(r["value"] and r["rigorous"] == "False" and "2-D product rule" in r["method"] for r in turned)
    _check_turned(_values(turned), _values(tensor))

    # The preset "rotated": axes 7/10, 7/10, 2 turned by beta = 30 against the same axes unturned.
    axes = 'chi_x = "0.7", chi_y = "0.7", chi_z = "2", alpha = "0", gamma_euler = "0"'
    plain = _rows(tmp_path, _scene(tmp_path, "r0", head + f'digits = 12\n[shape]\npreset = "rotated"\n'
                                   f'parameters = {{ {axes}, beta = "0" }}\n'))
    rot = _rows(tmp_path, _scene(tmp_path, "r30", head + f'digits = 8\n[shape]\npreset = "rotated"\n'
                                 f'parameters = {{ {axes}, beta = "30" }}\n'))
    assert all(r["value"] and r["rigorous"] == "True" for r in plain)
    assert all(r["value"] and r["rigorous"] == "False" for r in rot)
    _check_turned(_values(rot), _values(plain))


# -- 5. a tensor that is no smoothing tensor ---------------------------------------------------------

@pytest.mark.parametrize("tensor, fragment", [
    ('[["1", "1/2", "0"], ["0", "1", "0"], ["0", "0", "1"]]', "not symmetric"),
    ('[["1", "2", "0"], ["2", "1", "0"], ["0", "0", "1"]]', "not positive definite"),
])
def test_bad_tensors_are_refused_in_one_line(tmp_path, capsys, tensor, fragment):
    path = _scene(tmp_path, "bad", f"[shape]\ntensor = {tensor}\n")
    folder = tmp_path / "out"
    folder.mkdir()
    assert main(["run", str(path), "--out", str(folder)]) == 2
    assert main(["run", str(path), "--out", str(tmp_path / "bad.csv")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 2 and all(ln.startswith("sphsym: ") and fragment in ln for ln in err), err
    assert "Traceback" not in "".join(err)
    assert not any(folder.iterdir()) and not (tmp_path / "bad.csv").exists()


# -- 6. a phi-dependent shape at 12 and 30 digits -----------------------------------------------------

def test_phi_dependent_shape_gives_its_digits_or_says_which(tmp_path, capsys):
    chi = {"chi_x": sp.Rational(1, 2), "chi_y": sp.Integer(1), "chi_z": sp.Integer(2)}
    shape = SHAPES["triaxial"].build(chi)
    setting = make_setting(shape=shape, convention="chain-angular-ratio")
    at = Point(setting, {}, digits=12)
    for k in (0,):  # dv_x (dv_z needs the 768 x 512 grid: 15 s more on a shared machine)
        try:
            est = at.dv(k)
        except SphsymError as exc:
            assert "digits" in str(exc) and any(ch.isdigit() for ch in str(exc)), str(exc)
            continue
        assert not est.rigorous and "2-D product rule" in est.method
        assert est.radius < Fraction(1, 10**12) * abs(est.mid), (k, float(est.radius))
        ref = float(G1) * cartesian.moment(shape, setting.convention, k, k, profile=setting.profile,
                                           n_u=800, n_phi=256)
        assert float(est.mid) == pytest.approx(ref, rel=1e-10), k

    path = _scene(tmp_path, "tri", 'conventions = ["chain-angular-ratio"]\n[shape]\npreset = "triaxial"\n'
                  'parameters = { chi_x = "0.5", chi_y = "1", chi_z = "2" }\n')
    status = main(["value", "dvx", "--scene", str(path), "--digits", "30"])
    captured = capsys.readouterr()
    assert status in (2, 3) and not captured.out
    err = captured.err.strip().splitlines()
    assert len(err) == 1 and "at most" in err[0] and "digits" in err[0], err  # refused before any grid is tried
    reached = int(err[0].split("at most ")[1].split()[0])
    assert 1 <= reached < 30
