"""The suite's own process setup (tests/conftest.py): what it sets must have reached the libraries."""

from __future__ import annotations

import ctypes
import os
from pathlib import Path

import numpy as np
import pytest


def _loaded_openblas() -> Path | None:
    """The OpenBLAS numpy loaded into this process (its wheel's bundled copy), from /proc/self/maps."""
    maps = Path("/proc/self/maps")
    if not maps.exists():
        return None
    np.ones((2, 2)) @ np.ones((2, 2))  # numpy's BLAS is loaded with numpy; this only makes sure it is used
    paths = {line.split()[-1] for line in maps.read_text().splitlines() if "openblas" in line.rsplit("/", 1)[-1]}
    numpys = sorted(p for p in paths if "numpy" in p)
    return Path(numpys[0]) if numpys else None


def test_numpys_blas_runs_the_thread_count_conftest_set():
    """conftest sets OPENBLAS_NUM_THREADS before numpy is imported; had numpy been imported first (a
    plugin, an import moved above the setting) OpenBLAS would run a thread per core and oversubscribe
    the cores the pytest-xdist workers share. The library itself is asked."""
    path = _loaded_openblas()
    if path is None:
        pytest.skip("no OpenBLAS from numpy's wheel in this process (another BLAS, or not Linux)")
    lib = ctypes.CDLL(str(path))
    getter = next((getattr(lib, n) for n in ("scipy_openblas_get_num_threads64_", "openblas_get_num_threads64_",
                                               "openblas_get_num_threads") if hasattr(lib, n)), None)
    if getter is None:
        pytest.skip(f"{path.name} exports no get_num_threads")
    getter.restype = ctypes.c_int
    assert getter() == int(os.environ["OPENBLAS_NUM_THREADS"])
