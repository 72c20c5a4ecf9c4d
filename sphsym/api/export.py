"""A verified kernel as source an SPH code compiles: C99, Fortran 2003 or a standalone numba module.

What a code author would otherwise type by hand -- w and grad w of one setting -- is derived
here by SymPy from the same profile, shape and convention objects the verdict is computed
for, and written by SymPy's own code printers:

* a fixed shape (sphere, the paper's ellipsoid at one omega, a rotated tensor shape):
  W and dW/dx^k of :mod:`sphsym.symbolic.cartesian` (chain-rule conventions only: the
  reciprocal reading is no vector field), functions of the offset d = x_j - x_i and h0;
* the tensor form (``tensor=True``): W = det G kappa f(|G d|) of a symmetric inverse
  smoothing tensor G passed per call (ASPH), its gradient SymPy's derivative of that
  expression, det G kappa f'(|G d|) G^T G d / |G d|.  This is ``chain-det-full``.

Each function is one common-subexpression pass (SymPy's ``cse``) over the argument q and
every piece's outputs; the profile's pieces become branches; each piece is printed in the
form that keeps relative accuracy near the support's edge: factored over the rationals, so
(1 - q/2)^4 (1 + 2q) is evaluated as such and never as its expanded polynomial (which
cancels to a few digits at q -> 2), f' factored on its own (so f'(q)/q cancels exactly),
and exp(A) - exp(B) as exp(B) expm1(A - B).  Integer and half-integer powers are products
and one square root (no ``pow``).  Every irrational constant (the normalisation kappa,
sqrt(omega), exp(-9)) is evaluated by mpmath to 40 digits, rounded once to the nearest
double and printed with 17 significant digits, which round-trips.

No text from a user reaches the code: symbols are the generator's own names (a printer
refuses any other), numbers are printed by the printers, and the scene's name appears only
in the header comment, escaped to a safe alphabet.  The header holds the setting, the
sphsym version and commit, the verdict and the SHA-256 of the body that follows it.
"""

from __future__ import annotations

import hashlib
import random
import re
from dataclasses import replace
from fractions import Fraction
from functools import lru_cache

import mpmath
import sympy as sp
from sympy.codegen.cfunctions import expm1

from sphsym.api.compiled_kernel import _argument
from sphsym.api.export_languages import G_NAMES, OFFSETS, TABLE, TEST_G, Lowered, Routine, _Constants
from sphsym.api.particles import APPLICABLE, kernel_for
from sphsym.api.verdict import check_setting
from sphsym.errors import InputError, SphsymError
from sphsym.model.conventions import Convention
from sphsym.model.profile import KernelProfile
from sphsym.model.setting import Setting
from sphsym.model.shape import UNIT, Shape, sphere
from sphsym.model.symbols import X, h0, phi, q, theta
from sphsym.symbolic.cartesian import gradient, h_cartesian, value
from sphsym.version import __version__, source_commit

LANGUAGES = ("c", "fortran", "numba")
TENSOR_CODE = "chain-det-full"
_MEANING = {
    "chain": "chain-rule Jacobian (the gradient is a vector field)",
    "reciprocal": "reciprocal Jacobian of Eqs. 20-21 (not a vector field)",
    "angular": "normalisation kappa/h(d_hat)^3 (the paper's, direction-dependent)",
    "volume": "normalisation kappa/h0^3 (the volume's, as adaptive-SPH codes have it)",
    "det": "normalisation det G kappa (the tensor's volume)",
    "full": "gradient of the whole kernel, its normalisation included",
    "ratio": "gradient through r/h only (Eq. 9), the normalisation held fixed",
}
_QQ = sp.Symbol("qq", nonnegative=True)
_F, _FP = sp.Function("F"), sp.Function("Fp")


# --- the kernel as pieces of expressions -----------------------------------------------

