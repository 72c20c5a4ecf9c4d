"""The LaTeX packages the report loads, read from the ``\\usepackage`` lines of sphsym/apps/*.py,
each with the file kpsewhich must find and the Debian package that brings it.

Used by scripts/setup.sh (so a partial TeX install is named at setup, not by pdflatex later):
prints ``FILE DEBIAN-PACKAGE`` per line.  Standard library only: runs before the install.
"""

from __future__ import annotations

import ast
import re
import sys
from pathlib import Path

#: Where Debian (bookworm) puts each package's .sty; one not listed is looked for in texlive-latex-extra.
DEBIAN = {"geometry": "texlive-latex-base", "fontenc": "texlive-latex-base", "amsmath": "texlive-latex-base",
          "graphicx": "texlive-latex-base", "longtable": "texlive-latex-base", "hyperref": "texlive-latex-base",
          "amssymb": "texlive-base", "lmodern": "lmodern", "breqn": "texlive-latex-recommended",
          "booktabs": "texlive-latex-recommended", "xcolor": "texlive-latex-recommended"}
#: Files a package needs beside its .sty (the T1 Latin Modern fonts behind fontenc[T1] + lmodern).
EXTRA = {"lmodern": ["t1lmr.fd"], "fontenc": ["t1enc.def"]}
_USE = re.compile(r"\\usepackage(?:\[[^\]]*\])?\{([^}]*)\}")


def packages(root: Path) -> list[str]:
    """Every package a ``\\usepackage`` string constant names (adjacent literals are one constant)."""
    found: list[str] = []
    for path in sorted((root / "sphsym" / "apps").glob("*.py")):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Constant) and isinstance(node.value, str):
                for names in _USE.findall(node.value):
                    found += [n.strip() for n in names.split(",") if n.strip() and n.strip() not in found]
    return found


def main() -> int:
    root = Path(__file__).resolve().parents[1]
    for name in packages(root):
        for file in [f"{name}.sty", *EXTRA.get(name, [])]:
            print(file, DEBIAN.get(name, "texlive-latex-extra"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
