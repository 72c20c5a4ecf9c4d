import os
import shutil
import tempfile

# One BLAS thread per process, set before anything imports numpy (nothing has yet: pytest, its
# plugins and hypothesis do not), and inherited by the pytest-xdist workers and every subprocess.
# The suite runs one process per core; OpenBLAS's default of a thread per core in each of them
# oversubscribes the cores, and its idle threads spin: a (10^6, 3) @ (3, 3) product (a user
# kernel's G d on a quadrature grid) cost 200 ms of CPU under two workers against 11-31 ms on one
# thread.  A user's own setting wins (setdefault).
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import pytest
from hypothesis import HealthCheck, settings

# Two hypothesis profiles: "ci", what the suite needs (the default, here and in CI; derandomized
# in CI so that a CI failure reproduces), and "thorough", ten times the examples, for a long run
# or the bench (SPHSYM_HYPOTHESIS_PROFILE=thorough, or --hypothesis-profile thorough).  A test that
# sets its own count scales it by strategies.examples(n), so "thorough" reaches every test.
settings.register_profile(
    "ci", max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow],
    derandomize=bool(os.environ.get("CI")),
)
settings.register_profile("thorough", max_examples=250, deadline=None, suppress_health_check=[HealthCheck.too_slow])
settings.load_profile(os.environ.get("SPHSYM_HYPOTHESIS_PROFILE", "ci"))


def pytest_configure(config):
    """Every session derives from a cold cache of its own (shared by its tests and their
    subprocesses, and by its pytest-xdist workers), so no result stored by an earlier run or
    another checkout is trusted. SPHSYM_TEST_CACHE_DIR names a folder to reuse instead (for
    quick local reruns)."""
    reuse = os.environ.get("SPHSYM_TEST_CACHE_DIR")
    if reuse is None and os.environ.get("PYTEST_XDIST_WORKER") and os.environ.get("SPHSYM_CACHE_DIR"):
        reuse = os.environ["SPHSYM_CACHE_DIR"]  # a worker: the folder its controller made (and removes)
    os.environ["SPHSYM_CACHE_DIR"] = reuse or tempfile.mkdtemp(prefix="sphsym-test-cache-")
    config.sphsym_private_cache = None if reuse else os.environ["SPHSYM_CACHE_DIR"]


def pytest_collection_modifyitems(config, items):
    """Under pytest-xdist (scripts/test.sh: -n 2 --dist loadgroup), the tests that share an
    expensive fixture run on one worker, so it is built once: the ledger run (``checks``) for
    every test that uses it, and a module-scoped fixture for its module's tests."""
    if not config.pluginmanager.hasplugin("xdist"):
        return
    for item in items:
        info = getattr(item, "_fixtureinfo", None)
        if info is None:
            continue
        if "checks" in info.names_closure:
            item.add_marker(pytest.mark.xdist_group("ledger"))
            continue
        scopes = {d.scope for defs in info.name2fixturedefs.values() for d in defs}
        if "module" in scopes or "session" in scopes:
            item.add_marker(pytest.mark.xdist_group(item.module.__name__))


def pytest_unconfigure(config):
    if getattr(config, "sphsym_private_cache", None):
        shutil.rmtree(config.sphsym_private_cache, ignore_errors=True)


@pytest.fixture(scope="session")
def checks(pytestconfig):
    """One run in the session's cache (conftest: a fresh folder unless SPHSYM_TEST_CACHE_DIR
    is set), so every group is computed and stored, sharing derivations with the other tests."""
    from sphsym.ledger import run as ledger
    from sphsym.symbolic.cache import cache_dir

    folder = cache_dir()
    assert folder is not None
    fresh = not any(folder.glob("check-*"))
    pytestconfig.sphsym_checks_computed = fresh  # read by the test that the stored groups agree
    # Alone, the groups run on every core, each computed (evidence and all) by the worker that
    # returns it; under pytest-xdist the other worker has the other core, so they run here.
    workers = 1 if os.environ.get("PYTEST_XDIST_WORKER") else os.cpu_count() or 1
    return ledger.run(progress=False, reuse=True, workers=workers)


def _tallies() -> dict[str, list]:
    """What this process's hostile tests tried (module attributes), by name."""
    import sys

    out: dict[str, list] = {}
    scenes = sys.modules.get("test_scenes") or sys.modules.get("tests.test_scenes")
    for name in ("HOSTILE_TRIED", "SCENES_TRIED"):
        out[name] = list(getattr(scenes, name, None) or [])
    out["FRAGMENTS"] = list(getattr(scenes, "_FRAGMENTS", None) or [])
    limits = sys.modules.get("test_hostile_limits") or sys.modules.get("tests.test_hostile_limits")
    out["LIMITS_TRIED"] = [list(t) for t in getattr(limits, "TRIED", None) or []]
    return out


_FROM_WORKERS: list[dict[str, list]] = []


def pytest_sessionfinish(session):
    """A pytest-xdist worker hands its tallies to the controller (which prints them)."""
    if hasattr(session.config, "workeroutput"):
        session.config.workeroutput["sphsym_tallies"] = _tallies()


def pytest_testnodedown(node, error):
    tallies = getattr(node, "workeroutput", {}).get("sphsym_tallies")
    if tallies:
        _FROM_WORKERS.append(tallies)


def pytest_terminal_summary(terminalreporter):
    """The count of hostile expressions hypothesis generated this run (issue 12 asks for it),
    summed over the pytest-xdist workers when there are any."""
    every = [_tallies(), *_FROM_WORKERS]
    hostile = [x for t in every for x in t["HOSTILE_TRIED"]]
    fragments = max((len(t["FRAGMENTS"]) for t in every), default=0)
    scene_files = [x for t in every for x in t["SCENES_TRIED"]]
    limits = [x for t in every for x in t["LIMITS_TRIED"]]
    if hostile:
        terminalreporter.write_line(f"sphsym: {len(hostile)} hostile expressions tried by hypothesis "
                                    f"(plus {fragments} fixed fragments)")
    if scene_files:
        terminalreporter.write_line(f"sphsym: {len(scene_files)} malformed scene files tried by hypothesis")
    if limits:
        slowest = max(limits, key=lambda t: t[1])
        terminalreporter.write_line(f"sphsym: {len(limits)} hostile limit inputs tried, all refused; slowest "
                                    f"refusal {slowest[1]:.2f} s wall in the test process ({slowest[0]})")
