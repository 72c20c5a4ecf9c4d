"""The particle kernel gradient compiled from its symbolic source (numba).

The gradient dW/dx^k of a setting (profile x shape x convention) is derived by SymPy in
x, y, z (:func:`sphsym.symbolic.cartesian.gradient`), rewritten exactly in |G d| and |d| where
the shape is a quadratic form (:func:`_in_quadratic_form`), each profile piece substituted, the
three components of each piece reduced by one common-subexpression pass, and printed by
SymPy's Python code printer into one loop over the offsets: for each offset, r, h(d_hat),
q = r/h, the piece that holds q, and the three components at once.  No text from a user
reaches the generator: a user's shape or profile is a SymPy tree built by sphsym's own
parser, and only SymPy's printer writes the source.  numba compiles it (about a second per
setting, once per process); without numba the callable falls back to the numpy path.

The public face is :func:`sphsym.api.particles.kernel_gradient` (``sphsym.kernel_gradient``)::

    >>> import numpy as np
    >>> from sphsym import kernel_gradient
    >>> grad = kernel_gradient(omega="2", convention="consistent")
    >>> grad(np.array([[0.3, 0.1, 0.2]])).shape
    (1, 3)
"""

from __future__ import annotations

import math
from collections.abc import Callable
from functools import lru_cache

import numpy as np
import sympy as sp
from sympy.printing.pycode import PythonCodePrinter

from sphsym.model.setting import Setting
from sphsym.model.symbols import X, h0, q
from sphsym.symbolic.cartesian import gradient, h_cartesian


