"""Issue 29 (trust, round 3), the rest: names checked at the scene's door (item 5) and the low
list of item 9 -- a folder or a BOM as the scene, numbers spelled so that float()/int() would
take them, an h0/dx that reaches no neighbour, a shape that is not one function on the sphere,
a tensor minor below the precision used, a relative cache folder, ESC in echoed paths, a user
SystemExit(0), Ctrl-C during a pool, and the report's scene fragments.

Each test failed on the code before this round (or pins what held, where it says so)."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from sphsym.apps.cli import main

ROOT = Path(__file__).resolve().parents[1]
BOM = b"\xef\xbb\xbf"

PAPER_SCENE = ('conventions = ["paper"]\ncomponents = ["x"]\nquantities = ["dv"]\ndigits = 5\n'
               '[shape]\npreset = "paper-ellipsoid"\nparameters = { omega = ["2"] }\n')
CUBIC = '[["1 - 1.5*q^2 + 0.75*q^3", "1"], ["0.25*(2 - q)^3", "2"]]'


def _refused(capsys, argv: list[str], status: int = 2) -> str:
    """``main(argv)`` refuses with one line (no raw control character, no traceback) and ``status``."""
    got = main([str(a) for a in argv])
    err = capsys.readouterr().err
    assert got == status, (got, err)
    assert err.count("\n") == 1 and "Traceback" not in err, err
    assert not any(not c.isprintable() for c in err.rstrip("\n")), repr(err)
    return err


def _write(path: Path, text: str | bytes) -> Path:
    path.write_bytes(text if isinstance(text, bytes) else text.encode())
    return path


# -- item 5: names are checked at load, echoed escaped ---------------------------------------------

@pytest.mark.parametrize("toml, what", [
    (f'name = "s"\n[profile]\nname = "a\\u001b[2J\\nforged"\npieces = {CUBIC}\n', "profile name"),
    ('name = "x,=HYPERLINK(\\"http://example.invalid\\")"\n' + PAPER_SCENE, "name"),
    ('name = "a\\u001b[2J"\n' + PAPER_SCENE, "name"),
    ('name = "@SUM(1)"\n' + PAPER_SCENE, "name"),
    ('name = "s"\nconventions = ["paper"]\ncomponents = ["x"]\ndigits = 5\n[shape]\n'
     'h = "h0*(1 + cos(theta)**2/4)"\nparameters = { "=HYPERLINK(1)" = "1" }\n', "parameter name"),
    ('name = "s"\nconventions = ["paper"]\ncomponents = ["x"]\ndigits = 5\n[shape]\n'
     'h = "h0*(1 + cos(theta)**2/4)"\nparameters = { "a\\nb\\u001b" = "1" }\n', "parameter name"),
], ids=["profile-esc", "scene-formula", "scene-esc", "scene-at", "parameter-formula", "parameter-newline"])
def test_a_name_that_is_not_identifier_like_is_refused_at_load(tmp_path, capsys, toml, what):
    """Before: the profile's ESC reached stderr raw (a screen clear), the scene's and the
    parameters' names reached the CSV's header and # scene: cell."""
    scene = _write(tmp_path / "s.toml", toml)
    err = _refused(capsys, ["run", scene, "--out", tmp_path / "s.csv"])
    assert what in err and "is not accepted" in err and "letters, digits" in err, err
    assert "\u001b" not in err and not (tmp_path / "s.csv").exists()


def test_the_ascii_terminal_gets_the_refused_name_escaped(tmp_path):
    """A non-ASCII name is refused (it would be a file name LaTeX cannot include), and the
    refusal reaches an ASCII terminal escaped, not as an encoder's internal error."""
    scene = _write(tmp_path / "s.toml", 'name = "caf\\u00e9\\u001b"\n' + PAPER_SCENE)
    done = subprocess.run([sys.executable, "-m", "sphsym", "run", str(scene), "--explain"], capture_output=True,
                          text=True, env={**os.environ, "PYTHONIOENCODING": "ascii"}, timeout=120)
    assert done.returncode == 2 and "caf\\xe9\\x1b" in done.stderr and done.stderr.count("\n") == 1, done.stderr


def test_a_particle_scene_name_is_checked_too(tmp_path, capsys):
    scene = _write(tmp_path / "p.toml", 'name = "p\\u001b]0;owned\\u0007"\n[particles]\nlattice = "sc"\n')
    err = _refused(capsys, ["lattice", "--scene", scene, "--out", tmp_path])
    assert "name" in err and "\\x1b" in err and list(tmp_path.iterdir()) == [scene]


