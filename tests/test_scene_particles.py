"""A scene's [particles]: the scene's own kernel summed over lattices or the user's positions,
in the same tidy table as its continuum rows (one scene format)."""

from __future__ import annotations

import csv
import io
import subprocess
from pathlib import Path

import inprocess
import numpy as np
import pytest

from sphsym.api.lattices import points

SCENE = """
name = "wendland-particles"
profile = "wendland-c2"
conventions = ["consistent", "chain-angular-ratio", "paper"]
components = ["x", "z"]
digits = 12
[shape]
preset = "paper-ellipsoid"
parameters = {{ omega = "2" }}
[particles]
{particles}
"""


def _run(tmp_path: Path, particles: str) -> subprocess.CompletedProcess:
    path = tmp_path / "scene.toml"
    path.write_text(SCENE.format(particles=particles))
    return inprocess.sphsym("run", path)  # in this process (tests/inprocess.py): the rows are the subject


def _rows(text: str) -> list[dict]:
    return list(csv.DictReader(io.StringIO("".join(ln + "\n" for ln in text.splitlines() if not ln.startswith("#")))))


@pytest.fixture(scope="module")
def sums(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("particles")
    np.save(tmp / "sc.npy", points("sc", 33.0))  # covers the support at h0/dx = 8 (2 * 2 * 8 = 32)
    done = _run(tmp, 'lattices = ["sc"]\nh_ratios = [4, 8]\npositions = "sc.npy"')
    assert done.returncode == 0, done.stderr
    return _rows(done.stdout)


def test_particle_rows_converge_to_the_scene_continuum(sums):
    """Wendland C2 (not the built-in cubic spline) on the paper's ellipsoid: each chain-rule
    convention's sum approaches its own certified continuum value as h0/dx grows."""
    lattice = [r for r in sums if r["lattice"] == "sc"]
    assert {r["convention"] for r in lattice} == {"consistent", "chain-angular-ratio"}  # paper: no vector field
    for conv in ("consistent", "chain-angular-ratio"):
        for comp in ("x", "z"):
            sel = {r["h0_dx"]: r for r in lattice if (r["convention"], r["component"]) == (conv, comp)}
            continuum = float(sel["8"]["continuum"])
            errors = [abs(float(sel[h]["value"]) - continuum) for h in ("4", "8")]
            assert errors[1] < errors[0] and errors[1] < 3e-3, (conv, comp, errors)
    continuum_rows = [r for r in sums if r["lattice"] == "" and r["quantity"] == "dv"]
    by = {(r["convention"], r["component"]): r["value"] for r in continuum_rows}
    assert all(r["continuum"] == by[(r["convention"], r["component"])] for r in lattice)


def test_user_positions_give_the_lattice_sums(sums):
    """positions = "sc.npy" holding the same lattice gives the same sums, to the last bit."""
    from_file = [r for r in sums if r["lattice"] == "sc.npy"]
    assert len(from_file) == len([t for t in sums if t["lattice"] == "sc"]) > 0  # an empty loop would assert nothing
    for r in from_file:
        twin = next(t for t in sums if t["lattice"] == "sc" and all(t[k] == r[k] for k in
                                                                      ("convention", "component", "h0_dx")))
        assert r["value"] == twin["value"]


def test_positions_that_do_not_cover_the_support_are_refused(tmp_path):
    np.save(tmp_path / "small.npy", points("sc", 10.0))
    done = _run(tmp_path, 'lattices = []\nh_ratios = [8]\npositions = "small.npy"')
    assert done.returncode == 2 and "covering" in done.stderr and "Traceback" not in done.stderr
    assert len(done.stderr.strip().splitlines()) == 1


@pytest.mark.parametrize("particles, words", [
    ('lattice = ["sc"]', "older particle-scene format"),
    ('sigmas = [0.1]', "sphsym lattice --scene"),
    ('positions = "missing.npy"', "cannot read positions"),
    ('lattices = ["hcp"]', "particles.lattices"),
    ('h_ratios = [0]', "particles.h_ratios"),
])
def test_bad_particle_tables_are_refused_in_one_line(tmp_path, particles, words):
    (tmp_path / "bad.csv").write_text("1,2\n")
    done = _run(tmp_path, particles)
    assert done.returncode == 2 and words in done.stderr and "Traceback" not in done.stderr, done.stderr
    assert len(done.stderr.strip().splitlines()) == 1


def test_a_csv_of_the_wrong_shape_is_refused(tmp_path):
    (tmp_path / "bad.csv").write_text("1,2\n3,4\n")
    done = _run(tmp_path, 'positions = "bad.csv"')
    assert done.returncode == 2 and "N x 3" in done.stderr
