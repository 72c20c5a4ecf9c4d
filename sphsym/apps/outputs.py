"""Output paths as users mean them, checked before any work starts.

* ``-`` is standard output.
* A regular file (new or existing) is written atomically in its own folder: a
  temporary file, flushed and fsynced, then renamed over the target.  A symlink is
  written *through*: its target is replaced, the link stays.
* Anything else that exists and is not a regular file or folder (``/dev/null``,
  ``/dev/stdout``, ``/dev/full``, a FIFO, a terminal), and every path under ``/dev`` or
  ``/proc``, is opened and written in place, never replaced.
* A folder, a missing or unwritable parent folder, or two outputs that are the same
  file is an :class:`~sphsym.errors.InputError` at once, before any computation.
"""

from __future__ import annotations

import os
import stat
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path

from sphsym.errors import InputError

_IN_PLACE_ROOTS = ("/dev/", "/proc/")


@dataclass(frozen=True)
class Output:
    """Where one output goes: ``stdout``, a ``file`` (replaced atomically) or a ``stream``
    (a device, FIFO or other special file, written in place)."""

    given: str
    kind: str
    path: Path | None = None

    def write(self, text: str) -> None:
        if self.kind == "stdout":
            sys.stdout.write(text)
            sys.stdout.flush()
        elif self.kind == "stream":
            with open(self.path, "w", encoding="utf-8") as fh:  # type: ignore[arg-type]
                fh.write(text)
        else:
            _replace(self.path, text)  # type: ignore[arg-type]


def output(given: str | os.PathLike, what: str = "output") -> Output:
    """Validate ``given`` as an output path now; raises InputError naming what is wrong."""
    text = os.fspath(given)
    if text == "-":
        return Output(text, "stdout")
    if not text:
        raise InputError(f"{what}: an empty path; give a file name, or - for standard output")
    try:
        st = os.stat(text)  # follows symlinks: what a write would reach
    except FileNotFoundError:
        st = None
    except OSError as exc:
        raise InputError(f"cannot write {text}: {exc.strerror}") from None
    if st is not None and stat.S_ISDIR(st.st_mode):
        raise InputError(f"cannot write {text}: it is a folder; give a file name")
    absolute = os.path.abspath(text)
    if (st is not None and not stat.S_ISREG(st.st_mode)) or absolute.startswith(_IN_PLACE_ROOTS):
        if st is None:
            raise InputError(f"cannot write {text}: no such device or file")
        if not os.access(text, os.W_OK):
            raise InputError(f"cannot write {text}: permission denied")
        return Output(text, "stream", Path(text))
    target = Path(os.path.realpath(text))  # through any symlink, dangling or not
    _probe(target.parent, text)
    return Output(text, "file", target)


def outputs(*given: tuple[str | os.PathLike | None, str]) -> list[Output | None]:
    """Several outputs at once: each validated, and no two of them the same file."""
    out = [None if g is None else output(g, what) for g, what in given]
    seen: dict[str, str] = {}
    for o in out:
        if o is None or o.kind == "stdout":
            continue
        ident = _identity(o)
        if ident in seen:
            raise InputError(f"{seen[ident]} and {o.given} are the same file; give two different outputs")
        seen[ident] = o.given
    return out


def folder(given: str | os.PathLike, what: str = "output folder") -> Path:
    """An existing folder that can be written (checked by creating a file in it)."""
    path = Path(given)
    if not path.is_dir():
        raise InputError(f"{what} {path} is not an existing folder; create it or give another")
    _probe(path, str(path))
    return path


def _identity(o: Output) -> str:
    try:
        st = os.stat(o.path)  # type: ignore[arg-type]
        return f"{st.st_dev}:{st.st_ino}"
    except OSError:
        return str(o.path)


def _probe(parent: Path, given: str) -> None:
    """The folder exists and a file can be created in it (read-only filesystems, /proc)."""
    if not parent.is_dir():
        raise InputError(f"cannot write {given}: folder {parent} does not exist")
    try:
        fd, tmp = tempfile.mkstemp(dir=parent, prefix=".sphsym-probe-")
    except OSError as exc:
        raise InputError(f"cannot write {given}: {exc.strerror or exc} in {parent}") from None
    os.close(fd)
    os.unlink(tmp)


def _replace(path: Path, text: str) -> None:
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fh.write(text)
            fh.flush()
            os.fsync(fh.fileno())
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)  # mkstemp makes 0600; give the file the usual mode
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def atomic_write(path: str | os.PathLike, text: str) -> None:
    """Validate and write one output (the rules above)."""
    output(path).write(text)


__all__ = ["Output", "atomic_write", "folder", "output", "outputs"]
