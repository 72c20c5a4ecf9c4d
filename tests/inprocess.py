"""``python -m sphsym ARGS`` run inside the test's process, for tests whose subject is a command's
output, files and exit status rather than the process itself (issue 28: a fresh interpreter costs
1-3 s of imports, JIT compiles and derivations before the command's own work, and the suite ran
hundreds of them).

What stays a real subprocess: tests of the process as such (start-up time, signals, a closed or
ASCII terminal, what a cold process reads from a forged cache, concurrent first runs).

The command runs through ``sphsym.apps.cli.main`` with file descriptors 1 and 2 redirected, so
that what a child it starts (pdflatex, cc) writes is captured too, exactly as the subprocess's
``capture_output=True`` captured it. An exception that escapes ``main`` becomes status 1 and its
traceback on stderr, as the interpreter would print it, so "no traceback" assertions still fail.

``fresh=True`` stands in for the fresh process of a test about what the disk cache holds (a forged
or planted entry): the command runs in a fork of the test's process whose every in-memory cache of
sphsym is emptied first (what this process derived, checked or trusted, ``sphsym.clear_caches()``)
together with the warnings said once per process; nothing the command read from a forged folder
outlives it, and the test process keeps its own caches (no start-up imports, no derivations lost).
:func:`python` is the same for ``python -c CODE``. Each test file that uses them keeps at least one
real process per kind of forgery, so the emulation itself is checked against the real thing.
"""

from __future__ import annotations

import contextlib
import os
import subprocess
import sys
import tempfile
import traceback
from collections.abc import Callable, Iterator, Mapping
from pathlib import Path


@contextlib.contextmanager
def _redirected(files: tuple | None = None) -> Iterator[tuple[tempfile._TemporaryFileWrapper,
                                                             tempfile._TemporaryFileWrapper]]:
    out, err = files or (tempfile.TemporaryFile(), tempfile.TemporaryFile())
    streams = sys.stdout, sys.stderr
    for stream in streams:
        stream.flush()
    saved = os.dup(1), os.dup(2)
    try:
        os.dup2(out.fileno(), 1)
        os.dup2(err.fileno(), 2)
        sys.stdout = open(1, "w", encoding="utf-8", closefd=False)  # noqa: SIM115 (restored below)
        sys.stderr = open(2, "w", encoding="utf-8", closefd=False)  # noqa: SIM115
        yield out, err
    finally:
        for stream in (sys.stdout, sys.stderr):
            with contextlib.suppress(Exception):
                stream.flush()
        sys.stdout, sys.stderr = streams
        os.dup2(saved[0], 1)
        os.dup2(saved[1], 2)
        os.close(saved[0])
        os.close(saved[1])


@contextlib.contextmanager
def _environment(env: Mapping[str, str] | None, cwd: str | Path | None) -> Iterator[None]:
    before, here = dict(os.environ), os.getcwd()
    try:
        if env is not None:
            os.environ.clear()
            os.environ.update(env)
        if cwd is not None:
            os.chdir(cwd)
        yield
    finally:
        os.environ.clear()
        os.environ.update(before)
        os.chdir(here)


#: What a process remembers beside its caches (module, name of a set or dict): emptied by :func:`forget`.
#: tests/test_inprocess.py checks it against tests/test_caches.py's list of module-level containers.
PROCESS_STATE: tuple[tuple[str, str], ...] = (("sphsym.symbolic.cache", "_warned"),)


def forget() -> None:
    """What a fresh process would not remember: sphsym's in-memory caches (derivations, programs,
    the entries checked or trusted in this process, ``sphsym.clear_caches()``) and
    :data:`PROCESS_STATE` (the cache warnings said once per process)."""
    import importlib

    import sphsym

    sphsym.clear_caches()
    for module, name in PROCESS_STATE:
        getattr(importlib.import_module(module), name).clear()