@pytest.mark.parametrize("name", ["wendland-c2", "fig_2", "a", "Scene-3_b", "x" * 64])
def test_plain_names_are_kept(name):
    from sphsym.api import scene as scenes
    from sphsym.model import inputs

    assert inputs.name(name, "scene name") == name
    assert scenes.load_data({"name": name, "profile": {"name": name, "pieces": [["1 - q", "1"]]}}, "<dict>",
                            ROOT).profile.name == name


@pytest.mark.parametrize("name", ["x" * 65, "-x", "_x", "a b", "a.b", "a/b", "", "é", 3])
def test_names_outside_the_rule_are_refused(name):
    from sphsym.errors import InputError
    from sphsym.model import inputs

    with pytest.raises(InputError, match="accepted"):
        inputs.name(name, "scene name")


# -- item 9: the scene file itself ---------------------------------------------------------------

def test_run_of_a_directory_says_it_is_one(tmp_path, capsys):
    """Before: "cannot write 3: Is a directory" (the descriptor's number, and not an output)."""
    folder = tmp_path / "scenes"
    folder.mkdir()
    err = _refused(capsys, ["run", folder])
    assert f"scene {folder} is a directory" in err and ".toml" in err and "accepted" in err, err


def test_a_scene_with_a_utf8_bom_is_read(tmp_path, capsys):
    """Before: "is not valid TOML: Invalid statement (at line 1, column 1)"."""
    scene = _write(tmp_path / "bom.toml", BOM + ('name = "bom"\n' + PAPER_SCENE).encode())
    assert main(["run", str(scene), "--explain"]) == 0
    assert "scene bom:" in capsys.readouterr().out
    _write(scene, BOM + BOM + b'name = "bom"\n')  # one mark is the encoding's; a second is text
    assert "not valid TOML" in _refused(capsys, ["run", scene, "--explain"])


# -- item 9: numbers that float() and int() would take --------------------------------------------

@pytest.mark.parametrize("budget", ["1_0", "1_000", "inf", "nan", "\u0661\u0660", "0x10", "0", "-5", "1e9"])
def test_a_budget_is_a_plain_positive_decimal(capsys, budget):
    """Before: --budget 1_0 (float() reads 10) ran the command."""
    err = _refused(capsys, ["value", "dvx", "--omega", "2", "--digits", "5", "--budget", budget])
    assert "--budget" in err and "accepted" in err, err


@pytest.mark.parametrize("argv", [
    ["value", "dvx", "--omega", "1_0"], ["value", "dvx", "--omega", "2", "--digits", "1_0"],
    ["value", "dvx", "--omega", "2", "--gamma", "1_5"], ["table", "--points", "1_0"],
    ["table", "--points", "\u00b2"], ["table", "--points", "\u0661\u0662"],
    ["table", "--omega-range", "1", "2", "1_0"], ["conservation", "--seed", "1_0"],
    ["lattice", "--h-ratios", "1_0"], ["lattice", "--sigma", "0_1"], ["lattice", "--noise-h", "2_0"],
    ["lattice", "--realisations", "3_2"], ["lattice", "--omega", "2_0"],
], ids=lambda a: " ".join(a))
def test_every_numeric_option_refuses_underscores_and_other_digits(tmp_path, capsys, argv):
    """Before: table --points ² was an internal error (int("²") after isdigit()), --points ١٢ ran 12 points."""
    out = ["--out", str(tmp_path)] if argv[0] == "lattice" else []
    err = _refused(capsys, [*argv, *out])
    assert "accepted" in err or "give" in err, err
    assert list(tmp_path.iterdir()) == []


# -- item 9: an h0/dx at which the kernel reaches no neighbour ----------------------------------------

@pytest.mark.parametrize("ratios", ["1e-300", "0.2", "0.2,1,2"])
def test_an_h_ratio_that_reaches_no_neighbour_is_refused_before_the_sums(tmp_path, capsys, ratios):
    """Before: --h-ratios 1e-300 gave sum 0, order nan and exit status 0."""
    err = _refused(capsys, ["lattice", "--lattice", "sc", "--convention", "consistent", "--h-ratios", ratios,
                            "--realisations", "2", "--sigma", "0.01", "--out", tmp_path])
    assert "no neighbour" in err and "accepted: h0/dx" in err and "at least 0.25" in err, err
    assert "lattice sums" not in err and list(tmp_path.iterdir()) == []