def _best_horner(poly: sp.Expr, interval: tuple[sp.Rational, sp.Rational]) -> sp.Expr:
    """Horner's form in q - a, b - q or q, whichever cancels least on [a, b]: the largest over
    the interval of sum |c_k| |v|^k / |p| (exact, on 33 points), so that a B-spline's inner piece
    is summed from terms of its own size, not from the expanded polynomial's large ones."""
    a, b = interval
    best, best_cost = None, None
    for variable, back in ((q, q), (q - a, q + a), (b - q, b - q)):
        v = sp.Symbol("v")
        shifted = sp.Poly(sp.expand(poly.subs(q, back.subs(q, v) if variable != q else v)), v)
        cost = sp.Integer(0)
        for i in range(33):
            point = a + (b - a) * sp.Rational(i, 32)
            at = variable.subs(q, point)
            value_ = shifted.eval(at)
            size = sum(abs(c) * abs(at) ** k for (k,), c in shifted.terms())
            cost = max(cost, size / abs(value_) if value_ != 0 else sp.oo)
        if best_cost is None or cost < best_cost:
            best, best_cost = sp.horner(shifted.as_expr(), v).subs(v, variable), cost
    return best


@lru_cache(maxsize=256)
def _edge_form(expr: sp.Expr, interval: tuple[sp.Rational, sp.Rational] = (sp.Integer(0), sp.Integer(1))) -> sp.Expr:
    """A piece written to keep relative accuracy where it is small: a polynomial factored over
    the rationals, each linear factor as (1 + (a/b) q) and the rest in Horner form; exp(A) - c
    with c = exp(B) as exp(B) expm1(A - B), A - B factored.

    Once per (piece, interval) and process: every routine of every setting of a profile writes
    the same pieces (w and grad w of one export alone ask each twice; 0.2-0.5 s of SymPy each)."""
    expr = sp.sympify(expr, strict=True)  # SymPy objects (or numbers) only: a string is refused, never parsed
    if expr.is_polynomial(q):
        coefficient, factors = sp.factor_list(sp.expand(expr), q)
        out = sp.sympify(coefficient, strict=True)
        for factor, power in factors:
            a, b = (sp.Poly(factor, q).all_coeffs() + [0])[:2] if sp.degree(factor, q) == 1 else (None, None)
            if a is not None and b != 0:
                out *= b**power * sp.Pow(1 + (a / b) * q, power, evaluate=False)
            else:
                base = _best_horner(factor, interval)
                out *= sp.Pow(base, power, evaluate=False) if power > 1 else base
        return out
    if expr.is_Add:
        terms = [t for t in expr.args if t.has(q)]
        constant = sp.Add(*(t for t in expr.args if not t.has(q)))
        if len(terms) == 1 and isinstance(terms[0], sp.exp) and constant != 0 and isinstance(-constant, sp.exp):
            a, b = terms[0].args[0], (-constant).args[0]
            return sp.exp(b) * expm1(sp.factor(a - b))
    return expr


def _with_pieces(expr: sp.Expr, profile: KernelProfile) -> list[sp.Expr]:
    """``expr`` in F(qq) and Fp(qq) (F' of the profile) with each piece substituted in edge form."""
    out, lower = [], sp.Integer(0)
    for poly, upper in profile.pieces:
        f_edge, fp_edge = _edge_form(poly, (lower, upper)), _edge_form(sp.diff(poly, q), (lower, upper))
        out.append(expr.replace(_F, sp.Lambda(q, f_edge)).replace(_FP, sp.Lambda(q, fp_edge)))
        lower = upper
    return out


def _abstract(expr: sp.Expr, argument: sp.Expr) -> sp.Expr:
    """f(arg) -> F(qq) and f'(arg) (a Subs of a Derivative, as sp.diff leaves it) -> Fp(qq)."""
    f = sp.Function("f")
    expr = expr.replace(lambda e: isinstance(e, sp.Subs) and isinstance(e.expr, sp.Derivative)
                        and e.expr.expr.func == f, lambda e: _FP(e.point[0]))
    expr = expr.replace(f, _F)
    return expr.xreplace({argument: _QQ, 1 / argument: 1 / _QQ})


