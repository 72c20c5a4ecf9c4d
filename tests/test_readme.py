"""The README and docs/ state what the measurements show: figures are read from the reports, not
retyped, and every command example parses (and, where output is shown, prints that output)."""

from __future__ import annotations

import json
import re
import shlex
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text(encoding="utf-8")
DOCS = {p.name: p.read_text(encoding="utf-8") for p in sorted((ROOT / "docs").glob("*.md"))}
ARCHITECTURE = DOCS["architecture.md"]  # the stages and the module map
NUMERICS = DOCS["numerics.md"]  # the double path's measured accuracy
BENCHMARKS = DOCS["benchmarks.md"]  # the speed tables (the bench block)
SCENES = DOCS["scenes.md"]  # the scene example (the scene block)
VERDICTS = DOCS["verdicts.md"]  # the verdict table (the verdicts block)
PAGES = {"README.md": README, **{f"docs/{k}": v for k, v in DOCS.items()}}


def test_double_path_worst_case_is_the_measured_one():
    """Old main claimed 'measured maximum 3.8 ulp' and '<= 5e-19'; the measured worst cases must appear instead
    (in docs/numerics.md)."""
    report = json.loads((ROOT / "reports" / "double-accuracy.json").read_text())
    worst = report["overall"]["max_ulp_conditioned"]
    near = report["overall"]["max_abs_ill_conditioned"]
    assert f"{worst['ulp']:.2f}" in NUMERICS and worst["omega"] in NUMERICS
    assert near["omega"] in NUMERICS
    assert report["overall"]["estimate_exceeded"] == 0
    for row in report["rows"]:  # every convention's worst case is in the numerics page's table
        if row["max_ulp"]["ulp"] > 1:
            assert f"{row['max_ulp']['ulp']:.2f}" in NUMERICS and row["max_ulp"]["omega"] in NUMERICS, row["convention"]
    fitted = report["overall"]["pieces_max_ulp"]  # the default path: the numerics page's 1-ulp claim and its worst case
    assert report["overall"]["pieces_over_1_ulp"] == 0 and fitted["ulp"] <= 1
    assert f"{fitted['ulp']:.2f} ulp ({fitted['convention']} {fitted['quantity']} at ω = {fitted['omega']})" in NUMERICS


def test_readme_module_map_names_existing_modules():
    named = set(re.findall(r"`(sphsym/[\w/]+\.py)`", ARCHITECTURE))
    assert len(named) > 20  # the map names the modules (an empty loop would assert nothing)
    for path in named:
        assert (ROOT / path).is_file(), path
    for name in ("model", "symbolic", "evaluation", "api", "ledger", "apps"):
        assert (ROOT / "sphsym" / name / "__init__.py").is_file()
        assert f"sphsym/{name}/" in ARCHITECTURE


def test_readme_verdict_table_is_the_checked_in_report():
    """The table is generated; reports/check.json is itself compared with a fresh run in test_ledger."""
    import tomllib

    from sphsym.apps.report import verdict_block

    rows = json.loads((ROOT / "reports" / "check.json").read_text())
    reasons = {k: v["reason"] for k, v in tomllib.loads((ROOT / "derivations" / "ledger.toml").read_text()).items()}
    begin, end = "<!-- verdicts:begin -->\n", "\n<!-- verdicts:end -->"
    assert begin in VERDICTS and end in VERDICTS
    shown = VERDICTS.split(begin, 1)[1].split(end, 1)[0]
    assert shown == verdict_block(rows, reasons), (
        "docs/verdicts.md verdict table is stale: replace the block with sphsym.apps.report.verdict_block(...)")


def test_readme_scene_example_is_what_the_commands_print(capsys):
    """The scene file, its --explain plan and its output, as shown in docs/scenes.md."""
    from sphsym.apps.cli import main

    shown = SCENES.split("<!-- scene:begin -->\n", 1)[1].split("\n<!-- scene:end -->", 1)[0]
    scene = (ROOT / "scenes" / "wendland-triaxial.toml").read_text()
    assert shown.startswith("```toml\n" + scene + "```")
    path = str(ROOT / "scenes" / "wendland-triaxial.toml")
    assert main(["run", path, "--explain"]) == 0
    explain = capsys.readouterr().out
    assert main(["run", path]) == 0
    output = capsys.readouterr().out.replace(path, "scenes/wendland-triaxial.toml")
    assert ("$ .venv/bin/sphsym run scenes/wendland-triaxial.toml --explain\n" + explain) in shown
    assert ("$ .venv/bin/sphsym run scenes/wendland-triaxial.toml\n" + output) in shown


