"""Numeric backends: SymPy expressions compiled against plain translation tables.

Printing is kept apart from evaluation: an expression tree is turned once into
nested closures over one backend's table, the way ``lambdify`` maps names to
modules, but without generating source text and with exact rationals preserved
(``lambdify`` would print 1/3 as a float for a custom module).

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

from sphsym.derivation.closedform import AsinhRatio, AtanRatio, Moment
from sphsym.errors import InputError, Unsupported
from sphsym.evaluation.basis import arb_asinh_ratio as _arb_asinh_ratio
from sphsym.evaluation.basis import arb_atan_ratio as _arb_atan_ratio
from sphsym.evaluation.program import fold

Env = dict[str, Any]
Node = Callable[[Env], Any]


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


def _constant(table: dict[str, Any], p: int, q: int) -> Node:
    value = table["rational"](p, q)
    # Numbers are rebuilt at call time for the precision-dependent backends.
    if table is TABLES["numpy"] or table is TABLES["longdouble"]:
        return lambda env: value
    make = table["rational"]
    return lambda env: make(p, q)


def _build(expr: sp.Expr, table: dict[str, Any], name: str) -> Node:
    if expr.is_Symbol:
        key = expr.name
        return lambda env: env[key]
    if expr.is_Integer or expr.is_Rational:
        return _constant(table, int(expr.p), int(expr.q))
    if expr is sp.pi:
        pi = table["pi"]
        return (lambda env: pi) if not callable(pi) else (lambda env: pi())
    if expr.is_Add or expr.is_Mul:
        return fold([_build(a, table, name) for a in expr.args], product=bool(expr.is_Mul))
    if expr.is_Pow:
        base, exp = expr.args
        b = _build(base, table, name)
        if exp.is_Integer:
            n = int(exp)
            if name in ("numpy", "longdouble") and 2 <= abs(n) <= 4:
                # numpy's power is a slow general routine for arrays (longdouble above all);
                # up to x^4 repeated products are faster and as accurate (<= 3 roundings).
                power = _small_power(abs(n))
                return (lambda env: power(b(env))) if n > 0 else (lambda env: 1 / power(b(env)))
            if n >= 0:
                return lambda env: b(env) ** n
            return lambda env: 1 / b(env) ** (-n)
        if exp.is_Rational and exp.q == 2:
            n = int(exp.p)
            return _analytic_sqrt_power(b, n, table, name)
        e = _build(exp, table, name)
        if name == "acb":
            return lambda env: b(env).pow(e(env), analytic=env.get("analytic", False))
        return lambda env: table["pow"](b(env), e(env))
    if isinstance(expr, Moment):
        m, n = (sp.Rational(a) for a in expr.args[:2])
        t = _build(expr.args[2], table, name)
        a1, a2, b1, scale = n, m + sp.Rational(1, 2), m + sp.Rational(3, 2), 2 * m + 1
        if name in ("arb", "acb"):
            # Exact parameters as fmpq: arb then knows their differences are exact.
            pa = [fmpq(int(x.p), int(x.q)) for x in (a1, a2)]
            pb = [fmpq(int(b1.p), int(b1.q))]
            return lambda env: table["hyper"](pa, pb, -t(env)) / int(scale)
        if name == "numpy":
            fa, fb, fs = [float(a1), float(a2)], [float(b1)], float(scale)
            return lambda env: table["hyper"](fa, fb, -t(env)) / fs
        ma, mb = [(int(a1.p), int(a1.q)), (int(a2.p), int(a2.q))], [(int(b1.p), int(b1.q))]
        rational = table["rational"]
        return lambda env: table["hyper"]([rational(*x) for x in ma], [rational(*x) for x in mb],
                                          -t(env)) / int(scale)
    if isinstance(expr, sp.atan2) and "atan2" in table:
        y, x = (_build(a, table, name) for a in expr.args)
        fn2 = table["atan2"]
        return lambda env: fn2(y(env), x(env))
    func = _FUNCTIONS.get(expr.func)
    if func is not None:
        arg = _build(expr.args[0], table, name)
        fn = table[func]
        if fn == "analytic":
            return lambda env: arg(env).log(analytic=env.get("analytic", False))
        return lambda env: fn(arg(env))
    raise UnsupportedExpression(f"no {name} translation for {expr.func.__name__} in {expr}")


def _small_power(n: int) -> Callable[[Any], Any]:
    if n == 2:
        return lambda x: x * x
    if n == 3:
        return lambda x: x * x * x
    return lambda x: (x * x) * (x * x)


def _analytic_sqrt_power(b: Node, n: int, table: dict[str, Any], name: str) -> Node:
    """x**(n/2) through one square root, so a complex backend sees one branch cut."""
    if name == "acb":
        def root(env: Env) -> Any:
            return b(env).sqrt(analytic=env.get("analytic", False))
    else:
        sqrt = table["sqrt"]

        def root(env: Env) -> Any:
            return sqrt(b(env))
    if n >= 0:
        return lambda env: root(env) ** n
    return lambda env: 1 / root(env) ** (-n)


def compile_expr(expr: sp.Expr, symbols: tuple[sp.Symbol, ...], backend: str) -> Callable[..., Any]:
    """f(*values, analytic=False) evaluating ``expr`` with ``backend``'s table."""
    if backend not in TABLES:
        raise InputError(f"unknown backend {backend!r}; accepted: {', '.join(TABLES)}")
    # strict: numbers become SymPy numbers, but a string is refused, never parsed as code.
    node = _build(sp.sympify(expr, strict=True), TABLES[backend], backend)
    names = [s.name for s in symbols]

    def evaluate(*values: Any, analytic: bool = False) -> Any:
        env = dict(zip(names, values))
        env["analytic"] = analytic
        return node(env)

    return evaluate


def to_mpf(x: Fraction) -> mpmath.mpf:
    return mpmath.mpf(x.numerator) / x.denominator


