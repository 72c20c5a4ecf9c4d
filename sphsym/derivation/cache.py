"""On-disk cache of symbolic derivations.

Keys hash the inputs (shape, convention, profile as their SymPy ``srepr``), the
package version, the source of the engine itself, the Python version and the
versions of sympy, mpmath, numpy, scipy, python-flint and gmpy2, so a change to any
of them makes old entries unreachable.  Each entry stores a SHA-256 of its payload; an
entry that fails to load or to match is deleted and rebuilt, never trusted.

Location: ``$SPHSYM_CACHE_DIR``, else ``$XDG_CACHE_HOME/sphsym``, else
``~/.cache/sphsym``.  ``SPHSYM_CACHE_DIR=off`` disables it; ``sphsym cache clear``
empties it.
"""

from __future__ import annotations

import hashlib
import os
import pickle
import tempfile
from collections.abc import Callable
from functools import lru_cache
from pathlib import Path
from typing import Any, TypeVar

T = TypeVar("T")


def cache_dir() -> Path | None:
    env = os.environ.get("SPHSYM_CACHE_DIR")
    if env == "off":
        return None
    if env:
        return Path(env)
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "sphsym"


@lru_cache(maxsize=1)
def _source_hash() -> str:
    """The engine's source, the Python version and the versions of the libraries it derives with."""
    import sys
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


def key(namespace: str, *parts: Any) -> str:
    import sympy as sp

    from sphsym.version import __version__

    h = hashlib.sha256()
    for item in (namespace, __version__, _source_hash(), *parts):
        h.update((sp.srepr(item) if isinstance(item, sp.Basic) else repr(item)).encode())
        h.update(b"\0")
    return f"{namespace}-{h.hexdigest()[:32]}"


def cached(namespace: str, parts: tuple, build: Callable[[], T]) -> T:
    """``build()``, or its stored result for the same inputs and engine source."""
    folder = cache_dir()
    if folder is None:
        return build()
    path = folder / (key(namespace, *parts) + ".pickle")
    if path.exists():
        try:
            blob = path.read_bytes()
            digest, payload = blob[:64], blob[64:]
            if hashlib.sha256(payload).hexdigest().encode() == digest:
                return pickle.loads(payload)
        except Exception:  # noqa: BLE001 - any failure means "rebuild"
            pass
        path.unlink(missing_ok=True)
    value = build()
    try:
        folder.mkdir(parents=True, exist_ok=True)
        payload = pickle.dumps(value)
        fd, tmp = tempfile.mkstemp(dir=folder, suffix=".tmp")
        with os.fdopen(fd, "wb") as fh:
            fh.write(hashlib.sha256(payload).hexdigest().encode() + payload)
        os.replace(tmp, path)
    except (OSError, pickle.PicklingError, TypeError, AttributeError):
        pass  # an unwritable or unpicklable cache only costs time
    return value


def clear() -> int:
    folder = cache_dir()
    if folder is None or not folder.is_dir():
        return 0
    n = 0
    for path in folder.glob("*.pickle"):
        path.unlink(missing_ok=True)
        n += 1
    return n
