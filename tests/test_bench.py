"""The benchmark's plumbing (not its timings): it loads from the checkout and writes what it promises."""

import json

from sphsym.apps.bench import load


def test_bench_loads_and_formats():
    speed = load()
    rows = [speed.Row("dvx", "closed form (atan), arb", 50, "2", 1.5e-5, 1e-6, 50.0),
            speed.Row("dvx", "scipy.integrate.quad", 16, "1000000", float("nan"), 0.0, 0.0),
            speed.Row("dvz", "sphsym.values (numpy, vectorised)", 16, "mixed", 5e-8, 1e-9, 15.3, 2e7)]
    targets = [speed.Target("table", "under 10 s", "0.27 s", True), speed.Target("check", "under 60 s", "-", None)]
    report = speed.Report(rows, targets)
    text = speed.markdown(report)
    assert "| table | under 10 s | 0.27 s | yes |" in text
    assert "| check | under 60 s | - | - |" in text
    assert "raised" in text  # a method that raised is shown as such, not as a time
    data = json.loads(speed.to_json(report))
    assert set(data) == {"targets", "rows", "host_loop_s"} and data["rows"][2]["values_per_second"] == 2e7
    assert "Host speed" not in text  # no loop timed: no claim about the host
    report.host_loop_s = [0.31, 0.52]
    assert "took 0.31 s and 0.52 s CPU before and after the run" in speed.markdown(report)
    assert 0 < speed.host_loop_seconds() < 60


def test_mixed_omega_sample_covers_the_hard_places():
    speed = load()
    w = speed._any_omega(10_000)
    assert w.min() < 1e-11 and w.max() > 1e11
    assert ((abs(w - 1) < 1e-6) & (w != 1)).sum() > 100
    assert (abs(w - 0.8641983782503758) < 1e-4).sum() > 100


def test_a_recorded_run_is_read_only_for_its_own_commit(tmp_path, monkeypatch):
    """The suite's and the main command's targets come from scripts/timing.sh's record: a missing,
    malformed, failed or other-commit record never reads as met."""
    import subprocess

    speed = load()
    monkeypatch.setattr(speed, "TIMINGS", tmp_path / "build" / "timings")
    speed.TIMINGS.mkdir(parents=True)
    assert speed.recorded_target("test suite", "test-suite", "g", 180).met is None  # no record
    (speed.TIMINGS / "test-suite.json").write_text("{not json")
    assert speed.recorded_target("test suite", "test-suite", "g", 180).met is None
    # git diff --quiet COMMIT: 0 (the same sources) for the record's own commit, 1 for another.
    monkeypatch.setattr(speed.subprocess, "run",
                        lambda args, **k: subprocess.CompletedProcess(args, 0 if "abc123" in args else 1, "", ""))
    record = {"name": "test-suite", "wall_s": 150.0, "cpu_s": 290.0, "status": 0, "commit": "abc123",
              "date": "2026-12-21T08:00:00Z", "load": "1.0 1.0 1.0"}
    for changed, met in (({}, True), ({"wall_s": 200.0}, False), ({"status": 1}, False), ({"commit": "other"}, False)):
        (speed.TIMINGS / "test-suite.json").write_text(json.dumps({**record, **changed}))
        target = speed.recorded_target("test suite", "test-suite", "g", 180)
        assert target.met is met, (changed, target)
    # The host's speed after the run, when the record has it (scripts/timing.sh's loop), in the detail.
    (speed.TIMINGS / "test-suite.json").write_text(json.dumps({**record, "host_loop_s": 0.5}))
    assert "host loop 0.50 s CPU after the run" in speed.recorded_target("test suite", "test-suite", "g", 180).detail
    assert "host loop" not in target.detail


def test_the_cold_scene_runs_clear_caches_that_exist():
    """The scenes target clears these before each run: a renamed cache ended the whole bench at its
    twentieth minute (AttributeError: quadrature._gauss_legendre)."""
    from sphsym.benchmarks import commands

    caches = commands.cold_caches()
    assert caches and all(callable(getattr(c, "cache_clear", None)) for c in caches)
