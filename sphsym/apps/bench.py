"""``sphsym bench``: runs the repository's ``benchmarks/`` package.

The benchmark code lives outside the engine (``benchmarks/speed.py``): it measures
the package and nothing in the package depends on it.  It is installed beside
``sphsym`` from a source checkout, so it is imported like any package.
"""

from __future__ import annotations

from types import ModuleType

from sphsym.errors import InputError


def load() -> ModuleType:
    try:
        from benchmarks import speed
    except ImportError:
        raise InputError("the benchmarks package is not installed; sphsym bench runs from a source checkout "
                         "(git clone, then pip install -e .)") from None
    return speed
