"""Every shell block of README.md and docs/*.md pastes: run in a fresh shell after the README's
two commands (a clean environment, no venv activated, its own folder holding the checkout's
``.venv``, scenes and examples), exactly as written, each command ends in 0 (``check-kernel``
also in 1, its documented verdict "does not work").

A block whose first line is ``# slow: WHY`` is run only with ``SPHSYM_README_BLOCKS=all`` (the
default run stays near 20 s of CPU), and ``# needs: WHY`` (a Dask cluster) never; the skip says
why. Every block is checked for spelling (every ``sphsym`` is ``.venv/bin/sphsym``) and shell
syntax (``bash -n``), and tests/test_readme.py parses its ``sphsym`` lines with the real parser.
The README's two commands are the setup this test runs after: they are not run again.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
_BLOCK = re.compile(r"^```(sh|bash|shell)\n(.*?)^```$", re.S | re.M)
_GENERATED = re.compile(r"<!-- (\w+):begin -->.*?<!-- \1:end -->", re.S)
#: A bare ``sphsym`` (or ``python -m sphsym``) as a command word: not on the PATH after the two commands.
_BARE = re.compile(r"(^|[;&|(]\s*|^\s*(\w+=\S+\s+)+)(sphsym|python3? -m sphsym)\b", re.M)
#: What a block may read from the checkout; its own outputs go to a fresh folder.
_LINKED = (".venv", "scenes", "examples", "scripts", "derivations")
_COPIED = ("sphsym", "benchmarks")  # copied: find(1) does not descend into a symlinked start point


def _blocks() -> list:
    out = []
    for page in PAGES:
        text = _GENERATED.sub(lambda m: "\n" * m.group(0).count("\n"), page.read_text(encoding="utf-8"))
        for m in _BLOCK.finditer(text):
            line = text[: m.start()].count("\n") + 1
            name = f"{page.relative_to(ROOT)}:{line}"
            out.append(pytest.param(name, m.group(2), id=name))
    return out


def _skip_reason(body: str, *, every: bool = False) -> str | None:
    first = body.splitlines()[0] if body.strip() else ""
    if m := re.match(r"#\s*(slow|needs):\s*(.+)", first):
        if m[1] == "slow" and every:
            return None
        return f"{m[1]}: {m[2]}" + (" (run it with SPHSYM_README_BLOCKS=all)" if m[1] == "slow" else "")
    if all(ln.startswith("bash scripts/") for ln in body.splitlines() if ln.strip()):
        return "the README's two commands: this test runs after them"
    return None


def test_there_are_blocks_to_run_and_blocks_marked_slow():
    reasons = [_skip_reason(p.values[1]) for p in _blocks()]
    assert reasons.count(None) >= 3 and any(r and r.startswith("slow") for r in reasons)


@pytest.mark.parametrize(("where", "body"), _blocks())
def test_block_is_spelled_to_paste(where, body):
    bare = [m.group(0).strip() for m in _BARE.finditer(body)]
    assert not bare, f"{where}: {bare}: write .venv/bin/sphsym (the venv is not activated after the two commands)"
    done = subprocess.run(["bash", "-n"], input=body, capture_output=True, text=True)
    assert done.returncode == 0, f"{where}: {done.stderr}"


@pytest.fixture(scope="module")
def fresh_clone(tmp_path_factory):
    """A folder that looks like the checkout after the two commands, outputs kept apart."""
    where = tmp_path_factory.mktemp("clone")
    for name in _LINKED:
        (where / name).symlink_to(ROOT / name)
    for name in _COPIED:
        shutil.copytree(ROOT / name, where / name, ignore=shutil.ignore_patterns("__pycache__"))
    (where / "reports").mkdir()
    return where


@pytest.mark.parametrize(("where", "body"), _blocks())
def test_block_runs_in_a_fresh_shell(where, body, fresh_clone):
    reason = _skip_reason(body, every=os.environ.get("SPHSYM_README_BLOCKS") == "all")
    if reason:
        pytest.skip(reason)
    env = {"PATH": "/usr/local/bin:/usr/bin:/bin", "HOME": os.environ.get("HOME", "/tmp"), "LANG": "C.UTF-8",
           "SPHSYM_CACHE_DIR": os.environ["SPHSYM_CACHE_DIR"]}  # the session's cache (conftest), shared
    statuses = fresh_clone / "statuses"
    script = f"exec 3>{statuses}\ntrap 'echo \"$? $BASH_COMMAND\" >&3' ERR\n{body}"
    done = subprocess.run(["bash", "-c", script], cwd=fresh_clone, env=env, capture_output=True, text=True,
                          timeout=600)
    failed = [ln for ln in statuses.read_text().splitlines()
              if not (ln.startswith("1 ") and " check-kernel " in ln)]  # exit 1: the kernel's verdict
    assert not failed, f"{where}: {failed}\n{done.stderr[-2000:]}"
