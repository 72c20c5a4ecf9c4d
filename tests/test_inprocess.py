"""tests/inprocess.py's fresh state is a fresh process's: nothing remembered after ``forget()``
(the forged-cache tests run the command in the test's process on that promise)."""

from __future__ import annotations

import os

import inprocess
import test_caches

import sphsym
from sphsym.symbolic import cache


def test_every_module_level_container_that_is_not_a_cache_or_a_registry_is_forgotten():
    """A new once-per-process container (listed in test_caches.NOT_MEMOS, which every module-level
    empty container must be in when it is not in sphsym.caches.MEMOS) must be forgotten too."""
    state = {key for key, why in test_caches.NOT_MEMOS.items() if "filled at import" not in why}
    assert state == set(inprocess.PROCESS_STATE), state ^ set(inprocess.PROCESS_STATE)


def test_forget_leaves_nothing_in_memory(tmp_path, monkeypatch):
    monkeypatch.setenv("SPHSYM_CACHE_DIR", str(tmp_path / "cache"))
    assert sphsym.value("dvx", "2", digits=10) is not None
    cache._warned.add("an entry named on stderr")
    assert sphsym.cache_entries() > 0
    inprocess.forget()
    assert sphsym.cache_entries() == 0 and not cache._warned


def test_a_fresh_run_forgets_before_and_after(tmp_path):
    """A cache warning said once per process is said again by each fresh run, what the run
    derived is not kept after it, and what this process held before it is still held."""
    assert sphsym.value("dvz", "3", digits=10) is not None
    held = sphsym.cache_entries()
    assert held > 0
    folder = tmp_path / "shared"
    folder.mkdir(mode=0o777)
    folder.chmod(0o777)  # not private: the cache warns (once per process) and computes without it
    env = {**os.environ, "SPHSYM_CACHE_DIR": str(folder)}
    runs = [inprocess.sphsym("value", "dvx", "--omega", "2", "--digits", "10", env=env, fresh=True) for _ in range(2)]
    for done in runs:
        assert done.returncode == 0 and done.stderr.count("not private") == 1, done.stderr
    assert sphsym.cache_entries() == held  # the runs' own derivations stayed in their processes
    same = inprocess.sphsym("value", "dvx", "--omega", "2", "--digits", "10", env=env)
    assert same.returncode == 0 and same.stdout == runs[0].stdout
