"""The command line as a user runs it: output, JSON keys, and one-line errors."""

import json
import subprocess
import sys
from fractions import Fraction

import pytest

from sphsym.cli import main


def run(*args):
    return subprocess.run([sys.executable, "-m", "sphsym", *args], capture_output=True, text=True, timeout=600)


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
    (["check", "--json", "/no/such/folder/x.json"], "does not exist"),
])
def test_bad_input_is_one_line_and_exit_2(args, fragment):
    p = run(*args)
    assert p.returncode == 2
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and fragment in lines[0], p.stderr
    assert "Traceback" not in p.stderr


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


def test_check_runs_every_entry_and_matches_the_ledger(tmp_path):
    out = tmp_path / "check.json"
    p = run("check", "--json", str(out), "--quiet")
    assert p.returncode == 0, p.stderr
    rows = json.loads(out.read_text())
    ids = {r["id"] for r in rows}
    assert {"eq20", "eq21", "eq20.line2", "eq21.line1", "claim.root_x", "claim.root_z"} <= ids
    for r in rows:
        assert set(r) >= {"id", "paper", "derived", "verdict", "evidence"}
        assert r["verdict"] in {"follows", "does-not-follow", "typo", "not-checkable"}
        assert r["crosscheck"] and r["matches_record"]
