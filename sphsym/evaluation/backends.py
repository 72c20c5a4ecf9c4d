"""Numeric backends: SymPy expressions compiled against plain translation tables.

An expression tree is turned once into a small Python function over one backend's
table, the way ``lambdify`` maps names to modules, but with every number and function
bound by name rather than printed (exact rationals preserved: ``lambdify`` would print
1/3 as a float for a custom module; and no text of the expression is ever parsed).

Tables: ``numpy`` (double, vectorised), ``longdouble`` (numpy with its constants in
``np.longdouble``), ``mpmath`` (arbitrary precision, no
bounds), ``arb`` (real balls) and ``acb`` (complex balls, for ``acb.integral``;
branch-cut functions forward its ``analytic`` flag so the integrator is told where
the integrand is not holomorphic -- forgetting it gives tight, wrong enclosures).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from fractions import Fraction
from typing import Any

import mpmath
import numpy as np
import sympy as sp
from flint import acb, arb, fmpq

from sphsym.errors import InputError, Unsupported
from sphsym.evaluation.basis import arb_asinh_ratio as _arb_asinh_ratio
from sphsym.evaluation.basis import arb_atan_ratio as _arb_atan_ratio
from sphsym.symbolic.closedform import AsinhRatio, AtanRatio, Moment


def _scipy_special():
    """scipy.special, imported when a double-precision 2F1 or erf is first evaluated (0.14 s of import)."""
    import scipy.special  # lazy: 0.14-1.2 s (-X importtime); only a double-precision 2F1 or erf needs it

    return scipy.special


def _arb_hyp2f1(a: list, b: list, z: arb) -> arb:
    (a1, a2), (b1,) = a, b
    return z.hypgeom_2f1(a1, a2, b1)


def _acb_hyp2f1(a: list, b: list, z: acb) -> acb:
    (a1, a2), (b1,) = a, b
    return z.hypgeom_2f1(a1, a2, b1)


# L(s) = int_0^1 du / (1 + (s - 1) u^2), evaluated without cancellation in each backend.
# With t = s - 1 and x = sqrt(|t|): atan(x)/x for t > 0; for t < 0, atanh(x)/x written as
# (log1p(x) - log(s)/2)/x, a sum of two non-negative terms that stays accurate both for
# s -> 0 (where atanh(x) with x -> 1 would need 1 - x) and for s -> 1.  s, not t, is the
# argument because s = omega^-3 is computed directly, while 1 + t would lose it.


def _floats(s: Any) -> np.ndarray:
    s = np.asarray(s)
    return s if s.dtype.kind == "f" else s.astype(float)  # keeps longdouble


def _branches(s: np.ndarray, above: Callable, below: Callable) -> np.ndarray:
    """above(x, s) for s > 1 and below(x, s) for s < 1, x = sqrt(|s - 1|), divided by x; 1 at s = 1.

    In double both branches over the whole array and one select are fastest (SIMD);
    in longdouble each transcendental costs 20-40x more, so only the entries that
    need a branch are computed.
    """
    t = s - 1.0
    x = np.abs(t)
    np.sqrt(x, out=x)
    with np.errstate(divide="ignore", invalid="ignore"):
        if s.dtype == np.float64 or s.ndim == 0:
            out = np.where(t > 0, above(x, s), below(x, s))
        else:
            out = np.empty_like(s)
            up = t > 0
            out[up] = above(x[up], s[up])
            out[~up] = below(x[~up], s[~up])
        out /= x
    out[t == 0] = 1.0
    return out


def _np_atan_ratio(s: Any) -> Any:
    # log(s) is correctly rounded for the floating-point s, so it needs no log1p(t).
    return _branches(_floats(s), lambda x, s: np.arctan(x), lambda x, s: np.log1p(x) - 0.5 * np.log(s))


def _mp_branches(s: Any, above: Callable, below: Callable) -> Any:
    """The mpmath counterpart of :func:`_branches`."""
    t = s - 1
    if t == 0:
        return mpmath.mpf(1)
    x = mpmath.sqrt(abs(t))
    return (above(x, s) if t > 0 else below(x, s)) / x


def _mp_atan_ratio(s: Any) -> Any:
    return _mp_branches(s, lambda x, s: mpmath.atan(x), lambda x, s: mpmath.log1p(x) - mpmath.log(s) / 2)


# K(s) = int_0^1 du / sqrt(1 + (s - 1) u^2): asinh(x)/x for t > 0; for t < 0, asin(x)/x
# written as atan2(x, sqrt(s))/x, which needs no 1 - x as s -> 0.


def _np_asinh_ratio(s: Any) -> Any:
    return _branches(_floats(s), lambda x, s: np.arcsinh(x), lambda x, s: np.arctan2(x, np.sqrt(s)))


def _mp_asinh_ratio(s: Any) -> Any:
    return _mp_branches(s, lambda x, s: mpmath.asinh(x), lambda x, s: mpmath.atan2(x, mpmath.sqrt(s)))


def _acb_asinh_ratio(s: acb) -> acb:
    return acb(_arb_asinh_ratio(s.real)) if s.imag == 0 else acb.nan()


def _acb_atan_ratio(s: acb) -> acb:
    return acb(_arb_atan_ratio(s.real)) if s.imag == 0 else acb.nan()


TABLES: dict[str, dict[str, Any]] = {
    "numpy": {
        "rational": lambda p, q: p / q,
        "pi": math.pi,
        "sin": np.sin, "cos": np.cos, "tan": np.tan, "sqrt": np.sqrt, "log": np.log,
        "atan": np.arctan, "atanh": np.arctanh, "asin": np.arcsin, "asinh": np.arcsinh,
        "exp": np.exp, "pow": np.power, "acos": np.arccos, "atan2": np.arctan2, "erf": lambda x: _scipy_special().erf(x),
        "hyper": lambda a, b, z: _scipy_special().hyp2f1(a[0], a[1], b[0], z),
        "atan_ratio": _np_atan_ratio,
        "asinh_ratio": _np_asinh_ratio,
    },
    "longdouble": {},  # numpy with constants in np.longdouble; filled below
    "mpmath": {
        "rational": lambda p, q: mpmath.mpf(p) / q,
        "pi": lambda: mpmath.mp.pi,
        "sin": mpmath.sin, "cos": mpmath.cos, "tan": mpmath.tan, "sqrt": mpmath.sqrt,
        "log": mpmath.log, "atan": mpmath.atan, "atanh": mpmath.atanh, "asin": mpmath.asin,
        "asinh": mpmath.asinh, "exp": mpmath.exp, "pow": mpmath.power, "acos": mpmath.acos,
        "atan2": mpmath.atan2, "erf": mpmath.erf,
        "hyper": lambda a, b, z: mpmath.hyp2f1(a[0], a[1], b[0], z),
        "atan_ratio": _mp_atan_ratio,
        "asinh_ratio": _mp_asinh_ratio,
    },
    "arb": {
        "rational": lambda p, q: arb(fmpq(p, q)),
        "pi": arb.pi,
        "sin": arb.sin, "cos": arb.cos, "tan": arb.tan, "sqrt": arb.sqrt, "log": arb.log,
        "atan": arb.atan, "atanh": arb.atanh, "asin": arb.asin, "asinh": arb.asinh,
        "exp": arb.exp, "pow": lambda x, e: x**e, "acos": arb.acos, "atan2": arb.atan2, "erf": arb.erf,
        "hyper": _arb_hyp2f1,
        "atan_ratio": _arb_atan_ratio,
        "asinh_ratio": _arb_asinh_ratio,
    },
    "acb": {
        "rational": lambda p, q: acb(fmpq(p, q)),
        "pi": acb.pi,
        "sin": acb.sin, "cos": acb.cos, "tan": acb.tan, "exp": acb.exp,
        "sqrt": "analytic", "log": "analytic", "pow": "analytic",
        "atan": acb.atan, "atanh": acb.atanh, "asin": acb.asin, "asinh": acb.asinh, "erf": acb.erf,
        "hyper": _acb_hyp2f1,
        "atan_ratio": _acb_atan_ratio,
        "asinh_ratio": _acb_asinh_ratio,
    },
}

TABLES["longdouble"] = {
    **TABLES["numpy"],
    "rational": lambda p, q: np.longdouble(p) / np.longdouble(q),
    "pi": np.longdouble("3.14159265358979323846264338327950288"),
}

_FUNCTIONS = {
    sp.sin: "sin", sp.cos: "cos", sp.tan: "tan", sp.log: "log", sp.exp: "exp",
    sp.atan: "atan", sp.atanh: "atanh", sp.asin: "asin", sp.asinh: "asinh", sp.acos: "acos",
    AtanRatio: "atan_ratio", AsinhRatio: "asinh_ratio", sp.erf: "erf",
}


class UnsupportedExpression(Unsupported, TypeError):
    pass


class _Emitter:
    """One backend's program for one expression, as Python source over the table's names.

    Each distinct subexpression becomes one assignment ``tK = ...`` (SymPy shares identical
    subtrees, e.g. ``omega**3`` in a numerator and a denominator, and each is computed once);
    sums and products are left to right in the expression's argument order, as
    :func:`sphsym.evaluation.program.fold` does for a stored program, so both give the same
    ball.  The source holds only names this class makes: every number and function of the
    table is bound in the namespace, never printed, so nothing of the expression is parsed.
    Measured: 2-3x faster per call than the nested closures it replaced (the u-integrand of
    dv_x under ``acb.integral``), the same balls bit for bit."""

    def __init__(self, table: dict[str, Any], name: str, symbols: tuple[sp.Symbol, ...]) -> None:
        self.table, self.name = table, name
        self.namespace: dict[str, Any] = {}
        self.lines: list[str] = []
        self.done: dict[sp.Basic, str] = {}
        self.args = {s.name: f"a{i}" for i, s in enumerate(symbols)}
        self.precise = table is not TABLES["numpy"] and table is not TABLES["longdouble"]

    def bind(self, value: Any) -> str:
        key = f"c{len(self.namespace)}"
        self.namespace[key] = value
        return key

    def emit(self, expr: sp.Basic) -> str:
        """The name holding ``expr``'s value (an argument, or a temporary assigned once)."""
        if expr.is_Symbol:
            if expr.name not in self.args:
                raise UnsupportedExpression(f"{expr.name} is not among the arguments")
            return self.args[expr.name]
        if expr in self.done:
            return self.done[expr]
        line = self._line(expr)
        temp = f"t{len(self.done)}"
        self.lines.append(f"    {temp} = {line}")
        self.done[expr] = temp
        return temp

    def _line(self, expr: sp.Basic) -> str:
        table, name = self.table, self.name
        if expr.is_Integer or expr.is_Rational:
            p, q = int(expr.p), int(expr.q)
            # Numbers are rebuilt at call time for the precision-dependent backends, except
            # small dyadic ones (1, -1, 2, 1/2, 3/4 ...): exact at any precision, so the value
            # built once is the value built at call time.
            if not self.precise or (abs(p) < 2**30 and q < 2**30 and q & (q - 1) == 0):
                return self.bind(table["rational"](p, q))
            return f"{self.bind(table['rational'])}({self.bind(p)}, {self.bind(q)})"
        if expr is sp.pi:
            pi = table["pi"]
            return f"{self.bind(pi)}()" if callable(pi) else self.bind(pi)
        if expr.is_Add or expr.is_Mul:
            parts = [self.emit(a) for a in expr.args]
            return (" * " if expr.is_Mul else " + ").join(parts)
        if expr.is_Pow:
            base, exp = expr.args
            b = self.emit(base)
            if exp.is_Integer:
                n = int(exp)
                if name in ("numpy", "longdouble") and 2 <= abs(n) <= 4:
                    # numpy's power is a slow general routine for arrays (longdouble above all);
                    # up to x^4 repeated products are faster and as accurate (<= 3 roundings).
                    power = {2: f"{b} * {b}", 3: f"{b} * {b} * {b}", 4: f"({b} * {b}) * ({b} * {b})"}[abs(n)]
                    return power if n > 0 else f"1 / ({power})"
                return f"{b} ** {self.bind(n)}" if n >= 0 else f"1 / {b} ** {self.bind(-n)}"
            if exp.is_Rational and exp.q == 2:
                # x**(n/2) through one square root, so a complex backend sees one branch cut.
                n = int(exp.p)
                root = f"{b}.sqrt(analytic=analytic)" if name == "acb" else f"{self.bind(table['sqrt'])}({b})"
                return f"({root}) ** {self.bind(n)}" if n >= 0 else f"1 / ({root}) ** {self.bind(-n)}"
            e = self.emit(exp)
            if name == "acb":
                return f"{b}.pow({e}, analytic=analytic)"
            return f"{self.bind(table['pow'])}({b}, {e})"
        if isinstance(expr, Moment):
            return self._moment(expr)
        if isinstance(expr, sp.atan2) and "atan2" in table:
            y, x = (self.emit(a) for a in expr.args)
            return f"{self.bind(table['atan2'])}({y}, {x})"
        func = _FUNCTIONS.get(expr.func)
        if func is not None:
            arg = self.emit(expr.args[0])
            fn = table[func]
            if fn == "analytic":
                return f"{arg}.log(analytic=analytic)"
            return f"{self.bind(fn)}({arg})"
        raise UnsupportedExpression(f"no {name} translation for {expr.func.__name__} in {expr}")

    def _moment(self, expr: Moment) -> str:
        table, name = self.table, self.name
        m, n = (sp.Rational(a) for a in expr.args[:2])
        t = self.emit(expr.args[2])
        a1, a2, b1, scale = n, m + sp.Rational(1, 2), m + sp.Rational(3, 2), 2 * m + 1
        hyper = self.bind(table["hyper"])
        if name in ("arb", "acb"):
            # Exact parameters as fmpq: arb then knows their differences are exact.
            pa = self.bind([fmpq(int(x.p), int(x.q)) for x in (a1, a2)])
            pb = self.bind([fmpq(int(b1.p), int(b1.q))])
            return f"{hyper}({pa}, {pb}, -{t}) / {self.bind(int(scale))}"
        if name == "numpy":
            fa, fb = self.bind([float(a1), float(a2)]), self.bind([float(b1)])
            return f"{hyper}({fa}, {fb}, -{t}) / {self.bind(float(scale))}"
        rational = self.bind(table["rational"])
        ma = ", ".join(f"{rational}({self.bind(int(x.p))}, {self.bind(int(x.q))})" for x in (a1, a2))
        mb = f"{rational}({self.bind(int(b1.p))}, {self.bind(int(b1.q))})"
        return f"{hyper}([{ma}], [{mb}], -{t}) / {self.bind(int(scale))}"

    def function(self, expr: sp.Basic) -> Callable[..., Any]:
        result = self.emit(expr)
        params = ", ".join(self.args.values())
        source = "\n".join([f"def evaluate({params}{', ' if params else ''}analytic=False):",
                            *self.lines, f"    return {result}"])
        exec(compile(source, f"<sphsym {self.name} program>", "exec"), self.namespace)  # noqa: S102 - names only
        return self.namespace["evaluate"]


def compile_expr(expr: sp.Expr, symbols: tuple[sp.Symbol, ...], backend: str) -> Callable[..., Any]:
    """f(*values, analytic=False) evaluating ``expr`` with ``backend``'s table."""
    if backend not in TABLES:
        raise InputError(f"unknown backend {backend!r}; accepted: {', '.join(TABLES)}")
    # strict: numbers become SymPy numbers, but a string is refused, never parsed as code.
    return _Emitter(TABLES[backend], backend, tuple(symbols)).function(sp.sympify(expr, strict=True))


def to_mpf(x: Fraction) -> mpmath.mpf:
    return mpmath.mpf(x.numerator) / x.denominator


