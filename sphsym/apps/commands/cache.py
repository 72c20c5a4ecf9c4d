"""``sphsym cache``: where the disk cache of derivations is, and emptying it (kept light: no SymPy)."""

from __future__ import annotations

import argparse

from sphsym.api import cache
from sphsym.model import inputs


def cache_command(args: argparse.Namespace) -> int:
    if args.action == "path":
        print(cache.cache_dir() or "disabled (SPHSYM_CACHE_DIR=off)")
        return 0
    try:
        n = cache.clear()
    except OSError as exc:
        raise inputs.InputError(f"cannot clear the cache: {exc.strerror or exc} ({exc.filename})") from None
    print(f"removed {n} cached entries from {cache.cache_dir()}")
    return 0
