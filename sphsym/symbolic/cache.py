"""On-disk cache of symbolic derivations and check results: a hint, never an authority.

Trust model
-----------
* **Nothing read back can run code.** Entries are JSON decoded by
  :mod:`sphsym.symbolic.serial`, which builds only numbers, symbols, whitelisted
  SymPy functions and the record types the *reader* names; no pickle.  A malformed or
  oversized tree (a node without its arguments, an exponent of 10^4000) is a miss.
* **An entry answers only its own question.** Its payload holds its full key (a
  SHA-256 of the namespace, the inputs, the package version, the source of the engine
  that computes it -- ``sphsym/model``, ``sphsym/symbolic``, ``sphsym/evaluation`` --,
  the Python version and the versions of sympy, mpmath, numpy, scipy, python-flint and
  gmpy2) and is authenticated by an HMAC-SHA256 under a random secret kept in the
  folder (``.secret``, mode 0600).  A swapped, truncated, stale or foreign entry fails
  the HMAC or the key comparison and is a miss.
* **The HMAC is not an authority.** Whoever can write the folder can read ``.secret`` and
  re-sign an entry.  So an entry yields a certified digit only once that digit is
  confirmed by an independent route at the precision and the point of the answer it
  feeds, or the answer is computed without it (issue 29; the table of what is verified
  where is in docs/trust.md).  ``verify`` of :func:`cached` and :func:`stored` is the first
  filter, once per process (a derivation's integrand must equal the one derived now; its
  forms must agree with a certified acb.integral at about 20 digits,
  :func:`sphsym.evaluation.program.disagreement`); each certified value is then confirmed
  at its own precision by the caller (:func:`sphsym.evaluation.methods.confirmed`,
  :func:`sphsym.symbolic.store.trusted`, :mod:`sphsym.api.fast`), which discards an
  entry that fails with :func:`discard_entry`.  An entry this process built, wrote or
  vouched for (:func:`derived_here`) needs no such check.  A disagreement discards the
  entry, names it once on stderr and recomputes.  Check evidence (``sphsym check``), the
  noise integrals and the limits are not read back at all.
* **Only a private folder is used.** The folder is created with mode 0700 and used only
  when it is a directory (not a symlink) owned by the current user and not writable by
  group or others, and its secret a private regular file; otherwise sphsym computes
  without a cache and says so once on stderr.  The secret is created atomically (a
  temporary file linked into place), so concurrent first runs agree on one secret.
* Any failure (a directory or FIFO where an entry or the secret should be, a read-only
  folder, a full disk, an entry of the wrong type) is a miss: the value is computed and,
  where possible, stored; it is never a traceback or a hang.

Location: ``$SPHSYM_CACHE_DIR``, else ``$XDG_CACHE_HOME/sphsym`` (an absolute
``XDG_CACHE_HOME`` only, as the XDG specification says), else ``~/.cache/sphsym``.
``SPHSYM_CACHE_DIR=off`` disables it; ``sphsym cache clear`` removes the entries it
wrote (and nothing else).
"""

from __future__ import annotations

import errno
import hashlib
import hmac
import json
import os
import re
import secrets
import stat
import sys
import tempfile
from collections.abc import Callable, Iterable
from functools import lru_cache
from pathlib import Path
from typing import Any, TypeVar

from sphsym.errors import InputError
from sphsym.model.inputs import printable
from sphsym.version import __version__

# serial (SymPy) is imported where entries are encoded or decoded: the plain-data entries
# below are read by the fast command-line path without SymPy.

T = TypeVar("T")
FORMAT = b"sphsym-cache 2\n"
SUFFIX = ".json"
#: An entry larger than this is not read (a forged giant file costs nothing).
MAX_ENTRY_BYTES = 64 * 2**20
SECRET = ".secret"
SECRET_BYTES = 32
#: Temporary files this module creates: entries being written, a secret being created.
_TMP_PREFIX = ".sphsym-"
#: The names of the entries this module writes: ``namespace-<32 hex digits>.json``.
_ENTRY_NAME = re.compile(r"[a-z][a-z0-9-]{0,63}-[0-9a-f]{32}\.json")
_TMP_NAME = re.compile(r"\.sphsym-(entry|secret)-[A-Za-z0-9_]{1,32}\.tmp")
#: The engine: the parts of the package a derivation is computed by (its cache key hashes
#: their source).  The command line, the API faces and the ledger are not in it.
ENGINE_SOURCES = ("model", "symbolic", "evaluation", "errors.py")
#: The package folder whose source :func:`source_hash` reads (a copy, in the tests).
PACKAGE = Path(__file__).parents[1]
#: A check (``verify``) of a value read back: None when it agrees with an independent
#: route, else the reason it does not.
Verify = Callable[[Any], "str | None"]
_NOFOLLOW = getattr(os, "O_NOFOLLOW", 0)
_NONBLOCK = getattr(os, "O_NONBLOCK", 0)
_warned: set[str] = set()
#: Full keys of the entries checked (or built) in this process: checked once, then trusted.
_verified: set[str] = set()
#: Full keys of the entries this process built, wrote or found equal to what it derived: trusted
#: at every precision (the check once per process above is at about 20 digits only).
_derived_here: set[str] = set()


