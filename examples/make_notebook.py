"""Write examples/notebook.ipynb (nbformat v4, outputs cleared): sphsym in Jupyter.

Run ``python examples/make_notebook.py`` after changing the cells below; tests/test_notebook.py
executes the notebook and checks its outputs.
"""

from __future__ import annotations

from pathlib import Path

import nbformat
from nbformat.v4 import new_code_cell, new_markdown_cell, new_notebook

HERE = Path(__file__).resolve().parent

CELLS = [
    new_markdown_cell("# sphsym in a notebook\n\n"
                      "Certified values of Selhammar's *The Use of Non-Spherical Kernels in SPH*: each value is "
                      "printed with a bound on |printed - true|."),
    new_code_cell("import sphsym\n\nsphsym.__version__"),
    new_markdown_cell("dv_x/dt of Eq. 20 for the paper's ellipsoid at omega = 2 (the paper's convention), "
                      "to 15 digits:"),
    new_code_cell('sphsym.value("dvx", "2", digits=15)'),
    new_markdown_cell("A scene given as a dict (the TOML file's tables as Python data): the Wendland C2 profile "
                      "on the paper's ellipsoid at three omega, as printed and under exact calculus."),
    new_code_cell('scene = {\n'
                  '    "name": "wendland-notebook",\n'
                  '    "profile": "wendland-c2",\n'
                  '    "conventions": ["paper", "consistent"],\n'
                  '    "quantities": ["dv"],\n'
                  '    "components": ["x", "z"],\n'
                  '    "digits": 12,\n'
                  '    "shape": {"preset": "paper-ellipsoid", "parameters": {"omega": ["0.5", "1", "2"]}},\n'
                  '}\n'
                  'result = sphsym.run_scene(scene)\n'
                  'result'),
    new_code_cell('df = result.to_pandas()\n'
                  'df[["omega", "convention", "component", "value", "error_bound", "value_float", "momentum"]]'),
    new_markdown_cell("Under `consistent` every row is -(gamma - 1) = -2/3; the paper's reading departs from it "
                      "away from the sphere:"),
    new_code_cell('result.figure()'),
]


def notebook() -> nbformat.NotebookNode:
    """The example notebook, outputs cleared.

    Example
    -------
    >>> len(notebook().cells) > 0
    True
    """
    nb = new_notebook(cells=CELLS)
    nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3", "language": "python"}
    nb.metadata["language_info"] = {"name": "python"}
    return nb


def main() -> None:
    nb = notebook()
    for i, cell in enumerate(nb.cells):  # stable ids: a rewrite changes nothing unless the cells do
        cell["id"] = f"cell-{i}"
    nbformat.validate(nb)
    nbformat.write(nb, HERE / "notebook.ipynb")


if __name__ == "__main__":
    main()
