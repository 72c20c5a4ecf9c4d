"""Scenes and the untrusted expressions in them: the parser builds only what it knows, a
scene computes only what it asks for, and its results agree with independent methods."""

from __future__ import annotations

import csv
import io
import os
import time
from fractions import Fraction
from pathlib import Path

import pytest
import sympy as sp
from hypothesis import given, settings
from hypothesis import strategies as st
from strategies import examples

from sphsym.api import scene as scenes
from sphsym.apps.cli import main
from sphsym.errors import InputError
from sphsym.model.expressions import parse
from sphsym.model.symbols import h0, phi, theta

ROOT = Path(__file__).resolve().parents[1]
#: The committed scene outputs: the small runs below write their rows byte for byte, and the
#: cross-checks against independent routes read every point of them.
COMMITTED = ROOT / "reports" / "scenes"


def test_the_parser_builds_what_sympy_would_from_the_same_parts():
    eps = sp.Symbol("eps", real=True)
    got = parse("h0*exp(eps*P4(cos(theta)))", parameters={"eps": eps})
    assert got == h0 * sp.exp(eps * sp.legendre(4, sp.cos(theta)))
    assert parse("-2^-1 + 0.1*pi") == sp.Rational(-1, 2) + sp.pi / 10  # decimals exact, ^ binds tighter than -
    assert parse("2**3**2") == 2**9  # right-associative, as in Python


@pytest.mark.parametrize("text, fragment", [
    ('__import__("os").system("true")', "unexpected"),
    ("h0*x", "unknown name 'x'"),
    ("eval(1)", "unknown function 'eval'"),
    ("theta**1000", "exponent beyond"),
    ("1e999999999999", "exponent beyond"),
    ("(" * 80 + "1" + ")" * 80, "nested deeper"),
    ("h0;1", "unexpected ';'"),
    ("cos(", "unexpected end"),
    ("", "empty"),
    ("θ", "ASCII"),
    ("1" * 3000, "at most 2000"),
    ("P9(theta)", "unknown function"),
])
def test_hostile_expressions_are_refused_at_once(text, fragment):
    start = time.process_time()
    with pytest.raises(InputError, match=fragment):
        parse(text)
    assert time.process_time() - start < 0.5


@given(st.text(alphabet="h0thetaphicosinexp+-*/^()., 123456789eE_P", max_size=60))
def test_any_text_parses_or_is_refused_cleanly(text):
    try:
        expr = parse(text)
    except InputError:
        return
    assert isinstance(expr, sp.Basic)
    assert expr.free_symbols <= {h0, theta, phi}  # only the names it knows: nothing else was reachable


def _run(tmp_path, text: str) -> list[dict]:
    path = tmp_path / "s.toml"
    path.write_text(text)
    out = tmp_path / "out.csv"
    assert main(["run", str(path), "--out", str(out)]) == 0
    return list(csv.DictReader(io.StringIO("".join(ln for ln in out.read_text().splitlines(True)
                                                   if not ln.startswith("#")))))


def test_the_p4_shape_refutes_only_if_for_any_profile(tmp_path):
    """Certified by acb.integral: h0 exp(0.2 P4) gives -(gamma-1) under Eq. 11 as printed
    (chain-angular-ratio) with a Wendland C2 profile too, as the ledger's claim.iff found by
    SymPy for the spline; the sphere (eps = 0) agrees with the closed form under every reading."""
    rows = _run(tmp_path, (ROOT / "scenes" / "legendre-p4.toml").read_text())
    by = {(r["eps"], r["convention"], r["component"]): r for r in rows}
    for comp in "xz":
        assert by[("0.2", "chain-angular-ratio", comp)]["momentum"] == "satisfied"
        assert by[("0.2", "consistent", comp)]["momentum"] == "satisfied"
        assert by[("0.2", "paper", comp)]["momentum"] == "violated"
        for conv in ("paper", "chain-angular-ratio", "consistent"):
            assert by[("0", conv, comp)]["value"] == "-0.66666666666666666667"


