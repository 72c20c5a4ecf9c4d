"""docs/kernels.md: every command in its ```sh blocks runs as written, from the repository's top
folder, with the exit status and the words the page promises; its Python block runs."""

from __future__ import annotations

import re
import shlex
from pathlib import Path

import inprocess
import pytest

ROOT = Path(__file__).resolve().parents[1]
PAGE = (ROOT / "docs" / "kernels.md").read_text(encoding="utf-8")
#: What the page says each command gives: exit status and the words of its verdict.
PROMISED = {
    "examples/asph/asph.toml": (0, ["verdict: works"]),
    "examples/asph/asph-no-det.toml": (1, ["verdict: fails: normalisation", "1/N = 0.5"]),
    "examples/asph/asph-one-g.toml": (1, ["verdict: fails: gradient, first-order consistency", "correction L"]),
    "scenes/kernel-triaxial.toml": (1, ["fails: normalisation", "fails: gradient, first-order consistency"]),
}


def _blocks(kind: str) -> list[str]:
    return re.findall(rf"```{kind}\n(.*?)```", PAGE, flags=re.S)


COMMANDS = [line for block in _blocks("sh") for line in block.splitlines()
            if line.strip() and not line.lstrip().startswith("#")]  # "# slow: ..." marks a block, it is no command


def test_every_command_is_promised_something():
    assert COMMANDS and all(any(k in c for k in PROMISED) for c in COMMANDS), COMMANDS
    assert all(c.startswith(".venv/bin/sphsym ") for c in COMMANDS)


@pytest.mark.parametrize("command", COMMANDS)
def test_command_runs_as_written(command):
    words = shlex.split(command)
    # .venv/bin/sphsym is this interpreter's console script: run the same entry point, in this
    # process (the subject is the command's output, not the process; tests/inprocess.py).
    done = inprocess.sphsym(*words[1:], cwd=ROOT)
    status, promised = next(v for k, v in PROMISED.items() if k in command)
    assert done.returncode == status, (done.stdout, done.stderr)
    for text in promised:
        assert text in done.stdout + done.stderr, text
    assert "Traceback" not in done.stderr


def test_python_block_runs(capsys, monkeypatch):
    """The block as a reader pastes it into a fresh interpreter: its own namespace, from the top folder."""
    (block,) = _blocks("python")
    monkeypatch.chdir(ROOT)
    exec(compile(block, "docs/kernels.md", "exec"), {"__name__": "__main__"})  # noqa: S102 (the page's own code)
    assert capsys.readouterr().out.split() == ["works", "0"]
