"""The notebook face: reprs of Result and Check, sphsym.run_scene, the package's public names,
and the shipped example notebook executed by nbclient with its outputs checked."""

from __future__ import annotations

import importlib.util
import re
import sys
import time
from pathlib import Path

import pytest

import sphsym
from sphsym.api.checks import Check
from sphsym.api.result import Result
from sphsym.apps import notebook
from sphsym.errors import InputError

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "examples" / "notebook.ipynb"
HOSTILE = "<script>alert('x')</script> & $\\x_{1}^~%#"

SCENE = {"name": "nb-test", "profile": "wendland-c2", "conventions": ["paper", "consistent"], "quantities": ["dv"],
         "components": ["x"], "digits": 10, "shape": {"preset": "paper-ellipsoid", "parameters": {"omega": ["1", "2"]}}}
SCENE_TOML = """name = "nb-test"
profile = "wendland-c2"
conventions = ["paper", "consistent"]
quantities = ["dv"]
components = ["x"]
digits = 10
[shape]
preset = "paper-ellipsoid"
parameters = { omega = ["1", "2"] }
"""


@pytest.fixture(scope="module")
def dict_result() -> notebook.SceneResult:
    return sphsym.run_scene(SCENE)


def _no_raw_repr(text: str) -> None:
    for raw in ("Result(", "Check(", "Estimate(", "Fraction(", "Rational(", "Symbol("):
        assert raw not in text


def test_result_latex_has_the_value_and_its_bound():
    r = sphsym.value("dvx", "2", digits=15)
    latex = r._repr_latex_()
    assert latex.startswith("$") and latex.endswith("$")
    assert r"\mathrm{dv}_{x}(\omega=2) = " + r.value in latex
    mantissa, exponent = r.error_bound.split("E")
    assert rf"\pm {mantissa}\times10^{{{int(exponent)}}}" in latex
    assert "rigorous" in latex and "closed form" in latex
    _no_raw_repr(latex)


def test_result_html_is_a_table_and_escapes():
    r = sphsym.value("dvx", "2", digits=15)
    page = r._repr_html_()
    assert page.startswith("<table") and r.value in page and "rigorous" in page
    _no_raw_repr(page)
    hostile = Result("dvx", "2", "5/3", HOSTILE, 12, "-1.5", "3.0E-7", HOSTILE, rigorous=False)
    page = hostile._repr_html_()
    assert "<script>" not in page and "&lt;script&gt;" in page and "estimate" in page
    latex = hostile._repr_latex_()
    assert "<script>" in latex  # text is text in LaTeX; its specials are what must be escaped
    body = latex[1:-1]
    assert "$" not in body.replace(r"\$", "")  # no unescaped dollar closes the math early
    assert r"\_" in body and r"\%" in body and r"\#" in body and r"\backslash" in body


def test_check_reprs_show_verdicts_and_typeset_equation():
    c = Check("eq20.line2", "Eq. 20, line 2", "(gamma - 1)*sin(theta)**2/omega", {"paper": "equal"},
              "follows from the previous printed line", True, False)
    latex = c._repr_latex_()
    assert r"\gamma" in latex and r"\sin" in latex and "**" not in latex
    assert "step: follows" in latex and "exact: does-not-follow" in latex and "eq20.line2" in latex
    page = c._repr_html_()
    assert "eq20.line2" in page and "follows" in page and "does-not-follow" in page and r"\(" in page
    _no_raw_repr(latex + page)
    hostile = Check(HOSTILE, HOSTILE, HOSTILE, {HOSTILE: HOSTILE}, HOSTILE, None, None)
    page = hostile._repr_html_()
    assert "<script>" not in page and "&lt;script&gt;" in page and "not-checkable" in page
    assert "$" not in hostile._repr_latex_()[1:-1].replace(r"\$", "")


def test_run_scene_from_a_dict_equals_the_file(dict_result, tmp_path):
    path = tmp_path / "scene.toml"
    path.write_text(SCENE_TOML)
    from_file = sphsym.run_scene(path)
    assert from_file.rows == dict_result.rows
    assert sphsym.run_scene(str(path)).rows == dict_result.rows
    assert [tuple(r.point.values()) + (r.convention,) for r in dict_result.rows] == [
        ("1", "paper"), ("1", "consistent"), ("2", "paper"), ("2", "consistent")]
    row = dict_result.rows[-1]
    assert isinstance(row, notebook.Row) and row.value == "-0.6666666667" and row.rigorous
    assert row.estimate is not None and row.momentum == "satisfied"
    assert list(tmp_path.iterdir()) == [path]  # nothing written beside the scene


def test_run_scene_dict_messages_name_the_dict():
    with pytest.raises(InputError, match=r"scene <dict>: unknown keys colour"):
        sphsym.run_scene({"colour": "red"})
    with pytest.raises(InputError, match="takes a dict or the path"):
        sphsym.run_scene(42)  # type: ignore[arg-type]