def test_the_noise_study_h_and_a_scene_h_ratio_are_checked_too(tmp_path, capsys):
    err = _refused(capsys, ["lattice", "--lattice", "sc", "--h-ratios", "2", "--noise-h", "1e-9",
                            "--realisations", "2", "--out", tmp_path])
    assert "no neighbour" in err
    scene = _write(tmp_path / "s.toml", 'name = "s"\n' + PAPER_SCENE.replace('"paper"', '"consistent"')
                   + '[particles]\nlattices = ["fcc"]\nh_ratios = [1e-300, 2]\n')
    err = _refused(capsys, ["run", scene, "--explain"])
    assert "particles.h_ratios" in err and "no neighbour" in err and "fcc" in err, err


def test_a_zero_sigma_is_refused_not_an_internal_error(tmp_path, capsys):
    """Before: --sigma 0 ran both studies, then exit 70 (ZeroDivisionError: the noise ratio 0/0)."""
    assert "sigma" in _refused(capsys, ["lattice", "--sigma", "0", "--out", tmp_path])


# -- item 9: a shape must be one function on the sphere -----------------------------------------------

def _shape_scene(tmp_path: Path, h: str) -> Path:
    return _write(tmp_path / "h.toml", f'name = "h"\nconventions = ["paper"]\ncomponents = ["x"]\ndigits = 5\n'
                                       f'[shape]\nh = "{h}"\n')


@pytest.mark.parametrize("h, where", [
    ("h0*(1 + phi)", "phi = 2 pi"), ("h0*(2 + sin(phi/3))", "phi = 2 pi"),
    ("h0*(2 + cos(phi))", "pole theta = 0"), ("h0*(1 + abs(phi - pi))", "pole theta = 0"),
    ("h0*(2 + cos(theta)*sin(phi))", "pole theta = 0"),
    ("h0*(3 + (1 - cos(theta))*sin(phi))", "pole theta = pi"),
])
def test_a_shape_that_jumps_on_the_sphere_is_refused(tmp_path, capsys, h, where):
    """Before: h0*(1 + phi) was accepted though h(theta, 0) != h(theta, 2 pi)."""
    err = _refused(capsys, ["run", _shape_scene(tmp_path, h), "--explain"])
    assert "not continuous on the sphere" in err and where in err and "accepted" in err, err


@pytest.mark.parametrize("h", ["h0*(2 + sin(theta)*cos(phi))", "h0*(2 + sin(theta)**2*cos(3*phi))",
                               "h0*(1 + 0.3*abs(cos(theta)))", "h0*(2 + sin(theta)*abs(phi - pi))"])
def test_a_shape_that_is_one_function_on_the_sphere_is_kept(tmp_path, capsys, h):
    assert main(["run", str(_shape_scene(tmp_path, h)), "--explain"]) == 0, capsys.readouterr().err


def test_the_seam_check_is_exact_where_sympy_reduces_and_a_proof_where_it_does_not():
    import sympy as sp

    from sphsym.evaluation.positivity import single_valued_problem
    from sphsym.model.symbols import phi, theta

    assert single_valued_problem(2 + sp.sin(theta) * sp.cos(5 * phi)) is None
    assert single_valued_problem(2 + sp.cos(theta)) is None
    tiny = single_valued_problem(2 + sp.Rational(1, 10**20) * phi * sp.sin(theta))  # a jump of 1e-20 h0
    assert tiny is not None and "differ by 1.5e-20 h0" in tiny, tiny  # at theta = pi/13, the first sample off 0


# -- item 9: a tensor minor below the precision used ----------------------------------------------------

def test_a_tensor_minor_below_the_precision_is_said_so(tmp_path, capsys):
    """Before: diag(1, 1, 1e-100) was refused as "its leading 3 x 3 minor is 0" (nsimplify's 0)."""
    def tensor(entry: str) -> Path:
        return _write(tmp_path / "t.toml", 'name = "t"\nconventions = ["paper"]\ncomponents = ["x"]\ndigits = 5\n'
                                           f'[shape]\ntensor = [[1, 0, 0], [0, 1, 0], [0, 0, "{entry}"]]\n')

    err = _refused(capsys, ["run", tensor("1e-100"), "--explain"])
    assert "not positive definite to the precision used" in err and "minor is 0" not in err and "1e-50" in err, err
    err = _refused(capsys, ["run", tensor("0"), "--explain"])
    assert "not positive definite (its leading 3 x 3 minor is 0)" in err, err
    assert main(["run", str(tensor("1e-20")), "--explain"]) == 0  # small, exact, above the precision: kept


# -- item 9: a relative cache folder ---------------------------------------------------------------------

