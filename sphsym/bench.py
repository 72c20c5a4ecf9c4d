"""``sphsym bench``: finds the repository's ``benchmarks/`` and runs it.

The benchmark code lives outside the engine (``benchmarks/speed.py``): it measures
the package and nothing in the package depends on it.
"""

from __future__ import annotations

import importlib
import sys
from pathlib import Path
from types import ModuleType

from .inputs import InputError


def load() -> ModuleType:
    root = Path(__file__).resolve().parents[1]
    if not (root / "benchmarks" / "speed.py").is_file():
        raise InputError(f"benchmarks/ not found next to {Path(__file__).parent}; "
                         "sphsym bench runs from a source checkout (git clone, pip install -e .)")
    if str(root) not in sys.path:
        sys.path.insert(0, str(root))
    return importlib.import_module("benchmarks.speed")
