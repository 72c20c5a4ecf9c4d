"""The package version, kept apart so that low modules (the cache key) need not import the package face."""

from __future__ import annotations

import subprocess
from functools import lru_cache
from pathlib import Path

__version__ = "0.1.0"


@lru_cache(maxsize=1)
def source_commit() -> str:
    """The git commit of the sources this package runs from (with ``+modified`` when its files
    differ from it), or ``unknown`` outside a checkout: what a generated file names as its origin."""
    here = Path(__file__).resolve().parent
    try:
        head = subprocess.run(["git", "-C", str(here), "rev-parse", "HEAD"], capture_output=True, text=True,
                              timeout=10, check=True).stdout.strip()
        dirty = subprocess.run(["git", "-C", str(here), "status", "--porcelain", "--", "."], capture_output=True,
                               text=True, timeout=10, check=True).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return "unknown"
    return head[:12] + ("+modified" if dirty else "") if head else "unknown"
