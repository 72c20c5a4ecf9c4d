"""Progress on long work, on stderr: a live line on a terminal, a line every few
seconds otherwise (CI logs, pipes), nothing when switched off."""

from __future__ import annotations

import sys
import time


class Progress:
    """``with Progress(total, "check", show=None) as p: p.step(i, name)``.

    ``show=None`` means "always report": live on a terminal, every ``every`` seconds
    elsewhere; ``False`` silences it.
    """

    def __init__(self, total: int, label: str, *, show: bool | None = None, every: float = 5.0) -> None:
        self.total, self.label, self.every = total, label, every
        self.enabled = show is not False
        self.live = self.enabled and sys.stderr.isatty()
        self.start = self.last = time.monotonic()

    def step(self, done: int, what: str = "") -> None:
        if not self.enabled:
            return
        now = time.monotonic()
        if self.live:
            print(f"\r[{done}/{self.total}] {what:<40}", end="", file=sys.stderr, flush=True)
        elif now - self.last >= self.every:
            self.last = now
            print(f"sphsym: {self.label} {done}/{self.total} {what} ({now - self.start:.0f} s)",
                  file=sys.stderr, flush=True)

    def __enter__(self) -> Progress:
        return self

    def __exit__(self, *exc: object) -> None:
        if self.live:
            print("\r" + " " * 60 + "\r", end="", file=sys.stderr, flush=True)


__all__ = ["Progress"]
