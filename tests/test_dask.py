"""Independent tasks on Dask (issue 21): the same rows whichever executor ran them."""

from __future__ import annotations

import threading
import time

import pytest

distributed = pytest.importorskip("distributed")

from sphsym.api import scene as scenes  # noqa: E402
from sphsym.apps.cli import main  # noqa: E402
from sphsym.executor import SCHEDULER_ENV, DaskExecutor, pool  # noqa: E402

SCENE = """name = "dask"
conventions = ["paper", "consistent"]
components = ["x", "z"]
quantities = ["dv", "S"]
digits = 10
[shape]
preset = "paper-ellipsoid"
parameters = { omega = ["0.5", "0.8", "1.2", "2"] }
"""


@pytest.fixture(scope="module")
def cluster():
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None,
                                  silence_logs=40) as c:
        yield c.scheduler_address
    # Every Client the module's tests made is closed: none leaves its event loop's thread running
    # (a left one was found by hypothesis, through its heartbeats' use of `random`, tests later).
    deadline = time.monotonic() + 5
    while any(t.name == "IO loop" for t in threading.enumerate()) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not any(t.name == "IO loop" for t in threading.enumerate())


def test_a_scene_gives_the_same_rows_on_dask(tmp_path, monkeypatch, cluster):
    path = tmp_path / "s.toml"
    path.write_text(SCENE)
    scene = scenes.load(str(path))
    local = scenes.compute(scene, workers=1)
    monkeypatch.setenv(SCHEDULER_ENV, cluster)
    executor = pool(2)
    try:  # closed, or its Client's loop thread outlives the test (its heartbeats draw on `random`,
        # which a later hypothesis test in this worker reports as a strategy's use of it)
        assert isinstance(executor, DaskExecutor)
    finally:
        executor.shutdown()
    assert scenes.compute(scene) == local


def test_the_command_line_takes_a_scheduler(tmp_path, capsys, cluster):
    path = tmp_path / "s.toml"
    path.write_text(SCENE)
    assert main(["run", str(path), "--scheduler", cluster]) == 0
    on_dask = capsys.readouterr().out
    assert main(["run", str(path)]) == 0
    assert capsys.readouterr().out == on_dask.replace(f" --scheduler {cluster}", "")


@pytest.mark.parametrize("address, says", [("nonsense", "not a scheduler address"),
                                           ("tcp://127.0.0.1:9", "cannot reach the Dask scheduler")])
def test_a_bad_scheduler_is_one_line(tmp_path, capsys, address, says):
    path = tmp_path / "s.toml"
    path.write_text(SCENE)
    assert main(["run", str(path), "--scheduler", address]) == 2
    err = capsys.readouterr().err
    assert says in err and err.count("\n") == 1
