"""The README states what the measurements show: figures are read from the reports, not retyped."""

from __future__ import annotations

import json
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text(encoding="utf-8")


def test_double_path_worst_case_is_the_measured_one():
    """Old main claimed 'measured maximum 3.8 ulp' and '<= 5e-19'; the measured worst cases must appear instead."""
    report = json.loads((ROOT / "reports" / "double-accuracy.json").read_text())
    worst = report["overall"]["max_ulp_conditioned"]
    near = report["overall"]["max_abs_ill_conditioned"]
    assert f"{worst['ulp']:.2f}" in README and worst["omega"] in README
    assert near["omega"] in README
    assert report["overall"]["estimate_exceeded"] == 0
    for row in report["rows"]:  # every convention's worst case is in the README's table
        if row["max_ulp"]["ulp"] > 1:
            assert f"{row['max_ulp']['ulp']:.2f}" in README and row["max_ulp"]["omega"] in README, row["convention"]
    fitted = report["overall"]["pieces_max_ulp"]  # the default path: the README's 1-ulp claim and its worst case
    assert report["overall"]["pieces_over_1_ulp"] == 0 and fitted["ulp"] <= 1
    assert f"{fitted['ulp']:.2f} ulp ({fitted['convention']} {fitted['quantity']} at ω = {fitted['omega']})" in README


def test_readme_module_map_names_existing_modules():
    import re

    for path in set(re.findall(r"`(sphsym/[\w/]+\.py)`", README)):
        assert (ROOT / path).is_file(), path
    for name in ("model", "derivation", "evaluation", "api", "ledger", "apps"):
        assert (ROOT / "sphsym" / name / "__init__.py").is_file()
        assert f"sphsym/{name}/" in README


def test_readme_verdict_table_is_the_checked_in_report():
    """The table is generated; reports/check.json is itself compared with a fresh run in test_ledger."""
    import tomllib

    from sphsym.apps.report import verdict_block

    rows = json.loads((ROOT / "reports" / "check.json").read_text())
    reasons = {k: v["reason"] for k, v in tomllib.loads((ROOT / "derivations" / "ledger.toml").read_text()).items()}
    begin, end = "<!-- verdicts:begin -->\n", "\n<!-- verdicts:end -->"
    assert begin in README and end in README
    shown = README.split(begin, 1)[1].split(end, 1)[0]
    assert shown == verdict_block(rows, reasons), (
        "README verdict table is stale: replace the block with sphsym.apps.report.verdict_block(...)")


def test_readme_scene_example_is_what_the_commands_print(capsys):
    """The scene file, its --explain plan and its output, as shown in the README."""
    from sphsym.apps.cli import main

    shown = README.split("<!-- scene:begin -->\n", 1)[1].split("\n<!-- scene:end -->", 1)[0]
    scene = (ROOT / "scenes" / "wendland-triaxial.toml").read_text()
    assert shown.startswith("```toml\n" + scene + "```")
    path = str(ROOT / "scenes" / "wendland-triaxial.toml")
    assert main(["run", path, "--explain"]) == 0
    explain = capsys.readouterr().out
    assert main(["run", path]) == 0
    output = capsys.readouterr().out.replace(path, "scenes/wendland-triaxial.toml")
    assert ("$ sphsym run scenes/wendland-triaxial.toml --explain\n" + explain) in shown
    assert ("$ sphsym run scenes/wendland-triaxial.toml\n" + output) in shown


def test_readme_speed_tables_are_the_committed_bench_run():
    """The README's speed figures are reports/bench.json as sphsym.apps.bench.readme_block formats it."""
    from sphsym.apps.bench import readme_block

    data = json.loads((ROOT / "reports" / "bench.json").read_text())
    begin, end = "<!-- bench:begin -->\n", "\n<!-- bench:end -->"
    shown = README.split(begin, 1)[1].split(end, 1)[0]
    assert shown == readme_block(data), "README speed tables are stale: paste readme_block(reports/bench.json)"