def cache_dir() -> Path | None:
    """The configured folder (trusted or not); None when the cache is off.

    A relative ``XDG_CACHE_HOME`` is ignored, as the XDG specification requires: it would
    make the cache depend on the working directory.  A relative ``SPHSYM_CACHE_DIR`` is
    refused (an InputError, one line and exit status 2 on the command line) for the same
    reason: the user named it, so ignoring it silently would hide the mistake.
    """
    env = os.environ.get("SPHSYM_CACHE_DIR")
    if env == "off":
        return None
    if env:
        if not os.path.isabs(env):
            raise InputError(f"SPHSYM_CACHE_DIR={printable(env)} is a relative path (the cache would "
                             "depend on the working folder); accepted: an absolute path, or 'off'")
        return Path(env)
    xdg = os.environ.get("XDG_CACHE_HOME", "")
    base = xdg if os.path.isabs(xdg) else os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "sphsym"


def _private(st: os.stat_result) -> bool:
    return st.st_uid == os.getuid() and not st.st_mode & (stat.S_IWGRP | stat.S_IWOTH)


def _warn(folder: Path, why: str) -> None:
    if str(folder) not in _warned:
        _warned.add(str(folder))
        print(f"sphsym: cache folder {printable(str(folder))} {why}; computing without a cache "
              "(set SPHSYM_CACHE_DIR to a private folder, or to 'off')", file=sys.stderr)


class _Untrusted(Exception):
    pass


def _refusal(folder: Path) -> str | None:
    """Why ``folder`` (which exists) is not used, or None when it is a private directory."""
    st = os.lstat(folder)
    if not stat.S_ISDIR(st.st_mode):
        return "is not a directory" if not stat.S_ISLNK(st.st_mode) else "is a symlink, not a directory"
    if not _private(st):
        return "is not private (it must be owned by you and not writable by group or others)"
    return None


def _trusted_folder() -> tuple[Path, bytes] | None:
    """The cache folder and its secret, or None (off, or not private: warned once)."""
    folder = cache_dir()
    if folder is None:
        return None
    try:
        if not os.path.lexists(folder):
            folder.mkdir(mode=0o700, parents=True, exist_ok=True)
        why = _refusal(folder)
        if why:
            _warn(folder, why)
            return None
        return folder, _secret(folder)
    except OSError as exc:
        _warn(folder, f"cannot be used ({exc.strerror or exc})")
        return None
    except _Untrusted as exc:
        _warn(folder, str(exc))
        return None


def _secret(folder: Path) -> bytes:
    """The folder's secret, created if missing.

    Created atomically: the random bytes are written and flushed to a private temporary
    file which is then hard-linked to ``.secret`` (the link fails if another process won
    the race, and then that process's secret is read).  So ``.secret`` is never seen
    half-written, and a full disk leaves no secret (this run goes without a cache).
    Opened without blocking and accepted only as a private regular file: a FIFO planted
    as ``.secret`` is refused, not waited on.
    """
    path = folder / SECRET
    if not os.path.lexists(path):
        _create_secret(folder, path)
    try:
        fd = os.open(path, os.O_RDONLY | _NOFOLLOW | _NONBLOCK)
    except OSError as exc:
        if exc.errno in (errno.ELOOP, errno.EMLINK):
            raise _Untrusted("has a secret that is a symlink") from None
        raise
    with os.fdopen(fd, "rb") as fh:
        st = os.fstat(fh.fileno())
        if not stat.S_ISREG(st.st_mode) or not _private(st) or st.st_mode & 0o077:
            raise _Untrusted(f"has a secret that is not a private regular file (remove {path})")
        data = fh.read(2 * SECRET_BYTES)
    if len(data) != SECRET_BYTES:
        raise _Untrusted(f"has a damaged secret (remove {path}; every entry is then a miss)")
    return data