def test_a_triaxial_scene_agrees_with_the_cartesian_route(tmp_path):
    """The 2-D product rule of a scene against the engine's Cartesian-gradient quadrature
    (no spherical Jacobian at all), for a shape that depends on phi."""
    from sphsym.model.conventions import parse as convention
    from sphsym.model.profile import wendland_c2
    from sphsym.model.shape import triaxial
    from sphsym.symbolic.cartesian import moment

    rows = _run(tmp_path, (ROOT / "scenes" / "wendland-triaxial.toml").read_text())
    shape = triaxial(sp.Rational(1, 2), sp.Integer(1), sp.Integer(2))
    consistent = [r for r in rows if r["convention"] == "consistent"]
    assert consistent, rows  # an empty loop would assert nothing
    for r in consistent:
        k = "xyz".index(r["component"])
        cart = moment(shape, convention("consistent"), k, k, profile=wendland_c2(), n_u=300, n_phi=128)
        assert abs(float(r["value"]) - 2 / 3 * cart) < 1e-6, r


def test_only_the_requested_components_are_computed(tmp_path, monkeypatch):
    calls = []
    from sphsym.symbolic import store

    real = store.derive

    def spy(k, l, *args, **kw):
        calls.append((k, l))
        return real(k, l, *args, **kw)

    monkeypatch.setattr(store, "derive", spy)
    rows = _run(tmp_path, 'conventions = ["consistent"]\ncomponents = ["z"]\ndigits = 8\n'
                          '[shape]\npreset = "paper-ellipsoid"\nparameters = { omega = "2" }\n')
    assert [r["component"] for r in rows] == ["z"] and set(calls) == {(2, 2)}


def test_explain_plans_without_computing(capsys, monkeypatch):
    monkeypatch.setattr(scenes, "compute", lambda scene: pytest.fail("--explain computed"))
    assert main(["run", str(ROOT / "scenes" / "legendre-p4.toml"), "--explain"]) == 0
    out = capsys.readouterr().out
    assert "phi integral: done symbolically" in out and "2 parameter point(s)" in out
    assert main(["run", str(ROOT / "scenes" / "wendland-triaxial.toml"), "--explain"]) == 0
    assert "kept: a 2-D product rule" in capsys.readouterr().out


@pytest.mark.parametrize("text, fragment", [
    ('profile = "nope"', "unknown profile"),
    ('bogus = 1', "unknown keys"),
    ('[shape]\nh = "h0*os.system(1)"', "unexpected"),
    ('[shape]\npreset = "cube"', "unknown shape preset"),
    ('[shape]\npreset = "sphere"\nh = "h0"', "exactly one"),
    ('digits = 1000', "digits"),
    ('components = ["w"]', "components"),
    ('[shape]\nh = "h0*(1+a)"\nparameters = { a = "1e99999999" }', "out of range"),
    ("not toml = = =", "not valid TOML"),
    ('[shape]\npreset = "paper-ellipsoid"\nparameters = { omega = "-2" }', "accepted: numbers > 0"),
    ('[shape]\npreset = "triaxial-ratios"\nparameters = { ratio_y = ["1", "0"], ratio_z = "1" }', "numbers > 0"),
    ('[shape]\nh = "h0*(1 + a*cos(theta))"\nparameters = { a = ["0.5", "2"] }', "h is not proved positive"),
    ('[profile]\npieces = 3', "1..16 pieces"),
])
def test_bad_scenes_are_one_line(text, fragment, tmp_path, capsys):
    _refused(text, fragment, tmp_path, capsys)