def _tidy(expr: sp.Expr) -> sp.Expr:
    """One fraction with rationalised radicals when that is shorter (exact): the Cartesian route
    writes an ellipsoid's gradient through r and the direction, which cancels a few digits; for
    an ellipsoid this gives kappa f'(q) (G^2 d)^k / (h0^4 |G d|), as a careful author writes it."""
    f, fp = _F(_QQ), _FP(_QQ)
    out = sp.Integer(0)
    for term, one, zero in ((f, f, fp), (fp, fp, f)):  # w and grad w are linear in F and F': A F + B F'
        part = expr.xreplace({one: 1, zero: 0})
        out += (_shorter(part) if part != 0 else part) * term
    return out


@lru_cache(maxsize=256)
def _shorter(expr: sp.Expr) -> sp.Expr:
    """radsimp(together(expr)) when it is shorter (an exact rewriting; skipped for large expressions).

    Once per expression and process (a deterministic rewriting: seeded points): the argument q of a
    shape, and many a gradient part, are the same for every profile and convention of that shape."""
    if sp.count_ops(expr) > 400:
        return expr
    together = sp.together(expr)
    merged = sp.cancel(sp.powsimp(sp.powdenest(together, force=True), force=True))
    candidates = (sp.radsimp(together), sp.factor(sp.cancel(together)), merged)
    symbols = sorted(set().union(expr.free_symbols, *(c.free_symbols for c in candidates)), key=str)
    reference = _values_at(expr, symbols)
    kept = [c for c in candidates if reference is not None and _same(_values_at(c, symbols), reference)]
    return min([*kept, expr], key=sp.count_ops)


#: The points and digits at which two spellings of one expression are compared.
_SAME_POINTS, _SAME_DIGITS = 12, 60


def _values_at(expr: sp.Expr, symbols: list[sp.Symbol]) -> list | None:
    """``expr`` at :data:`_SAME_POINTS` seeded random real points (h0, qq in [0.2, 1.1], the
    coordinates in [-1, 1]) to 60 digits, compiled once (``lambdify`` to mpmath) rather than
    substituted and ``evalf``'d at every point (issue 28); None where it cannot be evaluated."""
    rng = random.Random(3)
    try:
        compiled = sp.lambdify(symbols, expr, "mpmath")
    except (TypeError, NameError, SyntaxError):  # a function mpmath cannot name
        return None
    out = []
    with mpmath.workdps(_SAME_DIGITS):
        for _ in range(_SAME_POINTS):
            point = [mpmath.mpf(rng.uniform(0.2, 1.1) if s.name in ("h0", "qq", "h_0") else rng.uniform(-1, 1))
                     for s in symbols]
            try:
                out.append(compiled(*point))
            except (TypeError, ValueError, ZeroDivisionError):
                return None
    return out


def _same(a: list | None, b: list) -> bool:
    """Two spellings' values (:func:`_values_at`) agree to 35 digits at every point: ``force=True``
    merges radicals as if their bases were >= 0 (they are: |x|^2, quadratic forms, h > 0), and
    this refutes the rare case not."""
    if a is None:
        return False
    with mpmath.workdps(_SAME_DIGITS):
        return all(abs(x - y) <= mpmath.mpf(10) ** -35 * (1 + abs(y)) for x, y in zip(a, b, strict=True))


def _as_quadratic_form(shape: Shape) -> Shape:
    """The same shape spelled h0 / sqrt(x_hat^T M x_hat), unexpanded, when it is an ellipsoid.

    M is read exactly from (h0/h)^2 at six directions and the identity checked at 24 random
    directions to 50 digits (a refutation test: a shape that fails keeps its own spelling).
    The trigsimp'd spelling of a rotated tensor turns, in x, y, z, into ratios of rho = |(x, y)|
    that cancel tens of ulp; this one gives (G^2 d)^k / |G d| after :func:`_shorter`."""
    if shape.params or not shape.h.has(theta) and not shape.h.has(phi):
        return shape
    form = _quadratic_form(shape.h)
    return shape if form is None else Shape(shape.name, h0 / sp.sqrt(form), {}, shape.volume_cube)  # same <h^3>


