"""Issue 29 (trust, round 3): the second output of a command is named and checked before
the work (item 2), and a budget holds while the work runs (item 4)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest
from inprocess import sphsym as _inproc  # the command in this process: its outputs are the subject

ROOT = Path(__file__).resolve().parents[1]
SCENE = ROOT / "scenes" / "kernel-triaxial.toml"


def _sphsym(*args, cwd=None, timeout=300):
    return subprocess.run([sys.executable, "-m", "sphsym", *map(str, args)], capture_output=True, text=True,
                          cwd=cwd, timeout=timeout, env=dict(os.environ))


def _one_line(done, status=2):
    assert done.returncode == status, (done.returncode, done.stderr)
    assert done.stderr.count("\n") == 1 and "Traceback" not in done.stderr, done.stderr
    return done.stderr


# -- item 2: every file a command writes is named and checked before the work --------------------

COMMANDS = [("conservation", "--lattice", "sc"), ("check-kernel", SCENE)]


@pytest.mark.parametrize("command", COMMANDS, ids=["conservation", "check-kernel"])
def test_an_existing_figure_the_user_did_not_name_is_refused_before_the_work(tmp_path, command):
    (tmp_path / "notes.png").write_bytes(b"the user's own file")
    err = _one_line(_inproc(*command, "--out", tmp_path / "notes.txt"))
    assert "notes.png" in err and "--figure" in err
    assert (tmp_path / "notes.png").read_bytes() == b"the user's own file"
    assert not (tmp_path / "notes.txt").exists()


@pytest.mark.parametrize("command", COMMANDS, ids=["conservation", "check-kernel"])
def test_a_read_only_named_figure_is_refused_before_the_work(tmp_path, command):
    ro = tmp_path / "ro.png"
    ro.write_bytes(b"keep")
    ro.chmod(0o444)
    err = _one_line(_inproc(*command, "--out", tmp_path / "t.csv", "--figure", ro))
    assert "ro.png" in err and "read-only" in err
    assert not (tmp_path / "t.csv").exists() and ro.read_bytes() == b"keep"


@pytest.mark.parametrize("command", COMMANDS, ids=["conservation", "check-kernel"])
def test_a_table_named_like_its_figure_is_refused(tmp_path, command):
    err = _one_line(_inproc(*command, "--out", tmp_path / "t.png"))
    assert "same file" in err
    assert not (tmp_path / "t.png").exists()


@pytest.mark.parametrize("command", COMMANDS, ids=["conservation", "check-kernel"])
def test_a_figure_in_a_missing_folder_or_on_stdout_is_refused(tmp_path, command):
    err = _one_line(_inproc(*command, "--out", tmp_path / "t.csv", "--figure", tmp_path / "no" / "f.png"))
    assert "does not exist" in err
    _one_line(_inproc(*command, "--out", tmp_path / "t.csv", "--figure", "-"))
    assert not (tmp_path / "t.csv").exists()


def test_help_names_the_figure():
    for command in ("conservation", "check-kernel"):
        done = _inproc(command, "--help")
        assert done.returncode == 0 and "--figure" in done.stdout and ".png" in done.stdout


@pytest.fixture(scope="module")
def failing_scene(tmp_path_factory):
    """kernel-triaxial.toml under its failing convention alone (chain-volume-full: N = 2): the
    outputs are the subject, and one convention's verdict costs half of the scene's four."""
    text = SCENE.read_text()
    lines = [ln for ln in text.splitlines() if ln.startswith("conventions = ")]
    assert len(lines) == 1 and "chain-volume-full" in lines[0]
    path = tmp_path_factory.mktemp("scene") / "kernel-triaxial-1.toml"
    path.write_text(text.replace(lines[0], 'conventions = ["chain-volume-full"]'))
    return path


def test_a_device_output_gets_no_figure_and_figure_none_writes_none(tmp_path, failing_scene):
    """--out /dev/null used to fail after all the work ("cannot write /dev/null.png")."""
    # Exit 1: the scene's chain-volume-full fails its verdict (on purpose); the outputs are what is tested.
    done = _inproc("check-kernel", failing_scene, "--out", "/dev/null")
    assert done.returncode == 1, done.stderr
    assert "figure" not in done.stderr
    done = _inproc("check-kernel", failing_scene, "--out", tmp_path / "k.csv", "--figure", "none")
    assert done.returncode == 1, done.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["k.csv"]


def test_the_figure_written_is_named_on_stderr_and_a_named_one_is_replaced(tmp_path, failing_scene):
    (tmp_path / "k.png").write_bytes(b"old figure")
    done = _inproc("check-kernel", failing_scene, "--out", tmp_path / "k.csv", "--figure", tmp_path / "k.png")
    assert done.returncode == 1, done.stderr  # the verdict of the scene's failing convention
    assert f"wrote the figure {tmp_path / 'k.png'}" in done.stderr
    assert (tmp_path / "k.png").read_bytes().startswith(b"\x89PNG")


# -- item 4: the budget holds while the work runs ------------------------------------------------

import time  # noqa: E402

BUDGET_LINE = "budget exceeded after"


def _stopped(done, budget, took):
    assert done.returncode == 4, (done.returncode, done.stderr[-500:])
    assert done.stderr.count("\n") == 1 and BUDGET_LINE in done.stderr and "finished:" in done.stderr, done.stderr
    assert f"--budget {budget}" in done.stderr
    # Stopped within a few seconds of the budget (the process's own start, a second or two, before it).
    assert took < budget + 20, took


# The scene had h0*(1+0.3*abs(cos(theta))); its values now take 4 s (the 165 s were the
# Piecewise that SymPy made of |cos theta|, which no quadrature read).  |cos 8 theta| with a kept
# symbolic is estimated at 4 s as well and takes 12 s of CPU (measured: SymPy factoring the
# u-integrand of degree 16 in u, and the nine pieces cut at the zeros of T_8(u)).
SLOW_SCENE = """name = "slow"
conventions = ["paper", "consistent", "chain-volume-full"]
components = ["x", "z"]
quantities = ["dv"]
digits = 30
[shape]
h = "h0*(2+a*abs(cos(8*theta)))"
parameters = { a = ["0.3"] }
"""


def test_run_of_a_scene_estimated_at_seconds_stops_at_its_budget(tmp_path):
    """A scene estimated at 4 s that takes three times longer (the issue's took 165 s of CPU).
    A real process: the budget's timer stops real work, and the process exits 4."""
    scene = tmp_path / "slow.toml"
    scene.write_text(SLOW_SCENE)
    began = time.monotonic()
    done = _sphsym("run", scene, "--budget", 5, "--out", tmp_path / "slow.csv")
    _stopped(done, 5, time.monotonic() - began)
    assert not (tmp_path / "slow.csv").exists()  # nothing half-written
    assert [p.name for p in tmp_path.iterdir()] == ["slow.toml"]


def test_a_long_mpmath_quadrature_stops_at_its_budget():
    """quad-mpmath-gl is estimated at 0.84 s at 500 digits (5 s at 1000) and takes tens of seconds
    (1000 digits: minutes).  In the test's process (the scene above is the real process whose real
    work a budget stops); 500 digits and a 1 s budget test the same as 1000 and 6 s did, for 1 s of CPU."""
    from sphsym.api import cost

    assert cost.value_seconds(500, "quad-mpmath-gl") < 1  # the estimate lets it start
    began = time.monotonic()
    done = _inproc("value", "dvx", "--omega", "2", "--method", "quad-mpmath-gl", "--digits", 500, "--budget", 1,
                   fresh=True)
    _stopped(done, 1, time.monotonic() - began)
    assert done.stdout == ""


def _slow(*args, **kwargs):
    time.sleep(30)
    raise AssertionError("the budget should have stopped this")


@pytest.mark.parametrize("argv, module, name", [
    (["value", "dvx", "--omega", "2", "--method", "quad-arb"], "sphsym.evaluation.methods", "quad_arb"),
    (["table", "--quantity", "dvx", "--omega", "2,3"], "sphsym.apps.tables", "_rows"),
    (["run", str(ROOT / "scenes" / "fig2.toml")], "sphsym.api.scene", "_point_rows"),
    (["lattice", "--lattice", "sc", "--h-ratios", "2", "--convention", "chain-volume-full", "--realisations", "2",
      "--sigma", "0.01"], "sphsym.api.particles", "_realisation"),
], ids=["value", "table", "run", "lattice"])
def test_every_budgeted_command_stops_at_its_budget_in_process(argv, module, name, monkeypatch, capsys, tmp_path):
    """Each task's work replaced by a 30 s sleep: the command stops after its 1 s budget with exit
    status 4 and one line, and the timer is gone once main() returns."""
    import importlib
    import signal

    from sphsym.api import cost
    from sphsym.apps.cli import main

    monkeypatch.setattr(importlib.import_module(module), name, _slow)
    monkeypatch.setattr(cost, "within", lambda *a, **k: None)  # the estimate is not what is tested here
    monkeypatch.setenv("SPHSYM_SCHEDULER", "")
    out = ["--out", str(tmp_path / "out")] if argv[0] in ("lattice", "run") else []
    (tmp_path / "out").mkdir()
    began = time.monotonic()
    status = main([*argv, "--budget", "1", *out])
    took = time.monotonic() - began
    err = capsys.readouterr().err
    assert status == 4, err
    last = err.splitlines()[-1]  # the lattice study says its stages before
    assert err.count(BUDGET_LINE) == 1 and last.startswith(f"sphsym: {BUDGET_LINE}") and "finished:" in last, err
    assert took < 10, took
    assert signal.getitimer(signal.ITIMER_REAL) == (0.0, 0.0)
    assert not list((tmp_path / "out").iterdir())  # nothing written, nothing half-written


def _swallowing(*args, **kwargs):
    """The budget's exception lost once, as Python loses one raised in an at-fork callback."""
    from sphsym.errors import BudgetExceeded

    try:
        time.sleep(30)
    except BudgetExceeded:
        pass
    time.sleep(30)
    raise AssertionError("the budget should have stopped this")


def test_a_budget_whose_first_raise_is_lost_still_stops_the_command(monkeypatch, capsys):
    """Seen under load: the alarm fired while ``sphsym lattice`` forked its pool, the raise was
    dropped inside logging's at-fork hook and the command ran its 30 s.  The alarm repeats."""
    import signal

    from sphsym.api import cost
    from sphsym.apps.cli import main

    monkeypatch.setattr("sphsym.apps.tables._rows", _swallowing)
    monkeypatch.setattr(cost, "within", lambda *a, **k: None)
    began = time.monotonic()
    status = main(["table", "--quantity", "dvx", "--omega", "2,3", "--budget", "1"])
    took = time.monotonic() - began
    err = capsys.readouterr().err
    assert status == 4 and err.count(BUDGET_LINE) == 1, err
    assert took < 10, took
    assert signal.getitimer(signal.ITIMER_REAL) == (0.0, 0.0)


def test_the_alarm_does_not_raise_inside_a_fork_and_repeats():
    """Inside os.fork's callbacks the alarm only re-arms (a raise there is dropped); outside it raises."""
    import os
    import signal

    from sphsym import deadline
    from sphsym.errors import BudgetExceeded

    deadline.start(60)
    try:
        deadline._forking(True)
        deadline._alarm(signal.SIGALRM, None)  # no exception
        assert 0 < signal.getitimer(signal.ITIMER_REAL)[0] <= deadline.REPEAT_SECONDS
        deadline._forking(False)
        with pytest.raises(BudgetExceeded):
            deadline._alarm(signal.SIGALRM, None)
        pid = os.fork()
        if pid == 0:
            os._exit(0)
        os.waitpid(pid, 0)
        assert deadline._state["forking"] is False  # the hooks set and cleared it around the fork
    finally:
        deadline.stop()
    assert signal.getitimer(signal.ITIMER_REAL) == (0.0, 0.0)


def test_help_and_docs_name_exit_status_4():
    done = _inproc("--help")
    assert "4 the --budget ran out" in done.stdout
    assert "status 4" in (ROOT / "docs" / "trust.md").read_text()


# -- items 6 and 8: a bad scheduler, a forged .npy header, a closed stdout -------------------------

@pytest.mark.parametrize("address", ["garbage", "file:///etc/passwd", "inproc://", "tcp://127.0.0.1:1/../../",
                                     "tcp://127.0.0.1:99999", "tcp://\u001b[2J:80"])
@pytest.mark.parametrize("how", ["env", "option"])
def test_a_malformed_scheduler_is_refused_first_in_one_line(tmp_path, address, how):
    """In the test's process (the refusal's line, status and files are the subject); one case in a
    real process, which must print the same."""
    env = dict(os.environ, SPHSYM_SCHEDULER=address) if how == "env" else dict(os.environ, SPHSYM_SCHEDULER="")
    extra = ["--scheduler", address] if how == "option" else []
    argv = ["run", str(ROOT / "scenes" / "fig2.toml"), "--out", str(tmp_path), *extra]
    began = time.monotonic()
    done = _inproc(*argv, env=env)
    err = _one_line(done)
    assert "not a scheduler address" in err and "tcp://HOST:PORT" in err and "\u001b" not in err
    assert time.monotonic() - began < 30  # parsed before any work (it was 43 s, and a traceback)
    assert not list(tmp_path.iterdir())
    if (address, how) == ("garbage", "env"):
        real = subprocess.run([sys.executable, "-m", "sphsym", *argv], capture_output=True, text=True, env=env,
                              timeout=120)
        assert (real.returncode, real.stdout, real.stderr) == (done.returncode, done.stdout, done.stderr)
        assert not list(tmp_path.iterdir())


def test_an_unreachable_scheduler_is_refused_quickly_without_a_traceback(tmp_path):
    env = dict(os.environ, SPHSYM_SCHEDULER="tcp://127.0.0.1:1")
    done = _inproc("run", ROOT / "scenes" / "fig2.toml", "--out", tmp_path, env=env)
    assert "cannot reach the Dask scheduler" in _one_line(done)
    assert not list(tmp_path.iterdir())


def test_a_npy_header_claiming_a_huge_shape_is_refused_before_allocating(tmp_path):
    from numpy.lib import format as npy

    from sphsym.api.particles import read_positions
    from sphsym.errors import InputError

    path = tmp_path / "huge.npy"
    with open(path, "wb") as fh:
        npy.write_array_header_1_0(fh, {"descr": "<f8", "fortran_order": False, "shape": (2**40, 3)})
        fh.write(b"\0" * 48)
    with pytest.raises(InputError, match="header claims shape"):
        read_positions(str(path))


def test_a_closed_stdout_is_exit_2_before_the_work():
    """A real process: file descriptor 1 closed before the interpreter starts."""
    done = subprocess.run([sys.executable, "-m", "sphsym", "table", "--omega", "2"], capture_output=False,
                          stdout=None, stderr=subprocess.PIPE, text=True, timeout=120, close_fds=True,
                          preexec_fn=lambda: os.close(1))
    assert done.returncode == 2, done.stderr
    assert "cannot write stdout" in done.stderr and done.stderr.count("\n") == 1


# -- item 7: a requested value that is missing is exit status 3 ------------------------------------

def test_a_scene_row_without_its_value_is_exit_3_with_the_rows_written(tmp_path, monkeypatch, capsys):
    from sphsym.apps.cli import main
    from sphsym.errors import NotCertified
    from sphsym.evaluation import estimate

    def refuse(*args, **kwargs):
        raise NotCertified("closed form at omega = 2: only certified to +/- 0.1 (forced by the test)")

    scene = tmp_path / "one.toml"
    scene.write_text('name = "one"\nconventions = ["paper"]\ncomponents = ["x"]\nquantities = ["dv"]\n'
                     'digits = 10\n[shape]\npreset = "paper-ellipsoid"\nparameters = { omega = ["2"] }\n')
    out = tmp_path / "one.csv"
    assert main(["run", str(scene), "--out", str(out)]) == 0
    capsys.readouterr()
    monkeypatch.setattr(estimate, "render", refuse)
    assert main(["run", str(scene), "--out", str(out)]) == 3
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "1 requested value missing" in err and "dvx under" in err, err
    assert out.exists()


# -- item 5: names from a file are inert in CSV cells and on stderr --------------------------------

def _formula_cells(text):
    import csv
    import io

    return [c for row in csv.reader(io.StringIO(text)) for c in row if c.lstrip()[:1] in ("=", "@", "+", "-")
            and not c.lstrip()[1:2].isdigit() and c.strip() not in ("-", "+")]


def test_a_scene_name_cannot_plant_a_formula_cell(tmp_path):
    scene = tmp_path / "x.toml"
    scene.write_text('name = "x,=HYPERLINK(\\"http://example.invalid\\")"\nconventions = ["paper"]\n'
                     'components = ["x"]\nquantities = ["dv"]\ndigits = 10\n[shape]\npreset = "paper-ellipsoid"\n'
                     'parameters = { omega = ["2"] }\n')
    done = _inproc("run", scene, "--out", tmp_path / "x.csv")
    assert done.returncode in (0, 2), done.stderr
    if done.returncode == 0:
        text = (tmp_path / "x.csv").read_text()
        assert "HYPERLINK" in text and not _formula_cells(text), text[:800]


def test_cells_with_formulas_and_control_characters_are_neutralised():
    from sphsym.apps.tables import commented_csv

    text = commented_csv({"scene": 'x,=HYPERLINK("a")', "command": "sphsym table --omega 0.5,2"},
                         ["omega", "=HYPERLINK(1)", "a\nb\u001b"], [["-2.5", "+1e-3", "-x"], [1, "-", "@SUM"]])
    assert not _formula_cells(text) and "\u001b" not in text and "a\\nb\\x1b" in text
    assert "--omega 0.5,2" in text and "-2.5,+1e-3" in text


def test_an_escape_in_an_echoed_name_reaches_stderr_escaped(tmp_path):
    done = _inproc("run", tmp_path / "bad\u001b[2J.toml")
    err = _one_line(done)
    assert "\u001b" not in err and "\\x1b" in err
