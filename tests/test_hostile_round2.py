"""Issue 19, the items a second audit found late: options where people put them, outputs
named in every message and refused before the work, and a positivity proof for shapes."""

from __future__ import annotations

import os
import tempfile
import time
from pathlib import Path

import pytest
import sympy as sp
from hypothesis import given, settings
from hypothesis import strategies as st

from sphsym.apps.cli import main
from sphsym.evaluation.positivity import MIN_WIDTH, prove_positive
from sphsym.model.symbols import phi, theta

TABLE = ["table", "--points", "3", "--digits", "5"]


def _refusal(capsys, argv: list[str]) -> str:
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err, err
    return err


def test_debug_is_accepted_after_the_command(capsys):
    assert main(["value", "dvx", "--omega", "2", "--digits", "5", "--debug"]) == 0
    assert "-2.2123" in capsys.readouterr().out


def test_a_full_device_is_named(capsys):
    if not Path("/dev/full").exists():
        pytest.skip("no /dev/full here")
    assert "cannot write /dev/full" in _refusal(capsys, [*TABLE, "--out", "/dev/full"])


def test_a_path_through_a_missing_folder_is_refused(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "x.csv").write_text("old")
    err = _refusal(capsys, [*TABLE, "--out", "sub/../x.csv"])
    assert "folder sub does not exist" in err
    assert (tmp_path / "x.csv").read_text() == "old"


@pytest.mark.parametrize("given", [",", "1,,2", " , "])
def test_an_empty_omega_entry_is_refused(capsys, given):
    assert "has an empty entry" in _refusal(capsys, ["table", "--omega", given])


def test_an_over_long_scene_output_is_refused_before_the_work(tmp_path, capsys):
    scene = tmp_path / "s.toml"
    scene.write_text('name = "long"\nconventions = ["paper"]\ncomponents = ["x"]\nquantities = ["dv"]\n'
                     'digits = 5\n[shape]\npreset = "paper-ellipsoid"\nparameters = { omega = ["2", "3"] }\n'
                     f'[outputs]\ntable = "{"a" * 300}.csv"\nfigure = "f.png"\nreport = "r.tex"\n')
    out = tmp_path / "out"
    out.mkdir()
    start = time.perf_counter()
    err = _refusal(capsys, ["run", str(scene), "--out", str(out)])
    assert "too long" in err.lower() and time.perf_counter() - start < 30
    assert sorted(os.listdir(out)) == []  # neither the figure nor the report was written


# --- Positivity: proved, never sampled --------------------------------------------------

REFUSED = ["h0*abs(cos(theta))", "h0*sin(theta)**2", "h0*(cos(theta) - 0.5)**2", "h0*sqrt(cos(theta))",
           "h0*abs(cos(theta)*sin(phi))", "h0/cos(theta)**2", "h0*(1 - cos(theta))"]
ACCEPTED = ["h0*(1 + cos(theta)**2)", "h0*(1.0001 + cos(theta))", "h0*(2 + sin(8*theta)*cos(7*phi))",
            "h0*(0.01 + abs(sin(theta)*sin(phi)))", "h0*exp(cos(theta))"]  # continuous at the poles (issue 29)


def _scene(tmp_path: Path, h: str) -> Path:
    path = tmp_path / "p.toml"
    path.write_text(f'name = "p"\nconventions = ["paper"]\ncomponents = ["x"]\nquantities = ["dv"]\n'
                    f'digits = 5\n[shape]\nh = "{h}"\n')
    return path


@pytest.mark.parametrize("h", REFUSED)
def test_a_shape_that_touches_zero_is_refused(tmp_path, capsys, h):
    err = _refusal(capsys, ["run", str(_scene(tmp_path, h)), "--explain"])
    assert "not proved positive" in err and "near theta" in err


@pytest.mark.parametrize("h", ACCEPTED)
def test_a_positive_shape_is_proved(tmp_path, capsys, h):
    assert main(["run", str(_scene(tmp_path, h)), "--explain"]) == 0


@settings(max_examples=60, deadline=None)
@given(st.lists(st.integers(-4, 4), min_size=1, max_size=4), st.integers(-8, 8), st.integers(0, 3))
def test_proof_and_dense_samples_never_disagree(coefficients, offset, m):
    """A proved shape has no sampled value <= 0; a shape with a negative sample is never proved."""
    import numpy as np

    h = sp.Rational(offset, 4) + sum(c * sp.cos(theta) ** (i + 1) for i, c in enumerate(coefficients)) \
        + sp.Rational(1, 3) * sp.sin(theta) * sp.cos(m * phi)
    result = prove_positive(h)
    f = sp.lambdify((theta, phi), h, "numpy")
    T, P = np.meshgrid(np.linspace(0, np.pi, 721), np.linspace(0, 2 * np.pi, 181))
    sampled = np.min(f(T, P) * np.ones_like(T))
    if result.proved:
        assert sampled > 0, (h, sampled)
    if sampled < -1e-12:
        assert not result.proved and result.where is not None
    assert MIN_WIDTH < 1e-6


# --- Budgets: long work is estimated and refused before it starts -----------------------

LONG = [["roots", "--digits", "5000"],
        ["value", "dvx", "--omega", "2", "--method", "quad-arb", "--digits", "5000", "--budget", "60"],
        ["table", "--points", "1000000", "--digits", "1000", "--out", "-"],
        ["lattice", "--realisations", "10000", "--out", tempfile.gettempdir()]]


@pytest.mark.parametrize("argv", LONG, ids=lambda a: a[0])
def test_long_work_is_refused_with_its_estimate(capsys, argv):
    start = time.perf_counter()
    err = _refusal(capsys, argv)
    assert "estimated at about" in err and "--budget" in err and time.perf_counter() - start < 10


@pytest.mark.parametrize("argv", LONG, ids=lambda a: a[0])
@pytest.mark.parametrize("budget", ["abc", "0", "-5", "inf", "nan", "1e99"])
def test_a_bad_budget_is_refused(capsys, argv, budget):
    assert "--budget" in _refusal(capsys, [*argv, "--budget", budget])


SMALL = {"value": ["value", "dvx", "--omega", "2", "--digits", "5"],
         "roots": ["roots", "--digits", "5"],
         "table": [*TABLE, "--out", "-"],
         "lattice": ["lattice", "--lattice", "sc", "--h-ratios", "2", "--realisations", "2",
                     "--out", tempfile.gettempdir()],
         "run": ["run", str(Path(__file__).parents[1] / "scenes" / "fig2.toml")]}


@pytest.mark.parametrize("command", sorted(SMALL))
def test_every_budgeted_command_holds_a_tiny_budget(capsys, command):
    """Each command with --budget refuses when the budget is below its estimate (the walk
    crosses commands with the option; a command that ignored it would run and exit 0)."""
    assert "beyond --budget" in _refusal(capsys, [*SMALL[command], "--budget", "0.0001"])