@lru_cache(maxsize=32)  # once per h and process: every convention and profile of a shape asks it
def _quadratic_form(h: sp.Expr) -> sp.Expr | None:
    """x_hat^T M x_hat with (h0/h)^2 = it in every direction, or None (:func:`_as_quadratic_form`)."""
    quad = (h0 / h) ** 2
    at = {name: sp.radsimp(sp.simplify(quad.subs({theta: t, phi: p}))) for name, (t, p) in {
        "xx": (sp.pi / 2, 0), "yy": (sp.pi / 2, sp.pi / 2), "zz": (0, 0),
        "xy": (sp.pi / 2, sp.pi / 4), "xz": (sp.pi / 4, 0), "yz": (sp.pi / 4, sp.pi / 2)}.items()}
    m = sp.Matrix([[at["xx"], at["xy"] - (at["xx"] + at["yy"]) / 2, at["xz"] - (at["xx"] + at["zz"]) / 2],
                   [0, at["yy"], at["yz"] - (at["yy"] + at["zz"]) / 2], [0, 0, at["zz"]]])
    m = sp.Matrix(3, 3, lambda i, j: m[min(i, j), max(i, j)])
    xhat = sp.Matrix(UNIT)
    form = sum(m[i, j] * xhat[i] * xhat[j] for i in range(3) for j in range(3))
    rng = random.Random(5)
    for _ in range(24):
        point = {theta: sp.Float(rng.uniform(0.01, 3.13), 60), phi: sp.Float(rng.uniform(0, 6.28), 60), h0: 1}
        if abs(sp.N(quad.subs(point) - form.subs(point), 50)) > sp.Float(10) ** -40:
            return None
    return form


@lru_cache(maxsize=32)
def fixed_routines(setting: Setting) -> tuple[Routine, Routine]:
    """w(d, h0) and grad w(d, h0) of a setting whose shape has no free parameter left.

    Once per setting and process (the routines are frozen SymPy data): this is nearly all of an
    export's cost (the Cartesian gradient, ``_tidy``'s together/cancel/factor), the same for every
    language, and a setting exported as C, Fortran and numba asks it three times."""
    shape, conv, profile = _as_quadratic_form(setting.shape), setting.convention, setting.profile
    rr = sp.sqrt(X[0] ** 2 + X[1] ** 2 + X[2] ** 2)

    argument = rr / h_cartesian(shape)
    w = _tidy(_abstract(value(shape, conv, profile), argument))
    grads = [_tidy(_abstract(gradient(shape, conv, k, profile), argument)) for k in range(3)]
    uppers = tuple(float(u) for _, u in profile.pieces)
    q_expr = _shorter(_argument(shape))
    return (Routine("sphsym_w", False, q_expr, uppers, tuple((p,) for p in _with_pieces(w, profile))),
            Routine("sphsym_grad_w", False, q_expr, uppers,
                    tuple(zip(*(_with_pieces(g, profile) for g in grads)))))


@lru_cache(maxsize=32)
def tensor_routines(profile: KernelProfile) -> tuple[Routine, Routine]:
    """w(d, G) = det G kappa f(|G d|) and its gradient, SymPy's derivative in x, y, z (once per
    profile and process, as :func:`fixed_routines`)."""
    gxx, gxy, gxz, gyy, gyz, gzz = sp.symbols(" ".join(G_NAMES), real=True)
    g = sp.Matrix([[gxx, gxy, gxz], [gxy, gyy, gyz], [gxz, gyz, gzz]])
    u = g * sp.Matrix(X)
    s = sp.sqrt(sum(c**2 for c in u))
    f = sp.Function("f")
    w_full = g.det() * profile.normalisation * f(s)
    uppers = tuple(float(v) for _, v in profile.pieces)
    w = _abstract(w_full, s)
    grads = [_abstract(sp.diff(w_full, X[k]), s) for k in range(3)]
    return (Routine("sphsym_w_tensor", True, s, uppers, tuple((p,) for p in _with_pieces(w, profile))),
            Routine("sphsym_grad_w_tensor", True, s, uppers, tuple(zip(*(_with_pieces(c, profile) for c in grads)))))


# --- constants and one CSE ---------------------------------------------------------------

