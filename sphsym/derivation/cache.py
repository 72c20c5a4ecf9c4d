"""On-disk cache of symbolic derivations and check results, trusted only as data.

Trust model
-----------
* **Nothing read back can run code.** Entries are JSON decoded by
  :mod:`sphsym.derivation.serial`, which builds only numbers, symbols, whitelisted
  SymPy functions and the record types the *reader* names; no pickle.
* **An entry answers only its own question.** Its payload holds its full key (a
  SHA-256 of the namespace, the inputs, the package version, the package source, the
  Python version and the versions of sympy, mpmath, numpy, scipy, python-flint and
  gmpy2) and is authenticated by an HMAC-SHA256 under a random secret kept in the
  folder (``.secret``, mode 0600).  A swapped, forged, truncated or foreign entry fails
  the HMAC or the key comparison and is a miss.
* **Only a private folder is used.** The folder is created with mode 0700 and used only
  when it is a directory owned by the current user and not writable by group or
  others (and its secret likewise); otherwise sphsym computes without a cache and says
  so once on stderr.
* Any failure (a directory where an entry should be, a read-only folder, a full disk,
  an entry of the wrong type) is a miss: the value is computed and, where possible,
  stored; it is never a traceback.

Location: ``$SPHSYM_CACHE_DIR``, else ``$XDG_CACHE_HOME/sphsym``, else
``~/.cache/sphsym``.  ``SPHSYM_CACHE_DIR=off`` disables it; ``sphsym cache clear``
empties it.
"""

from __future__ import annotations

import hashlib
import hmac
import json
import os
import secrets
import stat
import sys
import tempfile
from collections.abc import Callable, Iterable
from functools import lru_cache
from pathlib import Path
from typing import Any, TypeVar

# serial (SymPy) is imported where entries are encoded or decoded: the plain-data entries
# below are read by the fast command-line path without SymPy.

T = TypeVar("T")
FORMAT = b"sphsym-cache 2\n"
SUFFIX = ".json"
#: An entry larger than this is not read (a forged giant file costs nothing).
MAX_ENTRY_BYTES = 64 * 2**20
_warned: set[str] = set()


def cache_dir() -> Path | None:
    """The configured folder (trusted or not); None when the cache is off."""
    env = os.environ.get("SPHSYM_CACHE_DIR")
    if env == "off":
        return None
    if env:
        return Path(env)
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "sphsym"


def _private(st: os.stat_result) -> bool:
    return st.st_uid == os.getuid() and not st.st_mode & (stat.S_IWGRP | stat.S_IWOTH)


def _warn(folder: Path, why: str) -> None:
    if str(folder) not in _warned:
        _warned.add(str(folder))
        print(f"sphsym: cache folder {folder} {why}; computing without a cache "
              "(set SPHSYM_CACHE_DIR to a private folder, or to 'off')", file=sys.stderr)


def _trusted_folder() -> tuple[Path, bytes] | None:
    """The cache folder and its secret, or None (off, or not private: warned once)."""
    folder = cache_dir()
    if folder is None:
        return None
    try:
        if not folder.exists():
            folder.mkdir(mode=0o700, parents=True, exist_ok=True)
        st = os.lstat(folder)
        if not stat.S_ISDIR(st.st_mode):
            _warn(folder, "is not a directory")
            return None
        if not _private(st):
            _warn(folder, "is not private (it must be owned by you and not writable by group or others)")
            return None
        return folder, _secret(folder)
    except OSError as exc:
        _warn(folder, f"cannot be used ({exc.strerror or exc})")
        return None
    except _Untrusted as exc:
        _warn(folder, str(exc))
        return None


class _Untrusted(Exception):
    pass


def _secret(folder: Path) -> bytes:
    path = folder / ".secret"
    try:
        fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_NOFOLLOW", 0), 0o600)
    except FileExistsError:
        pass
    else:
        with os.fdopen(fd, "wb") as fh:
            fh.write(secrets.token_bytes(32))
    fd = os.open(path, os.O_RDONLY | getattr(os, "O_NOFOLLOW", 0))
    with os.fdopen(fd, "rb") as fh:
        st = os.fstat(fh.fileno())
        if not stat.S_ISREG(st.st_mode) or not _private(st) or st.st_mode & 0o077:
            raise _Untrusted("has a secret that is not private")
        data = fh.read(64)
    if len(data) != 32:
        raise _Untrusted("has a damaged secret (remove it with 'sphsym cache clear')")
    return data


@lru_cache(maxsize=1)
def _source_hash() -> str:
    """The engine's source, the Python version and the versions of the libraries it derives with."""
    from importlib.metadata import PackageNotFoundError, version

    here = Path(__file__).parents[1]  # the whole package: any stage can change a derivation
    h = hashlib.sha256()
    for path in sorted(here.rglob("*.py")):
        h.update(str(path.relative_to(here)).encode())
        h.update(path.read_bytes())
    h.update(sys.version.encode())
    for lib in ("sympy", "mpmath", "numpy", "scipy", "python-flint", "gmpy2"):
        try:
            h.update(f"{lib}={version(lib)}".encode())
        except PackageNotFoundError:
            h.update(f"{lib}=absent".encode())
    return h.hexdigest()


