"""The claims ledger, run once in process: every entry computed, two verdicts by one rule,
the recorded pairs matched, the checked-in report current, and the stored groups reused."""

from __future__ import annotations

import json
import os
import tomllib
from pathlib import Path

import pytest

from sphsym.api.checks import Check, verdicts_from
from sphsym.ledger import run as ledger
from sphsym.ledger.run import failures

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="session")
def by_id(checks) -> dict[str, Check]:
    return {c.id: c for c in checks}


def test_every_entry_matches_its_recorded_pair_and_cross_checks(checks):
    assert failures(checks) == []
    ids = [c.id for c in checks]
    assert len(ids) == len(set(ids))
    assert set(ids) == set(tomllib.loads((ROOT / "derivations" / "ledger.toml").read_text()))


def test_checked_in_report_is_current(checks):
    """reports/check.json and check.md (written by scripts/check.sh) are byte for byte what a
    fresh run writes: evidence carries bounds, not rounding noise, so this holds on any machine
    with the same library versions.  Regenerate with bash scripts/check.sh."""
    from sphsym.apps.report import markdown_table

    committed = (ROOT / "reports" / "check.json").read_text()
    assert committed == json.dumps([c.as_dict() for c in checks], indent=2) + "\n", \
        "reports/check.json is stale: run bash scripts/check.sh"
    assert (ROOT / "reports" / "check.md").read_text() == "# sphsym check\n\n" + markdown_table(checks) + "\n"


def test_stored_groups_give_the_same_report(checks, pytestconfig):
    """A second run reads every group the first stored and must give the same rows."""
    if not pytestconfig.sphsym_checks_computed:
        pytest.skip("SPHSYM_TEST_CACHE_DIR held stored check groups: the first run read them too")
    again = ledger.run(progress=False, reuse=True)
    assert [c.as_dict() for c in again] == [c.as_dict() for c in checks]


@pytest.mark.parametrize("step_ok, exact_ok, resumes, expected", [
    (True, True, False, ("follows", "follows")),
    (True, False, False, ("follows", "does-not-follow")),      # an inherited error
    (False, False, False, ("does-not-follow", "does-not-follow")),
    (False, False, True, ("typo", "typo")),                    # matches nothing, the chain resumes
    (None, None, False, ("not-checkable", "not-checkable")),
])
def test_one_rule_for_both_verdicts(step_ok, exact_ok, resumes, expected):
    assert verdicts_from(step_ok, exact_ok, resumes=resumes) == expected


def test_inherited_errors_are_charged_once_by_step_and_everywhere_by_exact(by_id):
    """Issue 8 item 6: eq30 and eq33 (both on Eq. 9's gradient) and eq19 against the Eq. 20-21
    lines after the break get their verdicts by the same rule."""
    assert (by_id["eq9"].step, by_id["eq9"].exact) == ("does-not-follow", "does-not-follow")
    for cid in ("eq11", "eq19", "eq30", "eq33", "eq20.line2", "eq20.line3", "eq20.line4", "eq20.line5",
                "eq21.line2", "eq21.line3", "eq21.line4"):
        assert (by_id[cid].step, by_id[cid].exact) == ("follows", "does-not-follow"), cid
    # The break itself: the reciprocal Jacobian step, charged where it is printed (Eq. 20's line 1
    # once its transcription's missing factor is restored; the transcribed line stays a typo).
    assert by_id["eq20.line1-restored"].step == by_id["eq21.line1"].step == "does-not-follow"
    assert by_id["eq20.line1"].step == "typo"


def test_eq32_does_not_follow_from_the_papers_own_definitions(by_id):
    """Issue 19 item 4: Eq. 9's d/dx_hat^k = r d/dx^k gives d x_hat^n/d x_hat^k = delta - x_hat^n
    x_hat^k and 14/5; the printed 56/15 needs the x_hat^k as free variables."""
    c = by_id["eq32"]
    assert (c.step, c.exact) == ("does-not-follow", "does-not-follow")
    assert c.derived["paper"] == "14/5" and c.derived["direction-ratio-delta-xhat"] == "56/15"


def test_not_integrable_is_checked_on_the_divergent_limits(by_id):
    c = by_id["claim.not_integrable"]
    assert (c.step, c.exact) == ("follows", "does-not-follow")


def test_only_if_is_refuted_by_a_shape_that_is_not_an_ellipsoid(by_id):
    """h = h0 exp(eps P4(cos theta)) has dh/dx^k != 0 and still gives -(gamma-1)C^k under Eq. 11 as
    printed; the full gradient gives it for every shape tried (divergence theorem)."""
    c = by_id["claim.iff"]
    assert "exp-P4" in c.derived["chain-angular-ratio"]
    for shape in ("paper-ellipsoid", "triaxial", "rotated", "exp-P4"):
        assert shape in c.derived["consistent"], c.derived["consistent"]
    assert (c.step, c.exact) == ("does-not-follow", "does-not-follow")


def test_eq32_reason_names_every_reading(by_id):
    ev = by_id["eq32"].evidence
    for coefficient in ("56/15", "14/5", "-7/15", "3", "0"):
        assert coefficient in ev, coefficient


def test_groups_run_on_a_pool_give_the_rows_of_the_session(checks, monkeypatch):
    """ledger.run(workers=2): each group computed, evidence and all, by the pool's worker that
    returns it, gives the rows the session's run gave (two short groups, on a fresh memo)."""
    names = ("section2.eq1-7", "section4.eq22-24")
    factories = [(n, f) for n, f in ledger.check_factories() if n in names]
    monkeypatch.setattr(ledger, "check_factories", lambda: factories)
    monkeypatch.setattr(ledger, "_COMPUTED", {})
    monkeypatch.setattr(ledger, "_group", _group_in_a_worker)
    pooled = ledger.run(progress=False, workers=2)
    assert {n for n, _ in factories} == set(names) and set(ledger._COMPUTED) == set(names)
    workers = {c.evidence.rsplit(" [pid ", 1)[1] for c in pooled}
    assert f"{os.getpid()}]" not in workers, "a group was computed in this process, not by the pool"
    session = {c.id: c for c in checks}
    for c in pooled:
        c.evidence = c.evidence.split(" [pid ")[0]
    assert pooled and [c.as_dict() for c in pooled] == [session[c.id].as_dict() for c in pooled]


def _group_in_a_worker(name):
    """ledger._group, its evidence marked with the process that computed it."""
    name, group = _GROUP(name)
    for c in group:
        c.evidence += f" [pid {os.getpid()}]"
    return name, group


_GROUP = ledger._group