def lower(routine: Routine, constants: _Constants) -> Lowered:
    """One CSE over q and every piece's outputs, the temporaries placed where they are needed
    (as :mod:`sphsym.api.compiled_kernel` places them: q's before the support test, those two
    pieces share after it, a piece's own in its branch)."""
    names = {h0: sp.Symbol("h0", positive=True)}
    n_out = len(routine.outputs[0])
    flat = [routine.argument, *(o for outs in routine.outputs for o in outs)]
    flat = [constants.fold(sp.sympify(e, strict=True).xreplace(names)) for e in flat]
    subs, reduced = sp.cse(flat, symbols=sp.numbered_symbols("t"), order="canonical")
    owners = _owners_any(subs, reduced, n_out)
    before, shared = [], []
    own: dict[int, list] = {j: [] for j in range(len(routine.outputs))}
    for sym, expr in subs:
        users = owners[sym]
        if "qq" in users:
            before.append((sym, expr))
        elif len(users) > 1:
            shared.append((sym, expr))
        else:
            own[next(iter(users))].append((sym, expr))
    pieces = tuple((tuple(own[j]), tuple(reduced[1 + n_out * j: 1 + n_out * (j + 1)]))
                   for j in range(len(routine.outputs)))
    return Lowered(routine, tuple(before), reduced[0], tuple(shared), pieces)


def _owners_any(subs, reduced, n_out: int) -> dict:
    """:func:`sphsym.api.compiled_kernel._owners` for ``n_out`` outputs per piece."""
    owners: dict = {sym: set() for sym, _ in subs}
    for i, expr in enumerate(reduced):
        who = "qq" if i == 0 else (i - 1) // n_out
        for sym in expr.free_symbols & owners.keys():
            owners[sym].add(who)
    for sym, expr in reversed(subs):
        for dep in expr.free_symbols & owners.keys():
            owners[dep] |= owners[sym]
    return owners


# --- the header and the public function ----------------------------------------------------

_SAFE = re.compile(r"[A-Za-z0-9 _.,:;=+()\[\]<>#-]")


def escaped(text: str) -> str:
    """User text for a comment in any of the languages: a safe alphabet, everything else as \\xNN
    (so no */, no newline, no non-ASCII reaches the file), cut at 120 characters."""
    out = "".join(c if _SAFE.fullmatch(c) else "".join(f"\\x{b:02x}" for b in c.encode()) for c in text[:120])
    return out + (" ..." if len(text) > 120 else "")


def _convention_words(conv: Convention | None) -> str:
    if conv is None:
        return f"{TENSOR_CODE}: {_MEANING['chain']}; {_MEANING['det']}; {_MEANING['full']}"
    return f"{conv.code}: " + "; ".join(_MEANING[p] for p in (conv.jacobian, conv.normalisation, conv.gradient))


def _verdict_lines(setting: Setting, values: dict[str, Fraction] | None = None) -> list[str]:
    """The :class:`~sphsym.api.verdict.KernelVerdict` of the exported setting in the header, or why it
    is not given.  The tensor form's verdict is that of the sphere under chain-det-full: y = G x maps
    W = det G kappa f(|G x|) to kappa f(|y|)."""
    try:
        v = check_setting(setting, dict(values or {}), digits=6, lattices=())
    except (SphsymError, ArithmeticError, ValueError) as exc:
        return [f"verdict: not computed ({escaped(str(exc).split(';')[0][:80])})"]
    diag = " ".join(v.continuum[f"first.{a}{a}"][0] for a in "xyz" if f"first.{a}{a}" in v.continuum)
    return [f"verdict: {escaped(v.summary)} (sphsym check-kernel; docs/kernels.md)",
            f"         N = {v.continuum['normalisation'][0]}; F^xx F^yy F^zz = {diag} (6 digits, within their bounds)"]


