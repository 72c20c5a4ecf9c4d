"""The cache as an attacker meets it (issue 9): planted code, swapped and forged entries,
directories and odd files where entries should be, folders that are not private."""

from __future__ import annotations

import hashlib
import os
import pickle
import stat

import pytest
import sympy as sp

import sphsym
from sphsym.symbolic import cache, serial

X = sp.Symbol("x", positive=True)


@pytest.fixture()
def folder(tmp_path, monkeypatch):
    d = tmp_path / "cache"
    monkeypatch.setenv("SPHSYM_CACHE_DIR", str(d))
    cache._warned.clear()
    return d


def _entry(folder, namespace):
    (path,) = folder.glob(f"{namespace}-*{cache.SUFFIX}")
    return path


class _Marker:
    """Unpickling this touches a marker file (what a planted payload would do)."""

    def __init__(self, path):
        self.path = path

    def __reduce__(self):
        return (open, (self.path, "w"))


def test_planted_pickle_is_never_loaded(folder, tmp_path):
    build = lambda: sp.Rational(56, 15) * X
    cache.cached("demo", ("k",), build)
    marker = tmp_path / "pwned"
    payload = pickle.dumps(_Marker(str(marker)))
    stem = cache.key("demo", "k")
    # The old format (checksum + pickle) under every name the old and new code would look for.
    for name in (stem + ".pickle", stem + cache.SUFFIX):
        (folder / name).write_bytes(hashlib.sha256(payload).hexdigest().encode() + payload)
    assert cache.cached("demo", ("k",), build) == build()
    assert not marker.exists()


def test_swapped_entries_are_misses(folder):
    calls = []

    def build(v):
        calls.append(v)
        return v

    cache.cached("demo", ("a",), lambda: build(sp.Integer(1)))
    cache.cached("demo", ("b",), lambda: build(sp.Integer(2)))
    a, b = (folder / (cache.key("demo", n) + cache.SUFFIX) for n in "ab")
    blob_a, blob_b = a.read_bytes(), b.read_bytes()
    a.write_bytes(blob_b)
    b.write_bytes(blob_a)
    assert cache.cached("demo", ("a",), lambda: build(sp.Integer(1))) == 1
    assert cache.cached("demo", ("b",), lambda: build(sp.Integer(2))) == 2
    assert len(calls) == 4  # both rebuilt: each entry carries its own authenticated key


def test_forged_entry_without_the_secret_is_a_miss(folder):
    cache.cached("demo", ("k",), lambda: sp.Integer(1))
    path = _entry(folder, "demo")
    head, mac, payload = path.read_bytes().split(b"\n", 2)
    forged = payload.replace(b'"1"', b'"999"')
    assert forged != payload
    # A valid-looking MAC under a guessed key, and a plain SHA-256 "checksum".
    for mac in (hashlib.sha256(forged).hexdigest().encode(), b"0" * 64):
        path.write_bytes(head + b"\n" + mac + b"\n" + forged)
        assert cache.cached("demo", ("k",), lambda: sp.Integer(1)) == 1


@pytest.mark.parametrize("damage", ["directory", "fifo", "symlink", "empty", "garbage", "unreadable"])
def test_odd_things_where_an_entry_should_be_are_misses(folder, tmp_path, damage):
    cache.cached("demo", ("k",), lambda: sp.Integer(1))
    path = _entry(folder, "demo")
    path.unlink()
    if damage == "directory":
        path.mkdir()
    elif damage == "fifo":
        os.mkfifo(path)
    elif damage == "symlink":
        other = tmp_path / "elsewhere"
        other.write_text("x")
        path.symlink_to(other)
    elif damage == "empty":
        path.write_bytes(b"")
    elif damage == "garbage":
        path.write_bytes(cache.FORMAT + os.urandom(300))
    else:
        path.write_bytes(b"x")
        path.chmod(0)
    assert cache.cached("demo", ("k",), lambda: sp.Integer(7)) == 7  # computed; no traceback, no hang


