"""sphsym check-kernel: normalisation, int grad W and F^kl with the verdict (issue 18, item 1)."""

from __future__ import annotations

import csv
import io
import math
from fractions import Fraction
from pathlib import Path

import inprocess
import pytest

ROOT = Path(__file__).resolve().parents[1]


def _check(scene: Path, tmp_path: Path, status: int = 1) -> tuple[str, dict]:
    """check-kernel's table and CSV rows; ``status`` 1 when a convention of the scene fails (every
    shipped scene has one), 0 when all work."""
    out = tmp_path / f"{scene.stem}.csv"
    done = inprocess.sphsym("check-kernel", scene, "--out", out)  # in this process: the outputs are the subject
    assert done.returncode == status, done.stderr
    rows = list(csv.DictReader(io.StringIO("".join(ln for ln in out.read_text().splitlines(True)
                                                     if not ln.startswith("#")))))
    return done.stdout, {(r["convention"], r["quantity"], r["component"]): r for r in rows}


def test_a_volume_defect_is_named_as_normalisation_not_gradient(tmp_path):
    """chi = (1, 1, 2) under chain-volume-full: N = 2 and F = -2 I (the divergence theorem), a
    normalisation defect; chain-angular-ratio's defect is the gradient's; consistent works."""
    summary, rows = _check(ROOT / "scenes" / "kernel-triaxial.toml", tmp_path)
    lines = {ln.split()[3]: ln for ln in summary.splitlines()[2:]}
    assert "fails: normalisation " in lines["chain-volume-full"] and "renormalise by 1/N" in lines["chain-volume-full"]
    assert "fails: gradient, first-order consistency" in lines["chain-angular-ratio"]
    assert "works" in lines["consistent"]
    assert Fraction(rows[("chain-volume-full", "normalisation", "")]["value"]) == 2
    for c in ("xx", "yy", "zz"):
        assert Fraction(rows[("chain-volume-full", "first", c)]["value"]) == -2


def test_a_rotated_tensor_has_the_rotation_of_the_diagonal_F(tmp_path):
    """G = diag(sqrt 2, sqrt 2, 1/2) turned 30 degrees about y: F'^xz = -sin cos (F^zz - F^xx) of the
    unrotated kernel (the paper's omega = 2 under chain-angular-ratio) to the 8 printed digits, N = 1,
    int grad W = 0."""
    import sphsym

    fxx = Fraction(sphsym.value("dvx", "2", digits=20, convention="chain-angular-ratio").estimate.mid) * Fraction(3, 2)
    fzz = Fraction(sphsym.value("dvz", "2", digits=20, convention="chain-angular-ratio").estimate.mid) * Fraction(3, 2)
    s, c = 0.5, math.sqrt(3) / 2
    # The shipped scene, asking only for the convention this test reads (a scene computes only
    # what it asks for; check.sh writes the shipped scene's every row).
    text = (ROOT / "scenes" / "kernel-rotated-tensor.toml").read_text()
    shipped = 'conventions = ["chain-angular-ratio", "consistent", "chain-volume-full", "chain-det-full"]'
    assert shipped in text
    scene = tmp_path / "kernel-rotated-tensor.toml"
    scene.write_text(text.replace(shipped, 'conventions = ["chain-angular-ratio"]'))
    _, rows = _check(scene, tmp_path, status=1)
    got = {k[2]: float(r["value"]) for k, r in rows.items() if k[0] == "chain-angular-ratio" and k[1] == "first"}
    assert got["xz"] == pytest.approx(got["zx"], rel=1e-7)
    assert abs(got["xz"]) == pytest.approx(s * c * float(fzz - fxx), rel=1e-7)
    assert got["xx"] == pytest.approx(c * c * float(fxx) + s * s * float(fzz), rel=1e-7)
    assert got["zz"] == pytest.approx(s * s * float(fxx) + c * c * float(fzz), rel=1e-7)
    assert got["yy"] == pytest.approx(float(fxx), rel=1e-7)
    assert float(rows[("chain-angular-ratio", "normalisation", "")]["value"]) == 1
    assert all(abs(float(rows[("chain-angular-ratio", "zeroth", a)]["value"])) < 1e-12 for a in "xyz")


def test_check_kernel_refuses_a_bad_scene_in_one_line(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text('[shape]\ntensor = [["1", "2", "0"], ["2", "1", "0"], ["0", "0", "1"]]\n')
    done = inprocess.sphsym("check-kernel", bad)  # a refusal's status and line are the subject, not the process
    assert done.returncode == 2 and "positive definite" in done.stderr and "Traceback" not in done.stderr
    assert done.stderr.count("\n") == 1, done.stderr
