"""The printed equations are typeset from SymPy objects that show the page (issue 27).

The typeset forms of Eqs. 20-21 are built with evaluation off, so each line keeps the
terms the paper prints; each is checked here against the transcription the checks use, so
the page shown and the line checked cannot drift apart.  The equations no check computes
with (Eqs. 1-7, 9, 11, 12, 19, 22-24) are SymPy objects too, and no printed form typesets
to the ASCII of SymPy's string form.
"""

from __future__ import annotations

import re
import shutil
import subprocess

import pytest
import sympy as sp
from sphsym.derivations import section2, section3, section4, section5
from sphsym.derivations._helpers import evaluated

from sphsym.apps.typeset import math, tex, text
from sphsym.evaluation.compare import equal

PRINTED = {**section2.PRINTED, **section3.PRINTED, **section4.PRINTED, **section5.PRINTED}
#: What SymPy's string form or a plain-text transcription leaves in a PDF.
ASCII = re.compile(r"\*\*|_hat|x_hat|sqrt\(|log\(|Derivative\(|\boo\b|\{'|\('|dx_\{")


def _integrand(shown: sp.Basic) -> sp.Expr:
    """The typeset line with its integral signs removed and C_x = C_z = 1, evaluated."""
    plain = evaluated(shown)
    plain = plain.replace(lambda e: isinstance(e, sp.Integral), lambda e: e.function)
    return plain.subs({section3.C_X: 1, section3.C_Z: 1})


@pytest.mark.parametrize("eq, line", [("eq20", line) for line in section3.EQ20] + [("eq21", line) for line in section3.EQ21],
                         ids=lambda x: x if isinstance(x, str) else x.label)
def test_each_typeset_line_is_the_transcription_it_shows(eq, line):
    assert line.shown is not None
    cmp = equal(_integrand(line.shown), line.integrand, symbolic=False, samples=6)
    assert cmp.equal, (eq, line.label, cmp.describe())


@pytest.mark.parametrize("entry", ["eq25.line1", "eq25.line2", "eq25.line3", "eq26.line1", "eq26.line2"])
def test_eqs_25_26_as_typeset_are_the_transcriptions(entry):
    """Eqs. 25-26 as set (integral signs, C^k, h) are the checked lines once the integrals are done,
    C = 1 and h the paper's ellipsoid."""
    from sphsym.model.shape import paper_ellipsoid

    shown = evaluated(section4.SHOWN[entry]).doit().subs({section4._C_K: 1, section4._C_Z: 1})
    shown = shown.subs(section4._h, paper_ellipsoid().h)
    line = (section4.EQ25 + section4.EQ26)[list(section4.SHOWN).index(entry)]
    assert equal(shown, line, symbolic=False, samples=6).equal, entry


def test_the_test_can_fail():
    """A typeset line compared with the next one's transcription differs (line 1 lacks a factor)."""
    first, second = section3.EQ20[0], section3.EQ20[2]
    assert not equal(_integrand(first.shown), second.integrand, symbolic=False, samples=6).equal


def test_lines_2_and_3_of_eq20_read_as_printed():
    """Before: SymPy's simplification made line 2 read exactly as line 3, and the prefactor (3 - 3 gamma)."""
    two, three = (math(PRINTED[f"eq20.line{i}"], as_built=True) for i in (2, 3))
    assert two != three
    assert r"\frac{1}{\cos{\left(\theta \right)} \cos{\left(\phi \right)}}" in two  # the printed reciprocal
    for latex in (two, three):
        assert latex.startswith(r"- \frac{3 \left(\gamma - 1\right) C_{x}}{4 \pi}")


@pytest.mark.parametrize("entry", ["eq1", "eq2", "eq3", "eq4", "eq5", "eq6", "eq7", "eq9", "eq11", "eq12", "eq19",
                                   "eq22.Sxx", "eq22.Szz", "eq23", "eq24"])
def test_the_equations_no_check_computes_with_are_sympy_objects(entry):
    assert isinstance(PRINTED[entry], sp.Basic), entry


