"""The budget of a command, enforced while it runs (``--budget SECONDS``).

:mod:`sphsym.api.cost` refuses work *estimated* beyond the budget before it starts; an
estimate can be wrong by a factor of 40 (a shape with ``abs(cos(theta))`` is a harder
integrand than the fits saw), so the budget also holds while the work runs: the command
line calls :func:`start`, which arms a wall-clock timer (``SIGALRM``); when it fires, the
main thread raises :class:`BudgetExceeded` at its next Python instruction, which unwinds
the work (process pools are terminated, temporary files removed: nothing half-written) and
the command exits with status 4 and one line, ``budget exceeded after N s (--budget B);
finished: ...``, saying what was done (:func:`done` keeps that summary).  The long loops
also call :func:`check` (the certify loop between precision steps, the quadratures'
integrands), so a thread or a worker that the signal cannot reach stops too.

Wall-clock time, not CPU time: the budget is how long the user waits, workers included.  A
single call into C (one step of an arb integral at tens of thousands of bits) is stopped
when it returns to Python.  Python callers of the API never get a deadline: only
:func:`start` sets one, and the command line clears it when the command ends.
"""

from __future__ import annotations

import logging  # noqa: F401 - imported first, so its at-fork hooks run inside ours (below)
import os
import signal
import sys
import threading
import time
from typing import Any

from sphsym.errors import BudgetExceeded

_state: dict[str, Any] = {"start": None, "budget": None, "done": "", "inner": "", "previous": None}
#: Seconds between repeats of the alarm once the budget has run out, until :func:`stop`.  Python
#: drops an exception raised where it cannot propagate (an ``os.fork`` at-fork callback, a
#: ``__del__``): seen, ``sphsym lattice`` forking its pool as the alarm fired, the budget's raise
#: lost in ``logging._releaseLock`` and the command running on.  A repeat raises it again.
REPEAT_SECONDS = 0.25


def _forking(flag: bool) -> None:
    _state["forking"] = flag


# While os.fork runs its at-fork callbacks (logging's lock, registered before ours, runs inside
# ours: "before" hooks run last-registered first, "after" hooks first-registered first), the alarm
# does not raise: Python would drop the exception there (pytest reports it as unraisable); the
# repeat raises it a quarter second later, outside the fork.
if hasattr(os, "register_at_fork"):
    os.register_at_fork(before=lambda: _forking(True), after_in_parent=lambda: _forking(False),
                        after_in_child=lambda: _forking(False))


def start(budget: float) -> None:
    """Hold the rest of this command to ``budget`` seconds of wall-clock time from now."""
    stop()
    _state.update(start=time.monotonic(), budget=float(budget), done="", inner="")
    if hasattr(signal, "setitimer") and threading.current_thread() is threading.main_thread():
        _state["previous"] = signal.signal(signal.SIGALRM, _alarm)
        signal.setitimer(signal.ITIMER_REAL, float(budget))


def stop() -> None:
    """No deadline any more (the command ended): the timer is cancelled, the handler restored."""
    if _state["budget"] is not None and hasattr(signal, "setitimer") \
            and threading.current_thread() is threading.main_thread():
        signal.setitimer(signal.ITIMER_REAL, 0)
        if _state["previous"] is not None:
            signal.signal(signal.SIGALRM, _state["previous"])
    _state.update(start=None, budget=None, done="", inner="", previous=None)


def done(summary: str, *, inner: bool = False) -> None:
    """What the command has finished so far, for the message if the budget runs out: its tasks
    (grid points, table cells), or with ``inner`` the steps of the value under way (precision
    steps, quadratures), which a finished task clears."""
    if _state["budget"] is not None:
        if inner:
            _state["inner"] = summary
        else:
            _state.update(done=summary, inner="")


def check() -> None:
    """Raise :class:`BudgetExceeded` when the deadline has passed (cheap: one clock read)."""
    budget = _state["budget"]
    if budget is not None and time.monotonic() - _state["start"] > budget:
        raise exceeded()


def exceeded() -> BudgetExceeded:
    elapsed = time.monotonic() - (_state["start"] or time.monotonic())
    finished = "; ".join(filter(None, (_state["done"], _state["inner"] and f"of the value under way {_state['inner']}")))
    return BudgetExceeded(f"budget exceeded after {elapsed:.0f} s (--budget {_state['budget']:g}); finished: "
                          f"{finished or 'nothing yet'}; give a larger --budget to finish")


def _alarm(signum: int, frame: object) -> None:
    signal.setitimer(signal.ITIMER_REAL, REPEAT_SECONDS)  # again, in case this raise is lost
    if _state.get("forking") or isinstance(sys.exc_info()[1], BudgetExceeded):
        return  # inside a fork's callbacks, or the first is unwinding the work (a finally, an except)
    raise exceeded()


__all__ = ["BudgetExceeded", "check", "done", "exceeded", "start", "stop"]
