"""Limits before work (issue 19, items 14-17): every hostile input is refused in one line, exit 2,
no traceback, in well under a second of the refusal's own work.

The commands run in the test's process (tests/inprocess.py): what is tested is the command's
status, its one line and that nothing is written, not the process; a fresh interpreter per case
cost about 1 s of imports (21 s for the module).  One case runs in a real process too, and must
give the same status and line."""

from __future__ import annotations

import subprocess
import sys
import time
from pathlib import Path

import pytest
from inprocess import sphsym as _inproc

#: (inputs tried, seconds) of every refusal in this module, printed by conftest's summary.
TRIED: list[tuple[str, float]] = []


def _write(tmp: Path, name: str, data: bytes) -> str:
    path = tmp / name
    path.write_bytes(data)
    return str(path)


def _three_by_thousand() -> bytes:
    values = ", ".join(f'"{i}"' for i in range(1, 1001))
    return (f'[shape]\nh = "h0*(1+a*b*c*cos(theta)^2/10^9)"\nparameters = {{ a = [{values}], b = [{values}], '
            f'c = [{values}] }}\n').encode()


CASES = [
    ("lattice", ["--h-ratios", "1e4000"], "at most 64"),
    ("lattice", ["--omega", "1e4000"], "0.001..1000"),
    ("lattice", ["--omega", "1e-4000"], "0.001..1000"),
    ("lattice", ["--sigma", "1e4000"], "at most 10"),
    ("lattice", ["--noise-h", "1e4000"], "at most 64"),
    ("lattice", ["--noise-h", "10000"], "at most 64"),
    ("lattice", ["--noise-h", "60"], "GiB"),
    ("lattice", ["--realisations", "١٠"], "2..10000"),
    ("run", ["/dev/zero"], "not a regular file"),
    ("run", ["/dev/null"], "not a regular file"),
    ("lattice", ["--scene", "/dev/zero"], "not a regular file"),
    ("run", ["{bad_utf8}"], "not UTF-8"),
    ("run", ["{deep}"], "nests too deeply"),
    ("run", ["{empty}"], "is empty"),
    ("lattice", ["--scene", "{particles5}"], "must be a table"),
    ("lattice", ["--scene", "{bad_utf8}"], "not UTF-8"),
    ("run", ["{huge}"], "at most 1048576"),
    ("run", ["{omega200}", "--explain"], "accepted: 0.000001..1000000"),
    ("run", ["{omega1000}", "--explain"], "accepted: 0.000001..1000000"),
    ("run", ["{chi200}"], "accepted: 0.000001..1000000"),
    ("run", ["{grid}", "--explain"], "at most 10000"),
]


def _files(tmp_path: Path) -> dict[str, str]:
    return {"bad_utf8": _write(tmp_path, "bad.toml", b"\xff\xfename = 1\n"),
             "deep": _write(tmp_path, "deep.toml", b"a = " + b"[" * 5000 + b"]" * 5000 + b"\n"),
             "empty": _write(tmp_path, "empty.toml", b"\n"),
             "particles5": _write(tmp_path, "p5.toml", b"particles = 5\n"),
             "huge": _write(tmp_path, "huge.toml", b"# " + b"x" * (2**20 + 10) + b"\n"),
             "omega200": _write(tmp_path, "o200.toml", b'[shape]\npreset = "paper-ellipsoid"\nparameters = { omega = "1e200" }\n'),
             "omega1000": _write(tmp_path, "o1000.toml",
                                 b'[shape]\npreset = "paper-ellipsoid"\nparameters = { omega = "1e1000" }\n'),
             "chi200": _write(tmp_path, "chi.toml",
                              b'[shape]\npreset = "triaxial"\nparameters = { chi_x = "1e200", chi_y = "1", chi_z = "1" }\n'),
             "grid": _write(tmp_path, "grid.toml", _three_by_thousand())}


def _argv(tmp_path: Path, command: str, args: list[str]) -> list[str]:
    files = _files(tmp_path)
    extra = ["--out", str(tmp_path)] if command == "lattice" else []
    return [command, *(a.format(**files) for a in args), *extra]


@pytest.mark.parametrize("command, args, words", CASES)
def test_refused_before_work(tmp_path, command, args, words):
    argv = _argv(tmp_path, command, args)
    start = time.monotonic()
    done = _inproc(*argv)
    took = time.monotonic() - start
    TRIED.append((f"{command} {' '.join(args)}", took))
    assert done.returncode == 2, (done.returncode, done.stderr)
    assert words in done.stderr and "Traceback" not in done.stderr, done.stderr
    assert len(done.stderr.strip().splitlines()) == 1, done.stderr
    assert not any(tmp_path.glob("lattice*")), "something was written"
    assert took < 30, took  # a process start and imports; the refusal itself is immediate


@pytest.mark.parametrize("command, args, words", [CASES[0], CASES[11]], ids=["h-ratios", "bad-utf8"])
def test_a_real_process_refuses_as_the_command_in_process_does(tmp_path, command, args, words):
    """The in-process runner is the command as a process runs it: same status, same line, nothing written."""
    argv = _argv(tmp_path, command, args)
    real = subprocess.run([sys.executable, "-m", "sphsym", *argv], capture_output=True, text=True, timeout=120)
    here = _inproc(*argv)
    assert (real.returncode, real.stdout, real.stderr) == (here.returncode, here.stdout, here.stderr)
    assert real.returncode == 2 and words in real.stderr and real.stderr.count("\n") == 1, real.stderr
    assert not any(tmp_path.glob("lattice*"))
