"""The command line and the API as an attacker or a careless user meets them (issue 9):
outputs that are links, FIFOs, devices, folders or the same file; inputs that used to
hang or overflow; errors that used to end in a traceback; and random argument lists."""

from __future__ import annotations

import errno
import os
import stat
import time
from fractions import Fraction

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from sphsym import value, values
from sphsym.apps import outputs
from sphsym.apps.cli import main
from sphsym.errors import InputError

TABLE = ["table", "--points", "3", "--digits", "5"]


def _one_line(capsys) -> str:
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err, err
    return err


# --- Outputs -------------------------------------------------------------------------

def test_symlink_is_written_through(tmp_path, capsys):
    real, link = tmp_path / "real.csv", tmp_path / "link.csv"
    real.write_text("old")
    link.symlink_to(real.name)
    assert main([*TABLE, "--out", str(link)]) == 0
    assert link.is_symlink() and real.read_text().startswith("# generator: sphsym")


def test_dangling_symlink_creates_its_target(tmp_path):
    link = tmp_path / "link.csv"
    link.symlink_to("made.csv")
    assert main([*TABLE, "--out", str(link)]) == 0
    assert link.is_symlink() and (tmp_path / "made.csv").read_text().startswith("# generator")


def test_fifo_is_written_in_place(tmp_path):
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    received = []
    import threading

    reader = threading.Thread(target=lambda: received.append(open(fifo).read()))
    reader.start()
    assert main([*TABLE, "--out", str(fifo)]) == 0
    reader.join(10)
    assert stat.S_ISFIFO(os.lstat(fifo).st_mode) and received[0].startswith("# generator")


@pytest.mark.skipif(os.geteuid() != 0, reason="creating a device node needs root (CI runs as root)")
def test_device_node_is_not_replaced(tmp_path):
    null = tmp_path / "null"
    os.mknod(null, stat.S_IFCHR | 0o666, os.makedev(1, 3))  # a /dev/null of our own
    assert main([*TABLE, "--out", str(null)]) == 0
    assert stat.S_ISCHR(os.lstat(null).st_mode)


@pytest.mark.parametrize("args, fragment", [
    (["check", "--out", "{tmp}"], "is a folder"),
    (["check", "--out", "{tmp}/a.json", "--out", "{tmp}/a.json"], "same file"),
    ([*TABLE, "--out", "/proc/x"], "cannot write /proc/x"),
    ([*TABLE, "--out", "{tmp}/missing/x.csv"], "does not exist"),
    (["bench", "--quick"], "needs --out"),
    (["bench", "--out", "{tmp}/nope"], "not an existing folder"),
])
def test_bad_outputs_fail_before_any_work(args, fragment, tmp_path, capsys, monkeypatch):
    import sphsym.ledger.run as ledger

    monkeypatch.setattr(ledger, "run", lambda **kw: pytest.fail("the checks ran before the output was checked"))
    assert main([a.format(tmp=tmp_path) for a in args]) == 2
    assert fragment in _one_line(capsys)


def test_read_only_filesystem_fails_before_the_checks(tmp_path, capsys, monkeypatch):
    import sphsym.ledger.run as ledger

    monkeypatch.setattr(ledger, "run", lambda **kw: pytest.fail("the checks ran before the output was checked"))

    def refuse(*a, **k):
        raise OSError(errno.EROFS, "Read-only file system")

    monkeypatch.setattr(outputs.tempfile, "mkstemp", refuse)
    assert main(["check", "--out", str(tmp_path / "c.json")]) == 2
    assert "Read-only file system" in _one_line(capsys)
    assert not (tmp_path / "c.json").exists()


def test_interrupted_write_leaves_nothing(tmp_path, monkeypatch):
    target = tmp_path / "t.csv"
    target.write_text("kept")
    monkeypatch.setattr(outputs.os, "fsync", lambda fd: (_ for _ in ()).throw(KeyboardInterrupt()))
    assert main([*TABLE, "--out", str(target)]) == 130
    assert target.read_text() == "kept" and sorted(p.name for p in tmp_path.iterdir()) == ["t.csv"]


def test_cache_clear_on_a_read_only_folder_is_one_line(tmp_path, capsys, monkeypatch):

    import os

    from sphsym.symbolic import cache

    monkeypatch.setenv("SPHSYM_CACHE_DIR", str(tmp_path))
    tmp_path.chmod(0o700)
    # An entry clear would remove (its name pattern and format header): clear removes only its own files.
    (tmp_path / f"demo-{'0' * 32}.json").write_bytes(cache.FORMAT + b"{}")

    def refuse(*args, **kwargs):
        raise PermissionError(errno.EACCES, "Permission denied")

    monkeypatch.setattr(os, "unlink", refuse)
    assert main(["cache", "clear"]) == 2
    assert "cannot clear the cache" in _one_line(capsys)