def _refused(text: str, fragment: str, tmp_path, capsys) -> None:
    """``sphsym run`` on a scene with ``text`` exits 2 with one line containing ``fragment``."""
    path = tmp_path / "bad.toml"
    path.write_text(text)
    assert main(["run", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and fragment in err, err


def test_a_user_profile_equal_to_eq8_reproduces_the_engine(tmp_path):
    """The M&L spline typed as a user's pieces gives, through a scene, what sphsym.value gives
    for the built-in profile (two paths: scene derivation with a user profile, and value())."""
    from sphsym import value

    rows = _run(tmp_path, 'conventions = ["chain-angular-ratio"]\ncomponents = ["z"]\ndigits = 15\n'
                          '[profile]\nname = "my-cubic"\npieces = [["1 - 1.5*q^2 + 0.75*q^3", "1"], ["0.25*(2 - q)^3", "2"]]\n'
                          '[shape]\npreset = "paper-ellipsoid"\nparameters = { omega = ["0.5", "2"] }\n')
    assert sorted(r["omega"] for r in rows) == ["0.5", "2"]  # one row per omega: no empty loop
    for r in rows:
        assert r["value"] == value("dvz", r["omega"], convention="chain-angular-ratio", digits=15).value


@pytest.mark.parametrize("pieces, fragment", [
    ('[["1 - q", "1"], ["0.5*(2 - q)", "2"]]', "not continuous at q = 1"),
    ('[["1 - q/4", "2"]]', "does not vanish at the edge"),
    ('[["q - 2", "2"]]', "not normalisable"),
    ('[["1 - q", "1"], ["0", "0.5"]]', "must be a number above"),
    ('[["1 - x", "1"]]', "unknown name 'x'"),
    ('[]', "1..16 pieces"),
])
def test_bad_user_profiles_say_what_fails(pieces, fragment, tmp_path, capsys):
    _refused(f'[profile]\nname = "bad"\npieces = {pieces}\n', fragment, tmp_path, capsys)


def test_a_sweep_over_every_core_gives_the_serial_rows():
    scene_text = ('conventions = ["consistent"]\ncomponents = ["z"]\ndigits = 10\n[shape]\npreset = "paper-ellipsoid"\n'
                  'parameters = { omega = ["0.5", "0.6", "0.7", "0.8", "0.9", "1.1", "1.5", "2"] }\n')
    import tempfile

    with tempfile.NamedTemporaryFile("w", suffix=".toml", delete=False) as fh:
        fh.write(scene_text)
    scene = scenes.load(fh.name)
    assert len(scene.grid) >= scenes.PARALLEL_FROM
    assert scenes.compute(scene, workers=2) == scenes.compute(scene, workers=1)


@pytest.mark.parametrize("name", ["fig1", "gamma-7-5", "asph-volume"])
def test_shipped_ellipsoid_scenes_match_the_python_api(name, tmp_path):
    """Each shipped scene on the paper's ellipsoid, against sphsym.value for the same point
    (for the M&L profile; every profile gives the same dv, as eq11.radial shows)."""
    from sphsym import value

    text = (ROOT / "scenes" / f"{name}.toml").read_text()
    scene = scenes.load(str(ROOT / "scenes" / f"{name}.toml"))
    rows = _run(tmp_path, text)
    assert rows, name  # an empty loop would assert nothing
    for r in rows:
        expected = value("dv" + r["component"], r["omega"], convention=r["convention"], digits=scene.digits,
                         gamma=scene.gamma)
        assert abs(Fraction(r["value"]) - Fraction(expected.value)) <= Fraction(r["error_bound"]) + Fraction(
            expected.error_bound), (r, expected)


#: Hostile inputs tried in this session (printed in the terminal summary by conftest.py).
HOSTILE_TRIED: list[str] = []
_FRAGMENTS = ["().__class__", "__import__('os')", "__builtins__", "lambda x: x", "import os", "exec('1')",
              "eval('1')", "f'{1}'", "'%s' % 1", "9**9**9", "2^2^2^2^2^2", "(" * 70, "cos(" * 70, "\u0441os(theta)",
              "h0\u00b7theta", "open('/etc/passwd')", "globals()", "theta.__dict__", "[1]", "{1: 2}", "a if b else c",
              "1e400", "0x10", "1_000", "h0*theta", "sin(phi)", "P4(cos(theta))", "+", "*", ","]


@settings(max_examples=examples(300))  # each is parsed in well under a millisecond
@given(st.lists(st.sampled_from(_FRAGMENTS), min_size=1, max_size=6).map(" ".join))
def test_hostile_expressions_never_run_code_and_end_quickly(text):
    HOSTILE_TRIED.append(text)
    start = time.process_time()
    try:
        expr = parse(text)
    except InputError as exc:
        assert str(exc).startswith(("expression", "expression:")) and exc.__traceback__ is not None
    else:
        assert expr.free_symbols <= {h0, theta, phi}
    assert time.process_time() - start < 0.5, text


def _rows_of(path: Path) -> list[dict]:
    return list(csv.DictReader(ln for ln in path.read_text().splitlines() if not ln.startswith("#")))


#: The shipped scenes on small inputs: the same scene files with fewer parameter values (the full
#: regeneration is scripts/check.sh's job).  Each point is computed on its own, so every row at
#: these points must be the committed row, byte for byte.  fig2 keeps 1.37, next to the pole of
#: |S_zz| E_z; triaxial-sweep keeps (ratio_y, ratio_z) = (2, 1), its Cartesian cross-check.
SMALL = {"fig2": {"omega": ["0.5", "1.37", "2"]},
         "triaxial-sweep": {"ratio_y": ["1", "2"], "ratio_z": ["0.5", "1"]},
         "wendland-c2-analysis": {"omega": ["0.5", "1"]}}


def _small_scene(name: str, folder: Path) -> Path:
    """scenes/NAME.toml with its parameter line replaced by SMALL[name] (every other line kept)."""
    text = (ROOT / "scenes" / f"{name}.toml").read_text()
    lines = [ln for ln in text.splitlines() if ln.startswith("parameters = ")]
    assert len(lines) == 1, name
    small = ", ".join(f'{k} = [{", ".join(repr(v).replace(chr(39), chr(34)) for v in vs)}]'
                      for k, vs in SMALL[name].items())
    path = folder / f"{name}.toml"
    path.write_text(text.replace(lines[0], "parameters = { " + small + " }"))
    assert scenes.load(str(path)).name == name
    return path


@pytest.fixture(scope="module")
def shipped(tmp_path_factory):
    """The three report scenes on their small inputs, run into a fresh folder as scripts/check.sh runs them."""
    out = tmp_path_factory.mktemp("scenes")
    for name in SMALL:
        assert main(["run", str(_small_scene(name, out)), "--out", str(out)]) == 0
    return out


def _split(text: str) -> tuple[list[str], list[str]]:
    """(the comment lines but the command, the other lines) of a scene table."""
    lines = text.splitlines()
    return ([ln for ln in lines if ln.startswith("#") and not ln.startswith("# command:")],
            [ln for ln in lines if not ln.startswith("#")])


def _in_order(part: list[str], whole: list[str]) -> bool:
    it = iter(whole)
    return all(any(ln == w for w in it) for ln in part)


@pytest.mark.parametrize("name", list(SMALL))
def test_committed_scene_outputs_are_current(shipped, name):
    """The small input writes exactly the committed rows at its points (and the rows that take no
    point, Eq. 32's), in the committed order, under the committed metadata and header; its
    report's table rows are the committed report's."""
    committed = ROOT / "reports" / "scenes" / f"scene-{name}"
    fresh_meta, fresh_rows = _split((shipped / f"scene-{name}.csv").read_text())
    meta, rows = _split(committed.with_suffix(".csv").read_text())
    assert fresh_meta == meta and fresh_rows[0] == rows[0], f"reports/scenes/scene-{name}.csv is stale"
    header = rows[0].split(",")
    keys = header[:header.index("convention")]
    assert keys == list(SMALL[name])
    kept = [ln for ln in rows[1:] if all(v == "" or v in SMALL[name][k] for k, v in zip(keys, ln.split(",")))]
    assert len(kept) < len(rows) - 1 and fresh_rows[1:] == kept, f"reports/scenes/scene-{name}.csv is stale"
    table = [ln for ln in (shipped / f"scene-{name}.tex").read_text().splitlines() if ln.endswith(r"\\")]
    assert len(table) > len(kept)
    assert _in_order(table, committed.with_suffix(".tex").read_text().splitlines()), \
        f"reports/scenes/scene-{name}.tex is stale"
    assert (shipped / f"scene-{name}.png").stat().st_size > 10_000


def test_fig2_scene_quadrature_agrees_with_the_closed_form():
    """The scene's E_z and E_z,corr (acb.integral of I_z^2 at each omega) against sphsym.value
    (SymPy's closed form of the same integral, evaluated in arb): two independent routes."""
    from sphsym import value

    rows = _rows_of(COMMITTED / "scene-fig2.csv")  # every point; the small run writes these rows (above)
    points = len({r["omega"] for r in rows})
    # dv_z is drawn too (the pole of |S_zz| E_z is where it changes sign); the grid is refined there.
    assert {r["quantity"] for r in rows} == {"dv", "Ez", "Ezcorr"} and len(rows) == points * 2 * 3 and points >= 17
    for r in rows:
        if r["quantity"] == "dv":
            continue
        expected = value(r["quantity"], r["omega"], convention=r["convention"], digits=12)
        assert abs(Fraction(r["value"]) - Fraction(expected.value)) <= Fraction(r["error_bound"]) + Fraction(
            expected.error_bound), (r, expected)


def test_wendland_scene_agrees_with_the_spline_api_and_the_cartesian_route():
    """Wendland C2 through the whole analysis: dv, S, E_z, E_z,corr equal the M&L values of
    sphsym.value within both bounds (profile independence, measured); each Eq. 32 reading
    that is calculus agrees with its Cartesian quadrature (no spherical algebra)."""
    from sphsym import value

    rows = _rows_of(COMMITTED / "scene-wendland-c2-analysis.csv")
    api = {"S": "S{c}{c}", "dv": "dv{c}", "Ez": "Ez", "Ezcorr": "Ezcorr"}
    checked = 0
    for r in rows:
        if r["quantity"] == "eq32":
            if "Cartesian quadrature" in r["method"]:
                cart = float(r["method"].rsplit(" ", 1)[1])
                assert abs(cart - float(r["value"])) < 1e-3, r
                checked += 1
            continue
        if r["value"] == "":
            continue
        name = api[r["quantity"]].format(c=r["component"])
        expected = value(name, r["omega"], convention=r["convention"], digits=15)
        assert abs(Fraction(r["value"]) - Fraction(expected.value)) <= Fraction(r["error_bound"]) + Fraction(
            expected.error_bound), (r, expected)
    assert checked == 4


def test_triaxial_sweep_is_two_dimensional_where_h_depends_on_phi():
    """Off the axisymmetric line (ratio_y != 1) every value comes from the 2-D rule and is
    labelled an estimate; consistent gives -(gamma-1) within its estimate in every direction;
    the point (ratio_y, ratio_z) = (2, 1) agrees with the Cartesian-gradient quadrature."""
    from sphsym.model.conventions import parse as convention
    from sphsym.model.shape import triaxial
    from sphsym.symbolic.cartesian import moment

    rows = _rows_of(COMMITTED / "scene-triaxial-sweep.csv")
    assert len(rows) == 9 * 2 * 3 * 2
    marked = (COMMITTED / "scene-triaxial-sweep.tex").read_text().count(r"$\sim$")
    assert marked == sum(r["rigorous"] == "False" for r in rows) > 0  # estimates are marked in the report section
    for r in rows:
        two_d = r["ratio_y"] != "1"
        assert (r["rigorous"] == "False") == two_d and ("product rule" in r["method"]) == two_d, r
        if r["quantity"] == "dv" and r["convention"] == "consistent":
            assert r["momentum"] == "satisfied", r
    chi = sp.Rational(1, 2) ** sp.Rational(1, 3)  # ratio_y = 2, ratio_z = 1 at unit volume
    shape = triaxial(chi, 2 * chi, chi)
    for r in rows:
        if (r["ratio_y"], r["ratio_z"], r["quantity"], r["convention"]) == ("2", "1", "dv", "chain-angular-ratio"):
            k = "xyz".index(r["component"])
            cart = moment(shape, convention("chain-angular-ratio"), k, k, n_u=300, n_phi=128)
            assert abs(float(r["value"]) - 2 / 3 * cart) < 1e-6 + float(r["error_bound"]), (r, cart)


@pytest.mark.parametrize("outputs, fragment", [
    ('table = "../x.csv"', "not a plain file name"),
    ('table = "/tmp/x.csv"', "not a plain file name"),
    ('figure = "sub/x.png"', "not a plain file name"),
    ('report = ".hidden.tex"', "not a plain file name"),
    ('figure = "x.svg"', "must end in .png or .pdf"),
    ('table = "a.csv"\nreport = "a.csv"', "must end in .tex"),
    ('plot = "x.png"', "[outputs] takes"),
    ('figure = "x.png"', "needs a parameter given as a list"),
])
def test_scene_outputs_never_leave_the_folder(outputs, fragment, tmp_path, capsys):
    path = tmp_path / "bad.toml"
    path.write_text('[shape]\npreset = "paper-ellipsoid"\nparameters = { omega = "2" }\n[outputs]\n' + outputs + "\n")
    out = tmp_path / "out"
    out.mkdir()
    assert main(["run", str(path), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and fragment in err, err
    assert list(out.iterdir()) == [] and not (tmp_path / "x.csv").exists()


def test_a_figure_scene_needs_a_folder(tmp_path, capsys):
    path = tmp_path / "s.toml"
    path.write_text('[shape]\npreset = "paper-ellipsoid"\nparameters = { omega = ["1", "2"] }\n'
                    '[outputs]\nfigure = "f.png"\n')
    assert main(["run", str(path), "--out", str(tmp_path / "t.csv")]) == 2
    assert "give --out FOLDER" in capsys.readouterr().err and not (tmp_path / "t.csv").exists()


def test_unknown_quantities_are_named(tmp_path, capsys):
    from sphsym.api.scene import SCENE_QUANTITIES

    _refused('quantities = ["dv", "noise"]', "quantities must be a list from " + ", ".join(SCENE_QUANTITIES),
             tmp_path, capsys)


def test_profile_dependence_is_measured_and_current(tmp_path, monkeypatch):
    """sphsym profiles: every profile of the registry gives the same dv, S, E_z and E_z,corr,
    and the Eq. 32 coefficient of the paper's reading moves with the profile; the committed
    table is what a fresh run writes.  The fresh run is the small input (every profile and
    reading, one convention at one omega: the full table is scripts/check.sh's job); each of
    its rows is computed on its own, so it must be the committed row, byte for byte."""
    from sphsym.apps import profile_dependence

    monkeypatch.setattr(profile_dependence, "COMPARED_CONVENTIONS", ("paper",))
    monkeypatch.setattr(profile_dependence, "OMEGAS", (Fraction(2),))
    if os.environ.get("PYTEST_XDIST_WORKER"):  # the other core runs the other worker: the rows here, in this
        table = profile_dependence.table       # process (its derivations shared), not in a fresh pool
        monkeypatch.setattr(profile_dependence, "table", lambda workers=1: table(workers=1))
    out = tmp_path / "p.csv"
    assert main(["profiles", "--out", str(out)]) == 0
    committed = (ROOT / "reports" / "profile-dependence.csv").read_text()

    def parts(text):
        lines = text.splitlines()
        meta = [ln for ln in lines if ln.startswith("#") and not ln.startswith(("# command:", "# summary:"))]
        return meta, [ln for ln in lines if not ln.startswith("#")]

    fresh_meta, fresh = parts(out.read_text())
    meta, rows = parts(committed)
    kept = [rows[0]] + [ln for ln in rows[1:] if ln.startswith("eq32,") or ",paper,2," in ln]
    assert fresh_meta == meta and fresh == kept and len(kept) == 1 + 6 + 6, \
        "reports/profile-dependence.csv is stale: run bash scripts/check.sh"
    for verdict in (profile_dependence.summary(_rows_of(out)), profile_dependence.summary(_rows_of(
            ROOT / "reports" / "profile-dependence.csv"))):
        assert {k: verdict[k] for k in ("dv", "S", "Ez", "Ezcorr")} == dict.fromkeys(("dv", "S", "Ez", "Ezcorr"),
                                                                                      "independent")
        assert verdict["eq32.direction-ratio-delta-xhat"] == "depends"
        assert verdict["eq32.position-ratio"] == "independent"
    assert f"# summary: {'; '.join(f'{k} {v}' for k, v in verdict.items())}" in committed


def test_readme_states_the_measured_spread_of_eq32():
    rows = _rows_of(ROOT / "reports" / "profile-dependence.csv")
    paper = next(r for r in rows if r["convention"] == "direction-ratio-delta-xhat")
    text = (ROOT / "README.md").read_text()
    assert f"({float(paper['lowest']):.2f} to {float(paper['highest']):.2f} over the six)" in text


#: Malformed scene files tried in this session (printed in the terminal summary by conftest.py).
SCENES_TRIED: list[str] = []
_KEYS = ["name", "pieces", "profile", "conventions", "components", "quantities", "digits", "gamma", "description", "shape",
         "outputs", "bogus", "__class__", "h", "preset", "parameters", "table", "figure", "report"]
_VALUES = st.one_of(
    st.sampled_from(['"paper"', '"wendland-c2"', '"../../etc/passwd"', '"/tmp/x.csv"', '"x.png"', '"h0*theta"',
                     '"__import__(\'os\')"', '"9**9**9"', '"1e99999"', '"0.5"', '["0.5", "2"]', '["x", "q"]',
                     '["Ez", "nope"]', "[]", "{}", "true", "-1", "0", "101", "1e400", "nan", "inf", '"\\u0441os"',
                     '{ omega = "2" }', '{ omega = ["1", "2"] }', '{ preset = "sphere" }', '{ h = "h0" }',
                     '{ table = "a.csv" }', '{ figure = "../a.png" }', '[[1, 2]]', '"' + "(" * 80 + '"',
                     '{ omega = "-2" }', '{ omega = "0" }', '[["1 - q", "1"]]', '[["q", "x"]]', "3"]),
    st.integers(-10**6, 10**6).map(str),
    st.text(alphabet="abc\"'[]{}=,.#\\ \n", max_size=12),
)


@settings(max_examples=examples(150), deadline=None)
@given(st.lists(st.tuples(st.sampled_from(_KEYS), _VALUES), max_size=6),
       st.sampled_from(["", "[shape]\n", "[outputs]\n", "[profile]\n", "[shape]\npreset = \"paper-ellipsoid\"\n"]))
def test_malformed_scene_files_are_refused_in_one_line_or_loaded(pairs, table):
    """Random scene files (valid or broken TOML, wrong keys, types and ranges): ``load`` either
    returns a Scene or raises InputError, never anything else, and quickly; nothing is computed."""
    import tempfile

    text = table + "".join(f"{k} = {v}\n" for k, v in pairs)
    SCENES_TRIED.append(text)
    with tempfile.NamedTemporaryFile("w", suffix=".toml", delete=False) as fh:
        fh.write(text)
    start = time.process_time()
    try:
        scene = scenes.load(fh.name)
    except InputError as exc:
        assert "\n" not in str(exc) and str(exc), text
    else:
        assert isinstance(scene, scenes.Scene)
        for name in scene.outputs.values():  # whatever loaded names only plain files in the output folder
            assert "/" not in name and not name.startswith(".")
    finally:
        Path(fh.name).unlink()
    assert time.process_time() - start < 2.0, text


def test_only_the_requested_quantities_are_computed(tmp_path, monkeypatch):
    """A scene asking for E_z alone derives no dv integral; one asking for dv alone derives no I_z."""
    from sphsym.symbolic import noise, store

    derived, noise_calls = [], []
    real_derive, real_contribution = store.derive, noise.contribution
    monkeypatch.setattr(store, "derive", lambda *a, **k: derived.append(a[:2]) or real_derive(*a, **k))
    monkeypatch.setattr(noise, "contribution", lambda *a, **k: noise_calls.append(1) or real_contribution(*a, **k))
    rows = _run(tmp_path, 'conventions = ["consistent"]\ncomponents = ["x", "z"]\nquantities = ["Ez"]\ndigits = 8\n'
                          '[shape]\npreset = "paper-ellipsoid"\nparameters = { omega = "2" }\n')
    assert [(r["quantity"], r["component"]) for r in rows] == [("Ez", "z")] and derived == [] and noise_calls
    derived.clear()
    noise_calls.clear()
    rows = _run(tmp_path, 'conventions = ["consistent"]\ncomponents = ["x"]\nquantities = ["dv"]\ndigits = 8\n'
                          '[shape]\npreset = "paper-ellipsoid"\nparameters = { omega = "3" }\n')
    assert {r["quantity"] for r in rows} == {"dv"} and set(derived) == {(0, 0)} and not noise_calls
