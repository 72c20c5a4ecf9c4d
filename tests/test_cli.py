"""The command line as a user runs it: output, JSON keys, and one-line errors."""

import json
import subprocess
import sys
from fractions import Fraction

import pytest

from sphsym.apps.cli import main


def run(*args, env=None):
    return subprocess.run([sys.executable, "-m", "sphsym", *args], capture_output=True, text=True, timeout=900,
                          env=env)


def test_value_json_has_the_documented_keys():
    p = run("value", "dvz", "--omega", "1", "--digits", "20", "--json")
    assert p.returncode == 0, p.stderr
    d = json.loads(p.stdout)
    assert set(d) >= {"quantity", "omega", "gamma", "convention", "digits", "value", "error_bound", "method"}
    assert abs(Fraction(d["value"]) + Fraction(2, 3)) <= Fraction(d["error_bound"])
    assert len(d["value"].lstrip("-0.").replace(".", "")) == 20


@pytest.mark.parametrize("args, fragment", [
    (["value", "dvx", "--omega", "-1"], "not positive"),
    (["value", "dvx", "--omega", "0"], "not positive"),
    (["value", "dvx", "--omega", "nan"], "not finite"),
    (["value", "dvx", "--omega", "inf"], "not finite"),
    (["value", "dvq", "--omega", "1"], "unknown quantity"),
    (["value", "dvx", "--omega", "1", "--convention", "nope"], "unknown convention"),
    (["value", "dvx", "--omega", "1", "--digits", "0"], "out of range"),
    (["value", "dvx", "--omega", "1", "--digits", "9999"], "out of range"),
    (["roots", "--convention", "nope"], "unknown convention"),
    (["check", "--out", "/no/such/folder/x.json"], "does not exist"),
])
def test_bad_input_is_one_line_and_exit_2(args, fragment, capsys):
    # In process: the same main() that the console script calls (one subprocess test covers python -m sphsym).
    assert main(args) == 2
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and fragment in lines[0], err
    assert "Traceback" not in err


@pytest.mark.parametrize("args, fragment", [
    (["value", "Sxx", "--omega", "2", "--method", "quad-arb"], "accepted: auto"),
    (["value", "eq32.position-full", "--omega", "banana"], "takes no omega"),
    (["value", "Ez", "--omega", "2", "--gamma", "7/5"], "does not depend on gamma"),
    (["value", "dvx", "--omega", "2", "--method", "nope"], "unknown method"),
])
def test_options_that_do_not_apply_are_one_line_and_exit_2(args, fragment, capsys):
    assert main(args) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and fragment in err, err


def test_roots_json_paper_and_consistent(capsys):
    assert main(["roots", "--digits", "25", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert len(d["dvx"]) == 1 and len(d["dvz"]) == 1
    # A root: the printed equation's closed form changes sign across it (checked with a value call).
    from sphsym import value

    for name in ("dvx", "dvz"):
        root = Fraction(d[name][0]["value"])
        eps = Fraction(1, 10**20)
        lo, hi = value(name, root * (1 - eps), digits=5), value(name, root * (1 + eps), digits=5)
        assert float(lo.value) * float(hi.value) < 0
    assert main(["roots", "--convention", "consistent", "--json"]) == 0
    assert json.loads(capsys.readouterr().out) == {"dvx": [], "dvz": []}


def test_check_writes_json_and_markdown_with_both_verdicts(checks, tmp_path, capsys):
    """In process, after the session's ledger run stored its groups: check reads them, prints
    both verdicts and writes the same rows as JSON and markdown."""
    out, md = tmp_path / "check.json", tmp_path / "check.md"
    assert main(["check", "--out", str(out), "--out", str(md)]) == 0
    printed = capsys.readouterr().out
    assert "step" in printed.splitlines()[0] and "exact" in printed.splitlines()[0]
    assert f"{len(checks)} checks: step " in printed and "; 0 problems" in printed
    rows = json.loads(out.read_text())
    assert [(r["id"], r["step"], r["exact"]) for r in rows] == [(c.id, c.step, c.exact) for c in checks]
    table = md.read_text()
    assert "| id | equation | step | exact | evidence |" in table
    assert all(f"| `{c.id}` |" in table for c in checks)
