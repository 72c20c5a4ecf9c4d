"""sphsym show ID --latex pastes into an article that loads only amsmath and compiles (issue 20)."""

from __future__ import annotations

import shutil
import subprocess

import pytest


@pytest.mark.skipif(shutil.which("pdflatex") is None, reason="pdflatex is not installed")
@pytest.mark.parametrize("entry", ["eq9", "eq20.line2"])
def test_show_latex_compiles_in_a_minimal_article(tmp_path, entry, capsys, checks):
    # In this process: the command's own code, and the checks the session has already run
    # (``checks``: sphsym.ledger.run keeps them) are not derived a second time.
    from sphsym.apps.cli import main

    assert main(["show", entry, "--latex"]) == 0
    shown = capsys.readouterr().out
    assert "dmath" not in shown  # breqn is not loaded in a minimal article
    (tmp_path / "t.tex").write_text("\\documentclass{article}\n\\usepackage{amsmath}\n\\begin{document}\n"
                                    + shown + "\n\\end{document}\n")
    done = subprocess.run(["pdflatex", "-interaction=nonstopmode", "-halt-on-error", "t.tex"], cwd=tmp_path,
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stdout[-2000:]
