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
"""

from __future__ import annotations

import contextlib
import os
import subprocess
import sys
import tempfile
import traceback
from collections.abc import Iterator, Mapping
from pathlib import Path


@contextlib.contextmanager
def _redirected() -> Iterator[tuple[tempfile._TemporaryFileWrapper, tempfile._TemporaryFileWrapper]]:
    out, err = tempfile.TemporaryFile(), tempfile.TemporaryFile()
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


def sphsym(*args: object, cwd: str | Path | None = None, env: Mapping[str, str] | None = None,
           timeout: float | None = None) -> subprocess.CompletedProcess:
    """What ``subprocess.run([sys.executable, "-m", "sphsym", *args], capture_output=True,
    text=True, cwd=cwd, env=env)`` returns, computed in this process (``timeout`` is accepted for
    the same call shape and left to pytest-timeout)."""
    from sphsym.apps.cli import main

    argv = [str(a) for a in args]
    status: int
    with _environment(env, cwd), _redirected() as (out, err):
        try:
            status = int(main(argv) or 0)
        except SystemExit as stop:  # argparse's usage errors, --help, --version
            code = stop.code
            status = code if isinstance(code, int) else (0 if code is None else 1)
            if not isinstance(code, int) and code is not None:
                print(code, file=sys.stderr)
        except BaseException:  # noqa: BLE001 (a crash: the interpreter's own report)
            traceback.print_exc()
            status = 1
    out.seek(0)
    err.seek(0)
    stdout, stderr = out.read().decode("utf-8", "replace"), err.read().decode("utf-8", "replace")
    return subprocess.CompletedProcess([sys.executable, "-m", "sphsym", *argv], status, stdout, stderr)