def test_wrong_record_type_is_a_miss(folder):
    """A genuine entry read by a caller that expects other record types."""
    from sphsym.symbolic.limits import Limit

    cache.cached("demo", ("k",), lambda: Limit("0", sp.Integer(1), None), types=(Limit,))
    assert cache.cached("demo", ("k",), lambda: "rebuilt", types=()) == "rebuilt"


@pytest.mark.parametrize("mode", [0o777, 0o775, 0o757])
def test_folder_writable_by_others_is_not_used(folder, mode, capsys):
    folder.mkdir(mode=0o700)
    folder.chmod(mode)
    calls = []
    cache.cached("demo", ("k",), lambda: calls.append(1))
    cache.cached("demo", ("k",), lambda: calls.append(1))
    assert len(calls) == 2 and not list(folder.iterdir())
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "not private" in err  # said once


def test_new_folder_is_private_and_secret_is_0600(folder):
    cache.cached("demo", ("k",), lambda: 1)
    assert stat.S_IMODE(folder.stat().st_mode) == 0o700
    assert stat.S_IMODE((folder / ".secret").stat().st_mode) == 0o600


def test_unwritable_folder_computes_without_storing(folder, monkeypatch):
    """A read-only or full folder (simulated: root ignores permissions) only costs time."""
    import errno

    cache.cached("demo", ("k",), lambda: 1)

    def refuse(*args, **kwargs):
        raise OSError(errno.EROFS, "Read-only file system")

    monkeypatch.setattr(cache.tempfile, "mkstemp", refuse)
    assert cache.cached("demo", ("other",), lambda: 2) == 2
    assert cache.cached("demo", ("k",), lambda: 3) == 1  # what is stored is still read


def test_serial_round_trips_and_refuses_what_it_does_not_know():
    from sphsym.symbolic.closedform import AtanRatio

    value = {"e": sp.atan(X) / 3 + sp.pi * X**sp.Rational(-3, 2), "t": (1, None, "s"), 7: [True, 2**80],
             "f": AtanRatio(X), "cls": AtanRatio}
    data = serial.encode(value)
    assert serial.decode(data, types=(AtanRatio,)) == value
    with pytest.raises(serial.Undecodable):
        serial.decode(data)  # AtanRatio not named by the reader
    for bad in ({"dataclass": "Check", "fields": {}}, {"sympy": ["Function", "eval", []]},
                {"sympy": ["Symbol", "x", {"positive": "yes"}]}, {"int": "1" * 30000}, {"nope": 1}):
        with pytest.raises(serial.Undecodable):
            serial.decode(bad)
    with pytest.raises(serial.Unencodable):
        serial.encode(object())


# -- the cache is a hint, never an authority (issue: "A forged cache entry is certified") ------

import hmac  # noqa: E402
import json  # noqa: E402
import shutil  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
from pathlib import Path  # noqa: E402

import inprocess  # noqa: E402

WARNING = "disagrees with an independent check"
VALUE_DVX = [sys.executable, "-m", "sphsym", "value", "dvx", "--omega", "2"]
API_DVX = [sys.executable, "-c", "import sphsym; print(sphsym.value('dvx', '2').value)"]


def _run(cmd, folder, timeout=300, real=True, twin=False):
    """``cmd`` with the cache at ``folder``: a real process, or (``real=False``) the same command or
    code in this process with nothing in memory, as a fresh process starts (tests/inprocess.py,
    ``fresh=True``); one case of each kind of forgery below stays a real process, and with ``twin`` it
    is run in this process too on a copy of the folder, which must print the same."""
    env = dict(os.environ, SPHSYM_CACHE_DIR=str(folder))
    if real and twin:  # and the same in this process on a twin of the folder: the emulation must agree
        other = Path(folder).with_name(Path(folder).name + "-twin")
        shutil.rmtree(other, ignore_errors=True)
        shutil.copytree(folder, other)
        done = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=timeout)
        here = _run(cmd, other, real=False)
        assert (here.returncode, here.stdout, here.stderr) == (done.returncode, done.stdout, done.stderr), (here, done)
        return done
    if real:
        return subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=timeout)
    if cmd[1:3] == ["-m", "sphsym"]:
        return inprocess.sphsym(*cmd[3:], env=env, fresh=True)
    assert cmd[1] == "-c", cmd
    return inprocess.python(cmd[2], *cmd[3:], env=env, fresh=True)


