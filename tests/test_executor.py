"""Pool workers end when their parent does (issue 19, item 10)."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time

import pytest

pytestmark = pytest.mark.skipif(not sys.platform.startswith("linux"), reason="PR_SET_PDEATHSIG is Linux's")

PARENT = textwrap.dedent("""
    import os, sys, time
    from sphsym.executor import pool

    def work(_):
        # One write(2) of a few bytes to a pipe is atomic: print's two writes (the number, then
        # the newline) from the two workers interleaved under load (two pids on one line).
        os.write(1, f"{os.getpid()}\\n".encode())
        time.sleep(120)

    with pool(2) as ex:
        list(ex.map(work, range(2)))
""")


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    with open(f"/proc/{pid}/stat") as fh:  # a zombie is dead for our purpose
        return fh.read().split()[2] != "Z"


@pytest.mark.parametrize("sig", [signal.SIGKILL, signal.SIGTERM])
def test_workers_end_when_the_parent_is_killed(sig):
    parent = subprocess.Popen([sys.executable, "-c", PARENT], stdout=subprocess.PIPE, text=True)
    workers = [int(parent.stdout.readline()) for _ in range(2)]
    assert all(_alive(w) for w in workers)
    parent.send_signal(sig)
    parent.wait(timeout=30)
    deadline = time.monotonic() + 20
    while time.monotonic() < deadline and any(_alive(w) for w in workers):
        time.sleep(0.1)
    left = [w for w in workers if _alive(w)]
    for w in left:
        os.kill(w, signal.SIGKILL)
    assert not left, f"workers {left} outlived their parent"


def test_an_abandoned_pool_quiets_only_its_manager_and_the_hook_is_installed_once(monkeypatch):
    import threading
    from concurrent.futures import InvalidStateError
    from types import SimpleNamespace

    from sphsym import executor

    seen = []
    monkeypatch.setattr(threading, "excepthook", lambda args: seen.append(args.exc_type))
    monkeypatch.setattr(executor, "_previous_hook", None)
    first, second, other = threading.Thread(), threading.Thread(), threading.Thread()
    executor._quiet_manager(first)
    hook = threading.excepthook
    executor._quiet_manager(second)
    assert threading.excepthook is hook is executor._manager_hook  # once, not a wrapper per pool
    hook(SimpleNamespace(thread=first, exc_type=InvalidStateError))
    hook(SimpleNamespace(thread=other, exc_type=InvalidStateError))
    hook(SimpleNamespace(thread=second, exc_type=ValueError))
    assert seen == [InvalidStateError, ValueError]