def test_readme_speed_tables_are_the_committed_bench_run():
    """The speed figures (docs/benchmarks.md) are reports/bench.json as sphsym.apps.bench.readme_block formats it."""
    from sphsym.apps.bench import readme_block

    data = json.loads((ROOT / "reports" / "bench.json").read_text())
    begin, end = "<!-- bench:begin -->\n", "\n<!-- bench:end -->"
    shown = BENCHMARKS.split(begin, 1)[1].split(end, 1)[0]
    assert shown == readme_block(data), "docs/benchmarks.md speed tables are stale: paste readme_block(reports/bench.json)"


# --- The README itself: short, conventions first, every example parsed or run ---------------------------

#: The generated blocks and where each lives (refreshed by the generators between their markers).
GENERATED = {"lattice": "README.md", "verdicts": "docs/verdicts.md", "bench": "docs/benchmarks.md",
             "scene": "docs/scenes.md"}


def _without_generated(text: str) -> str:
    return re.sub(r"<!-- (\w+):begin -->.*?<!-- \1:end -->", "", text, flags=re.S)


def _fenced(text: str, lang: str) -> list[str]:
    """The bodies of the ```LANG blocks, outside the generated blocks (those are compared whole)."""
    return re.findall(rf"^```{lang}\n(.*?)^```$", _without_generated(text), flags=re.S | re.M)


def _section(text: str, title: str) -> str:
    return text.split(f"\n## {title}\n", 1)[1].split("\n## ", 1)[0]


def test_readme_is_a_newcomers_page():
    assert len(README.splitlines()) < 300
    assert "M. Selhammar, *The Use of Non-Spherical Kernels in Smooth Particle Hydrodynamics*" in README
    assert "bash scripts/check.sh" in README and "bash scripts/test.sh" in README
    for page in ("architecture", "numerics", "trust", "benchmarks", "verdicts", "scenes", "particles"):
        assert f"(docs/{page}.md)" in README, page  # every docs page is linked from the README


def test_generated_blocks_keep_their_markers_in_one_place():
    for name, home in GENERATED.items():
        for page, text in PAGES.items():
            count = text.count(f"<!-- {name}:begin -->")
            assert count == (1 if page == home else 0), (name, page)
            assert text.count(f"<!-- {name}:end -->") == count, (name, page)


def test_links_point_at_files_that_exist():
    for page, text in PAGES.items():
        base = (ROOT / page).parent
        for target in re.findall(r"\]\(([^)#\s]+)(?:#[^)]*)?\)|src=\"([^\"]+)\"", text):
            target = target[0] or target[1]
            if "://" not in target:
                assert (base / target).exists(), (page, target)
        for path in re.findall(r"`((?:sphsym|tests|scenes|examples|scripts|benchmarks)/[\w./-]+\.(?:py|toml|sh))`", text):
            assert (ROOT / path).is_file(), (page, path)  # every file a page names exists


def test_conventions_are_defined_once_before_use_with_one_name_each():
    from sphsym.model.conventions import ALL, CONVENTIONS

    table = _section(README, "Conventions")
    rows = {m[0]: m[1] for m in re.findall(r"^\| `([\w-]+)` \| (?:`([\w-]+)`)? ?\|", table, flags=re.M)}
    assert set(rows) == {c.code for c in ALL}  # every JACOBIAN-NORMALISATION-GRADIENT code
    assert {alias: code for code, alias in rows.items() if alias} == {k: v.code for k, v in CONVENTIONS.items()}
    start = README.index("\n## Conventions\n")
    assert start < README.index("`consistent`") and start < README.index("chain-angular-ratio")
    rest = _without_generated(README.replace(table, ""))
    for code in (v.code for v in CONVENTIONS.values()):  # an aliased kernel is called by its alias elsewhere
        assert code not in rest, code


def _command_lines() -> list[tuple[str, str]]:
    lines = []
    for page, text in PAGES.items():
        for body in _fenced(text, "sh"):
            for line in body.splitlines():
                if line.startswith(("sphsym ", ".venv/bin/sphsym ", "bash ")):
                    lines.append((page, line))
    return lines


