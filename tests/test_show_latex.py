"""sphsym show ID --latex pastes into an article that loads only amsmath and compiles (issue 20)."""

from __future__ import annotations

import shutil
import subprocess
import sys

import pytest


@pytest.mark.skipif(shutil.which("pdflatex") is None, reason="pdflatex is not installed")
@pytest.mark.parametrize("entry", ["eq9", "eq20.line2"])
def test_show_latex_compiles_in_a_minimal_article(tmp_path, entry):
    shown = subprocess.run([sys.executable, "-m", "sphsym", "show", entry, "--latex"], capture_output=True,
                           text=True, timeout=900)
    assert shown.returncode == 0, shown.stderr
    assert "dmath" not in shown.stdout  # breqn is not loaded in a minimal article
    (tmp_path / "t.tex").write_text("\\documentclass{article}\n\\usepackage{amsmath}\n\\begin{document}\n"
                                    + shown.stdout + "\n\\end{document}\n")
    done = subprocess.run(["pdflatex", "-interaction=nonstopmode", "-halt-on-error", "t.tex"], cwd=tmp_path,
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stdout[-2000:]