def test_no_printed_form_typesets_to_ascii():
    for entry, form in PRINTED.items():
        latex = math(form, as_built=True)
        assert not ASCII.search(latex), (entry, latex)
        if entry.startswith(("eq20", "eq21", "eq25", "eq26")):  # the prefactor as printed, not SymPy's (3 - 3 gamma)
            assert r"3 - 3 \gamma" not in latex and r"\frac{3}{4} - " not in latex, (entry, latex)
    assert r"\hat{x}^{k}" in math(PRINTED["eq9"], as_built=True)
    assert r"\frac{\partial h}{\partial \hat{x}^{k}}" in math(PRINTED["eq9"], as_built=True)


def test_prose_is_escaped_and_never_rewritten():
    """The prose converter once read "Eqs. 20-21" as arithmetic ("Eqs. -1"): text is only escaped."""
    assert tex("singular at the roots of the printed Eqs. 20-21") == "singular at the roots of the printed Eqs. 20--21"
    assert tex("x = 20-21") == "x = 20-21"  # not a range of numbered things: the hyphen stays
    assert tex("--out") == "-{}-out"
    assert tex("dθ/dx̂ᵏ → ∞") == r"d$\theta$/d$\hat{x}^{k}$ $\to$ $\infty$"
    assert tex("a_b {c} 50% $x$ #1 ^^5c") == r"a\_b \{c\} 50\% \$x\$ \#1 \^{}\^{}5c"


def test_prose_prints_its_sympy_objects():
    from sphsym.api.checks import joined, say

    omega = sp.Symbol("omega", positive=True)
    p = say("limit ", omega ** sp.Rational(-3, 2), " as omega -> 0")
    assert str(p) == "limit omega**(-3/2) as omega -> 0"  # the plain form (check.json) as before
    assert text(p) == r"limit $\frac{1}{\omega^{\frac{3}{2}}}$ as omega $\to$ 0"
    both = joined("; ", [p, "plain"])
    assert str(both) == "limit omega**(-3/2) as omega -> 0; plain" and r"\omega" in text(both)
    import pickle

    assert text(pickle.loads(pickle.dumps(both))) == text(both)


@pytest.mark.skipif(shutil.which("pdflatex") is None, reason="pdflatex is not installed")
def test_every_printed_form_compiles(tmp_path):
    """Each typeset form through pdflatex (amsmath only): a notation TeX cannot read (x'^{k} is a
    double superscript) fails here, not in the middle of the report."""
    body = "\n".join(f"% {entry}\n\\begin{{multline*}}\n{math(form, as_built=True)}\n\\end{{multline*}}"
                     for entry, form in PRINTED.items())
    (tmp_path / "t.tex").write_text("\\documentclass{article}\n\\usepackage{amsmath,amssymb}\n\\begin{document}\n"
                                    + body + "\n\\end{document}\n")
    done = subprocess.run(["pdflatex", "-interaction=nonstopmode", "-halt-on-error", "t.tex"], cwd=tmp_path,
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stdout[-1500:]


@pytest.mark.skipif(shutil.which("pdflatex") is None, reason="pdflatex is not installed")
def test_every_character_the_escaper_knows_compiles(tmp_path):
    """Every mapped character, alone and in the runs the ledger writes (δₖₗ, x̂ᵏ, h₀³, ⁻¹), through
    pdflatex: a run of scripts must be one script, not a double subscript."""
    from sphsym.apps.typeset import _ESCAPES, _MATH

    sample = " ".join([*_MATH, *_ESCAPES, "δₖₗ x̂ᵏ ẑ h₀³ ⁻¹ ∂x̂ⁿ/∂x̂ᵏ Eqs. 20-21 --out a_b ^^5c"])
    (tmp_path / "t.tex").write_text("\\documentclass{article}\n\\usepackage[T1]{fontenc}\n\\usepackage{amsmath,amssymb}\n"
                                    "\\begin{document}\n" + tex(sample) + "\n\\end{document}\n")
    done = subprocess.run(["pdflatex", "-interaction=nonstopmode", "-halt-on-error", "t.tex"], cwd=tmp_path,
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stdout[-1500:]