def _status(body: Callable[[], object]) -> int:
    """``body()``'s exit status as the interpreter would give it, its crash reported on stderr."""
    try:
        return int(body() or 0)  # type: ignore[call-overload]
    except SystemExit as stop:  # argparse's usage errors, --help, --version, sys.exit()
        code = stop.code
        if not isinstance(code, int) and code is not None:
            print(code, file=sys.stderr)
        return code if isinstance(code, int) else (0 if code is None else 1)
    except BaseException:  # noqa: BLE001 (a crash: the interpreter's own report)
        traceback.print_exc()
        return 1


def _completed(argv: list[str], body: Callable[[], object], cwd: str | Path | None, env: Mapping[str, str] | None,
               fresh: bool) -> subprocess.CompletedProcess:
    if fresh:
        return _forked(argv, body, cwd, env)
    with _environment(env, cwd), _redirected() as (out, err):
        status = _status(body)
    return _read(argv, status, out, err)


def _read(argv: list[str], status: int, out: tempfile._TemporaryFileWrapper,
          err: tempfile._TemporaryFileWrapper) -> subprocess.CompletedProcess:
    out.seek(0)
    err.seek(0)
    stdout, stderr = out.read().decode("utf-8", "replace"), err.read().decode("utf-8", "replace")
    return subprocess.CompletedProcess(argv, status, stdout, stderr)


def _forked(argv: list[str], body: Callable[[], object], cwd: str | Path | None,
            env: Mapping[str, str] | None) -> subprocess.CompletedProcess:
    """``fresh=True``: the command in a fork of this process whose in-memory state is emptied first
    (:func:`forget`), so it remembers what a fresh process would (nothing) without a new
    interpreter's imports; this process's own caches are left as they were (emptying them here made
    every later test of the worker derive again: the suite's CPU rose by what these tests saved)."""
    out, err = tempfile.TemporaryFile(), tempfile.TemporaryFile()  # shared with the child by descriptor
    sys.stdout.flush()
    sys.stderr.flush()
    read, write = os.pipe()
    pid = os.fork()
    if pid == 0:  # the child: its status through the pipe, then gone without pytest's exit handlers
        try:
            os.close(read)
            forget()
            with _environment(env, cwd), _redirected((out, err)):
                status = _status(body)
            os.write(write, str(status).encode())
        finally:
            os._exit(0)
    os.close(write)
    with os.fdopen(read, "rb") as pipe:
        report = pipe.read().decode()
    os.waitpid(pid, 0)
    return _read(argv, int(report) if report else 1, out, err)


def sphsym(*args: object, cwd: str | Path | None = None, env: Mapping[str, str] | None = None,
           timeout: float | None = None, fresh: bool = False) -> subprocess.CompletedProcess:
    """What ``subprocess.run([sys.executable, "-m", "sphsym", *args], capture_output=True,
    text=True, cwd=cwd, env=env)`` returns, computed in this process (``timeout`` is accepted for
    the same call shape and left to pytest-timeout; ``fresh``: see the module's docstring)."""
    from sphsym.apps.cli import main

    argv = [str(a) for a in args]
    return _completed([sys.executable, "-m", "sphsym", *argv], lambda: main(argv), cwd, env, fresh)


def python(code: str, *args: object, cwd: str | Path | None = None, env: Mapping[str, str] | None = None,
           timeout: float | None = None, fresh: bool = False) -> subprocess.CompletedProcess:
    """What ``subprocess.run([sys.executable, "-c", code, *args], ...)`` returns, the code run in
    this process in a namespace of its own (``__name__ == "__main__"``, ``sys.argv`` as ``-c`` sets it)."""
    argv = ["-c", *(str(a) for a in args)]

    def body() -> None:
        saved = sys.argv
        sys.argv = argv
        try:
            exec(compile(code, "<string>", "exec"), {"__name__": "__main__", "__builtins__": __builtins__})
        finally:
            sys.argv = saved

    return _completed([sys.executable, "-c", code, *argv[1:]], body, cwd, env, fresh)
