"""The languages of :mod:`sphsym.api.export`: one SymPy printer subclass and one emitter per language.

Each printer keeps SymPy's own printing (literals, functions) and changes only what the
language needs: powers as products and one square root (no ``pow``), the generator's names
only (any other symbol is refused, so no user text reaches the code), ``expm1`` where the
language lacks it (Fortran binds C's).  Each emitter lays one lowered routine out as the
language's function: q, the support test, the shared temporaries, a branch per piece.
"""

from __future__ import annotations

import re
from collections.abc import Callable
from dataclasses import dataclass

import mpmath
import sympy as sp
from sympy.printing.c import C99CodePrinter
from sympy.printing.fortran import FCodePrinter
from sympy.printing.pycode import PythonCodePrinter

#: The generator's own names; a printer refuses every other symbol.
G_NAMES = ("gxx", "gxy", "gxz", "gyy", "gyz", "gzz")
_NAME = re.compile(r"(x|y|z|h0|qq|w|out\([123]\)|gxx|gxy|gxz|gyy|gyz|gzz|t\d+|k\d+)")


# --- what the emitters take -------------------------------------------------------------------

@dataclass(frozen=True)
class Routine:
    """One generated function: its outputs per piece, q, the support and the named constants.

    ``outputs[j]`` are the expressions of piece j (one for w, three for grad w) in the
    loop's names; ``argument`` is q; beyond the support (or for a NaN q) every output is 0."""

    name: str
    tensor: bool
    argument: sp.Expr
    uppers: tuple[float, ...]
    outputs: tuple[tuple[sp.Expr, ...], ...]


class _Constants:
    """Every irrational constant subexpression as a named symbol k0, k1, ... with its double."""

    def __init__(self) -> None:
        self.values: dict[sp.Symbol, float] = {}
        self._by_expr: dict[sp.Expr, sp.Symbol] = {}

    def name(self, c: sp.Expr) -> sp.Symbol:
        if c not in self._by_expr:
            sym = sp.Symbol(f"k{len(self._by_expr)}", real=True)
            value_ = mpmath.mpf(sp.N(c, 40))
            self._by_expr[c], self.values[sym] = sym, float(value_)
        return self._by_expr[c]

    def fold(self, e: sp.Expr) -> sp.Expr:
        if not e.free_symbols:
            return e if e.is_Rational else self.name(e)
        if e.is_Mul or e.is_Add:
            const = [a for a in e.args if not a.free_symbols]
            rest = [self.fold(a) for a in e.args if a.free_symbols]
            joined = (sp.Mul if e.is_Mul else sp.Add)(*const)
            head = [] if not const else [joined if joined.is_Rational else self.name(joined)]
            return (sp.Mul if e.is_Mul else sp.Add)(*head, *rest, evaluate=False)
        if e.args:
            return e.func(*(self.fold(a) for a in e.args), evaluate=False)
        return e


@dataclass(frozen=True)
class Lowered:
    """A routine after one CSE: statements before q, q, shared statements, per piece statements and outputs."""

    routine: Routine
    before: tuple[tuple[sp.Symbol, sp.Expr], ...]
    q: sp.Expr
    shared: tuple[tuple[sp.Symbol, sp.Expr], ...]
    pieces: tuple[tuple[tuple[tuple[sp.Symbol, sp.Expr], ...], tuple[sp.Expr, ...]], ...]

    @property
    def temporaries(self) -> list[str]:
        out = [s for s, _ in self.before] + [s for s, _ in self.shared]
        out += [s for stmts, _ in self.pieces for s, _ in stmts]
        return [str(s) for s in out]


# --- printers: one per language ------------------------------------------------------------

