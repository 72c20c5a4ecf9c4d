"""Output paths as users mean them, checked before any work starts.

* ``-`` is standard output.
* A regular file (new or existing) is written atomically in its own folder: a
  temporary file, flushed and fsynced, then renamed over the target.  A symlink is
  written *through*: its target is replaced, the link stays.  The temporary file has an
  unpredictable name created with ``O_EXCL`` (:func:`tempfile.mkstemp`), so a link
  planted at a guessable name (``.report.pdf.tmp``) is never followed.
* An existing file keeps its mode (a private 0600 file stays private); one the user
  could not write (no write permission, or no write bit for anyone, which also stops
  root) is refused, as a shell redirect refuses it.  A new file gets ``0666 & ~umask``,
  like every other program's output.
* Anything else that exists and is not a regular file or folder (``/dev/null``,
  ``/dev/stdout``, ``/dev/full``, a FIFO, a terminal), and every path under ``/dev`` or
  ``/proc``, is opened and written in place, never replaced.  A target is never read
  (a link to ``/dev/zero`` must not be copied anywhere).
* A folder, a missing or unwritable parent folder, or two outputs that are the same
  file is an :class:`~sphsym.errors.InputError` at once, before any computation.
* A companion file (the figure beside a CSV, :func:`companion`) is checked by the same
  rules at the same time, and is never a file the user did not name: its default path
  (the CSV's with ``.png``) must not exist yet; ``--figure PATH`` names it (then it is
  replaced like ``--out``), ``--figure none`` writes none.
"""

from __future__ import annotations

import os
import stat
import sys
import tempfile
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import BinaryIO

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
        else:
            data = text.encode("utf-8")
            self.write_with(lambda fh: fh.write(data))

    def write_with(self, fill: Callable[[BinaryIO], object]) -> None:
        """``fill`` writes the content to a binary file object (a figure's ``savefig``, a copy):
        the same rules as :meth:`write` for content that is not text."""
        if self.kind == "stdout":
            sys.stdout.flush()
            fill(sys.stdout.buffer)
            sys.stdout.buffer.flush()
        elif self.kind == "stream":
            with open(self.path, "wb") as fh:  # type: ignore[arg-type]
                fill(fh)
        else:
            _replace(self.path, fill, self.given)  # type: ignore[arg-type]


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
    parent = os.path.dirname(text) or "."
    if st is None and not os.path.isdir(parent):
        # As the system reads it (component by component): sub/../x.csv needs a folder sub,
        # which a shell redirect refuses and os.path.realpath would silently skip.
        raise InputError(f"cannot write {text}: folder {_missing_part(parent)} does not exist; create it or "
                         "give another file")
    absolute = os.path.abspath(text)
    if st is not None and stat.S_ISREG(st.st_mode):
        _refuse_read_only(text, st)
    if (st is not None and not stat.S_ISREG(st.st_mode)) or absolute.startswith(_IN_PLACE_ROOTS):
        if st is None:
            raise InputError(f"cannot write {text}: no such device or file")
        if not os.access(text, os.W_OK):
            raise InputError(f"cannot write {text}: permission denied")
        return Output(text, "stream", Path(text))
    target = Path(os.path.realpath(text))  # through any symlink, dangling or not
    _probe(target.parent, text)
    return Output(text, "file", target)


def _missing_part(parent: str) -> str:
    """The first folder along ``parent`` that does not exist (what the user must create)."""
    parts = Path(parent).parts
    for i in range(1, len(parts) + 1):
        head = os.path.join(*parts[:i])
        if not os.path.isdir(head):
            return head
    return parent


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


def companion(primary: Output, figure: str | None, suffix: str = ".png") -> Output | None:
    """The figure written beside ``primary`` (checked now, before any work), or None.

    ``figure`` is what ``--figure`` gave: None for the default (``primary``'s path with
    ``suffix``; none when ``primary`` is standard output or a device, which have no path
    to put a figure beside), ``none`` for no figure, else a path the user named.  A
    default path that already exists is refused, not replaced: the user did not name
    it (coreutils never writes a file it was not asked to); naming it replaces it.
    """
    if figure == "none":
        return None
    if figure is not None:
        named = output(figure, "--figure")
        if named.kind == "stdout":
            raise InputError("--figure -: a figure cannot go to standard output; give a file name, or none")
    elif primary.kind != "file":
        return None
    else:
        derived = str(Path(primary.given).with_suffix(suffix))
        if derived == primary.given:
            raise InputError(f"--out {primary.given}: the figure would be the same file; give the table another "
                             f"suffix, or --figure PATH, or --figure none")
        if os.path.lexists(derived):
            raise InputError(f"the figure {derived} (from --out {primary.given}) already exists and was not named; "
                             f"give --figure {derived} to replace it, another --figure PATH, or --figure none")
        named = output(derived, "the figure")
    if named.kind != "stdout" and _identity(named) == _identity(primary):
        raise InputError(f"{primary.given} and {named.given} are the same file; give two different outputs")
    return named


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


def _refuse_read_only(given: str, st: os.stat_result) -> None:
    """An existing file the user could not write is refused, not replaced (a rename would
    succeed: it needs only the folder).  ``access`` answers for the real user; root is
    told yes for every file, so a file with no write bit for anyone is refused as well."""
    if not os.access(given, os.W_OK) or not st.st_mode & 0o222:
        raise InputError(f"cannot write {given}: it is read-only (mode {stat.S_IMODE(st.st_mode):04o}); "
                         "make it writable (chmod u+w) or give another file")


def _umask() -> int:
    """The process umask: there is no getter, so set it to 0 and restore it at once."""
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _new_mode(path: Path, given: str) -> int:
    """The mode the written file gets: an existing file's own permission bits (refused if it
    is read-only), else ``0666 & ~umask`` (mkstemp alone makes 0600)."""
    try:
        st = os.stat(path)
    except FileNotFoundError:
        return 0o666 & ~_umask()
    if not stat.S_ISREG(st.st_mode):
        return 0o666 & ~_umask()
    _refuse_read_only(given, st)
    return st.st_mode & 0o777  # no set-id bits on new content


def _replace(path: Path, fill: Callable[[BinaryIO], object], given: str | None = None) -> None:
    """Write ``path`` (a resolved, non-link path) atomically: an unpredictable temporary name in
    its folder, created exclusively, filled, fsynced, given its mode, then renamed over it."""
    mode = _new_mode(path, given or str(path))
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as fh:
            fill(fh)
            fh.flush()
            os.fsync(fh.fileno())
            os.fchmod(fh.fileno(), mode)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def atomic_write(path: str | os.PathLike, text: str) -> None:
    """Validate and write one output (the rules above)."""
    output(path).write(text)


def write_binary(path: str | os.PathLike, fill: Callable[[BinaryIO], object], what: str = "output") -> None:
    """Validate and write one binary output (a figure, a PDF) by the same rules: ``fill`` gets
    the open file; nothing is written to a fixed temporary name and no target is read."""
    output(path, what).write_with(fill)


__all__ = ["Output", "atomic_write", "companion", "folder", "output", "outputs", "write_binary"]
