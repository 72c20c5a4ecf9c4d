"""The command line's SymPy-free path for dvx and dvz gives exactly what the SymPy path gives,
refuses what it does not know, and starts without importing SymPy."""

from __future__ import annotations

import inprocess
import pytest

import sphsym
from sphsym.api import fast
from sphsym.api.values import value
from sphsym.errors import InputError
from sphsym.symbolic.cache import store

POINTS = ["1", "2", "0.5", "1e-300", "1e300", "0.86", "1.36", "0.8601", "1.0000000000000002", "0.9999999999999999",
          "3/7", "1e-12"]


@pytest.mark.parametrize("name", ["dvx", "dvz"])
@pytest.mark.parametrize("convention", ["paper", "consistent", "chain-volume-full", "reciprocal-angular-full"])
def test_the_fast_path_is_the_sympy_path(name, convention):
    # What the derivation store keeps when it derives, kept now (an earlier test in this process may
    # have derived it under another cache folder, where its program went).
    from sphsym.api.quantities import integral
    from sphsym.model.conventions import parse
    from sphsym.symbolic import programs
    from sphsym.symbolic.store import trusted

    sphsym.clear_caches()  # no program nor derivation remembered from earlier tests in this process
    programs.keep(trusted(integral(name, parse(convention))))  # derived (or re-derived) here
    for omega in POINTS:
        for digits, gamma in ((1, None), (15, "7/5"), (30, None), (200, "1.4"), (5000, None)):  # derived here: every digit
            slow = value(name, omega, digits=digits, gamma=gamma, convention=convention)
            quick = fast.value(name, omega, digits=digits, gamma=gamma, convention=convention)
            assert quick is not None
            assert quick.as_dict() == slow.as_dict(), (name, omega, digits, convention)
            assert quick.estimate == slow.estimate


def test_forms_with_a_pole_and_other_quantities_take_the_sympy_path():
    value("dvz", "2", convention="chain-angular-ratio")
    assert fast.value("dvz", "2", convention="chain-angular-ratio") is None  # A and B cancel at omega = 1
    assert fast.value("Ez", "2") is None and fast.value("dvz", "2", method="quad-arb") is None


def test_bad_options_are_the_same_errors():
    value("dvz", "2")
    for kwargs in ({"digits": "0"}, {"gamma": "1"}, {"digits": "x"}):
        with pytest.raises(InputError) as a:
            fast.value("dvz", "2", **kwargs)
        with pytest.raises(InputError) as b:
            value("dvz", "2", **kwargs)
        assert str(a.value) == str(b.value)
    with pytest.raises(InputError):
        fast.value("dvz", "-1")


def test_a_forged_program_is_refused():
    """A program naming anything outside the tiny language is a miss, not a call."""
    from sphsym.model.conventions import parse

    conv = parse("chain-volume-ratio")
    sphsym.clear_caches()  # nothing remembered from earlier tests in this process
    # Stored under the key the fast path reads (fast._parts), so the forged entries are what it finds.
    store("program", fast._parts("dvx", conv), {"tree": ["Function", "eval", [["Symbol", "omega", {}]]],
                                                "parameter": "omega", "kind": "atan"})
    assert fast.value("dvx", "2", convention="chain-volume-ratio") is None
    store("program", fast._parts("dvx", conv), {"tree": ["Symbol", "__import__", {}], "parameter": "omega",
                                                "kind": "x"})
    assert fast.value("dvx", "2", convention="chain-volume-ratio") is None


def test_the_command_line_value_confirms_the_program_by_an_integrand_it_derives():
    """Issue 29: a stored program is confirmed at the answer's own precision by acb.integral of
    the u-integrand derived in the process (SymPy: the entry's own integrand is no
    authority)."""
    value("dvz", "2")
    code = ("import sys\nfrom sphsym.apps.cli import main\nassert main(['value', 'dvz', '--omega', '2']) == 0\n"
            "from sphsym.symbolic import closedform\nfrom sphsym.api import fast\n"
            "assert fast._INTEGRANDS, 'no integrand derived'\n")
    # In this process with nothing in memory (inprocess, fresh=True), as a new process starts: the
    # program stored by the call above is read from the disk cache and must be confirmed there.
    done = inprocess.python(code, fresh=True)
    assert done.returncode == 0, done.stderr
    assert done.stdout.startswith("dvz(omega=2, gamma=5/3, paper) = 0.96817646582536916947")