def _create_secret(folder: Path, path: Path) -> None:
    fd, tmp = tempfile.mkstemp(dir=folder, prefix=_TMP_PREFIX + "secret-", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(secrets.token_bytes(SECRET_BYTES))
            fh.flush()
            os.fsync(fh.fileno())
        try:
            os.link(tmp, path)
        except FileExistsError:
            pass  # another process made it first: read theirs
    finally:
        Path(tmp).unlink(missing_ok=True)


def source_hash(parts: Iterable[str] = ENGINE_SOURCES, root: Path | None = None) -> str:
    """SHA-256 of the source under ``parts`` of the package (folders or files, relative to
    ``root``, the package folder by default), the Python version and the versions of the
    libraries the engine derives with.

    A derivation is keyed by this over :data:`ENGINE_SOURCES`, so editing the command line
    or the API faces does not discard every cached derivation; what depends on more (the
    check groups) adds the hash of what it depends on to its inputs.
    """
    return _source_hash(tuple(parts), root or PACKAGE)


#: NAME-VERSION of a distribution's metadata folder: the version starts at the first dash
#: followed by a digit (``python_flint-0.9.0``, and an unescaped ``python-flint-0.9.0``).
_DISTRIBUTION = re.compile(r"(.+?)-(\d[^-]*)")


def _normal(name: str) -> str:
    return re.sub(r"[-_.]+", "-", name).lower()


@lru_cache(maxsize=1)
def _library_versions(names: tuple[str, ...]) -> dict[str, str]:
    """The installed versions of ``names`` ("absent" where not installed), read from the
    distributions' ``NAME-VERSION.dist-info`` folder names in sys.path order (the first one
    found is the one imported): one listdir per sys.path entry, where importlib.metadata
    costs 40-50 ms of every command's start.  A name first found as an .egg-info (its folder
    name does not always carry the version) is asked of importlib.metadata."""
    wanted = {_normal(n): n for n in names}
    found: dict[str, str | None] = {}
    for entry in sys.path:
        try:
            listing = os.listdir(entry or ".")
        except OSError:
            continue
        for item in listing:
            suffix = ".dist-info" if item.endswith(".dist-info") else ".egg-info" if item.endswith(".egg-info") else ""
            parts = _DISTRIBUTION.match(item[: -len(suffix)]) if suffix else None
            name = wanted.get(_normal(parts.group(1))) if parts else None
            if name is not None and name not in found:
                found[name] = parts.group(2) if suffix == ".dist-info" else None
    asked = [n for n, v in found.items() if v is None]
    if asked:
        from importlib.metadata import PackageNotFoundError  # lazy: 50 ms (-X importtime) at every start
        from importlib.metadata import version as metadata_version  # (the same module)

        for n in asked:
            try:
                found[n] = metadata_version(n)
            except PackageNotFoundError:
                found[n] = "absent"
    return {n: found.get(n) or "absent" for n in names}


@lru_cache(maxsize=8)
def _source_hash(parts: tuple[str, ...], root: Path) -> str:
    h = hashlib.sha256()
    for part in parts:
        where = root / part
        files = sorted(where.rglob("*.py")) if where.is_dir() else [where] if where.is_file() else []
        h.update(f"[{part}]".encode())
        for path in files:
            h.update(str(path.relative_to(root)).encode() + b"\0")
            h.update(path.read_bytes())
    h.update(sys.version.encode())
    for lib, version in _library_versions(("sympy", "mpmath", "numpy", "scipy", "python-flint", "gmpy2")).items():
        h.update(f"{lib}={version}".encode())
    return h.hexdigest()


def full_key(namespace: str, *parts: Any) -> str:
    """SHA-256 over the namespace, the package version, the engine's source and the inputs."""
    h = hashlib.sha256()
    for item in (namespace, __version__, source_hash(), *parts):
        h.update(_text(item).encode())
        h.update(b"\0")
    return h.hexdigest()


def _text(item: Any) -> str:
    """srepr for a SymPy object (SymPy imported only then), repr for anything else."""
    if type(item).__module__.split(".")[0] == "sympy":
        import sympy as sp  # lazy: 1.5 s (-X importtime); the command line's stored programs need none

        if isinstance(item, sp.Basic):
            return sp.srepr(item)
    return repr(item)


def key(namespace: str, *parts: Any) -> str:
    """The entry's file stem: the namespace and the first 32 hex digits of its full key."""
    return f"{namespace}-{full_key(namespace, *parts)[:32]}"


def _open_regular(path: Path | str, dir_fd: int | None = None) -> bytes:
    """The first MAX_ENTRY_BYTES + 1 bytes of a regular file, opened without following a
    symlink or blocking on a FIFO; raises LookupError for anything else."""
    try:
        fd = os.open(path, os.O_RDONLY | _NOFOLLOW | _NONBLOCK, dir_fd=dir_fd)
    except OSError:
        raise LookupError from None
    try:
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode) or st.st_size > MAX_ENTRY_BYTES:
            raise LookupError
        with os.fdopen(fd, "rb") as fh:
            fd = -1
            return fh.read(MAX_ENTRY_BYTES + 1)
    except OSError:
        raise LookupError from None
    finally:
        if fd >= 0:
            os.close(fd)


