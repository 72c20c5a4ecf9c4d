import os
import shutil
import tempfile

import pytest
from hypothesis import HealthCheck, settings

settings.register_profile(
    "ci", max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow], derandomize=True
)
settings.register_profile("dev", max_examples=15, deadline=None, suppress_health_check=[HealthCheck.too_slow])
settings.load_profile("ci" if os.environ.get("CI") else "dev")


def pytest_configure(config):
    """Every session derives from a cold cache of its own (shared by its tests and their
    subprocesses), so no result stored by an earlier run or another checkout is trusted.
    SPHSYM_TEST_CACHE_DIR names a folder to reuse instead (for quick local reruns)."""
    reuse = os.environ.get("SPHSYM_TEST_CACHE_DIR")
    os.environ["SPHSYM_CACHE_DIR"] = reuse or tempfile.mkdtemp(prefix="sphsym-test-cache-")
    config.sphsym_private_cache = None if reuse else os.environ["SPHSYM_CACHE_DIR"]


def pytest_unconfigure(config):
    if getattr(config, "sphsym_private_cache", None):
        shutil.rmtree(config.sphsym_private_cache, ignore_errors=True)


@pytest.fixture(scope="session")
def checks(pytestconfig):
    """One run in the session's cache (conftest: a fresh folder unless SPHSYM_TEST_CACHE_DIR
    is set), so every group is computed and stored, sharing derivations with the other tests."""
    from sphsym.derivation.cache import cache_dir
    from sphsym.ledger import run as ledger

    folder = cache_dir()
    assert folder is not None
    fresh = not any(folder.glob("check-*"))
    pytestconfig.sphsym_checks_computed = fresh  # read by the test that the stored groups agree
    return ledger.run(progress=False, reuse=True)


def pytest_terminal_summary(terminalreporter):
    """The count of hostile expressions hypothesis generated this run (issue 12 asks for it)."""
    import sys

    module = sys.modules.get("test_scenes") or sys.modules.get("tests.test_scenes")
    if module is not None and getattr(module, "HOSTILE_TRIED", None):
        terminalreporter.write_line(f"sphsym: {len(module.HOSTILE_TRIED)} hostile expressions tried by hypothesis "
                                    f"(plus {len(module._FRAGMENTS)} fixed fragments)")
    if module is not None and getattr(module, "SCENES_TRIED", None):
        terminalreporter.write_line(f"sphsym: {len(module.SCENES_TRIED)} malformed scene files tried by hypothesis")
    limits = sys.modules.get("test_hostile_limits") or sys.modules.get("tests.test_hostile_limits")
    if limits is not None and getattr(limits, "TRIED", None):
        slowest = max(limits.TRIED, key=lambda t: t[1])
        terminalreporter.write_line(f"sphsym: {len(limits.TRIED)} hostile limit inputs tried, all refused; slowest "
                                    f"refusal {slowest[1]:.2f} s as a whole process ({slowest[0]})")
