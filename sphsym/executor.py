"""The one place that hands out an executor for independent tasks (grid points, table cells,
realisations).

Every pool is a :class:`concurrent.futures.ProcessPoolExecutor` whose workers end when their
parent does: on Linux each worker asks the kernel for SIGTERM at its parent's death
(``prctl(PR_SET_PDEATHSIG)``), and every worker also checks, between tasks, that its parent
is still the process that started it.  A killed ``sphsym run`` or ``table`` therefore leaves
no worker computing for nobody (seen before: 17 minutes).  Code that fans out asks for
:func:`pool` and uses only ``map``, so another executor with the same interface takes its
place here: when a Dask scheduler is named (``--scheduler tcp://HOST:PORT`` on the command
line, or ``$SPHSYM_SCHEDULER``), :func:`pool` returns a :class:`DaskExecutor` on it instead.
The tasks and so the rows are the same whichever executor ran them; Dask retries a task
whose worker was lost (twice) instead of failing the run.
"""

from __future__ import annotations

import os
import re
import signal
import socket
import sys
import threading
from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import Executor, InvalidStateError  # ProcessPoolExecutor (multiprocessing, 30 ms) only in pool()
from typing import Any

from sphsym.errors import InputError

_PR_SET_PDEATHSIG = 1
_parent: int | None = None


def _die_with_parent(parent: int) -> None:
    """Worker initializer: SIGTERM when the parent dies (Linux), and remember the parent."""
    global _parent
    _parent = parent
    if sys.platform.startswith("linux"):
        try:
            import ctypes  # lazy: 3 ms (-X importtime) on every start; only a pool worker asks

            libc = ctypes.CDLL(None, use_errno=True)
            libc.prctl(_PR_SET_PDEATHSIG, signal.SIGTERM, 0, 0, 0)
        except (OSError, AttributeError):  # no prctl: the check in orphaned() still ends the work
            pass
    if os.getppid() != parent:  # the parent died before the request took effect
        os._exit(1)


def orphaned() -> bool:
    """True in a worker whose parent is gone (for long tasks to stop early)."""
    return _parent is not None and os.getppid() != _parent


#: Where the Dask scheduler's address is read from (the command line's --scheduler sets it).
SCHEDULER_ENV = "SPHSYM_SCHEDULER"
#: Retries of a task whose worker was lost.
RETRIES = 2


#: A scheduler address: tcp://HOST:PORT only (a host name, IPv4 or [IPv6] literal, a port), no path.
_ADDRESS = re.compile(r"tcp://(?P<host>[A-Za-z0-9][A-Za-z0-9.\-]{0,252}|\[[0-9A-Fa-f:.]{2,45}\]):(?P<port>[0-9]{1,5})")
#: Seconds to wait for the scheduler's port before saying it cannot be reached.
CONNECT_SECONDS = 2.0


def parse_address(text: str, where: str) -> tuple[str, int]:
    """(host, port) of ``text``, which must be tcp://HOST:PORT; InputError naming ``where`` else."""
    match = _ADDRESS.fullmatch(text)
    port = int(match.group("port")) if match else 0
    if not match or not 1 <= port <= 65535:
        shown = repr(text[:60]).encode("ascii", "backslashreplace").decode()
        raise InputError(f"{where} = {shown} is not a scheduler address; give tcp://HOST:PORT (as printed by "
                         "'dask scheduler'), or unset it for local processes")
    return match.group("host").strip("[]"), port


def scheduler() -> str | None:
    """The Dask scheduler to use, or None (local processes); a malformed address is an
    InputError (parsed before any work or any connection)."""
    address = os.environ.get(SCHEDULER_ENV, "").strip()
    if not address:
        return None
    parse_address(address, f"${SCHEDULER_ENV}")
    return address


def reachable(address: str) -> None:
    """Refuse, within :data:`CONNECT_SECONDS`, a scheduler whose port does not answer (Dask's own
    client would wait 20 s and then print a traceback from its destructor)."""
    host, port = parse_address(address, "the scheduler")
    try:
        socket.create_connection((host, port), timeout=CONNECT_SECONDS).close()
    except OSError as exc:
        raise InputError(f"cannot reach the Dask scheduler at {address} ({exc.strerror or 'no answer'}); start "
                         "one with 'dask scheduler' and workers with 'dask worker ADDRESS'") from None


def distributed() -> bool:
    """True when independent tasks go to a Dask scheduler (then even small grids are sent)."""
    return scheduler() is not None