@pytest.mark.parametrize("argv", [["cache", "path"], ["value", "dvx", "--omega", "2", "--digits", "5"]])
def test_a_relative_cache_folder_is_refused_before_the_work(tmp_path, monkeypatch, capsys, argv):
    """Before: SPHSYM_CACHE_DIR=rel made a cache in whatever folder the command ran from."""
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("SPHSYM_CACHE_DIR", "rel\u001b[2J")
    err = _refused(capsys, argv)
    assert "SPHSYM_CACHE_DIR" in err and "relative" in err and "absolute" in err and "\\x1b" in err, err
    assert list(tmp_path.iterdir()) == []


# -- item 9: ESC in an echoed path -------------------------------------------------------------------------

def test_an_unknown_argument_with_an_escape_is_echoed_escaped(capsys):
    """Before: argparse's "unrecognized arguments: " line carried the raw ESC."""
    with pytest.raises(SystemExit) as stop:  # argparse's refusal leaves main() by SystemExit(2)
        main(["value", "dvx", "scene.toml", "\u001b[2J\u001b]0;owned\u0007"])  # one positional too many
    err = capsys.readouterr().err
    assert stop.value.code == 2 and err.count("\n") == 1 and "\u001b" not in err and "\\x1b[2J" in err, repr(err)


def test_the_cache_warning_echoes_its_folder_escaped(tmp_path, monkeypatch, capsys):
    import sphsym

    not_a_folder = _write(tmp_path / "c\u001b[2J", "a file")
    monkeypatch.setenv("SPHSYM_CACHE_DIR", str(not_a_folder))
    sphsym.clear_caches()  # a value this process already holds would never ask the cache (the test's order)
    assert main(["value", "dvx", "--omega", "2", "--digits", "5"]) == 0
    err = capsys.readouterr().err
    assert "is not a directory" in err and "c\\x1b[2J" in err and "\u001b" not in err, err


def test_the_files_written_into_a_folder_are_named_escaped(tmp_path, capsys):
    """Before: "wrote …" carried the folder's ESC raw."""
    out = tmp_path / "o\u001b[2J"
    out.mkdir()
    scene = _write(tmp_path / "one.toml", 'name = "one"\n' + PAPER_SCENE)
    assert main(["run", str(scene), "--out", str(out)]) == 0
    err = capsys.readouterr().err
    assert "wrote" in err and "o\\x1b[2J" in err and "\u001b" not in err, err


def test_a_write_error_echoes_its_path_escaped(tmp_path, monkeypatch, capsys):
    from sphsym.apps import outputs

    def fail(*args, **kwargs):
        raise OSError(28, "No space left on device", str(tmp_path / "x\u001b[2J.csv"))

    monkeypatch.setattr(outputs.Output, "write", lambda self, text: fail())
    err = _refused(capsys, ["table", "--omega", "2", "--digits", "5", "--quantity", "dvx", "--out",
                            tmp_path / "t.csv"])
    assert "cannot write" in err and "x\\x1b[2J.csv" in err, err


# -- item 9: a user SystemExit(0) ----------------------------------------------------------------------------

USER_SCENE = ('name = "k"\n[kernel]\npython = "userk:grad_w"\nw = "userk:w"\nreach = 2\n[particles]\n'
              'lattices = ["sc"]\nh_ratios = [2]\n')


@pytest.mark.parametrize("module, named", [
    ("import numpy as np\ndef grad_w(d, h0):\n    raise SystemExit(0)\ndef w(d, h0):\n    return d[:, 0]\n", "grad_w"),
    ("import numpy as np\ndef grad_w(d, h0):\n    return -d\ndef w(d, h0):\n    raise SystemExit(0)\n", "w"),
    ("raise SystemExit(0)\n", "failed to import"),
], ids=["in-grad_w", "in-w", "at-import"])
def test_a_user_systemexit_0_is_exit_2_naming_the_function(tmp_path, capsys, module, named):
    """The lead believed SystemExit was caught: it is (pinned here), at import and in each function."""
    _write(tmp_path / "userk.py", module)
    scene = _write(tmp_path / "k.toml", USER_SCENE)
    status = main(["check-kernel", str(scene), "--allow-code"])
    err = capsys.readouterr().err
    assert status == 2, err
    last = err.strip().splitlines()[-1]
    assert named in last and "SystemExit" in last and "Traceback" not in err, err


# -- item 9: Ctrl-C while a pool works -----------------------------------------------------------------------

# Forty points of |cos 3 theta| at 40 digits: 11 s of wall time on two workers (20 s CPU,
# measured), so the pool is still busy when SIGINT arrives a second after it started; the test
# checks that it was (a run that ended by itself, or never started its pool, is a failure, not a
# pass).  Before the abs() fix every value failed at once (no acb translation); |cos theta| itself
# now takes 3 s for the forty points, too little to be sure of a busy pool.
_POOLED_A = ", ".join(f'"{(30 + i) / 100:.2f}"' for i in range(40))
POOLED = f"""name = "pooled"
conventions = ["paper", "consistent", "chain-volume-full"]
components = ["x", "z"]
quantities = ["dv"]
digits = 40
[shape]
h = "h0*(1+a*abs(cos(3*theta)))"
parameters = {{ a = [{_POOLED_A}] }}
"""