def _read(path: Path, secret: bytes, expected: str, types: Iterable[type] | None) -> Any:
    """The value stored at ``path`` for ``expected``; raises LookupError on any miss.
    ``types`` None: the entry is plain JSON data, returned as it is (no SymPy)."""
    blob = _open_regular(path)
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
        from sphsym.symbolic.serial import decode  # lazy: serial imports SymPy (1.5 s)

        return decode(record["value"], types=types)
    except (ValueError, KeyError, RecursionError):  # serial.Undecodable is a ValueError
        raise LookupError from None


def _write(folder: Path, path: Path, secret: bytes, full: str, value: Any, *, plain: bool = False) -> None:
    if not plain:
        from sphsym.symbolic.serial import encode  # lazy: serial imports SymPy (1.5 s)

        value = encode(value)
    payload = json.dumps({"key": full, "version": __version__, "value": value},
                         separators=(",", ":"), sort_keys=True).encode()
    mac = hmac.new(secret, payload, hashlib.sha256).hexdigest().encode()
    fd, tmp = tempfile.mkstemp(dir=folder, prefix=_TMP_PREFIX + "entry-", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(FORMAT + mac + b"\n" + payload)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def discard_entry(namespace: str, parts: tuple, reason: str) -> None:
    """Remove the entry of (``namespace``, ``parts``) after a check at the precision of a value
    it fed failed (after it was read), naming it on stderr once; recomputing is the caller's."""
    where = _trusted_folder()
    if where is None:
        return
    full = full_key(namespace, *parts)
    _verified.discard(full)
    _derived_here.discard(full)
    _reject(where[0] / f"{namespace}-{full[:32]}{SUFFIX}", reason)


def _reject(path: Path, reason: str | None) -> None:
    """Discard an entry that failed its independent check, and say so once per entry
    (``reason`` None: the entry is malformed for its reader, a plain miss, not said)."""
    path.unlink(missing_ok=True)
    if reason is not None and path.name not in _warned:
        _warned.add(path.name)
        print(f"sphsym: cached entry {path.name} disagrees with an independent check ({reason}); "
              "discarded and recomputed", file=sys.stderr)


_MISS = object()


def _check(verify: Verify | None, value: Any, full: str) -> Any:
    """None when ``value`` may be used (checked now or before in this process), else why not
    (:data:`_MISS` when ``verify`` raised LookupError: malformed for its reader, a miss)."""
    if verify is None or full in _verified:
        return None
    try:
        reason = verify(value)
    except LookupError:
        return _MISS
    except Exception as exc:  # a value the check cannot even evaluate is not trusted
        reason = f"the check could not evaluate it ({type(exc).__name__})"
    if reason is None:
        _verified.add(full)
    return reason


def cached(namespace: str, parts: tuple, build: Callable[[], T], *, types: Iterable[type] = (),
           refresh: bool = False, verify: Verify | None = None) -> T:
    """``build()``, or its stored result for the same inputs and engine source.

    ``refresh`` builds even when a result is stored, and stores the new one.

    ``types`` lists the record dataclasses and SymPy function classes the value may
    contain besides plain data and SymPy's own numbers, symbols and functions; an
    entry naming anything else is a miss.

    ``verify(value)`` checks a stored value against an independent route (None: it
    agrees; else the reason it does not), once per entry and process, before the value
    is returned; a value that fails is discarded (warned once) and built again.  A
    ``verify`` that raises LookupError says the value is malformed for its reader: a
    plain miss, not warned about.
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
            value = _read(path, secret, full, types)
        except LookupError:
            pass
        else:
            reason = _check(verify, value, full)
            if reason is None:
                return value
            _reject(path, None if reason is _MISS else reason)
    value = build()
    _verified.add(full)  # built here: nothing to check
    _derived_here.add(full)
    from sphsym.symbolic.serial import Unencodable  # lazy: serial imports SymPy (1.5 s)

    try:
        _write(folder, path, secret, full, value)
    except (OSError, Unencodable, RecursionError):
        pass  # an unwritable folder or a value with no plain encoding only costs time
    return value


def stored(namespace: str, parts: tuple, verify: Verify | None = None) -> Any:
    """A plain-data entry (JSON lists, dicts, strings, numbers) or None; never imports SymPy.

    With ``verify`` (as for :func:`cached`) an entry that fails its check is discarded,
    warned about once, and None is returned (the caller computes the value).
    """
    where = _trusted_folder()
    if where is None:
        return None
    folder, secret = where
    full = full_key(namespace, *parts)
    path = folder / f"{namespace}-{full[:32]}{SUFFIX}"
    try:
        data = _read(path, secret, full, None)
    except LookupError:
        return None
    reason = _check(verify, data, full)
    if reason is None:
        return data
    _reject(path, None if reason is _MISS else reason)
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
        return
    _verified.add(full)  # written by this process from what it derived
    _derived_here.add(full)


def vouch(namespace: str, parts: tuple) -> None:
    """Say that the entry of (``namespace``, ``parts``) holds what this process derived (the
    caller compared it): :func:`derived_here` is then True for it."""
    full = full_key(namespace, *parts)
    _verified.add(full)
    _derived_here.add(full)


def derived_here(namespace: str, parts: tuple) -> bool:
    """Whether this process built, wrote or vouched for that entry: a value read from it needs no
    check at its own precision (one read from disk only otherwise, docs/trust.md)."""
    return full_key(namespace, *parts) in _derived_here


def clear() -> int:
    """Remove the entries this module wrote (and its secret); returns how many entries.

    Only files it can tell it wrote are removed: regular files directly in the folder
    named like an entry (``namespace-<32 hex>.json``) and starting with the format
    header, its own temporary files, and a private 32-byte ``.secret``.  Anything else
    in the folder is kept.  The folder is opened without following a symlink and must be
    one the cache would use (a private directory); otherwise OSError (with the path) is
    raised and nothing is removed.
    """
    folder = cache_dir()
    if folder is None or not os.path.lexists(folder):
        return 0
    try:
        dfd = os.open(folder, os.O_RDONLY | getattr(os, "O_DIRECTORY", 0) | _NOFOLLOW)
    except OSError as exc:
        if exc.errno in (errno.ELOOP, errno.ENOTDIR):
            raise OSError(errno.ENOTDIR, "not a directory the cache would use (a symlink or a file)",
                          str(folder)) from None
        raise OSError(exc.errno, exc.strerror, str(folder)) from None
    try:
        st = os.fstat(dfd)
        if not stat.S_ISDIR(st.st_mode) or not _private(st):
            raise OSError(errno.EPERM, "not a private cache folder (owned by you, not writable by group "
                          "or others); nothing removed", str(folder))
        n = 0
        for name in os.listdir(dfd):
            if _TMP_NAME.fullmatch(name):
                ours = _is_regular(name, dfd)
            elif _ENTRY_NAME.fullmatch(name):
                ours = _starts_with_format(name, dfd)
            elif name == SECRET:
                ours = _is_secret(name, dfd)
            else:
                ours = False
            if ours:
                try:
                    os.unlink(name, dir_fd=dfd)
                except FileNotFoundError:
                    continue
                except OSError as exc:
                    raise OSError(exc.errno, exc.strerror, str(folder / name)) from None
                n += name.endswith(SUFFIX)
        return n
    finally:
        os.close(dfd)


def _is_regular(name: str, dfd: int) -> bool:
    try:
        return stat.S_ISREG(os.stat(name, dir_fd=dfd, follow_symlinks=False).st_mode)
    except OSError:
        return False


def _starts_with_format(name: str, dfd: int) -> bool:
    try:
        return _open_regular(name, dir_fd=dfd).startswith(FORMAT)
    except LookupError:
        return False


def _is_secret(name: str, dfd: int) -> bool:
    try:
        st = os.stat(name, dir_fd=dfd, follow_symlinks=False)
    except OSError:
        return False
    return stat.S_ISREG(st.st_mode) and _private(st) and st.st_size <= 2 * SECRET_BYTES


__all__ = ["ENGINE_SOURCES", "FORMAT", "SUFFIX", "cache_dir", "cached", "clear", "derived_here", "discard_entry",
           "full_key", "key", "source_hash", "store", "stored", "vouch"]
