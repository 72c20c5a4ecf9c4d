"""Whole commands as a user runs them: child processes' CPU and wall time (start-up, check, show,
a refusal, the particle scene), and scenes against computing everything.
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from sphsym.model.conventions import ALL


def _takes(scene, conv) -> bool:
    """Whether the scene's shape takes convention ``conv`` (its normalisation's cube exists)."""
    from sphsym.errors import SphsymError

    try:
        setting, _ = scene.setting(conv, scene.grid[0])
        conv.normalisation_cube(setting.shape)
    except SphsymError:
        return False
    return True


def cold_caches() -> tuple:
    """What a cold scene run starts without: the derivations, the noise terms, the engine's sphere
    integrals and the quadrature nodes (each an lru_cache; tests/test_bench.py checks they exist)."""
    from sphsym.api import engine
    from sphsym.evaluation import quadrature
    from sphsym.symbolic import noise
    from sphsym.symbolic.store import derive

    return (derive, noise.contribution, engine._sphere_integral, engine._sphere_noise_moment,
            quadrature.gauss_legendre)


def scene_ratios() -> list[tuple[str, float, float]]:
    """(scene, CPU seconds of sphsym run's computation, of "everything at the default digits":
    every convention the shape takes, all three components, every quantity, 30 digits) for every shipped
    scene, both cold (disk cache off, in-memory derivations and quadrature nodes cleared), one core.

    A shape that depends on phi is computed by the double-precision 2-D rule, which certifies at most
    DOUBLE_DIGITS (13) digits: its "everything" is at those digits, since at 30 every value is refused
    before any work and "everything" would be no work at all (it measured 3.3 s against the kernel
    scene's 6.2 s: the symbolic set-up only)."""
    from dataclasses import replace

    from sphsym.api import scene as scenes
    from sphsym.evaluation import quadrature

    out = []
    folder = Path(__file__).resolve().parents[1] / "scenes"
    saved = os.environ.get("SPHSYM_CACHE_DIR")
    os.environ["SPHSYM_CACHE_DIR"] = "off"
    try:
        for path in sorted(folder.glob("*.toml")):
            if path.name == "particles.toml":
                continue
            scene = scenes.load(str(path))
            # Every convention the scene's shape takes (the det normalisation needs <h^3> in closed form).
            digits = 30 if scene.shape_at(scene.grid[0]).is_axisymmetric else quadrature.DOUBLE_DIGITS
            everything = replace(scene, conventions=tuple(c for c in ALL if _takes(scene, c)), components=("x", "y", "z"),
                                 digits=digits, quantities=tuple(scenes.SCENE_QUANTITIES))
            times = []
            for s in (scene, everything):
                for cache in cold_caches():
                    cache.cache_clear()
                t = time.process_time()
                scenes.compute(s, workers=1)
                times.append(time.process_time() - t)
            out.append((path.name, times[0], times[1]))
    finally:
        if saved is None:
            os.environ.pop("SPHSYM_CACHE_DIR", None)
        else:
            os.environ["SPHSYM_CACHE_DIR"] = saved
    return out


def scene_time() -> tuple[float, bool]:
    """CPU time (this process's children) of ``sphsym lattice scenes/particles.toml``."""
    scene = Path(__file__).resolve().parents[1] / "scenes" / "particles.toml"
    with tempfile.TemporaryDirectory() as folder:
        return _child_cpu(["lattice", str(scene), "--out", folder], dict(os.environ))


def _interpreter_wall(env: dict[str, str]) -> float:
    """Wall seconds of ``python -c pass``: the part of a command's start that is not sphsym's."""
    t = time.perf_counter()
    subprocess.run([sys.executable, "-c", "pass"], env=env, check=False)
    return time.perf_counter() - t


def _child_wall(args: list[str], env: dict[str, str]) -> float:
    """Wall seconds of ``python -m sphsym ARGS``: what a user waits for."""
    t = time.perf_counter()
    subprocess.run([sys.executable, "-m", "sphsym", *args], env=env, check=False, stdout=subprocess.DEVNULL,
                   stderr=subprocess.DEVNULL)
    return time.perf_counter() - t


def refusal_time() -> tuple[float, float, int]:
    """(CPU s, wall s, exit status) of ``sphsym run`` refusing a 10,000-point phi-dependent scene over
    a 1 s budget."""
    ratios = ", ".join(f'"{1 + k / 50}"' for k in range(100))
    scene = ('name = "bench-refusal"\nconventions = ["chain-angular-ratio"]\ncomponents = ["x", "y", "z"]\n'
             'quantities = ["dv"]\ndigits = 10\n[shape]\npreset = "triaxial-ratios"\n'
             f"parameters = {{ ratio_y = [{ratios}], ratio_z = [{ratios}] }}\n")
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "refusal.toml"
        path.write_text(scene)
        before, t = os.times(), time.perf_counter()
        done = subprocess.run([sys.executable, "-m", "sphsym", "run", str(path), "--budget", "1", "--out",
                               str(Path(folder) / "out.csv")], check=False, capture_output=True)
        wall, after = time.perf_counter() - t, os.times()
    cpu = (after.children_user - before.children_user) + (after.children_system - before.children_system)
    return cpu, wall, done.returncode


def _child_cpu(args: list[str], env: dict[str, str]) -> tuple[float, bool]:
    """CPU seconds (user + system) of ``python -m sphsym ARGS`` and its own children, and whether it succeeded.
    The child's CPU, not this process's and not wall time, so a loaded machine does not inflate it."""
    before = os.times()
    done = subprocess.run([sys.executable, "-m", "sphsym", *args], env=env, check=False,
                          stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    after = os.times()
    return (after.children_user - before.children_user) + (after.children_system - before.children_system), \
        done.returncode == 0


def check_times() -> tuple[float, float, bool]:
    """CPU times (user + system of the child) of a cold and a cached ``sphsym check``, and
    whether both succeeded.  The child's CPU, not this process's and not wall time, so a
    loaded machine does not inflate it."""
    times, ok = [], True
    with tempfile.TemporaryDirectory() as folder:
        env = {**os.environ, "SPHSYM_CACHE_DIR": folder}
        for _ in range(2):
            cpu, done = _child_cpu(["check", "--quiet"], env)
            times.append(cpu)
            ok = ok and done
    return times[0], times[1], ok
