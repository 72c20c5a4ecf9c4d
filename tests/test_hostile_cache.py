"""The cache as an attacker meets it (issue 9): planted code, swapped and forged entries,
directories and odd files where entries should be, folders that are not private."""

from __future__ import annotations

import hashlib
import os
import pickle
import stat

import pytest
import sympy as sp

from sphsym.derivation import cache, serial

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
    from sphsym.derivation.limits import Limit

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
    from sphsym.derivation.closedform import AtanRatio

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