class _Printer(PythonCodePrinter):
    """math.* calls and float literals; integer and half-integer powers as products and one
    square root (numba's pow is several times slower than the product it replaces)."""

    def _print_Pow(self, expr, rational=False):
        base, e = expr.args
        if e.is_Integer and 1 <= abs(int(e)) <= 4:
            b = self.parenthesize(base, 100)
            prod = "*".join([b] * abs(int(e)))
            return f"({prod})" if int(e) > 0 else f"(1.0/({prod}))"
        if e == sp.Rational(1, 2):
            return f"math.sqrt({self._print(base)})"
        if e == -sp.Rational(1, 2):
            return f"(1.0/math.sqrt({self._print(base)}))"
        if e.is_Rational and e.q == 2 and abs(e.p) <= 9:  # b**(n/2): b**((n-1)/2) sqrt(b), no pow call (LLVM
            b = self.parenthesize(base, 100)             # shares the sqrt with the one CSE already made)
            prod = "*".join([b] * ((abs(int(e.p)) - 1) // 2) + [f"math.sqrt({self._print(base)})"])
            return f"({prod})" if e > 0 else f"(1.0/({prod}))"
        return super()._print_Pow(expr, rational=rational)

    def _print_not_supported(self, expr):
        # A function the printer has no translation for would be written out by name into code that
        # is exec'd: refused instead (the kernel's expressions are SymPy's, built from parsed input).
        raise ValueError(f"no translation of {type(expr).__name__} in a kernel gradient")

    def _print_Symbol(self, expr):
        # Only the loop's own names can appear: x, y, z, h0 and the CSE temporaries t0, t1, ...
        name = {h0.name: "h0"}.get(expr.name, expr.name)
        if name not in ("x", "y", "z", "h0", "qq") and not (name[:1] == "t" and name[1:].isdigit()):
            raise ValueError(f"unexpected symbol {expr.name!r} in a kernel gradient (give the shape's parameters)")
        return name

    def _print_Rational(self, expr):
        return repr(float(expr))

    def _print_Integer(self, expr):
        return repr(float(expr))


@lru_cache(maxsize=32)
def _reduced(setting: Setting) -> tuple[tuple, tuple, dict, int]:
    """The CSE of a setting's loop: (subexpressions, [q, piece 0's three components, ...], each
    subexpression's users (:func:`_owners`), the number of pieces).  Once per setting and process:
    the SymPy work of a loop (the quadratic-form rewriting most of it), the same for its "each" and
    "sum" modes, which a setting's gradients and moment sums both compile."""
    profile, shape, conv = setting.profile, setting.shape, setting.convention
    f = sp.Function("f")
    # The profile's argument r/h is the loop's qq, computed once: it is replaced by a symbol
    # before the pieces are substituted, so f(q) and f'(q) are polynomials in qq.
    rr = sp.sqrt(X[0] ** 2 + X[1] ** 2 + X[2] ** 2)
    argument = rr / h_cartesian(shape)
    qq = sp.Symbol("qq", nonnegative=True)
    form = _quadratic_form(shape)
    grads = [gradient(shape, conv, k, profile) for k in range(3)]
    if form is not None:  # an ellipsoid or a smoothing tensor: r/h = sqrt(P(d))/h0, P a quadratic form
        ratios: dict[sp.Expr, sp.Expr] = {}
        grads, argument = [_in_quadratic_form(g, form, ratios) for g in grads], sp.sqrt(form[1]) / h0
    grads = [g.xreplace({argument: qq}) for g in grads]
    pieces = [[with_profile(g, f, poly, dpoly) for g in grads] for poly, dpoly, _ in profile.evaluation_pieces]
    # One CSE over qq and every piece's three components: what they share (|d|, the square
    # root of the shape's quadratic form) is computed once, before the branch, as a hand-written
    # loop has it; what one piece alone uses stays in its branch.
    subs, reduced = sp.cse([_argument(shape) if form is None else argument, *(c for comps in pieces for c in comps)],
                           symbols=sp.numbered_symbols("t"))
    return tuple(subs), tuple(reduced), _owners(subs, reduced), len(pieces)


def _source(setting: Setting, mode: str = "each") -> str:
    """The loop's source.  ``mode="each"``: ``_grad_all(d, h0, out)`` writes grad W of every
    offset into out (N, 3).  ``mode="sum"``: ``_moment_sums(d, h0, out)`` adds
    sum_i d_i^l dW/dx^k(d_i) into out[l, k] (3, 3) in the same pass, with no (N, 3) array."""
    profile = setting.profile
    printer = _Printer({"fully_qualified_modules": True})
    x, y, z = X
    each = mode == "each"
    lines = ["def _grad_all(d, h_value, out):" if each else "def _moment_sums(d, h_value, out):",
             *([] if each else [f"    s{a}{b} = 0.0" for a in range(3) for b in range(3)]),
             "    for i in range(d.shape[0]):",
             "        x = d[i, 0]", "        y = d[i, 1]", "        z = d[i, 2]", "        h0 = h_value"]
    subs, reduced, owners, n_pieces = _reduced(setting)
    placed = {"qq": [], "shared": [], **{j: [] for j in range(n_pieces)}}
    for sym, expr in subs:
        users = owners[sym]
        where = "qq" if "qq" in users else ("shared" if len(users) > 1 else next(iter(users)))
        placed[where].append(f"{printer.doprint(expr)}")
        placed[where][-1] = f"{sym} = {placed[where][-1]}"
    lines += [f"        {line}" for line in placed["qq"]]
    lines += [f"        qq = {printer.doprint(reduced[0])}",
              # "not 0 < qq <" sends the offset 0 (qq NaN, r/h = 0/0, or 0 where r cancelled) to zero, as
              # the numpy path does: the gradient of an even kernel at its own centre.
              f"        if not 0.0 < qq < {float(profile.support)!r}:",
              *(["            out[i, 0] = 0.0", "            out[i, 1] = 0.0", "            out[i, 2] = 0.0"]
                if each else []),
              "            continue"]
    lines += [f"        {line}" for line in placed["shared"]]
    for j, (_, upper) in enumerate(profile.pieces):
        last = j == n_pieces - 1
        lines.append("        else:" if last else f"        {'if' if j == 0 else 'elif'} qq < {float(upper)!r}:")
        lines += [f"            {line}" for line in placed[j]]
        for k in range(3):
            target = f"out[i, {k}]" if each else f"g{k}"
            lines.append(f"            {target} = {printer.doprint(reduced[1 + 3 * j + k])}")
        if not each:
            lines += [f"            s{a}{b} += {'xyz'[a]} * g{b}" for a in range(3) for b in range(3)]
    if not each:
        lines += [f"    out[{a}, {b}] += s{a}{b}" for a in range(3) for b in range(3)]
    del x, y, z
    return "\n".join(lines) + "\n"


def with_profile(expr: sp.Expr, f: sp.Function, piece: sp.Expr, derivative: sp.Expr) -> sp.Expr:
    """``expr`` with f and f' replaced by one piece of the profile and its derivative, both in the
    forms of :attr:`KernelProfile.evaluation_pieces` (no cancellation near a piece's end).  No
    ``doit``: it would evaluate the unevaluated shifted variables and expand them again."""
    def replace_subs(e: sp.Subs) -> sp.Expr:
        inner = e.expr
        if isinstance(inner, sp.Derivative) and inner.expr.func == f and inner.derivative_count == 1:
            return derivative.subs(q, e.point[0])
        return e

    expr = expr.replace(lambda e: isinstance(e, sp.Subs), replace_subs)
    expr = expr.replace(lambda e: isinstance(e, sp.Derivative) and e.expr.func == f and e.derivative_count == 1,
                        lambda e: derivative.subs(q, e.variables[0]))
    out = expr.replace(f, sp.Lambda(q, piece))
    if out.has(sp.Derivative, sp.Subs):
        raise ValueError(f"a derivative of f of order > 1 is left in {out}")
    return out


def _owners(subs: list[tuple[sp.Symbol, sp.Expr]], reduced: list[sp.Expr]) -> dict[sp.Symbol, set]:
    """For each CSE temporary, who needs it, directly or through another temporary: "qq"
    (the argument, reduced[0]) or the index of a piece (reduced[1 + 3 j + k])."""
    owners: dict[sp.Symbol, set] = {sym: set() for sym, _ in subs}
    for i, expr in enumerate(reduced):
        who = "qq" if i == 0 else (i - 1) // 3
        for sym in expr.free_symbols & owners.keys():
            owners[sym].add(who)
    for sym, expr in reversed(subs):  # temporaries come in dependency order: pass needs backwards
        for dep in expr.free_symbols & owners.keys():
            owners[dep] |= owners[sym]
    return owners


def _quadratic_form(shape) -> tuple[sp.Expr, sp.Expr] | None:
    """(S^2, P) when (h0/h)^2 = S^2 = P(d)/r^2 with P a quadratic form in x, y, z (an ellipsoid,
    a smoothing tensor: h = h0/|G d_hat|, P = |G d|^2), else None."""
    squared = sp.cancel((h0 / h_cartesian(shape)) ** 2)
    form = sp.expand(sp.cancel(squared * (X[0] ** 2 + X[1] ** 2 + X[2] ** 2)))
    if form.free_symbols - set(X) or not form.is_polynomial(*X) or sp.Poly(form, *X).total_degree() != 2:
        return None
    return squared, form


def _in_quadratic_form(expr: sp.Expr, form: tuple[sp.Expr, sp.Expr],
                       ratios: dict[sp.Expr, sp.Expr] | None = None) -> sp.Expr:
    """``expr`` with every half-integer power of S^2 = P/r^2 written as one of P over one of r,
    and the coefficient of each f(.) and f'(.) reduced: a rational function of x, y, z and the
    two roots s = sqrt(P) = |G d|, r = |d|, cancelled with s^2 = P and r^2 = x^2 + y^2 + z^2.
    r leaves where it can (for the volume and det normalisations entirely: grad q =
    G^2 d/(h0 |G d|)), and what remains is products of |G d|, r and d, as a hand-written loop
    has them.  Exact rewriting: the same function, fewer square roots and divisions.  ``ratios``
    remembers each base's ratio to S^2 (pass one dict for the expressions of one shape)."""
    squared, quad = form
    rr2 = X[0] ** 2 + X[1] ** 2 + X[2] ** 2
    # Each base's ratio to S^2 cancelled once: the walk meets the same few bases thousands of
    # times (the three components of a setting share them), and both lambdas need the ratio.
    ratios = {} if ratios is None else ratios

    def ratio(base: sp.Expr) -> sp.Expr:
        if base not in ratios:
            ratios[base] = sp.cancel(base / squared)
        return ratios[base]

    expr = expr.replace(lambda e: e.is_Pow and e.exp.is_Rational and e.exp.q == 2 and e.base.has(*X)
                        and ratio(e.base).is_number,
                        lambda e: ratio(e.base) ** e.exp * quad ** e.exp * rr2 ** (-e.exp))
    f = sp.Function("f")
    terms = {t: sp.Dummy(f"profile{i}") for i, t in enumerate([*expr.atoms(sp.Subs), *expr.atoms(f)])}
    s, r = sp.Dummy("s", positive=True), sp.Dummy("r", positive=True)
    roots = {s: quad, r: rr2}
    linear = expr.xreplace(terms).replace(lambda e: e.is_Pow and e.base in (quad, rr2) and e.exp.is_Rational,
                                          lambda e: (s if e.base == quad else r) ** (2 * e.exp))
    if not linear.is_rational_function(*X, s, r, *terms.values()) or linear.subs({t: 0 for t in terms.values()}) != 0:
        return expr  # a root this rewriting does not know, or a term free of the profile: keep it as it is

    def reduced(e: sp.Expr) -> sp.Expr:
        num, den = sp.fraction(sp.cancel(e))
        num, den = (sp.Add(*(c * sp.Mul(*(roots[v] ** (k // 2) * v ** (k % 2) for v, k in zip((s, r), m, strict=True)))
                             for m, c in sp.Poly(part, s, r).terms())) for part in (num, den))
        return sp.factor(sp.cancel(num / den)).xreplace({s: sp.sqrt(quad), r: sp.sqrt(rr2)})

    return sp.Add(*(reduced(linear.diff(symbol)) * term for term, symbol in terms.items()))


def _argument(shape) -> sp.Expr:
    """q = r/h(d_hat) in x, y, z, simplified when that is cheap (for an ellipsoid r cancels:
    q = |G d|/h0, one square root, as a hand-written loop has it)."""
    argument = sp.sqrt(X[0] ** 2 + X[1] ** 2 + X[2] ** 2) / h_cartesian(shape)
    if sp.count_ops(argument) > 80:
        return argument
    simpler = sp.simplify(sp.powdenest(argument, force=False))
    return simpler if sp.count_ops(simpler) < sp.count_ops(argument) else argument


def _numba():
    try:
        import numba  # lazy and optional: 1.0 s (-X importtime); only a compiled gradient needs it
    except ImportError:  # numba is optional: the numpy path answers
        return None
    return numba


@lru_cache(maxsize=32)
def compiled_loop(setting: Setting, mode: str = "each") -> Callable[[np.ndarray, float, np.ndarray], None] | None:
    """The compiled loop ``loop(d, h0, out)`` of a setting (None without numba); ``mode`` as
    :func:`_source` has it."""
    if _numba() is None:
        return None
    return _jitted(_source(setting, mode), "_grad_all" if mode == "each" else "_moment_sums")


@lru_cache(maxsize=32)
def _jitted(source: str, entry: str) -> Callable[[np.ndarray, float, np.ndarray], None]:
    """numba's compilation of one loop's source, once per source text: settings that differ only
    where the gradient does not look (gamma, a shape's name) write the same loop, and numba's
    compiler is about a second of each new setting (measured: 37 compilations of 28 distinct
    sources in one test worker)."""
    numba = _numba()
    namespace: dict = {"math": math}
    exec(compile(source, "<sphsym kernel gradient>", "exec"), namespace)  # noqa: S102 - SymPy's printer wrote it
    # error_model="numpy": r = 0 gives nan (as the numpy path does), never an exception in the loop.
    return numba.njit(nogil=True, error_model="numpy")(namespace[entry])


def gradients(setting: Setting, d: np.ndarray, h: float) -> np.ndarray | None:
    """dW/dx^k for k = x, y, z at the offsets ``d`` (N, 3), or None without numba."""
    loop = compiled_loop(setting)
    if loop is None:
        return None
    d = np.ascontiguousarray(d, dtype=np.float64)
    out = np.empty((len(d), 3))
    loop(d, float(h), out)
    return out


def moment_sums(setting: Setting, d: np.ndarray, h: float) -> np.ndarray | None:
    """M[l, k] = sum_i d_i^l dW/dx^k(d_i) over the offsets ``d`` (N, 3) in one fused pass (no
    (N, 3) gradient array), or None without numba.  Offsets at r = 0 add nothing."""
    loop = compiled_loop(setting, "sum")
    if loop is None:
        return None
    out = np.zeros((3, 3))
    loop(np.ascontiguousarray(d, dtype=np.float64), float(h), out)
    return out


__all__ = ["compiled_loop", "gradients", "moment_sums"]