def test_to_pandas(dict_result):
    pd = pytest.importorskip("pandas")
    df = dict_result.to_pandas()
    assert isinstance(df, pd.DataFrame) and len(df) == 4
    assert {"omega", "convention", "value", "error_bound", "value_float", "error_float"} <= set(df.columns)
    assert df["value_float"].dtype.kind == "f" and df["error_float"].dtype.kind == "f"
    assert df["value"].iloc[-1] == "-0.6666666667"
    assert abs(df["value_float"].iloc[-1] + 2 / 3) < 1e-9


def test_to_pandas_without_pandas(dict_result, monkeypatch):
    monkeypatch.setitem(sys.modules, "pandas", None)  # import pandas raises ImportError
    with pytest.raises(InputError) as info:
        dict_result.to_pandas()
    assert str(info.value) == "pandas is not installed; pip install 'sphsym[notebook]'"


def test_scene_result_html_and_figure(dict_result):
    import matplotlib.pyplot as plt

    open_before = plt.get_fignums()  # other tests of the session may have pyplot figures open
    page = dict_result._repr_html_()
    assert "<table" in page and "nb-test" in page and "-0.6666666667" in page
    fig = dict_result.figure()
    from matplotlib.figure import Figure

    assert isinstance(fig, Figure) and fig.axes[0].get_xlabel().startswith("omega")
    assert len(fig.axes[0].lines) == 2  # one line per convention
    assert plt.get_fignums() == open_before  # drawn without pyplot: nothing new left open


def test_package_face_is_the_public_api():
    names = dir(sphsym)
    assert "Any" not in names and "import_module" not in names
    assert "run_scene" in names and "value" in names
    public = [n for n in names if not n.startswith("_")]
    assert sorted(public) == sorted(n for n in sphsym.__all__ if not n.startswith("_"))
    for name in sphsym.__all__:
        getattr(sphsym, name)


def _notebook_writer():
    spec = importlib.util.spec_from_file_location("make_notebook", ROOT / "examples" / "make_notebook.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_shipped_notebook_is_current_and_cleared():
    nbformat = pytest.importorskip("nbformat")
    nb = nbformat.read(EXAMPLE, as_version=4)
    nbformat.validate(nb)
    code = [c for c in nb.cells if c.cell_type == "code"]
    assert code and all(c.outputs == [] and c.execution_count is None for c in code)
    assert [c.source for c in nb.cells] == [c.source for c in _notebook_writer().notebook().cells]


def _kernel_manager():
    """None when the default python3 kernel runs this interpreter (jupyter_client puts
    sys.executable for a spec's "python"), else a manager that starts this interpreter's ipykernel."""
    from jupyter_client.manager import KernelManager

    class ThisPython(KernelManager):
        def format_kernel_cmd(self, extra_arguments: list[str] | None = None) -> list[str]:
            return [sys.executable, "-m", "ipykernel_launcher", "-f", self.connection_file, *(extra_arguments or [])]

    try:
        argv = KernelManager(kernel_name="python3").format_kernel_cmd()
    except Exception:  # no python3 kernelspec at all
        return ThisPython(kernel_name="python3")
    return None if Path(argv[0]) == Path(sys.executable) else ThisPython(kernel_name="python3")


def test_example_notebook_runs():
    try:
        import nbclient
        import nbformat
    except ImportError as exc:
        pytest.skip(f"nbclient is not importable ({exc}); pip install 'sphsym[notebook]'")
    nb = nbformat.read(EXAMPLE, as_version=4)
    km = _kernel_manager()
    extra = {"km": km} if km is not None else {}
    start = time.monotonic()
    nbclient.NotebookClient(nb, kernel_name="python3", timeout=600, resources={"metadata": {"path": str(EXAMPLE.parent)}},
                            **extra).execute()
    print(f"example notebook ran in {time.monotonic() - start:.1f} s")
    outputs = [[o for o in c.outputs if o.output_type in ("execute_result", "display_data")]
               for c in nb.cells if c.cell_type == "code"]
    assert all(o.output_type != "error" for c in nb.cells if c.cell_type == "code" for o in c.outputs)
    value = sphsym.value("dvx", "2", digits=15).value
    shown = outputs[1][0].data
    assert value in shown["text/latex"] and value in shown["text/html"]
    assert "Result(" not in shown["text/latex"]
    assert "wendland-notebook: 12 rows" in outputs[2][0].data["text/plain"]
    frame = outputs[3][0].data["text/html"]
    assert len(re.findall(r"<tr>\s*<th>\d+</th>", frame)) == 12  # 3 omega x 2 conventions x 2 components
    assert "-0.666666666667" in frame and "value_float" in frame
    assert "image/png" in outputs[4][0].data
