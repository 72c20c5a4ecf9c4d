"""No source line holds a control character (issue 29, item 3).

A non-raw ``"\\begin"`` or ``"\\addcontentsline"`` is a backspace or a BEL followed by
letters, and an editor or a script that "fixes" escapes can write those bytes into the
file itself.  Either way the character reaches the LaTeX (pdflatex: "Unicode character
^^G") only on the path that uses it.  Ruff's W605 (selected through ``W`` in
pyproject.toml) catches invalid escapes such as ``"\\s"``, not valid ones such as
``"\\a"``; this test catches the bytes, whatever wrote them.
"""

from __future__ import annotations

import ast
import tomllib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
FOLDERS = ("sphsym", "derivations", "benchmarks", "tests", "scripts")
SUFFIXES = (".py", ".toml", ".sh", ".md")
#: Where a string constant is the package's own text (tests hold control characters on purpose, as input).
PACKAGE = ("sphsym", "derivations", "benchmarks")
#: Escapes that put a control character other than a line break into a string: ``\a \b \f \v``,
#: and ``\t`` followed by a letter (``"\texttt"``, ``"\theta"``: LaTeX meant, a TAB made).
_CONTROL_ESCAPES = ("\a", "\b", "\f", "\v")


def _sources() -> list[Path]:
    return sorted(p for folder in FOLDERS for p in (ROOT / folder).rglob("*")
                  if p.suffix in SUFFIXES and p.is_file() and ".venv" not in p.parts)


def _control(line: str) -> list[str]:
    return [f"U+{ord(ch):04X}" for ch in line if (ord(ch) < 32 and ch != "\t") or ord(ch) == 127]


def test_the_sources_are_found():
    names = {p.relative_to(ROOT).as_posix() for p in _sources()}
    assert {"sphsym/apps/document.py", "derivations/section3.py", "derivations/ledger.toml"} <= names


@pytest.mark.parametrize("path", _sources(), ids=lambda p: p.relative_to(ROOT).as_posix())
def test_no_control_character_in_a_source_line(path):
    bad = [(n, _control(line)) for n, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1)
           if _control(line)]
    assert not bad, f"{path.relative_to(ROOT)}: control characters at (line, chars) {bad[:5]}"


@pytest.mark.parametrize("path", [p for p in _sources() if p.suffix == ".py" and p.relative_to(ROOT).parts[0] in PACKAGE],
                         ids=lambda p: p.relative_to(ROOT).as_posix())
def test_no_string_constant_makes_a_control_character(path):
    """The escapes themselves: a string constant holding BEL, backspace, form feed, vertical tab, or a
    TAB before a letter (LaTeX's ``\\t...`` commands in a non-raw string)."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    bad = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Constant) and isinstance(node.value, str):
            s = node.value
            tab_letter = any(s[i] == "\t" and s[i + 1].isalpha() for i in range(len(s) - 1))
            if tab_letter or any(ch in s for ch in _CONTROL_ESCAPES):
                bad.append((node.lineno, s[:40]))
    assert not bad, f"{path.relative_to(ROOT)}: string constants with control characters (line, text) {bad[:5]}"


def test_ruff_selects_the_escape_rules():
    """W605 (invalid escape sequence) is in the selected rule set."""
    lint = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["ruff"]["lint"]
    selected, ignored = lint["select"], lint.get("ignore", [])
    assert ("W" in selected or "W605" in selected) and "W605" not in ignored and "W" not in ignored


def test_the_check_catches_a_bel(tmp_path):
    """The test can fail: the bytes of the bug it was written for are found."""
    assert _control('    return [r"\x07ddcontentsline{toc}"]') == ["U+0007"]
    assert _control("\tindented with a tab") == []