@pytest.fixture(scope="module")
def warm(tmp_path_factory):
    """A cache folder holding genuine derive-* and program-* entries for dvx (paper), and
    what the command line and the API print from it: derived once for the module."""
    folder = tmp_path_factory.mktemp("warm") / "cache"
    cli = _run(VALUE_DVX, folder, real=False)  # SymPy path: derives, stores the derivation and the program
    assert cli.returncode == 0, cli.stderr
    api = _run(API_DVX, folder, real=False)
    assert api.returncode == 0, api.stderr
    assert list(folder.glob("program-*")) and list(folder.glob("derive-*"))
    return folder, cli.stdout, api.stdout


@pytest.fixture()
def copy(warm, tmp_path):
    folder = tmp_path / "cache"
    shutil.copytree(warm[0], folder)
    folder.chmod(0o700)
    return folder


def _resign(folder, namespace, old, new):
    """Rewrite every ``namespace`` entry holding ``old`` and sign it again with the folder's
    own secret, as anyone who can write the folder can; returns how many were rewritten."""
    secret = (folder / ".secret").read_bytes()
    n = 0
    for path in folder.glob(f"{namespace}-*{cache.SUFFIX}"):
        head, _, payload = path.read_bytes().split(b"\n", 2)
        if old not in payload:
            continue
        payload = payload.replace(old, new)
        mac = hmac.new(secret, payload, hashlib.sha256).hexdigest().encode()
        path.write_bytes(head + b"\n" + mac + b"\n" + payload)
        n += 1
    return n


# The program's form is -4 + 3 omega^-3 L(omega^-3); its integrand holds 2 - 3 omega^3 ...
FORM_A = (b'"tree":["Add",[["Integer","-4"]', b'"tree":["Add",[["Integer","-5"]')
INTEGRAND = (b'["Integer","2"]', b'["Integer","3"]')


@pytest.mark.parametrize("old, new, real", [(*FORM_A, True), (*INTEGRAND, False)], ids=["form", "integrand"])
def test_a_resigned_forged_program_changes_no_printed_digit(copy, warm, old, new, real):
    assert _resign(copy, "program", old, new) >= 1
    done = _run(VALUE_DVX, copy, real=real, twin=real)
    assert done.returncode == 0, done.stderr
    assert done.stdout == warm[1]
    assert done.stderr.count(WARNING) == 1, done.stderr
    again = _run(VALUE_DVX, copy, real=real, twin=real)  # discarded and stored again: no warning the next time
    assert again.stdout == warm[1] and WARNING not in again.stderr


def test_a_resigned_forged_derivation_changes_no_digit_of_the_api_value(copy, warm):
    assert _resign(copy, "derive", b'"a":{"sympy":["Integer","-4"]}', b'"a":{"sympy":["Integer","-5"]}') >= 1
    for path in copy.glob("program-*"):  # else the first value is the stored program's and the derivation unread
        path.unlink()
    done = _run(API_DVX, copy, real=False)  # a real process reads a forged derivation in test_forged_precision
    assert done.returncode == 0, done.stderr
    assert done.stdout == warm[2]
    assert done.stderr.count(WARNING) == 1, done.stderr


TEN_4000 = b'["Integer","1' + b"0" * 4000 + b'"]'


@pytest.mark.parametrize("namespace, cmd", [("program", VALUE_DVX), ("derive", API_DVX)])
@pytest.mark.parametrize("old, new", [(b'["Integer","-4"]', b'["Integer"]'), (b'["Integer","-3"]', TEN_4000)],
                         ids=["Integer-without-value", "exponent-10^4000"])
