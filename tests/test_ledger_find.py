"""``ledger.find`` (what ``sphsym show ID`` runs): the group whose name says it produces the id
is computed first, and only it when the hint is right; a wrong or missing hint falls back to
the groups in the paper's order, so the hint costs time, never a row (issue 28)."""

from __future__ import annotations

import pytest

from sphsym.api.checks import Check
from sphsym.ledger import run as ledger


def _row(check_id: str) -> Check:
    return Check(id=check_id, equation="-", paper="-", derived={"all": "-"}, step_ok=True, exact_ok=True,
                 evidence="-")


def _fake_groups(monkeypatch, groups: dict[str, list[str]]) -> list[str]:
    """Replace the ledger's groups by cheap ones that record which of them ran."""
    ran: list[str] = []

    def factory(name: str, ids: list[str]):
        return lambda: ran.append(name) or [_row(i) for i in ids]

    monkeypatch.setattr(ledger, "check_factories", lambda: [(n, factory(n, ids)) for n, ids in groups.items()])
    monkeypatch.setattr(ledger, "_COMPUTED", {})
    return ran


GROUPS = {
    "section2.eq1-7": ["eq1", "eq2", "eq7"],
    "section2.spherical": ["claim.spherical", "claim.iff"],
    "section3.shape": ["eq13", "eq17"],
    "section3.eq20": ["eq20.line1", "eq20.line1-restored", "eq20"],
    "section3.roots": ["claim.root_x"],
    "section4.eq28-29": ["eq28.line2", "eq29.line4"],
}


@pytest.mark.parametrize("check_id, group", [
    ("eq20", "section3.eq20"), ("eq20.line1-restored", "section3.eq20"), ("eq2", "section2.eq1-7"),
    ("eq29.line4", "section4.eq28-29"), ("claim.root_x", "section3.roots"), ("claim.spherical", "section2.spherical"),
])
def test_find_computes_only_the_group_its_name_points_to(monkeypatch, check_id, group):
    ran = _fake_groups(monkeypatch, GROUPS)
    c, seen = ledger.find(check_id)
    assert c is not None and c.id == check_id and c.section == group.split(".")[0]
    assert ran == [group], ran


@pytest.mark.parametrize("check_id, before", [("eq17", 2), ("claim.iff", 1)])
def test_an_id_no_name_points_to_is_found_in_the_papers_order(monkeypatch, check_id, before):
    """eq17 lies in 'shape' and claim.iff in 'spherical': no name says so, so the groups run in
    order up to the one that holds it (as before the hint)."""
    ran = _fake_groups(monkeypatch, GROUPS)
    c, _ = ledger.find(check_id)
    assert c is not None and c.id == check_id
    assert ran == list(GROUPS)[:before + 1]


def test_a_wrong_hint_costs_a_group_not_a_row(monkeypatch):
    """A group named for eq20 that does not hold 'eq20' (ids moved between groups): the hinted
    group runs, then the others in order until the id appears."""
    moved = {"section2.eq1-7": ["eq1"], "section3.eq20": ["eq20.line1"], "section3.eq20-end": ["eq20"]}
    ran = _fake_groups(monkeypatch, moved)
    c, _ = ledger.find("eq20")
    assert c is not None and c.id == "eq20"
    assert ran == ["section3.eq20", "section3.eq20-end"]
    assert ledger.find("eq99") == (None, ["eq1", "eq20.line1", "eq20"])


def test_every_recorded_id_has_at_most_a_few_hinted_groups():
    """The hint over the real ledger: each equation id points to the one group of its number."""
    names = [n for n, _ in ledger.check_factories()]
    for check_id in ledger.recorded():
        hinted = ledger.likely_groups(check_id, names)
        assert len(hinted) <= 1, (check_id, hinted)
    assert ledger.likely_groups("eq20.line3", names) == ["section3.eq20"]
    assert ledger.likely_groups("eq27", names) == ["section4.eq25-27"]
