"""Outputs and inputs an attacker or a careless user hands over (issue "Trust, round 2"):
read-only and private targets, links planted at temporary names, devices as output
targets, user strings that forge CSV lines or LaTeX, numbers spelled with underscores or
non-ASCII digits, and a terminal that cannot show Unicode."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

SPHSYM = [sys.executable, "-m", "sphsym"]


def _sphsym(*args: str, cwd: Path, **env: str) -> subprocess.CompletedProcess:
    return subprocess.run([*SPHSYM, *args], cwd=cwd, capture_output=True, text=True, check=False,
                          env={**os.environ, **env}, timeout=300)


def _one_line_error(done: subprocess.CompletedProcess) -> str:
    assert done.returncode == 2, (done.returncode, done.stderr)
    assert done.stderr.count("\n") == 1 and "Traceback" not in done.stderr, done.stderr
    return done.stderr


SCENE = """name = {name}
description = {description}
gamma = "7/5"
conventions = ["paper"]
components = ["x"]
digits = 5
[shape]
preset = "paper-ellipsoid"
parameters = {{ omega = ["2"] }}
"""


# --- 16: a terminal that cannot encode Unicode ------------------------------------------

def test_ascii_terminal_gets_escapes_not_an_internal_error(tmp_path):
    """PYTHONIOENCODING=ascii: a non-ASCII scene name is echoed escaped, never an internal
    error (70) from the strict encoder.  Since issue 29 a name is ASCII letters, digits, - and
    _ (it becomes a file name LaTeX includes), so it is the refusal that is escaped (exit 2)."""
    scene = tmp_path / "s.toml"
    scene.write_text(SCENE.format(name='"caf\\u00e9"', description='"\\u2026"'), encoding="utf-8")
    done = _sphsym("run", str(scene), "--explain", cwd=tmp_path, PYTHONIOENCODING="ascii")
    assert done.returncode == 2, done.stderr
    assert "caf\\xe9" in done.stderr and done.stderr.count("\n") == 1


def _fig():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(1, 1))
    ax.plot([0, 1], [1, 0])
    return fig


def _umask(mask: int):
    """Context: the process umask set to ``mask`` for the block, then restored."""
    import contextlib

    @contextlib.contextmanager
    def manager():
        old = os.umask(mask)
        try:
            yield
        finally:
            os.umask(old)

    return manager()


TINY_TEX = "\\documentclass{article}\\begin{document}x\\end{document}\n"


# --- 6: existing files keep their mode; read-only ones are refused ------------------------

def test_read_only_file_is_refused_in_one_line_and_kept(tmp_path, capsys):
    """As a shell redirect refuses it; as root access() says yes, so the mode bits decide."""
    from sphsym.apps.cli import main

    target = tmp_path / "ro.csv"
    target.write_text("kept")
    target.chmod(0o444)
    assert main(["table", "--points", "3", "--digits", "5", "--out", str(target)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "read-only" in err and "ro.csv" in err, err
    assert target.read_text() == "kept" and (target.stat().st_mode & 0o777) == 0o444


def test_read_only_file_is_refused_by_every_writer(tmp_path):
    from sphsym.apps import outputs
    from sphsym.apps.figures import _save_one
    from sphsym.errors import InputError

    for name, write in (("a.txt", lambda p: outputs.atomic_write(p, "new")), ("f.png", lambda p: _save_one(_fig(), p))):
        target = tmp_path / name
        target.write_bytes(b"kept")
        target.chmod(0o444)
        with pytest.raises(InputError, match="read-only"):
            write(target)
        assert target.read_bytes() == b"kept"
        assert sorted(p.name for p in tmp_path.iterdir() if p.name.startswith(".")) == []


def test_private_file_stays_private(tmp_path):
    from sphsym.apps import outputs
    from sphsym.apps.figures import _save_one

    for name, write in (("a.txt", lambda p: outputs.atomic_write(p, "new")), ("f.png", lambda p: _save_one(_fig(), p))):
        target = tmp_path / name
        target.write_bytes(b"old")
        target.chmod(0o600)
        with _umask(0o022):
            write(target)
        assert (target.stat().st_mode & 0o777) == 0o600, name
        assert target.read_bytes() != b"old"


# --- 7: new files follow the umask --------------------------------------------------------

@pytest.mark.parametrize("mask, mode", [(0o022, 0o644), (0o027, 0o640)])
def test_new_figures_and_files_follow_the_umask(tmp_path, mask, mode):
    from sphsym.api.scene import Row
    from sphsym.apps import outputs
    from sphsym.apps.figures import _save, scene_figure

    with _umask(mask):
        _save(_fig(), tmp_path, "fig1")  # fig1, fig-wide, fig2a/b and lattice-* are saved by _save
        rows = [Row(point={"omega": w}, convention="paper", component="x", quantity="dv", value=str(w),
                    error_bound="0", method="m", rigorous=True) for w in ("1", "2")]
        scene_figure(rows, "omega", "t", tmp_path / "scene.png")
        outputs.atomic_write(tmp_path / "t.csv", "x")
    for name in ("fig1.pdf", "fig1.png", "scene.png", "t.csv"):
        assert ((tmp_path / name).stat().st_mode & 0o777) == mode, name


# --- 8: planted links at temporary names are not followed -----------------------------------

@pytest.mark.skipif(not __import__("shutil").which("pdflatex"), reason="needs pdflatex")
def test_compile_pdf_does_not_follow_a_link_at_the_old_temporary_name(tmp_path):
    from sphsym.apps import document

    victim = tmp_path / "victim.txt"
    victim.write_text("secret")
    out = tmp_path / "out"
    out.mkdir()
    (out / "report.tex").write_text(TINY_TEX)
    (out / ".report.pdf.tmp").symlink_to(victim)
    done, message = document.compile_pdf(out / "report.tex")
    assert done, message
    assert victim.read_text() == "secret"
    report = out / "report.pdf"
    assert not report.is_symlink() and report.read_bytes().startswith(b"%PDF")
    assert sorted(p.name for p in out.iterdir()) == [".report.pdf.tmp", "report.pdf", "report.tex"]


def test_figures_and_files_use_unpredictable_temporary_names(tmp_path, monkeypatch):
    """Every temporary file is made by mkstemp (O_EXCL) in the destination folder."""
    import tempfile

    from sphsym.apps import outputs
    from sphsym.apps.figures import _save_one

    made = []
    real = tempfile.mkstemp

    def spy(*args, **kwargs):
        fd, name = real(*args, **kwargs)
        made.append(Path(name))
        return fd, name

    monkeypatch.setattr(tempfile, "mkstemp", spy)
    victim = tmp_path / "victim.txt"
    victim.write_text("secret")
    for planted in (".f.png.tmp", ".f.png", ".a.csv.tmp", "f.tmp.png"):
        (tmp_path / planted).symlink_to(victim)
    _save_one(_fig(), tmp_path / "f.png")
    outputs.atomic_write(tmp_path / "a.csv", "x")
    assert victim.read_text() == "secret"
    made = [p for p in made if not p.name.startswith(".sphsym-probe-")]  # the folder's writability probe
    assert [p.parent for p in made] == [tmp_path, tmp_path]
    assert all(p.name.startswith((".f.png.", ".a.csv.")) and p.name.endswith(".tmp") for p in made)
    assert not any(p.exists() for p in made)


# --- 9: a target is never read; links and devices are written through ------------------------

def test_figure_through_a_link_to_a_device_keeps_the_link(tmp_path):
    from sphsym.apps.figures import _save_one

    link = tmp_path / "fig.png"
    link.symlink_to("/dev/null")
    _save_one(_fig(), link)
    assert link.is_symlink() and os.readlink(link) == "/dev/null"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["fig.png"]


def test_figure_through_a_link_writes_its_target(tmp_path):
    from sphsym.apps.figures import _save_one

    (tmp_path / "real.png").write_bytes(b"old")
    link = tmp_path / "fig.png"
    link.symlink_to("real.png")
    _save_one(_fig(), link)
    assert link.is_symlink() and (tmp_path / "real.png").read_bytes().startswith(b"\x89PNG")


_COMPILE = """
import resource, sys
from pathlib import Path
resource.setrlimit(resource.RLIMIT_FSIZE, (20_000_000, 20_000_000))  # /dev/zero copied: killed, not a full disk
from sphsym.apps import document
done, message = document.compile_pdf(Path(sys.argv[1]))
print(done, message)
"""


@pytest.mark.skipif(not __import__("shutil").which("pdflatex"), reason="needs pdflatex")
def test_compile_pdf_never_reads_a_link_to_dev_zero(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    scratch = tmp_path / "scratch"
    scratch.mkdir()
    (out / "report.tex").write_text(TINY_TEX)
    (out / "zero.png").symlink_to("/dev/zero")
    (out / "scenes").mkdir()
    (out / "scenes" / "zero.pdf").symlink_to("/dev/zero")
    done = subprocess.run([sys.executable, "-c", _COMPILE, str(out / "report.tex")], capture_output=True, text=True,
                          check=False, timeout=120, env={**os.environ, "TMPDIR": str(scratch)})
    assert done.returncode == 0 and done.stdout.startswith("True"), (done.returncode, done.stdout, done.stderr[-500:])
    assert (out / "zero.png").is_symlink() and list(scratch.iterdir()) == []


# --- 12: user text cannot forge CSV lines -----------------------------------------------------

@pytest.mark.parametrize("bad", ["a\nb", "a\rb", "tab\there", "esc\x1b[2J", "line\u2028sep", "x" * 201, 3, None])
def test_label_accepts_only_one_printable_line(bad):
    from sphsym.errors import InputError
    from sphsym.model.inputs import label

    with pytest.raises(InputError, match="scene name") as err:
        label(bad, "scene name")
    assert "\n" not in str(err.value) and "accepted" in str(err.value)


def test_label_keeps_plain_text():
    from sphsym.model.inputs import label

    assert label("Fig. 1, gamma = 7/5 (café)", "scene name") == "Fig. 1, gamma = 7/5 (café)"
    assert label("x" * 50, "scene name", max_length=50) == "x" * 50


def test_commented_csv_keeps_every_value_on_its_line():
    from sphsym.apps.tables import commented_csv

    text = commented_csv({"scene": "a\nb,c\r\nx\x1b\u2028y", "k\ney": "v"}, ["omega", "value"], [["2", "1"]])
    lines = text.split("\n")
    assert lines[:2] == ["# scene: a\\nb,c\\r\\nx\\x1b\\u2028y", "# k\\ney: v"] and lines[2] == "omega,value"
    assert len(text.splitlines()) == 4  # splitlines breaks at \u2028 too


def test_scene_name_with_a_newline_forges_no_csv_line(tmp_path, capsys):
    """Refused in one line, or written with no line before the header that a comment="#" reader takes."""
    from sphsym.apps.cli import main

    scene = tmp_path / "s.toml"
    scene.write_text(SCENE.format(name='"a\\nb,c"', description='"d"'))
    out = tmp_path / "out.csv"
    status = main(["run", str(scene), "--out", str(out)])
    err = capsys.readouterr().err
    if status == 2:
        assert err.count("\n") == 1 and "Traceback" not in err, err
        return
    assert status == 0, err
    lines = out.read_text().splitlines()
    header = next(i for i, ln in enumerate(lines) if not ln.startswith("#"))
    assert lines[header].startswith("omega,convention"), lines[:header + 1]
    assert "b,c" in "".join(lines[:header])  # the name is still there, escaped


# --- 13: LaTeX gets no user command ---------------------------------------------------------

def test_tex_escapes_every_special_character():
    from sphsym.apps.document import tex

    out = tex("\\ { } % $ & # _ ^ ~ ^^5c a\n\nb\r\x00\x7f")
    assert "^^" not in out and "\n" not in out and "\r" not in out and "\x00" not in out and "\x7f" not in out
    assert out.startswith(r"\textbackslash{} \{ \} \% \$ \& \# \_ \^{} \~{} \^{}\^{}5c a")
    unescaped = out.replace("\\textbackslash{}", "").replace("\\^{}", "").replace("\\~{}", "")
    for ch in "{}%$&#_":
        unescaped = unescaped.replace("\\" + ch, "")
    assert not set(unescaped) & set("\\{}%$&#_^~"), unescaped


@pytest.mark.parametrize("name", ["a}b.png", "a%b.png", "a b.png", "a{b}.pdf", "../x.png", "x^^5c.png", "é.png",
                                  ".hidden.png", ""])
def test_include_name_refuses_what_latex_would_read_as_markup(name):
    from sphsym.apps.document import include_name
    from sphsym.errors import InputError

    with pytest.raises(InputError, match="accepted"):
        include_name(name)


def test_include_name_keeps_plain_names():
    from sphsym.apps.document import include_name

    assert include_name("fig-2a_v1.0.png") == "fig-2a_v1.0.png"


@pytest.mark.parametrize("table", ["a}b.csv", "a%b.csv"])
def test_scene_table_with_a_markup_name_is_refused(tmp_path, table):
    """A scene table named ``a}b.csv`` (its figure would be ``a}b.png``) is refused in one line
    (before: pdflatex stopped at "Extra }")."""
    from sphsym.apps import document
    from sphsym.errors import InputError

    (tmp_path / "scenes").mkdir()
    (tmp_path / "scenes" / table).write_text("# scene: s\nomega,value\n1,2\n")
    with pytest.raises(InputError, match="cannot be included") as err:
        document._scenes(tmp_path)
    assert "\n" not in str(err.value)


def test_no_scene_file_is_input(tmp_path):
    """The report sets each scene from its table's header and its figure, and inputs no file it did
    not write (issue 29: ``\\input{/etc/hostname}`` reached the PDF through a planted fragment)."""
    from sphsym.apps import document

    (tmp_path / "scenes").mkdir()
    (tmp_path / "scenes" / "s.tex").write_text("\\input{/etc/hostname}\n")
    (tmp_path / "scenes" / "s.csv").write_text("# command: sphsym run s.toml\n# quantity dv: the acceleration\n"
                                               "omega,value\n1,2\n")
    (tmp_path / "scenes" / "s.png").write_bytes(b"")
    text = "\n".join(document._scenes(tmp_path))
    assert "\\input" not in text and "hostname" not in text
    assert "Scene s" in text and r"\includegraphics[width=0.95\textwidth]{scenes/s.png}" in text
    assert "1 row of omega, value" in text and "s.tex" in text  # named in "What is where", not read


# --- 17: numbers in ASCII digits only -------------------------------------------------------

@pytest.mark.parametrize("given", ["1_000", "1_0.0_1", "1e1_0", "1_0/3"])
def test_underscores_in_numbers_are_refused(given):
    from sphsym.errors import InputError
    from sphsym.model.inputs import exact

    with pytest.raises(InputError, match="omega") as err:
        exact(given, "omega")
    assert "accepted" in str(err.value) or "give" in str(err.value)


@pytest.mark.parametrize("given", ["١٠", "1_0", "٥", "１０", "1.0", "+", ""])
def test_digits_in_other_scripts_or_with_underscores_are_refused(given):
    from sphsym.errors import InputError
    from sphsym.model.inputs import digits_value

    with pytest.raises(InputError, match="digits") as err:
        digits_value(given)
    assert "1..5000" in str(err.value)


def test_plain_digits_are_still_read():
    from sphsym.model.inputs import digits_value, exact

    assert digits_value(" 12 ") == 12 and digits_value("+5") == 5 and digits_value(7) == 7
    assert exact("1000", "omega") == 1000 and exact(" 3/4 ", "omega") * 4 == 3


@pytest.mark.parametrize("args, what", [(["--omega", "1_000"], "omega"), (["--omega", "2", "--digits", "١٠"], "digits"),
                                        (["--omega", "2", "--digits", "1_0"], "digits"), (["--omega", "2", "--gamma", "1_5/3"], "gamma")])
def test_cli_refuses_underscored_and_foreign_digits_in_one_line(args, what, capsys):
    from sphsym.apps.cli import main

    assert main(["value", "dvx", *args]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and what in err, err
