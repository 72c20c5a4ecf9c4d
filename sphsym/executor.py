"""The one place that hands out an executor for independent tasks (grid points, table cells,
realisations).

Every pool is a :class:`concurrent.futures.ProcessPoolExecutor` whose workers end when their
parent does: on Linux each worker asks the kernel for SIGTERM at its parent's death
(``prctl(PR_SET_PDEATHSIG)``), and every worker also checks, between tasks, that its parent
is still the process that started it.  A killed ``sphsym run`` or ``table`` therefore leaves
no worker computing for nobody (seen before: 17 minutes).  Code that fans out asks for
:func:`pool` and uses only ``submit``/``map``, so another executor with the same interface
(a Dask client's, say) can take its place here.
"""

from __future__ import annotations

import os
import signal
import sys
from concurrent.futures import Executor, ProcessPoolExecutor

_PR_SET_PDEATHSIG = 1
_parent: int | None = None


def _die_with_parent(parent: int) -> None:
    """Worker initializer: SIGTERM when the parent dies (Linux), and remember the parent."""
    global _parent
    _parent = parent
    if sys.platform.startswith("linux"):
        try:
            import ctypes

            libc = ctypes.CDLL(None, use_errno=True)
            libc.prctl(_PR_SET_PDEATHSIG, signal.SIGTERM, 0, 0, 0)
        except (OSError, AttributeError):  # no prctl: the check in orphaned() still ends the work
            pass
    if os.getppid() != parent:  # the parent died before the request took effect
        os._exit(1)


def orphaned() -> bool:
    """True in a worker whose parent is gone (for long tasks to stop early)."""
    return _parent is not None and os.getppid() != _parent


def pool(workers: int) -> Executor:
    """A process pool of ``workers`` whose workers end with this process."""
    return ProcessPoolExecutor(workers, initializer=_die_with_parent, initargs=(os.getpid(),))


def workers(requested: int | None = None) -> int:
    """The number of workers to use: ``requested``, else every core."""
    return requested if requested is not None else (os.cpu_count() or 1)


__all__ = ["orphaned", "pool", "workers"]