def _children(pid: int) -> list[int]:
    out = []
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                stat = Path(f"/proc/{entry}/stat").read_text()
            except OSError:
                continue
            fields = stat.rsplit(")", 1)[1].split()
            if int(fields[1]) == pid and fields[0] != "Z":
                out.append(int(entry))
    return out


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="reads the process table from /proc")
@pytest.mark.parametrize("to_group", [True, False], ids=["terminal-ctrl-c", "kill-int-main"])
def test_ctrl_c_during_a_pooled_run_stops_at_once_with_nothing_written(tmp_path, to_group):
    """Ten grid points spread over a process pool (the issue's 26-30 s were queued tasks
    finishing first): SIGINT, to the process group as a terminal sends it or to the main
    process alone, ends the command within a few seconds, exit 130, one line, no worker left."""
    scene = _write(tmp_path / "pooled.toml", POOLED)
    # As a terminal's foreground job has it: SIGINT not ignored.  A process that ignores SIGINT passes
    # that on to its children, and Python then installs no KeyboardInterrupt (seen in a full suite
    # run: the command finished, exit 0, as if never signalled); a handled signal is reset by exec.
    inherited = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        proc = subprocess.Popen([sys.executable, "-m", "sphsym", "run", str(scene), "--out", str(tmp_path / "p.csv")],
                                stderr=subprocess.PIPE, text=True, start_new_session=True,
                                env={**os.environ, "SPHSYM_SCHEDULER": ""})
    finally:
        signal.signal(signal.SIGINT, inherited)
    try:
        began = time.monotonic()
        while len(_children(proc.pid)) < 2 and time.monotonic() - began < 120 and proc.poll() is None:
            time.sleep(0.1)
        workers = _children(proc.pid)
        if len(workers) < 2 and (os.cpu_count() or 1) < 2:
            pytest.skip("the pool did not start (one core)")
        assert len(workers) >= 2, ("the pool did not start", proc.poll(), len(workers))
        time.sleep(1.0)  # the workers are at their first tasks, the rest queued
        assert proc.poll() is None, ("the run ended by itself before the signal: the test's subject, a busy "
                                     "pool, was never there", proc.returncode, proc.stderr.read()[-800:])
        sent = time.monotonic()
        (os.killpg if to_group else os.kill)(proc.pid, signal.SIGINT)
        err = proc.communicate(timeout=60)[1]
        took = time.monotonic() - sent
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 130 and err == "sphsym: interrupted\n", (proc.returncode, err[-800:], inherited)
    assert took < 10, took
    time.sleep(0.5)
    assert not [w for w in workers if w in _children(proc.pid) or Path(f"/proc/{w}").exists()
                and Path(f"/proc/{w}/stat").read_text().rsplit(")", 1)[1].split()[0] != "Z"]
    assert not (tmp_path / "p.csv").exists()


# -- item 9: the report inputs no scene fragment ---------------------------------------------------------------

def test_the_pdf_build_gets_no_scene_tex_fragment(tmp_path, monkeypatch):
    """The report sets each scene from its table (tests/test_hostile_outputs.py::test_no_scene_file_is_input);
    the scenes' .tex fragments are not even copied where pdflatex runs, so a planted
    ``\\input{/etc/hostname}`` in one cannot be reached."""
    from sphsym.apps import document

    (tmp_path / "scenes").mkdir()
    _write(tmp_path / "scenes" / "s.tex", "\\input{/etc/hostname}\n")
    _write(tmp_path / "scenes" / "s.png", b"")
    _write(tmp_path / "report.tex", "\\documentclass{article}\\begin{document}x\\end{document}\n")
    seen = {}

    def pdflatex(argv, cwd, **kwargs):
        seen["scenes"] = sorted(p.name for p in (Path(cwd) / "scenes").iterdir())
        return subprocess.CompletedProcess(argv, 1, stdout="! stopped by the test\n", stderr="")

    monkeypatch.setattr(document.shutil, "which", lambda name: "/usr/bin/pdflatex")
    monkeypatch.setattr(document.subprocess, "run", pdflatex)
    done, message = document.compile_pdf(tmp_path / "report.tex")
    assert not done and "stopped by the test" in message
    assert seen["scenes"] == ["s.png"]
