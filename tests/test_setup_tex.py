"""scripts/setup.sh names a partial TeX install at setup (issue 27): every file the report's
\\usepackage lines need is looked up with kpsewhich, and a missing one is named with the Debian
package that brings it, instead of pdflatex failing at the end of the main command."""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SETUP = (ROOT / "scripts" / "setup.sh").read_text()
FUNCTION = SETUP[SETUP.index("tex_missing() {"):SETUP.index("tex_needed=$(tex_missing 2>/dev/null)")]


def _listed() -> dict[str, str]:
    done = subprocess.run([sys.executable, str(ROOT / "scripts" / "tex_packages.py")], capture_output=True, text=True,
                          check=True)
    return dict(line.split() for line in done.stdout.splitlines())


def test_every_usepackage_of_the_report_is_checked():
    used = set()
    for path in (ROOT / "sphsym" / "apps").glob("*.py"):
        text = path.read_text().replace('"\n', "").replace('r"', "")  # adjacent literals, as Python joins them
        for names in re.findall(r"\\usepackage(?:\[[^\]]*\])?\{([^}]*)\}", text):
            used |= {n.strip() for n in names.split(",")}
    assert used and {f"{n}.sty" for n in used} <= set(_listed())
    assert _listed()["breqn.sty"] == "texlive-latex-recommended"


def _tex_missing(tmp_path: Path, kpsewhich: str | None) -> subprocess.CompletedProcess:
    tools = tmp_path / "bin"
    tools.mkdir()
    for tool in ("pdflatex", "pdftotext"):
        (tools / tool).write_text("#!/bin/sh\nexit 0\n")
    if kpsewhich is not None:
        (tools / "kpsewhich").write_text(kpsewhich)
    for tool in tools.iterdir():
        tool.chmod(0o755)
    for tool in ("sort", "tr"):  # the only other commands the function runs: PATH is this folder alone
        (tools / tool).symlink_to(shutil.which(tool))
    return subprocess.run([shutil.which("bash"), "-c", FUNCTION + "\ntex_missing"], capture_output=True, text=True,
                          cwd=ROOT, env={**os.environ, "PATH": str(tools)})


@pytest.mark.parametrize("missing", ["breqn.sty", "lmodern.sty", "t1lmr.fd"])
def test_a_missing_file_is_named_with_its_debian_package(tmp_path, missing):
    done = _tex_missing(tmp_path, f'#!/bin/sh\n[ "$1" = {missing} ] && exit 1\nexit 0\n')
    package = _listed()[missing]
    assert done.stdout.split() == [package]
    assert f"setup: TeX: {missing} is missing (Debian package {package})" in done.stderr


def test_nothing_missing_needs_nothing(tmp_path):
    done = _tex_missing(tmp_path, "#!/bin/sh\nexit 0\n")
    assert done.stdout == "" and done.stderr == ""


def test_without_kpsewhich_every_package_is_needed(tmp_path):
    assert set(_tex_missing(tmp_path, None).stdout.split()) == set(_listed().values())
