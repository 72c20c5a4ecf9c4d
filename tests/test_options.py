"""One option vocabulary (issue 20): an option is taken or refused with the reason, never ignored."""

from __future__ import annotations

import json
from decimal import Decimal

import pytest

from sphsym.apps.cli import main

TABLE = ["table", "--digits", "5"]


def _refused(capsys, argv: list[str]) -> str:
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err, err
    return err


@pytest.mark.parametrize("argv, says", [
    ([*TABLE, "--quantity", "Sxx", "--gamma", "7/5", "--omega", "2"], "--gamma does not apply"),
    ([*TABLE, "--omega-range", "1", "2", "3", "--points", "5"], "--points"),
    ([*TABLE, "--omega", "2", "--omega-min", "1"], "--omega-min"),
    ([*TABLE, "--omega", "2", "--spacing", "linear"], "--spacing applies to --omega-range only"),
])
def test_an_option_that_would_be_ignored_is_refused(capsys, argv, says):
    assert says in _refused(capsys, argv)


def test_chain_names_the_four_chain_rule_conventions_everywhere(capsys):
    assert main([*TABLE, "--convention", "chain", "--omega", "2", "--quantity", "dvx"]) == 0
    out = capsys.readouterr().out
    for name in ("chain-angular-ratio", "consistent", "chain-volume-ratio", "chain-volume-full"):
        assert f",dvx,{name}," in out


def test_json_tables_carry_numbers_as_numbers(capsys):
    assert main([*TABLE, "--omega", "2,1e-3", "--format", "json"]) == 0
    data = json.loads(capsys.readouterr().out, parse_float=Decimal)
    assert data["metadata"]["digits"] == 5 and data["metadata"]["rows"] == 4
    omega, quantity, _, value, bound, *_ = data["rows"][0]
    assert omega == 2 and quantity == "dvx" and value == Decimal("-2.2123") and bound == Decimal("5.0E-05")


#: show takes an entry of the first group of checks (eq4), so the walk does not wait for the
#: sections before a later one (eq16 cost 2 minutes on a worker that had not run the ledger).
COMMANDS = {"value": ["value", "dvx", "--omega", "2", "--digits", "5"], "roots": ["roots", "--digits", "5"],
            "table": [*TABLE, "--omega", "2"], "show": ["show", "eq4"], "cache": ["cache", "path"]}
SHARED = {"--budget": "900", "--debug": None, "--profile": "wendland-c2", "--json": None}


@pytest.mark.parametrize("command", sorted(COMMANDS))
@pytest.mark.parametrize("option", sorted(SHARED))
def test_every_command_takes_or_refuses_each_shared_option(capsys, command, option):
    """The walk: each command x shared option ends in 0 or a one-line refusal that names the option."""
    argv = [*COMMANDS[command], option, *([SHARED[option]] if SHARED[option] else [])]
    try:
        status = main(argv)
    except SystemExit as exc:  # argparse's own refusal of an option the command does not have
        status = exc.code
    captured = capsys.readouterr()
    assert status in (0, 2) and "Traceback" not in captured.err, captured.err
    if status == 2:
        assert option in captured.err and captured.err.count("\n") == 1, captured.err