def test_malformed_forged_trees_are_a_miss(copy, warm, namespace, cmd, old, new):
    if namespace == "program":  # the program only: the derivation behind it stays genuine
        old = b'"tree":["Add",[' + old if old.endswith(b'"-4"]') else old
    assert _resign(copy, namespace, old, new) >= 1
    real = namespace == "derive" and new is TEN_4000  # one real process; the others in this one, nothing in memory
    done = _run(cmd, copy, real=real, twin=real)
    assert done.returncode == 0, done.stderr  # never 70 (an internal error)
    assert done.stdout == (warm[1] if cmd is VALUE_DVX else warm[2])


def test_the_program_is_checked_once_per_process(warm, monkeypatch):
    """The independent check runs before the first value of a process, not per call."""
    from sphsym.api import fast
    from sphsym.evaluation import program

    monkeypatch.setenv("SPHSYM_CACHE_DIR", str(warm[0]))
    sphsym.clear_caches()  # no program nor checked entry remembered: the process's first value
    calls = []
    real = program.disagreement

    def counting(*args, **kwargs):
        calls.append(1)
        return real(*args, **kwargs)

    monkeypatch.setattr(fast, "disagreement", counting)
    for w in ("2", "0.5", "3"):
        assert fast.value("dvx", w) is not None
    assert len(calls) == 1


def test_forged_check_evidence_is_not_reported(folder, monkeypatch):
    """A re-signed check-* group under the key the ledger used is not read back."""
    from sphsym.api.checks import Check
    from sphsym.ledger import run as ledger

    def genuine():
        return [Check("eq9", "Eq. 9", "paper", {"paper": "x"}, "recomputed evidence", True, True)]

    monkeypatch.setattr(ledger, "check_factories", lambda: [("section2.demo", genuine)])
    forged = [Check("eq9", "Eq. 9", "paper", {"paper": "x"}, "FORGED evidence", True, True)]
    cache.cached("check", ("section2.demo", ledger._inputs_hash()), lambda: forged, types=(Check,))
    checks = ledger.run(progress=False, reuse=True)
    assert [c.evidence for c in checks] == ["recomputed evidence"]


def test_a_fifo_as_the_secret_does_not_hang(folder):
    folder.mkdir(mode=0o700)
    os.mkfifo(folder / ".secret", 0o600)
    code = "from sphsym.symbolic import cache; print(cache.cached('demo', ('k',), lambda: 7))"
    done = _run([sys.executable, "-c", code], folder, timeout=60)
    assert done.returncode == 0 and done.stdout == "7\n"
    assert "secret" in done.stderr and done.stderr.count("\n") == 1


def test_a_full_disk_leaves_no_secret(folder, monkeypatch):
    import errno

    def full(fd):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(cache.os, "fsync", full)
    assert cache.cached("demo", ("k",), lambda: 5) == 5
    assert not (folder / ".secret").exists() and not list(folder.iterdir())


_RACE = """
import json, os, sys, traceback
from sphsym.symbolic import cache

cache.key("demo", "k")  # the source hash read once, before the children race
results = []
for trial in range(int(sys.argv[2])):
    os.environ["SPHSYM_CACHE_DIR"] = os.path.join(sys.argv[1], f"c{trial}")
    gate_r, gate_w = os.pipe()
    children = []
    for _ in range(8):
        out_r, out_w = os.pipe()
        err_r, err_w = os.pipe()
        pid = os.fork()
        if pid == 0:  # a child: blocks on the gate, then races its siblings to the empty folder
            os.close(gate_w)
            os.dup2(out_w, 1)
            os.dup2(err_w, 2)
            os.read(gate_r, 1)
            try:
                cache.store("demo", ("k",), 1)
                print(cache.stored("demo", ("k",)))
            except BaseException:
                traceback.print_exc()
            finally:
                sys.stdout.flush()
                sys.stderr.flush()
                os._exit(0)
        os.close(out_w)
        os.close(err_w)
        children.append((pid, out_r, err_r))
    os.close(gate_r)
    os.close(gate_w)  # opens the gate: every child's read returns at once
    outs = []
    for pid, out_r, err_r in children:
        os.waitpid(pid, 0)
        with os.fdopen(out_r) as out, os.fdopen(err_r) as err:
            outs.append([out.read(), err.read()])
    results.append(outs)
print(json.dumps(results))
"""


