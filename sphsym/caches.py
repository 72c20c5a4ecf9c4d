"""Every in-memory cache of the package, emptied at once: :func:`clear_caches`.

Each cache is owned by the object it serves (an ``lru_cache`` on the function, a memo dict
beside it); this module only finds them.  The function-level caches are found by walking the
loaded ``sphsym`` modules (an ``lru_cache`` at module level, or on a class), so a new one is
cleared without being listed here; the plain memo dicts are listed in :data:`MEMOS` by name.
The disk cache is not touched (``sphsym cache clear`` empties it), but what this process
remembered of it (the entries it checked or built, hence trusted) is: after a clear, an entry is
checked again as in a fresh process.  A ``cached_property`` belongs to its instance and goes with
it.  ``tests/test_caches.py`` reads the source for every ``lru_cache`` and every module-level empty
container, so a memo not found here fails a test.
"""

from __future__ import annotations

import sys
from collections.abc import Iterator

#: Module -> names of its plain memos (module-level dicts and sets of what this process derived or asked).
MEMOS: dict[str, tuple[str, ...]] = {
    "sphsym.symbolic.cache": ("_verified", "_derived_here"),
    "sphsym.symbolic.store": ("_DISK", "_REDERIVED"),
    "sphsym.symbolic.integrand": ("_DERIVED",),
    "sphsym.symbolic.programs": ("_KEPT",),
    "sphsym.api.values": ("_PREPARED", "_ASKED"),
    "sphsym.api.lean": ("PLANS",),
    "sphsym.api.fast": ("_PROGRAMS", "_INTEGRANDS"),
    "sphsym.evaluation.pieces": ("_KERNELS",),
    "sphsym.evaluation.estimate": ("_POWERS",),
    "sphsym.ledger.run": ("_COMPUTED",),
}


def _cached_functions() -> Iterator[object]:
    for name, module in list(sys.modules.items()):
        if not (name == "sphsym" or name.startswith("sphsym.")) or module is None:
            continue
        for value in list(vars(module).values()):
            owners = [value, *vars(value).values()] if isinstance(value, type) else [value]
            for obj in owners:
                target = getattr(obj, "__func__", obj)  # a staticmethod/classmethod's function
                if callable(getattr(target, "cache_clear", None)) and callable(getattr(target, "cache_info", None)):
                    yield target


def cache_entries() -> int:
    """How many entries the in-memory caches hold now (what :func:`clear_caches` would free)."""
    seen: set[int] = set()
    total = 0
    for fn in _cached_functions():
        if id(fn) not in seen:
            seen.add(id(fn))
            total += fn.cache_info().currsize  # type: ignore[attr-defined]
    for module, names in MEMOS.items():
        mod = sys.modules.get(module)
        total += sum(len(getattr(mod, n, {})) for n in names) if mod is not None else 0
    return total


def clear_caches() -> int:
    """Empty every in-memory cache of the loaded sphsym modules; returns how many entries were freed.

    Examples
    --------
    >>> import sphsym
    >>> _ = sphsym.value("dvx", "2", digits=10)
    >>> sphsym.clear_caches() > 0, sphsym.cache_entries()
    (True, 0)
    """
    freed = cache_entries()
    seen: set[int] = set()
    for fn in _cached_functions():
        if id(fn) not in seen:
            seen.add(id(fn))
            fn.cache_clear()  # type: ignore[attr-defined]
    for module, names in MEMOS.items():
        mod = sys.modules.get(module)
        for n in names if mod is not None else ():
            getattr(mod, n).clear()
    return freed


__all__ = ["MEMOS", "cache_entries", "clear_caches"]
