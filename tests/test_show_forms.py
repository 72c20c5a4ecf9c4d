"""``sphsym show ID`` builds the derived forms of its own section and, in Section 3, of its own
equation only (issue 28); what it prints for the id is what the whole report's forms hold."""

from __future__ import annotations

import pytest
from sphsym.derivations import section3

from sphsym.apps import document


@pytest.fixture(scope="module")
def every_form():
    return section3.derived_forms()


@pytest.mark.parametrize("check_id", ["eq20", "eq20.line1-restored", "eq21.line3", "eq17", "claim.root_x"])
def test_the_forms_of_one_id_are_those_of_the_whole_section(every_form, check_id):
    some = section3.derived_forms(check_id)
    assert some.get(check_id) == every_form.get(check_id)
    assert all(every_form[k] == v for k, v in some.items())
    other = {"eq20": "eq21", "eq21": "eq20"}.get(check_id.split(".")[0])
    if other:  # the other chain's references are not derived
        assert not any(k.split(".")[0] == other for k in some)
    else:
        assert some == every_form


def test_forms_of_one_section_hold_only_its_ids():
    printed, derived = document.forms("section3", "eq21")
    assert "eq21" in derived and "eq20" not in derived
    assert "eq21.line1" in printed and not any(k.startswith(("eq9", "eq30", "eq25")) for k in printed)