def test_concurrent_first_runs_agree_on_one_secret(tmp_path):
    """8 processes starting together on an empty folder, several times: none finds a
    half-written secret, and all read back what one of them stored.  One interpreter imports the
    cache module and forks the 8 racers per trial, held at a gate (a pipe) that opens for all at
    once: real processes, a tighter race than 8 interpreters finishing their imports at different
    times, and one start-up instead of 48 (5.5 s of CPU)."""
    trials = 10
    done = subprocess.run([sys.executable, "-c", _RACE, str(tmp_path), str(trials)], capture_output=True, text=True,
                          timeout=300)
    assert done.returncode == 0, done.stderr
    results = json.loads(done.stdout)
    assert len(results) == trials
    for trial, outs in enumerate(results):
        assert len(outs) == 8
        for out, err in outs:
            assert "secret" not in err, err
            assert out == "1\n", (out, err)
        folder = tmp_path / f"c{trial}"
        assert len((folder / ".secret").read_bytes()) == cache.SECRET_BYTES
        assert not list(folder.glob("*.tmp"))


def test_clear_removes_only_what_the_cache_wrote(folder, tmp_path):
    folder.mkdir(mode=0o700)
    cache.cached("demo", ("k",), lambda: 1)
    keep = {"check.json": "[]", "bench.json": "{}", "lattice.json": "{}", "double-accuracy.json": "{}",
            "derive-" + "0" * 32 + ".json": "{}"}  # named like an entry, without the format header
    for name, text in keep.items():
        (folder / name).write_text(text)
    (folder / "sub").mkdir()
    (folder / "sub" / ("demo-" + "1" * 32 + ".json")).write_bytes(cache.FORMAT + b"x")  # not in the folder itself
    assert cache.clear() == 1
    assert sorted(p.name for p in folder.iterdir()) == sorted([*keep, "sub"])
    assert (folder / "sub" / ("demo-" + "1" * 32 + ".json")).exists()


def test_clear_refuses_a_symlinked_or_shared_folder(folder, tmp_path, monkeypatch):
    folder.mkdir(mode=0o700)
    cache.cached("demo", ("k",), lambda: 1)
    before = sorted(p.name for p in folder.iterdir())
    link = tmp_path / "link"
    link.symlink_to(folder, target_is_directory=True)
    monkeypatch.setenv("SPHSYM_CACHE_DIR", str(link))
    with pytest.raises(OSError):
        cache.clear()
    monkeypatch.setenv("SPHSYM_CACHE_DIR", str(folder))
    folder.chmod(0o777)
    with pytest.raises(OSError):
        cache.clear()
    folder.chmod(0o700)
    assert sorted(p.name for p in folder.iterdir()) == before


def test_a_relative_xdg_cache_home_is_ignored(tmp_path, monkeypatch):
    monkeypatch.delenv("SPHSYM_CACHE_DIR")
    monkeypatch.setenv("HOME", str(tmp_path))
    monkeypatch.setenv("XDG_CACHE_HOME", "relative/cache")
    assert cache.cache_dir() == tmp_path / ".cache" / "sphsym"
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert cache.cache_dir() == tmp_path / "xdg" / "sphsym"


def test_a_derivation_key_does_not_depend_on_the_command_line_source(tmp_path, monkeypatch):
    """Editing sphsym/apps/ (or api/) keeps every cached derivation; editing the engine does not."""
    package = tmp_path / "sphsym"
    shutil.copytree(Path(cache.__file__).parents[1], package, ignore=shutil.ignore_patterns("__pycache__"))
    monkeypatch.setattr(cache, "PACKAGE", package)
    parts = ("derive", 0, 0, "reciprocal-angular-ratio", "paper-ellipsoid")

    def key_after(edit=None):
        if edit is not None:
            with open(package / edit, "a") as fh:
                fh.write("\n# edited\n")
        cache._source_hash.cache_clear()
        return cache.key(*parts)

    before = key_after()
    assert key_after("apps/cli.py") == before
    assert key_after("api/fast.py") == before
    assert key_after("symbolic/closedform.py") != before
    cache._source_hash.cache_clear()