# --- Inputs --------------------------------------------------------------------------

@pytest.mark.parametrize("omega", ["1e99999999", "1e-99999999", "9" * 9000, "1" * 20000, "1/" + "7" * 5000,
                                   "1e4001", "0." + "0" * 4001 + "1"])
def test_long_or_huge_inputs_are_refused_at_once(omega, capsys):
    # The command's modules imported first, by another refusal: the bound is on the input's own cost
    # (no 10**99999999 built), not on this worker's first imports, which took 0.56 s CPU on this machine's
    # slowest phase (a fixed loop timed 0.85 s there against 0.31 s in its quick ones).
    assert main(["value", "dvx", "--omega", "not-a-number"]) == 2
    capsys.readouterr()
    start = time.process_time()
    assert main(["value", "dvx", "--omega", omega]) == 2
    assert time.process_time() - start < 0.5
    assert "omega" in _one_line(capsys)


@pytest.mark.parametrize("omega, expected", [("1e4000", "-2.6667"), ("1e-4000", "3.1416E+6000")])
def test_the_edges_of_the_accepted_range_compute(omega, expected):
    """|exponent| = 4000 is accepted (the README's range); dvx tends to -8/3 and to
    (3 pi (gamma-1)/2) omega^(-3/2) = pi 10^6000 there (independent: the asymptotes of the printed
    Eq. 20; 5 digits, correctly rounded)."""
    assert value("dvx", omega, digits=5).value == expected


def test_non_ascii_digits_are_refused(capsys):
    assert main(["value", "dvx", "--omega", "\u0663"]) == 2  # ARABIC-INDIC DIGIT THREE
    assert "ASCII" in _one_line(capsys)


@pytest.mark.parametrize("omega", [np.float64(0.5), np.float32(0.5), np.int64(2), np.float64(2.0), np.float32(0.1),
                                   np.float64(0.7)])
def test_numpy_scalars_mean_their_exact_value(omega):
    """A numpy float is its binary value (issue 26: the reading of the double path), an int its integer."""
    exact = Fraction(int(omega)) if isinstance(omega, np.integer) else Fraction(*omega.as_integer_ratio())
    assert Fraction(value("dvz", omega, digits=10).omega) == exact


@pytest.mark.parametrize("call", [
    lambda: value(None, "0.5"), lambda: value(123, "0.5"), lambda: value("dvx", None),
    lambda: value("dvx", True), lambda: values("dvz", [True]), lambda: values("dvz", [10**400]),
    lambda: value("dvx", 10**5000), lambda: value("dvx", "1", gamma="1e99999999"),
])
def test_api_types_give_input_errors(call):
    with pytest.raises(InputError):
        call()


def test_not_certified_is_one_line_with_status_3(capsys):
    assert main(["value", "dvx", "--omega", "1e400", "--method", "quad-arb", "--digits", "1"]) == 3
    _one_line(capsys)


# --- Random argument lists -------------------------------------------------------------

_WORDS = st.sampled_from(["value", "roots", "table", "cache", "dvx", "dvz", "Sxx", "Ez", "eq32.position-full",
                          "--omega", "--digits", "--gamma", "--convention", "--method", "--json", "--points",
                          "--omega-min", "--omega-max", "--quantity", "paper", "consistent", "chain-volume-full",
                          "0.5", "2", "1e-300", "1e99999999", "-1", "nan", "7/5", "1/0", "0", "3", "5001",
                          "quad-arb", "closed-mpmath", "path", "--bogus", "", " ", "\u0663", "x" * 50])


@settings(suppress_health_check=[HealthCheck.function_scoped_fixture])  # capsys is read and cleared per example
@given(argv=st.lists(_WORDS, min_size=1, max_size=7))
def test_any_argument_list_exits_cleanly(argv, tmp_path_factory, capsys):
    out = tmp_path_factory.mktemp("out") / "t.csv"
    if argv[0] == "table":
        argv = [*argv, "--out", str(out)]
    if "roots" in argv or "table" in argv:  # keep each example cheap: few digits and rows
        argv = [*argv, "--digits", "3", "--points", "3"] if "table" in argv else [*argv, "--digits", "3"]
    start = time.process_time()
    try:
        status = main(argv)
    except SystemExit as exc:  # argparse: usage errors (2) and --help (0)
        status = exc.code
    assert status in (0, 2, 3), (argv, status)
    assert time.process_time() - start < 20, argv
    err = capsys.readouterr().err
    assert "Traceback" not in err
    if status:
        assert err.count("\n") == 1, (argv, err)
        assert not out.exists(), argv  # nothing half-written
