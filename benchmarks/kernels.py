"""Particle kernels: sphsym.kernel_gradient and the exported C kernel against the hand-written numba
loops of benchmarks/hand_kernel.py on the same offsets.
"""

from __future__ import annotations

import subprocess
import tempfile
from fractions import Fraction
from pathlib import Path

import numpy as np

from sphsym.model.conventions import ALL


def exported_against_hand_written(*, n: int = 2_000_000, omega: str = "2", repeats: int = 3) -> dict | None:
    """CPU time of the exported C (sphsym_grad_w_array through ctypes) against
    benchmarks/hand_kernel.py on the same offsets; None without a C compiler."""
    import ctypes
    import shutil

    from sphsym.benchmarks import hand_kernel

    from sphsym.api.export import export_kernel
    from sphsym.api.particles import best_cpu, kernel
    from sphsym.model.setting import make_setting

    if shutil.which("cc") is None:
        return None
    rng, cases = np.random.default_rng(1), []
    pointer = ctypes.POINTER(ctypes.c_double)
    with tempfile.TemporaryDirectory() as tmp:
        for profile, conv in ((p, c) for p, c in HAND_CASES if c == "chain-volume-full"):
            source = Path(tmp) / f"{profile}.c"
            source.write_text(export_kernel(make_setting(profile=profile, convention=conv), "c", values={"omega": omega}))
            subprocess.run(["cc", "-O2", "-shared", "-fPIC", "-o", str(source.with_suffix(".so")), str(source), "-lm"],
                           check=True)
            lib = ctypes.CDLL(str(source.with_suffix(".so")))
            lib.sphsym_grad_w_array.argtypes = [ctypes.c_long, pointer, ctypes.c_double, pointer]
            reach = kernel(omega, conv, profile).reach
            d = np.ascontiguousarray(rng.uniform(-2.2 * reach, 2.2 * reach, size=(n, 3)))
            out = np.empty((n, 3))

            def ours(d=d, out=out, lib=lib) -> None:
                lib.sphsym_grad_w_array(len(d), d.ctypes.data_as(pointer), 1.0, out.ctypes.data_as(pointer))

            hand_kernel.gradients(d[:8], float(Fraction(omega)), 1.0, profile)
            mine = best_cpu(ours, repeats)
            hand = best_cpu(lambda d=d, profile=profile: hand_kernel.gradients(d, float(Fraction(omega)), 1.0, profile),
                            repeats)
            cases.append({"profile": profile, "ratio": mine / hand, "ours_per_s": n / mine, "hand_per_s": n / hand})
    return {"n": n, "cases": cases, "ratio": max(c["ratio"] for c in cases)}


#: The (profile, convention) pairs timed against a hand-written loop: every vector-field
#: convention (jacobian chain) for the cubic spline and Wendland C2, each against its own loop in
#: benchmarks/hand_kernel.py (volume and det, ratio and full, are one field on the paper's
#: ellipsoid, det G = 1: one loop serves those four).
HAND_CASES = tuple((profile, c.code) for c in ALL if c.is_vector_field
                   for profile in ("monaghan-lattanzio", "wendland-c2"))
#: Conventions timed against the numpy path only (no hand-written loop of theirs): none.
OTHER_CONVENTIONS: tuple[str, ...] = ()


def against_hand_written(*, n: int = 2_000_000, omega: str = "2", repeats: int = 3) -> dict:
    """CPU time of sphsym's compiled gradient against its own hand-written loop
    (benchmarks/hand_kernel.py) on the same offsets, per profile and convention (both compiled
    before timing; best of ``repeats``, the two interleaved so that a load spike hits both), with
    the numpy path and the fused moment sum beside it; the other conventions (none now) against
    the numpy path alone."""
    from sphsym.benchmarks import hand_kernel

    from sphsym.api.compiled_kernel import gradients, moment_sums
    from sphsym.api.particles import best_cpu, kernel

    rng = np.random.default_rng(1)
    w = float(Fraction(omega))
    cases = []
    for profile, conv in HAND_CASES:
        ker = kernel(omega, conv, profile)
        d = rng.uniform(-2.2 * ker.reach, 2.2 * ker.reach, size=(n, 3))
        gradients(ker.setting, d[:8], 1.0)
        moment_sums(ker.setting, d[:8], 1.0)
        hand_kernel.gradients(d[:8], w, 1.0, profile, conv)
        ours = hand = float("inf")
        for _ in range(5 * repeats):  # 15 ms a call: cheap rounds, and the least of many is the loop's own time
            ours = min(ours, best_cpu(lambda: gradients(ker.setting, d, 1.0), 1))
            hand = min(hand, best_cpu(lambda: hand_kernel.gradients(d, w, 1.0, profile, conv), 1))
        numpy_path = best_cpu(lambda: [_numpy_component(ker, d, k) for k in range(3)], repeats)
        a, b = gradients(ker.setting, d, 1.0), hand_kernel.gradients(d, w, 1.0, profile, conv)
        ok = np.isfinite(a) & np.isfinite(b)
        diff = float(np.max(np.abs(a[ok] - b[ok])) / max(np.max(np.abs(b[ok])), 1e-300))
        fused = best_cpu(lambda: moment_sums(ker.setting, d, 1.0), repeats)
        cases.append({"profile": profile, "convention": conv, "ours_per_s": n / ours, "hand_per_s": n / hand,
                      "numpy_per_s": n / numpy_path, "ratio": ours / hand, "max_rel_diff": diff,
                      "fused_per_s": n / fused})
    others = []
    for conv in OTHER_CONVENTIONS:
        ker = kernel(omega, conv)
        d = rng.uniform(-2.2 * ker.reach, 2.2 * ker.reach, size=(n, 3))
        gradients(ker.setting, d[:8], 1.0)
        ours = best_cpu(lambda: gradients(ker.setting, d, 1.0), repeats)
        numpy_path = best_cpu(lambda: [_numpy_component(ker, d, k) for k in range(3)], repeats)
        others.append({"convention": conv, "ours_per_s": n / ours, "numpy_per_s": n / numpy_path})
    worst = max(cases, key=lambda c: c["ratio"])
    return {"n": n, "cases": cases, "others": others, "ratio": worst["ratio"], "worst": worst}


def _numpy_component(ker, d: np.ndarray, k: int) -> np.ndarray:
    from sphsym.api.particles import _compiled

    return _compiled(ker.setting, k)(d, 1.0)