def test_every_command_example_parses():
    """Each ```sh line `sphsym ...` parses with the real parser (nothing is run); `bash X` names a script."""
    from sphsym.apps.cli import _parser

    parser = _parser()
    commands = set()
    for page, line in _command_lines():
        words = shlex.split(line, comments=True)
        for word in words:  # the scene and script files an example names exist
            if word.startswith(("scenes/", "examples/", "scripts/")):
                assert (ROOT / word).is_file(), (page, line)
        if words[0] == "bash":
            assert (ROOT / words[1]).is_file(), (page, line)
            continue
        try:
            args = parser.parse_args(words[1:])
        except SystemExit:
            pytest.fail(f"{page}: {line!r} does not parse")
        commands.add(args.command)
    shown = re.findall(r"^\$ \.venv/bin/sphsym ([\w-]+)", "\n".join(_fenced(README, "text")), flags=re.M)
    sub = next(a for a in parser._actions if a.dest == "command")
    assert set(sub.choices) <= commands | set(shown)  # the tour has an example of every command


def _shown_outputs() -> list:
    """(page, command, the output shown under it) for every `$ sphsym ...` line of a ```text block."""
    shown = []
    for page, text in PAGES.items():
        for body in _fenced(text, "text"):
            for chunk in re.split(r"^(?=\$ )", body, flags=re.M):
                if chunk.startswith("$ "):
                    command, _, output = chunk[2:].partition("\n")
                    shown.append(pytest.param(page, command, output, id=f"{page}: {command}"))
    return shown


@pytest.mark.parametrize(("page", "command", "output"), _shown_outputs())
def test_shown_output_is_what_the_command_prints(page, command, output, capsys):
    from sphsym.apps.cli import main

    words = shlex.split(command)
    assert words[0] == ".venv/bin/sphsym", (page, command)  # pastes as it is after the README's two commands
    main(words[1:])
    printed = capsys.readouterr()
    assert printed.out + printed.err == output, (page, command)


def test_python_examples_run_as_shown():
    import doctest

    parser, runner = doctest.DocTestParser(), doctest.DocTestRunner(optionflags=doctest.NORMALIZE_WHITESPACE)
    blocks = [(page, body) for page, text in PAGES.items() for body in _fenced(text, "python")]
    assert blocks
    for i, (page, body) in enumerate(blocks):
        test = parser.get_doctest(body, {}, f"{page} python block {i}", page, 0)
        runner.run(test)
    assert runner.summarize(verbose=False).failed == 0


def test_readme_value_table_is_what_value_gives():
    """The findings' 12-digit table: each cell is sphsym.value at 12 digits (certified)."""
    import sphsym

    lines = [ln for ln in README.splitlines() if ln.startswith("| omega | dvx paper |")]
    assert len(lines) == 1
    head = lines[0].strip("|").split("|")
    columns = [c.split() for c in head[1:]]  # [quantity, convention]
    body = README.split(lines[0] + "\n|---", 1)[1].split("\n", 1)[1].split("\n\n", 1)[0]
    rows = [r.strip("|").split("|") for r in body.splitlines()]
    assert len(rows) >= 8
    for row in rows:
        omega = row[0].strip()
        for (quantity, convention), cell in zip(columns, row[1:], strict=True):
            assert sphsym.value(quantity, omega, convention=convention, digits=12).value == cell.strip(), \
                (quantity, convention, omega)


def test_readme_conservation_sentence_is_the_committed_measurement():
    """Which symmetrisations conserve linear and angular momentum: the README says what
    reports/conservation.csv (sphsym conservation) measured, in document.conservation_summary's words."""
    import csv
    import io

    from sphsym.apps.document import conservation_summary

    text = (ROOT / "reports" / "conservation.csv").read_text()
    rows = list(csv.DictReader(io.StringIO("".join(ln for ln in text.splitlines(True) if not ln.startswith("#")))))
    shown = README.split("<!-- conservation:begin -->\n", 1)[1].split("\n<!-- conservation:end -->", 1)[0]
    assert shown == conservation_summary(rows)
    assert "kernel mean (without dh/dx terms)" in shown.split(";")[0]  # the kernel mean conserves linear momentum
