"""The user's own kernel code (issue 18, item 3): run only with --allow-code, checked like input,
and the shipped example (a cubic spline with an ellipsoidal H in plain numpy) gives the
built-in kernel's numbers."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import inprocess
import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
SCENE = ROOT / "examples" / "user-kernel.toml"


def _cli(*args: str) -> subprocess.CompletedProcess:
    return inprocess.sphsym(*args)  # in this process (tests/inprocess.py): the verdict is the subject


def test_the_example_is_first_order_consistent_to_four_digits_on_fcc():
    done = _cli("check-kernel", str(SCENE), "--allow-code")
    assert done.returncode == 0, done.stderr
    assert "running user code" in done.stderr and "cubic_ellipsoid.py" in done.stderr
    table = [ln.split() for ln in done.stdout.splitlines()[2:] if ln.startswith("fcc")]
    at8 = next(r for r in table if r[1] == "8")
    assert float(at8[-1]) >= 4 and abs(float(at8[2]) - 1) < 1e-5


def test_without_the_flag_the_module_is_not_imported(tmp_path):
    shutil.copy(SCENE, tmp_path / "s.toml")
    (tmp_path / "cubic_ellipsoid.py").write_text(f"open({str(tmp_path / 'ran')!r}, 'w').close()\n"
                                                "def grad_w(d, h0):\n    return d\n\ndef w(d, h0):\n    return d[:, 0]\n")
    done = _cli("check-kernel", str(tmp_path / "s.toml"))
    assert done.returncode == 2 and "--allow-code" in done.stderr and len(done.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "ran").exists()
    done = _cli("run", str(tmp_path / "s.toml"))
    assert done.returncode == 2 and not (tmp_path / "ran").exists()


def test_the_example_gives_the_built_in_kernels_sums():
    """The same sums as sphsym's own chain-volume-full kernel of the paper's ellipsoid at omega = 2."""
    sys.path.insert(0, str(ROOT / "examples"))
    try:
        import cubic_ellipsoid
    finally:
        sys.path.pop(0)
    from sphsym.api.lattices import points
    from sphsym.api.particles import kernel, neighbours

    built_in = kernel("2", "chain-volume-full")
    pts = points("fcc", 4 * built_in.reach + 1)
    d = neighbours(pts, np.zeros(3), 4 * built_in.reach)
    theirs = cubic_ellipsoid.grad_w(d, 4.0)
    for k in (0, 2):
        ours = built_in.grad(d, k, 4.0)
        assert np.allclose(theirs[:, k], ours, rtol=1e-12, atol=1e-15), k


@pytest.mark.parametrize("body, words", [
    ("raise RuntimeError('boom')\n", "failed to import"),
    ("def grad_w(d, h0):\n    return d[:, :2]\n\ndef w(d, h0):\n    return d[:, 0]\n", "accepted: (N, 3)"),
    ("import numpy as np\ndef grad_w(d, h0):\n    return d * np.nan\n\ndef w(d, h0):\n    return d[:, 0]\n", "non-finite"),
    ("def w(d, h0):\n    return d[:, 0]\n", "no function grad_w"),
])
def test_a_broken_user_module_is_one_line(tmp_path, body, words):
    shutil.copy(SCENE, tmp_path / "s.toml")
    (tmp_path / "cubic_ellipsoid.py").write_text(body)
    done = _cli("check-kernel", str(tmp_path / "s.toml"), "--allow-code")
    assert done.returncode == 2 and words in done.stderr and "Traceback" not in done.stderr, done.stderr