def _fixed_setting(setting: Setting, values: dict[str, Fraction]) -> Setting:
    """The setting with its shape's parameters given (the paper's family at omega); chain only."""
    if setting.convention not in APPLICABLE:
        raise InputError(f"convention {setting.convention.name} cannot be exported: the reciprocal-Jacobian "
                         f"gradient is not a vector field; accepted: {', '.join(c.code for c in APPLICABLE)}")
    missing = [p for p in setting.parameters if p not in values]
    if missing:
        raise InputError(f"shape {setting.shape_name} needs {', '.join(missing)} to be exported; give "
                         f"{' and '.join(missing)} (--omega W, or a scene with one grid point)")
    return kernel_for(setting, values).setting


def export_kernel(setting: Setting, lang: str, *, tensor: bool = False, values: dict | None = None,
                  scene: str | None = None, with_test: bool = False) -> str:
    """The source of w and grad w of ``setting`` in ``lang`` (c, fortran, numba).

    ``tensor=True`` writes the ASPH form W = det G kappa f(|G d|) of the setting's profile
    (``chain-det-full``; the setting's shape and convention are not used).  ``values`` gives
    the shape's parameters (``{"omega": 2}`` for the paper's ellipsoid); ``scene`` is named in
    the header comment only; ``with_test`` appends a C ``main`` (under ``SPHSYM_TEST_MAIN``),
    a Fortran ``program`` or a numba ``__main__`` printing w and grad w at fixed offsets.
    The header comment names the setting and holds its verdict (:func:`sphsym.api.verdict.check_setting`,
    seconds of work); the code below it is :func:`export_body`'s, whose sha256 the header gives.
    The same setting and sphsym version give the same bytes."""
    values = {k: Fraction(str(v)) for k, v in (values or {}).items()}
    body = export_body(setting, lang, tensor=tensor, values=values, with_test=with_test)
    if tensor:
        described = ["shape: tensor form, W = det G kappa f(|G d|) with G the symmetric inverse smoothing tensor "
                     "(G[6] = xx xy xz yy yz zz)", f"convention: {_convention_words(None)}"]
        verdict_setting = replace(setting, shape=_sphere(), convention=Convention("chain", "det", "full"))
        verdict_lines = _verdict_lines(verdict_setting)
    else:
        where = ", ".join(f"{k} = {v}" for k, v in sorted(values.items()) if k in setting.parameters)
        described = [f"shape: {escaped(setting.shape_name)}" + (f" at {where}" if where else "") + ", functions of d "
                     "and h0", f"convention: {_convention_words(setting.convention)}"]
        verdict_lines = _verdict_lines(setting, values)
    digest = hashlib.sha256(body.encode()).hexdigest()
    header = [f"Generated by sphsym {__version__} (commit {source_commit()}): export-kernel --lang {lang}"
              + (" --tensor" if tensor else ""),
              *([f"scene: {escaped(scene)}"] if scene else []),
              f"profile: {escaped(setting.profile.name)} (kappa = {escaped(str(setting.profile.normalisation))})",
              *described,
              "d = x_j - x_i (as sphsym.kernel_gradient); grad w is dW/dd; w = grad w = 0 beyond the support",
              *verdict_lines,
              f"sha256 of the body below: {digest}"]
    return TABLE[lang].comment(header) + "\n" + body


def export_body(setting: Setting, lang: str, *, tensor: bool = False, values: dict | None = None,
                with_test: bool = False) -> str:
    """The code :func:`export_kernel` writes below its header comment: the routines of ``setting``
    lowered and printed in ``lang``, without the verdict (what code that embeds the kernel, and a
    test of the code alone, needs; the options are :func:`export_kernel`'s)."""
    if lang not in TABLE:
        raise InputError(f"unknown language {escaped(str(lang))}; accepted: {', '.join(LANGUAGES)}")
    language = TABLE[lang]
    if tensor:
        routines = tensor_routines(setting.profile)
    else:
        routines = fixed_routines(_fixed_setting(setting, {k: Fraction(str(v)) for k, v in (values or {}).items()}))
    constants = _Constants()
    lows = [lower(r, constants) for r in routines]
    return language.file(lows, constants, language.printer()) + (language.harness(tensor) if with_test else "")


def _sphere():
    return sphere()


__all__ = ["LANGUAGES", "OFFSETS", "TABLE", "TEST_G", "export_body", "export_kernel", "fixed_routines", "tensor_routines"]
