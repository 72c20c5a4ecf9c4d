"""SPH sums over particle lattices: symmetry, agreement with an independent brute-force
sum, convergence to the arb-certified continuum value, and one-line errors."""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial import cKDTree

from sphsym.api.scene_file import lattice_options
from sphsym.apps import particles
from sphsym.apps.cli import main
from sphsym.apps.lattices import points

ROOT = Path(__file__).resolve().parents[1]


def _sum(d, ker, k, l, h):
    return float(np.sum(d[:, l] * ker.grad(d, k, h)))


@pytest.mark.parametrize("lattice", ["sc", "bcc", "fcc"])
def test_odd_components_vanish_and_x_equals_y(lattice):
    ker = particles.kernel("2", "consistent")
    pts = points(lattice, 3 * ker.reach + 1)
    d = particles.neighbours(pts, np.zeros(3), 3 * ker.reach)
    scale = abs(_sum(d, ker, 2, 2, 3.0))
    for k, l in ((2, 0), (0, 2), (0, 1), (1, 2)):
        assert abs(_sum(d, ker, k, l, 3.0)) < 1e-12 * scale, (k, l)
    assert abs(_sum(d, ker, 0, 0, 3.0) - _sum(d, ker, 1, 1, 3.0)) < 1e-12 * scale
    assert abs(float(np.sum(ker.grad(d, 2, 3.0)))) < 1e-12 * scale  # sum of grad W: the constant term


def test_tree_sum_equals_brute_force():
    ker = particles.kernel("0.7", "chain-volume-ratio")
    pts = points("fcc", 1.5 * ker.reach + 2)
    centre = np.array([0.13, -0.21, 0.05])
    d = particles.neighbours(pts, centre, 1.5 * ker.reach, tree=cKDTree(pts))
    for axis in ("x", "z"):
        tree = particles.momentum_sum(d, ker, axis, 1.5)
        brute = particles.brute_force_sum(pts, centre, ker, axis, 1.5)
        assert abs(tree - brute) <= 1e-13 * max(1.0, abs(brute))


@pytest.mark.parametrize("conv", [c.code for c in particles.APPLICABLE])
def test_large_h_reaches_the_continuum(conv):
    """At h0/dx = 8 on sc the sum is within 3e-3 of the certified continuum value (the
    angular-full kernel, discontinuous in direction at the origin's neighbourhood, is the slowest)."""
    rows = particles.convergence(lattices=("sc",), conventions=(particles.kernel("2", conv).convention,),
                                 ratios=(2.0, 8.0))
    for r in rows:
        if r["h0_dx"] == 8.0:
            assert r["error"] < 3e-3, r
    assert max(r["error"] for r in rows if r["h0_dx"] == 8.0) < max(r["error"] for r in rows if r["h0_dx"] == 2.0)


def test_reciprocal_conventions_are_not_applicable():
    with pytest.raises(Exception, match="not a vector field"):
        particles.kernel("2", "paper")
    assert len(particles.APPLICABLE) == 6 and len(particles.NOT_APPLICABLE) == 6  # 2 x 3 normalisations x 2 gradients


@pytest.mark.parametrize("args, fragment", [
    (["--h-ratios", "0"], "accepted: numbers > 0"),
    (["--h-ratios", "1,-2"], "accepted: numbers > 0"),
    (["--lattice", "hcp"], "unknown lattice"),
    (["--sigma", "-0.1"], "accepted: numbers > 0"),
    (["--sigma", "0"], "accepted: numbers > 0"),  # no noise to measure: the ratio was 0/0 (issue 29)
    (["--convention", "paper"], "not a vector field"),
    (["--h-ratios", "60"], "GiB"),
    (["--realisations", "1"], "realisations"),
])
def test_bad_options_are_one_line(args, fragment, tmp_path, capsys):
    assert main(["lattice", *args, "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and fragment in err, err
    assert not list(tmp_path.iterdir())  # nothing written


def test_a_small_scene_runs_and_writes_everything(tmp_path):
    scene = tmp_path / "s.toml"
    scene.write_text('[particles]\nlattice = ["sc"]\nconventions = ["consistent"]\nh_ratios = [1, 2]\n'
                     'sigmas = [0.05]\nrealisations = 3\nnoise_h = 1.5\n')
    out = tmp_path / "out"
    out.mkdir()
    assert main(["lattice", "--scene", str(scene), "--out", str(out)]) == 0
    for name in ("lattice-convergence.csv", "lattice-noise.csv", "lattice.json", "lattice-convergence.png",
                 "lattice-noise.png"):
        assert (out / name).stat().st_size > 100, name
    summary = json.loads((out / "lattice.json").read_text())
    assert summary["convergence"][0]["convention"] == "chain-angular-full"


def test_the_scene_is_taken_as_run_takes_it_positional_or_by_flag(tmp_path, capsys, monkeypatch):
    # The realisations in this process, one after the other: the two spellings are the subject, and a
    # pool's workers (each compiling its kernels) cost 6 s of CPU; the test above runs the pool.
    monkeypatch.setattr(os, "cpu_count", lambda: 1)
    scene = tmp_path / "s.toml"
    scene.write_text('[particles]\nlattice = ["sc"]\nconventions = ["consistent"]\nh_ratios = [1, 2]\n'
                     'sigmas = [0.05]\nrealisations = 2\nnoise_h = 1.5\n')
    by_flag, positional = tmp_path / "flag", tmp_path / "positional"
    by_flag.mkdir()
    positional.mkdir()
    assert main(["lattice", "--scene", str(scene), "--out", str(by_flag)]) == 0
    assert main(["lattice", str(scene), "--out", str(positional)]) == 0
    for name in ("lattice-convergence.csv", "lattice-noise.csv"):  # the rows (the header names the command)
        rows = [[ln for ln in (f / name).read_text().splitlines() if not ln.startswith("#")] for f in (by_flag, positional)]
        assert rows[0] == rows[1] and len(rows[0]) > 2, name
    a, b = (json.loads((f / "lattice.json").read_text()) for f in (by_flag, positional))
    assert a["convergence"] == b["convergence"] and a["noise"] == b["noise"]
    capsys.readouterr()
    assert main(["lattice", str(scene), "--scene", str(scene), "--out", str(positional)]) == 2
    assert "give the scene once" in capsys.readouterr().err


def test_shipped_scene_parses():
    given = lattice_options(str(ROOT / "scenes" / "particles.toml"))
    assert given["lattice"] and given["h_ratios"]


def test_readme_states_the_committed_particle_results():
    from sphsym.apps.particles import readme_block

    summary = json.loads((ROOT / "reports" / "lattice.json").read_text())
    readme = (ROOT / "README.md").read_text()
    begin, end = "<!-- lattice:begin -->\n", "\n<!-- lattice:end -->"
    assert readme.split(begin, 1)[1].split(end, 1)[0] == readme_block(summary), \
        "README particle table is stale: replace it with sphsym.apps.particles.readme_block(reports/lattice.json)"


def test_random_offset_also_converges():
    """The particle off the lattice sites (a seeded random offset): the sum still reaches the continuum."""
    conv = particles.kernel("2", "chain-volume-ratio").convention
    rows = particles.convergence(lattices=("fcc",), conventions=(conv,), ratios=(8.0,), offset="random")
    assert all(r["error"] < 1e-3 for r in rows), rows