def full_key(namespace: str, *parts: Any) -> str:
    """SHA-256 over the namespace, the package version and source, and the inputs."""
    from sphsym.version import __version__

    h = hashlib.sha256()
    for item in (namespace, __version__, _source_hash(), *parts):
        h.update(_text(item).encode())
        h.update(b"\0")
    return h.hexdigest()


def _text(item: Any) -> str:
    """srepr for a SymPy object (SymPy imported only then), repr for anything else."""
    if type(item).__module__.split(".")[0] == "sympy":
        import sympy as sp

        if isinstance(item, sp.Basic):
            return sp.srepr(item)
    return repr(item)


def key(namespace: str, *parts: Any) -> str:
    """The entry's file stem: the namespace and the first 32 hex digits of its full key."""
    return f"{namespace}-{full_key(namespace, *parts)[:32]}"


def _read(path: Path, secret: bytes, expected: str, types: Iterable[type] | None) -> Any:
    """The value stored at ``path`` for ``expected``; raises LookupError on any miss.
    ``types`` None: the entry is plain JSON data, returned as it is (no SymPy)."""
    try:
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NOFOLLOW", 0) | getattr(os, "O_NONBLOCK", 0))
    except OSError:
        raise LookupError from None
    try:
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode) or st.st_size > MAX_ENTRY_BYTES:
            raise LookupError
        with os.fdopen(fd, "rb") as fh:
            fd = -1
            blob = fh.read(MAX_ENTRY_BYTES + 1)
    except OSError:
        raise LookupError from None
    finally:
        if fd >= 0:
            os.close(fd)
    if not blob.startswith(FORMAT):
        raise LookupError
    mac, _, payload = blob[len(FORMAT):].partition(b"\n")
    if not hmac.compare_digest(mac, hmac.new(secret, payload, hashlib.sha256).hexdigest().encode()):
        raise LookupError
    try:
        record = json.loads(payload)
        if not isinstance(record, dict) or record.get("key") != expected:
            raise LookupError
        if types is None:
            return record["value"]
        from sphsym.derivation.serial import decode

        return decode(record["value"], types=types)
    except (ValueError, KeyError, RecursionError):  # serial.Undecodable is a ValueError
        raise LookupError from None


def _write(folder: Path, path: Path, secret: bytes, full: str, value: Any, *, plain: bool = False) -> None:
    from sphsym.derivation.serial import encode
    from sphsym.version import __version__

    payload = json.dumps({"key": full, "version": __version__, "value": value if plain else encode(value)},
                         separators=(",", ":"), sort_keys=True).encode()
    mac = hmac.new(secret, payload, hashlib.sha256).hexdigest().encode()
    fd, tmp = tempfile.mkstemp(dir=folder, suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(FORMAT + mac + b"\n" + payload)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def cached(namespace: str, parts: tuple, build: Callable[[], T], *, types: Iterable[type] = (),
           refresh: bool = False) -> T:
    """``build()``, or its stored result for the same inputs and engine source.

    ``refresh`` builds even when a result is stored, and stores the new one.

    ``types`` lists the record dataclasses and SymPy function classes the value may
    contain besides plain data and SymPy's own numbers, symbols and functions; an
    entry naming anything else is a miss.
    """
    where = _trusted_folder()
    if where is None:
        return build()
    folder, secret = where
    full = full_key(namespace, *parts)
    path = folder / f"{namespace}-{full[:32]}{SUFFIX}"
    types = tuple(types)
    if not refresh:
        try:
            return _read(path, secret, full, types)
        except LookupError:
            pass
    value = build()
    from sphsym.derivation.serial import Unencodable

    try:
        _write(folder, path, secret, full, value)
    except (OSError, Unencodable, RecursionError):
        pass  # an unwritable folder or a value with no plain encoding only costs time
    return value


def stored(namespace: str, parts: tuple) -> Any:
    """A plain-data entry (JSON lists, dicts, strings, numbers) or None; never imports SymPy."""
    where = _trusted_folder()
    if where is None:
        return None
    folder, secret = where
    full = full_key(namespace, *parts)
    try:
        return _read(folder / f"{namespace}-{full[:32]}{SUFFIX}", secret, full, None)
    except LookupError:
        return None


def store(namespace: str, parts: tuple, data: Any) -> None:
    """Keep ``data`` (plain JSON data) for :func:`stored`; an unwritable folder only costs time."""
    where = _trusted_folder()
    if where is None:
        return
    folder, secret = where
    full = full_key(namespace, *parts)
    try:
        _write(folder, folder / f"{namespace}-{full[:32]}{SUFFIX}", secret, full, data, plain=True)
    except (OSError, TypeError, ValueError):
        pass


def clear() -> int:
    """Remove every entry (and the secret); returns how many entries were removed.

    Raises OSError (with the path) when the folder cannot be emptied.
    """
    folder = cache_dir()
    if folder is None or not folder.is_dir():
        return 0
    n = 0
    for path in [*folder.glob("*" + SUFFIX), *folder.glob("*.pickle"), *folder.glob("*.tmp")]:
        if path.is_file() or path.is_symlink():
            path.unlink()
            n += path.suffix != ".tmp"
    (folder / ".secret").unlink(missing_ok=True)
    return n