class _Products:
    """Integer powers up to 12 as products, half-integer ones as products and one square root."""

    one = "1.0"
    sqrt = "sqrt"

    def _print_Pow(self, expr, rational=False):  # noqa: ANN001, ANN201 - SymPy's printer signature
        base, e = expr.args
        b = self.parenthesize(base, 100)
        if e.is_Integer and 1 <= abs(int(e)) <= 12:
            prod = "*".join([b] * abs(int(e)))
            return f"({prod})" if int(e) > 0 else f"({self.one}/({prod}))"
        if e.is_Rational and e.q == 2 and abs(e.p) <= 25:
            prod = "*".join([b] * ((abs(int(e.p)) - 1) // 2) + [f"{self.sqrt}({self._print(base)})"])
            return f"({prod})" if e > 0 else f"({self.one}/({prod}))"
        raise ValueError(f"power {e} not printed without pow")

    def _print_Symbol(self, expr):  # noqa: ANN001, ANN201
        if not _NAME.fullmatch(expr.name):
            raise ValueError(f"unexpected symbol {expr.name!r} in a generated kernel")
        return f"sphsym_{expr.name}" if expr.name[0] == "k" else expr.name


class CPrinter(_Products, C99CodePrinter):
    """C99: literals as C99CodePrinter has them (3.0/4.0 folds at compile time), expm1 from <math.h>."""


class FortranPrinter(_Products, FCodePrinter):
    """Fortran 2003 free form; expm1 is C's, bound through an interface in the module."""

    one = "1.0d0"

    def __init__(self) -> None:
        super().__init__({"source_format": "free", "standard": 2003})

    def _print_expm1(self, expr):  # noqa: ANN001, ANN201
        return f"c_expm1({self._print(expr.args[0])})"

    def _print_Integer(self, expr):  # noqa: ANN001, ANN201 - no integer arithmetic in a double expression
        return f"{int(expr)}.0d0"


class NumbaPrinter(_Products, PythonCodePrinter):
    """Python for numba: math.* calls, rationals as float literals (repr round-trips)."""

    sqrt = "math.sqrt"

    def __init__(self) -> None:
        super().__init__({"fully_qualified_modules": True})

    def _print_Rational(self, expr):  # noqa: ANN001, ANN201
        return repr(float(expr))

    def _print_Integer(self, expr):  # noqa: ANN001, ANN201
        return repr(float(expr))

    def _print_expm1(self, expr):  # noqa: ANN001, ANN201
        return f"math.expm1({self._print(expr.args[0])})"


def _double(v: float) -> str:
    """17 significant digits: the nearest double to the exact constant, read back exactly."""
    text = f"{v:.16e}"
    assert float(text) == v
    return text


# --- emitters: one per language ----------------------------------------------------------

def _c_args(r: Routine) -> str:
    grad = r.name.startswith("sphsym_grad")
    second = "const double G[6]" if r.tensor else "double h0"
    return f"const double d[3], {second}" + (", double out[3]" if grad else "")


def _c_routine(low: Lowered, p: CPrinter) -> list[str]:
    r = low.routine
    grad = len(low.pieces[0][1]) == 3
    head = ("void " if grad else "double ") + f"{r.name}({_c_args(r)})"
    lines = [head, "{", "    const double x = d[0], y = d[1], z = d[2];"]
    if r.tensor:
        lines.append("    const double " + ", ".join(f"{n} = G[{i}]" for i, n in enumerate(G_NAMES)) + ";")

    def stmts(block, indent):
        return [f"{indent}const double {s} = {p.doprint(e)};" for s, e in block]

    def results(outs, indent):
        if grad:
            return [f"{indent}out[{k}] = {p.doprint(o)};" for k, o in enumerate(outs)] + [f"{indent}return;"]
        return [f"{indent}return {p.doprint(outs[0])};"]

    lines += stmts(low.before, "    ")
    lines.append(f"    const double qq = {p.doprint(low.q)};")
    zero = ["out[0] = 0.0; out[1] = 0.0; out[2] = 0.0; return;"] if grad else ["return 0.0;"]
    lines.append(f"    if (!(qq < {r.uppers[-1]!r})) {{ {zero[0]} }}  /* outside the support, or d = 0 where q is 0/0 */")
    lines += stmts(low.shared, "    ")
    for j, ((own, outs), upper) in enumerate(zip(low.pieces, r.uppers)):
        last = j == len(low.pieces) - 1
        lines.append("    {" if last and j == 0 else ("    else {" if last else
                     f"    {'if' if j == 0 else 'else if'} (qq < {upper!r}) {{"))
        lines += stmts(own, "        ") + results(outs, "        ") + ["    }"]
    return lines + ["}"]


def _c_file(lows: list[Lowered], constants: _Constants, p: CPrinter) -> str:
    lines = ["#include <math.h>", ""]
    lines += [f"static const double sphsym_{s} = {_double(v)};" for s, v in constants.values.items()]
    for low in lows:
        lines += ["", *_c_routine(low, p)]
    grad = next(low.routine for low in lows if low.routine.name.startswith("sphsym_grad"))
    second, each = ("const double *G", "G + 6 * i") if grad.tensor else ("double h0", "h0")
    lines += ["", f"/* grad w of n offsets d[3 i .. 3 i + 2] into out[3 i ..]{' (G[6 i ..] per offset)' if grad.tensor else ''} */",
              f"void {grad.name}_array(long n, const double *d, {second}, double *out)", "{",
              "    for (long i = 0; i < n; ++i) {", f"        {grad.name}(d + 3 * i, {each}, out + 3 * i);", "    }",
              "}"]
    return "\n".join(lines) + "\n"


def _c_harness(tensor: bool) -> str:
    calls = []
    for i, off in enumerate(OFFSETS):
        calls.append(f"    {{ const double d{i}[3] = {{{', '.join(repr(c) for c in off)}}}; double g[3];")
        if tensor:
            calls.append(f"      sphsym_grad_w_tensor(d{i}, G, g);")
            calls.append(f'      printf("%.17g %.17g %.17g %.17g\\n", sphsym_w_tensor(d{i}, G), g[0], g[1], g[2]); }}')
        else:
            calls.append(f"      sphsym_grad_w(d{i}, h0, g);")
            calls.append(f'      printf("%.17g %.17g %.17g %.17g\\n", sphsym_w(d{i}, h0), g[0], g[1], g[2]); }}')
    setup = (f"    const double G[6] = {{{', '.join(repr(c) for c in TEST_G)}}};" if tensor else "    const double h0 = 1.0;")
    return "\n".join(["", "#ifdef SPHSYM_TEST_MAIN", "#include <stdio.h>",
                      "/* w and grad w at fixed offsets, one line each: w gx gy gz */", "int main(void)", "{",
                      setup, *calls, "    return 0;", "}", "#endif", ""])


def _f_routine(low: Lowered, p: FortranPrinter) -> list[str]:
    r = low.routine
    grad = len(low.pieces[0][1]) == 3
    second = "g" if r.tensor else "h0"
    if grad:
        lines = [f"  subroutine {r.name}(d, {second}, out) bind(C, name=\"{r.name}\")"]
    else:
        lines = [f"  function {r.name}(d, {second}) result(w) bind(C, name=\"{r.name}\")"]
    lines.append("    real(c_double), intent(in) :: d(3)")
    lines.append("    real(c_double), intent(in) :: g(6)" if r.tensor else "    real(c_double), value, intent(in) :: h0")
    lines.append("    real(c_double), intent(out) :: out(3)" if grad else "    real(c_double) :: w")
    names = ["x", "y", "z", "qq", *(list(G_NAMES) if r.tensor else []), *low.temporaries]
    for i in range(0, len(names), 12):
        lines.append("    real(c_double) :: " + ", ".join(names[i:i + 12]))
    lines.append("    x = d(1); y = d(2); z = d(3)")
    if r.tensor:
        lines.append("    " + "; ".join(f"{n} = g({i + 1})" for i, n in enumerate(G_NAMES)))

    def assign(target: str, e: sp.Expr, indent: str) -> list[str]:
        text = p.doprint(e, assign_to=sp.Symbol(target) if _NAME.fullmatch(target) else target)
        return [indent + line.strip() if k == 0 else indent + "   " + line.strip()
                for k, line in enumerate(text.splitlines())]

    def stmts(block, indent):
        return [line for s, e in block for line in assign(str(s), e, indent)]

    def results(outs, indent):
        if grad:
            return [line for k, o in enumerate(outs) for line in assign(f"out({k + 1})", o, indent)]
        return assign("w", outs[0], indent)

    lines += stmts(low.before, "    ") + assign("qq", low.q, "    ")
    zero = "out = 0.0d0" if grad else "w = 0.0d0"
    lines += ["    ! outside the support, or d = 0 where q is 0/0 (NaN)",
              f"    if (.not. (qq < {r.uppers[-1]!r}d0)) then", f"      {zero}", "      return", "    end if"]
    lines += stmts(low.shared, "    ")
    for j, ((own, outs), upper) in enumerate(zip(low.pieces, r.uppers)):
        last = j == len(low.pieces) - 1
        if not (last and j == 0):
            lines.append("    else" if last else f"    {'if' if j == 0 else 'else if'} (qq < {upper!r}d0) then")
        indent = "    " if last and j == 0 else "      "
        lines += stmts(own, indent) + results(outs, indent)
    if len(low.pieces) > 1:
        lines.append("    end if")
    lines.append(f"  end {'subroutine' if grad else 'function'} {r.name}")
    return lines


def _f_file(lows: list[Lowered], constants: _Constants, p: FortranPrinter) -> str:
    names = [low.routine.name for low in lows]
    lines = ["module sphsym_kernel", "  use, intrinsic :: iso_c_binding, only: c_double", "  implicit none",
             "  private", f"  public :: {', '.join(names)}"]
    lines += [f"  real(c_double), parameter :: sphsym_{s} = {_double(v).replace('e', 'd')}"
              for s, v in constants.values.items()]
    lines += ["  interface", "    pure function c_expm1(a) bind(C, name=\"expm1\")",
              "      import :: c_double", "      real(c_double), value, intent(in) :: a",
              "      real(c_double) :: c_expm1", "    end function c_expm1", "  end interface", "contains"]
    for low in lows:
        lines += ["", *_f_routine(low, p)]
    return "\n".join([*lines, "end module sphsym_kernel"]) + "\n"


def _f_harness(tensor: bool) -> str:
    lines = ["", "program sphsym_kernel_test", "  use, intrinsic :: iso_c_binding, only: c_double",
             "  use sphsym_kernel", "  implicit none", "  real(c_double) :: g(3), w",
             "  real(c_double), parameter :: " + ("tg(6) = [" + ", ".join(f"{c!r}d0" for c in TEST_G) + "]"
                                                  if tensor else "h0 = 1.0d0")]
    for off in OFFSETS:
        d = "[" + ", ".join(f"{c!r}d0" for c in off) + "]"
        if tensor:
            lines += [f"  w = sphsym_w_tensor({d}, tg)", f"  call sphsym_grad_w_tensor({d}, tg, g)"]
        else:
            lines += [f"  w = sphsym_w({d}, h0)", f"  call sphsym_grad_w({d}, h0, g)"]
        lines.append("  write(*, '(4es25.16e3)') w, g")
    return "\n".join([*lines, "end program sphsym_kernel_test"]) + "\n"


def _numba_routine(low: Lowered, p: NumbaPrinter) -> list[str]:
    r = low.routine
    grad = len(low.pieces[0][1]) == 3
    args = "d, " + ("G" if r.tensor else "h0") + (", out" if grad else "")
    lines = ["@numba.njit(nogil=True, error_model=\"numpy\", cache=False)", f"def {r.name}({args}):",
             "    x = d[0]", "    y = d[1]", "    z = d[2]"]
    if r.tensor:
        lines += [f"    {n} = G[{i}]" for i, n in enumerate(G_NAMES)]

    def stmts(block, indent):
        return [f"{indent}{s} = {p.doprint(e)}" for s, e in block]

    def results(outs, indent):
        if grad:
            return [f"{indent}out[{k}] = {p.doprint(o)}" for k, o in enumerate(outs)] + [f"{indent}return"]
        return [f"{indent}return {p.doprint(outs[0])}"]

    lines += stmts(low.before, "    ") + [f"    qq = {p.doprint(low.q)}"]
    zero = ["out[0] = 0.0", "out[1] = 0.0", "out[2] = 0.0", "return"] if grad else ["return 0.0"]
    lines += [f"    if not qq < {r.uppers[-1]!r}:  # outside the support, or d = 0 where q is 0/0",
              *(f"        {z}" for z in zero)]
    lines += stmts(low.shared, "    ")
    for j, ((own, outs), upper) in enumerate(zip(low.pieces, r.uppers)):
        last = j == len(low.pieces) - 1
        if not (last and j == 0):
            lines.append("    else:" if last else f"    {'if' if j == 0 else 'elif'} qq < {upper!r}:")
        indent = "    " if last and j == 0 else "        "
        lines += stmts(own, indent) + results(outs, indent)
    return lines


def _numba_file(lows: list[Lowered], constants: _Constants, p: NumbaPrinter) -> str:
    lines = ["import math", "", "import numba", "import numpy as np", ""]
    lines += [f"sphsym_{s} = {_double(v)}" for s, v in constants.values.items()]
    for low in lows:
        lines += ["", "", *_numba_routine(low, p)]
    grad = next(low.routine for low in lows if low.routine.name.startswith("sphsym_grad"))
    second = "G" if grad.tensor else "h0"
    lines += ["", "", "@numba.njit(nogil=True, error_model=\"numpy\", cache=False)",
              f"def sphsym_grad_w_all(d, {second}, out):",
              "    \"\"\"grad w of every offset d[i] (N, 3) into out (N, 3).\"\"\"",
              "    for i in range(d.shape[0]):", f"        {grad.name}(d[i], {second}, out[i])"]
    return "\n".join(lines) + "\n"


def _numba_harness(tensor: bool) -> str:
    second = f"np.array({list(TEST_G)!r})" if tensor else "1.0"
    w, g = ("sphsym_w_tensor", "sphsym_grad_w_tensor") if tensor else ("sphsym_w", "sphsym_grad_w")
    return "\n".join(["", "", "if __name__ == \"__main__\":  # w and grad w at fixed offsets: w gx gy gz",
                      f"    _second = {second}", f"    for _d in {[list(o) for o in OFFSETS]!r}:",
                      "        _d = np.array(_d)", "        _g = np.empty(3)", f"        {g}(_d, _second, _g)",
                      f"        print(\" \".join(format(v, \".17g\") for v in ({w}(_d, _second), *_g)))", ""])


@dataclass(frozen=True)
class Language:
    """What one language needs: its printer, its file, its harness and its comment syntax."""

    printer: Callable[[], object]
    file: Callable[[list[Lowered], _Constants, object], str]
    harness: Callable[[bool], str]
    comment: Callable[[list[str]], str]


def _block_comment(lines: list[str]) -> str:
    return "/*\n" + "".join(f" * {line}\n" for line in lines) + " */\n"


def _prefixed(prefix: str) -> Callable[[list[str]], str]:
    return lambda lines: "".join(f"{prefix} {line}".rstrip() + "\n" for line in lines)


#: One entry per language: adding one is a printer, an emitter and a harness.
TABLE: dict[str, Language] = {
    "c": Language(lambda: CPrinter(), _c_file, _c_harness, _block_comment),
    "fortran": Language(FortranPrinter, _f_file, _f_harness, _prefixed("!")),
    "numba": Language(NumbaPrinter, _numba_file, _numba_harness, _prefixed("#")),
}
#: The offsets of the generated test harness (in units of h0, or of G^-1 for the tensor form).
OFFSETS = ((0.3, 0.1, 0.2), (0.7, -0.4, 0.25), (-0.2, 0.9, -0.6), (1.1, 0.3, -0.5), (0.05, -0.02, 0.01))
#: G of the harness (xx xy xz yy yz zz): symmetric positive definite, non-diagonal.
TEST_G = (1.25, 0.125, -0.25, 0.875, 0.0625, 1.5)


__all__ = ["G_NAMES", "OFFSETS", "TABLE", "TEST_G", "Language", "Lowered", "Routine"]