class DaskExecutor(Executor):
    """``map`` over a ``dask.distributed`` Client: results in the order of the inputs, each
    task retried on another worker if its worker is lost."""

    def __init__(self, address: str) -> None:
        reachable(address)
        try:
            import distributed  # lazy and optional: 2.2 s (-X importtime); only --scheduler asks
        except ImportError:
            raise InputError(f"a Dask scheduler is named ({address}) but dask.distributed is not installed; "
                             "install it with: pip install 'sphsym[dask]' (or unset SPHSYM_SCHEDULER)") from None
        refused = _refused(address)
        if refused is not None:
            raise InputError(f"cannot reach the Dask scheduler at {address}: {refused}; start one with "
                             "'dask scheduler' and workers with 'dask worker ADDRESS'")
        try:
            self.client = distributed.Client(address, timeout=20, set_as_default=False)
        except (OSError, TimeoutError, ValueError) as exc:
            raise InputError(f"cannot reach the Dask scheduler at {address}: {exc}; start one with "
                             "'dask scheduler' and workers with 'dask worker ADDRESS'") from None

    def map(self, fn: Callable, *iterables: Iterable, timeout: float | None = None,
            chunksize: int = 1) -> Iterator[Any]:
        futures = self.client.map(fn, *iterables, pure=False, retries=RETRIES)
        return iter(self.client.gather(futures))

    def submit(self, fn: Callable, /, *args: Any, **kwargs: Any) -> Any:
        return self.client.submit(fn, *args, pure=False, retries=RETRIES, **kwargs)

    def shutdown(self, wait: bool = True, *, cancel_futures: bool = False) -> None:
        self.client.close()


def _refused(address: str) -> str | None:
    """Why a tcp://HOST:PORT address refuses a connection, or None: a closed port answers at
    once, so it is told at once instead of after Client's 20 s of retries (a host that does
    not answer is left to Client's own timeout)."""
    from urllib.parse import urlsplit  # lazy: 40 ms (-X importtime) on every start; only --scheduler asks

    if not address.startswith("tcp://"):
        return None
    try:
        parts = urlsplit(address)
        host, port = parts.hostname, parts.port
    except ValueError:
        return None
    if not host or port is None:
        return None
    try:
        socket.create_connection((host, port), timeout=5).close()
    except ConnectionRefusedError as exc:
        return f"connection refused ({exc.strerror})"
    except OSError:
        return None
    return None


def pool(workers: int) -> Executor:
    """A process pool of ``workers`` whose workers end with this process, or the named Dask
    scheduler's executor (:func:`scheduler`)."""
    address = scheduler()
    if address is not None:
        return DaskExecutor(address)
    from concurrent.futures import ProcessPoolExecutor  # lazy: 39 ms (-X importtime); only pool() asks

    class Pool(ProcessPoolExecutor):
        """Leaving its ``with`` block by an exception (the budget ran out, Ctrl-C, a failed task)
        ends the workers at once and cancels the queued tasks, instead of waiting for the
        running ones (which could take the rest of a long task)."""

        def __exit__(self, kind: Any, exc: Any, tb: Any) -> bool:
            if kind is None:
                return bool(super().__exit__(kind, exc, tb))
            _quiet_manager(getattr(self, "_executor_manager_thread", None))
            for process in list((getattr(self, "_processes", None) or {}).values()):
                process.terminate()
            self.shutdown(wait=False, cancel_futures=True)
            return False

    return Pool(workers, initializer=_die_with_parent, initargs=(os.getpid(),))


#: The hook that was in place when :func:`_manager_hook` was installed (once per process).
_previous_hook: Callable[[Any], None] | None = None


def _manager_hook(args: Any) -> None:
    """threading.excepthook: an abandoned pool manager's InvalidStateError dropped, all else passed on."""
    if getattr(args.thread, "_sphsym_abandoned", False) and issubclass(args.exc_type, InvalidStateError):
        return
    (_previous_hook or threading.__excepthook__)(args)


def _quiet_manager(manager: Any) -> None:
    """Silence one known race of the pool's manager thread as the pool is abandoned: a worker's
    result that arrives for a future ``shutdown(cancel_futures=True)`` cancelled raises
    InvalidStateError in that thread (CPython 3.11's concurrent.futures), whose traceback then
    followed "sphsym: interrupted" at exit (seen after Ctrl-C to the main process alone).  Only
    that thread (marked here) and that error are dropped; the hook is installed once per process,
    not once per abandoned pool."""
    global _previous_hook
    if manager is None:
        return
    manager._sphsym_abandoned = True
    if threading.excepthook is not _manager_hook:
        _previous_hook = threading.excepthook
        threading.excepthook = _manager_hook


def workers(requested: int | None = None) -> int:
    """The number of workers to use: ``requested``, else every core."""
    return requested if requested is not None else (os.cpu_count() or 1)


__all__ = ["SCHEDULER_ENV", "DaskExecutor", "distributed", "orphaned", "parse_address", "pool", "reachable",
           "scheduler", "workers"]
