"""A closed form as a program over arb balls, built from plain data without SymPy; and the
independent check every cached form gets before it yields a certified value.

The command line's ``value`` must start in well under half a second, and SymPy's import
alone takes 0.25-0.45 s here.  So a derived form A + B L(s) is also kept (by
:mod:`sphsym.api.fast`) as the plain-data tree that :mod:`sphsym.symbolic.serial`
writes -- ``["Add", [...]]``, ``["Pow", [base, exp]]``, ``["Function", "AtanRatio", [...]]``
-- and this module turns that tree into nested closures over arb, the way the backends'
``arb`` table does for a SymPy expression.  It knows numbers, the one parameter, pi,
+, *, integer and half-integer powers (exponents up to :data:`MAX_EXPONENT`) and the two
bases; anything else, or a malformed node, is :class:`ProgramError`, and the caller falls
back to the SymPy path.

The cache is a hint, not an authority (:mod:`sphsym.symbolic.cache`): before a stored
form gives a certified value it is compared by :func:`disagreement` with a certified
``acb.integral`` of the u-integrand (:func:`u_integral`, no SymPy, no mpmath), at omega = 1
(where the integral is exactly -1 for the paper's ellipsoid) and at two omega drawn at
random in this process (:func:`sample_points`).  The integration shares no algebra with
the hypergeometric reduction that produced the form, so a form that is wrong at a
sampled point is caught; the integrand program (:func:`build_integrand`) is what the
SymPy-free path integrates, built from the integrand tree kept beside the form.
"""

from __future__ import annotations

import math
import random
from collections.abc import Callable
from fractions import Fraction
from typing import Any

from flint import acb, arb, ctx, fmpq

from sphsym.evaluation.basis import arb_asinh_ratio, arb_atan_ratio

Node = Callable[[arb], arb]
#: An integrand program: omega -> g(u, analytic) over acb, the function ``acb.integral`` calls.
Integrand = Callable[[acb], Callable[[acb, bool], acb]]
FUNCTIONS: dict[str, Callable[[arb], arb]] = {"AtanRatio": arb_atan_ratio, "AsinhRatio": arb_asinh_ratio}
MAX_NODES = 10_000
#: Largest |n| in x**n or x**(n/2): the derived forms use a few units; a forged 10**4000
#: would cost arb a 13 000-bit exponent for nothing.
MAX_EXPONENT = 256
#: Digits of integers a program may hold (the derived forms hold a few).
MAX_DIGITS = 1000
#: Bits the independent check compares at (2^-67 < 10^-20).
CHECK_BITS = 67


def fold(parts: list[Callable[[Any], Any]], *, product: bool) -> Callable[[Any], Any]:
    """The node summing (or multiplying) its parts' values left to right, in the parts' order:
    shared with the backends' SymPy compiler, so a program and a compiled expression do the
    same operations in the same order (and give the same ball)."""
    first, rest = parts[0], parts[1:]
    if product:
        def mul(env: Any) -> Any:
            total = first(env)
            for p in rest:
                total = total * p(env)
            return total
        return mul

    def add(env: Any) -> Any:
        total = first(env)
        for p in rest:
            total = total + p(env)
        return total
    return add


class ProgramError(ValueError):
    """A tree this module does not evaluate (use the SymPy path)."""


def build(tree: Any, parameter: str) -> Node:
    """The program of ``tree`` as a function of the arb value of ``parameter``."""
    if not isinstance(parameter, str):
        raise ProgramError("the parameter must be a name")
    count = [0]
    return _node(tree, parameter, count)


def _int(x: Any) -> int:
    """An integer written by serial (a decimal string or a JSON int), strictly: no
    underscores, blanks or signs int() would also accept, at most MAX_DIGITS digits."""
    if isinstance(x, int) and not isinstance(x, bool):
        if abs(x) >= 10**MAX_DIGITS:
            raise ProgramError("integer too large")
        return x
    if not isinstance(x, str) or not 0 < len(x.lstrip("-")) <= MAX_DIGITS or x.count("-") > 1 \
            or not x.lstrip("-").isascii() or not x.lstrip("-").isdigit() or "-" in x[1:]:
        raise ProgramError("malformed integer")
    return int(x)


def _args(t: list, n: int | None = None) -> list:
    if len(t) < 2 or not isinstance(t[1], list) or (n is not None and len(t[1]) != n) or not t[1]:
        raise ProgramError(f"malformed {t[0]} node")
    return t[1]


def _exponent(exp: Any) -> tuple[int, int]:
    """(n, q) of an exponent n/q, q in (1, 2); ProgramError for anything else or too large."""
    if not isinstance(exp, list) or len(exp) < 2:
        raise ProgramError("malformed exponent")
    if exp[0] == "Integer" and len(exp) == 2:
        n, q = _int(exp[1]), 1
    elif exp[0] == "Rational" and len(exp) == 3 and _int(exp[2]) == 2:
        n, q = _int(exp[1]), 2
    else:
        raise ProgramError("a power that is not integer or half-integer")
    if abs(n) > MAX_EXPONENT:
        raise ProgramError("an exponent beyond what a derived form holds")
    return n, q


def _node(t: Any, name: str, count: list[int]) -> Node:
    count[0] += 1
    if count[0] > MAX_NODES or not isinstance(t, list) or not t or not isinstance(t[0], str):
        raise ProgramError("not a program tree")
    head = t[0]
    if head == "Integer" and len(t) == 2:
        n = _int(t[1])
        return lambda x: arb(n)
    if head == "Rational" and len(t) == 3:
        p, q = _int(t[1]), _int(t[2])
        if q <= 0:
            raise ProgramError("malformed rational")
        return lambda x: arb(fmpq(p, q))
    if head == "Symbol" and len(t) >= 2:
        if t[1] != name:
            raise ProgramError(f"unknown symbol {t[1]!r}")
        return lambda x: x
    if head == "Constant" and len(t) == 2 and t[1] == "pi":
        return lambda x: arb.pi()
    if head in ("Add", "Mul"):
        return fold([_node(a, name, count) for a in _args(t)], product=head == "Mul")
    if head == "Pow":
        base, exp = _args(t, 2)
        b = _node(base, name, count)
        n, q = _exponent(exp)
        if q == 1:
            return (lambda x: b(x) ** n) if n >= 0 else (lambda x: 1 / b(x) ** (-n))
        # b**(n/2) = sqrt(b)**n
        return (lambda x: b(x).sqrt() ** n) if n >= 0 else (lambda x: 1 / b(x).sqrt() ** (-n))
    if head == "Function" and len(t) == 3 and t[1] in FUNCTIONS and isinstance(t[2], list) and len(t[2]) == 1:
        f, arg = FUNCTIONS[t[1]], _node(t[2][0], name, count)
        return lambda x: f(arg(x))
    raise ProgramError(f"no program for {head}")


# -- the integrand, and the independent check ------------------------------------------------

def build_integrand(tree: Any, variable: str, parameter: str) -> Integrand:
    """The u-integrand ``tree`` (a rational function of ``variable`` and ``parameter`` with
    half-integer powers) for ``acb.integral``: omega -> g(u, analytic) over acb, a square
    root taken with arb's ``analytic`` flag so the integrator is told about its cut.

    Every subtree free of u is evaluated once per omega (at the working precision of the
    call): acb.integral calls g a few hundred times per integral, and Python's per-node
    cost is most of the check's time."""
    if not (isinstance(variable, str) and isinstance(parameter, str)) or variable == parameter:
        raise ProgramError("the variable and the parameter must be two names")
    plan = _plan(tree, (variable, parameter), [0])

    def at(w: acb) -> Callable[[acb, bool], acb]:
        constant, g = _bind(plan, w)
        if constant:
            return lambda u, analytic: g
        return lambda u, analytic: g((u, analytic))

    return at


def _plan(t: Any, names: tuple[str, str], count: list[int]) -> tuple:
    """The checked tree as nested tuples: ("n", p, q), ("u",), ("w",), ("pi",),
    ("add" | "mul", [parts]), ("pow", part, n, q)."""
    count[0] += 1
    if count[0] > MAX_NODES or not isinstance(t, list) or not t or not isinstance(t[0], str):
        raise ProgramError("not an integrand tree")
    head = t[0]
    if head == "Integer" and len(t) == 2:
        return ("n", _int(t[1]), 1)
    if head == "Rational" and len(t) == 3:
        p, q = _int(t[1]), _int(t[2])
        if q <= 0:
            raise ProgramError("malformed rational")
        return ("n", p, q)
    if head == "Symbol" and len(t) >= 2 and t[1] in names:
        return ("u",) if t[1] == names[0] else ("w",)
    if head == "Constant" and len(t) == 2 and t[1] == "pi":
        return ("pi",)
    if head in ("Add", "Mul"):
        return (head.lower(), [_plan(a, names, count) for a in _args(t)])
    if head == "Pow":
        base, exp = _args(t, 2)
        return ("pow", _plan(base, names, count), *_exponent(exp))
    raise ProgramError(f"no integrand program for {head}")


Env = tuple  # (u, analytic)


def _bind(plan: tuple, w: acb) -> tuple[bool, Any]:
    """(True, value) for a part free of u, else (False, g(env)); the parts of a sum or
    product free of u are combined first (an enclosure either way)."""
    kind = plan[0]
    if kind == "n":
        return True, acb(arb(fmpq(plan[1], plan[2])))
    if kind == "w":
        return True, w
    if kind == "pi":
        return True, acb.pi()
    if kind == "u":
        return False, lambda env: env[0]
    if kind in ("add", "mul"):
        product = kind == "mul"
        parts = [_bind(p, w) for p in plan[1]]
        constants = [v for c, v in parts if c]
        varying = [v for c, v in parts if not c]
        if constants:
            total = constants[0]
            for v in constants[1:]:
                total = total * v if product else total + v
            if not varying:
                return True, total
            varying.append(lambda env, total=total: total)
        return False, fold(varying, product=product)
    _, base, n, q = plan
    constant, b = _bind(base, w)
    if constant:
        root = b if q == 1 else b.sqrt()
        return True, root**n if n >= 0 else 1 / root ** (-n)
    if q == 1:
        return False, (lambda env: b(env) ** n) if n >= 0 else (lambda env: 1 / b(env) ** (-n))

    def sqrt(env: Env) -> acb:
        return b(env).sqrt(analytic=env[1])
    return False, (lambda env: sqrt(env) ** n) if n >= 0 else (lambda env: 1 / sqrt(env) ** (-n))


def acb_integral(g: Callable[[acb, bool], acb], a: acb, b: acb, **options: Any) -> acb:
    """``acb.integral(g, a, b, **options)`` with an exception raised inside ``g`` passed on.

    python-flint's callback does not pass on what its function raises: a Ctrl-C or the budget's
    timer that fires inside ``g`` was lost, and the integral went on with a value it never got
    (seen: ``sphsym run`` of a pooled scene exited 0 after SIGINT, the main process checking a
    cached program here; elsewhere a SystemError, exit 70).  The first exception is kept, every
    later call returns 0 at once so the integral ends, and the exception is raised when it does:
    no ball computed across an exception is ever returned."""
    raised: list[BaseException] = []

    def guarded(x: acb, analytic: bool) -> acb:
        if raised:
            return acb(0)
        try:
            return g(x, analytic)
        except BaseException as exc:  # noqa: BLE001 - kept, and raised below as what it is
            raised.append(exc)
            return acb(0)

    try:
        out = acb.integral(guarded, a, b, **options)
    except SystemError:
        if not raised:
            raise
    if raised:
        raise raised[0]
    return out


def u_integral(f: Integrand, omega: Fraction, prec: int, *, even: bool = False) -> arb:
    """The ball of int_{-1}^{1} f(u, omega) du by ``acb.integral`` at ``prec`` bits, asked
    for ``prec - 20`` bits; ``even``: twice the integral over [0, 1] (the paper's ellipsoid
    is even in u; half the work).  No break points: measured, acb.integral's own bisection
    is as fast for 1/4 <= omega <= 4 as the quadrature module's panels."""
    with ctx.workprec(prec):
        g = f(acb(arb(fmpq(omega.numerator, omega.denominator))))
        tol = arb(2) ** -(prec - 20)
        if even:
            return 2 * acb_integral(g, acb(0), acb(1), rel_tol=tol, abs_tol=tol).real
        return sum((acb_integral(g, acb(lo), acb(hi), rel_tol=tol, abs_tol=tol) for lo, hi in ((-1, 0), (0, 1))),
                   acb(0)).real


def _tight(at: Callable[[int], arb]) -> arb | None:
    """``at(prec)`` at rising precision until its relative radius (or, at a zero, its radius)
    is below 2^-CHECK_BITS; None when it never is (not certified: the check fails)."""
    for prec in (CHECK_BITS + 23, 2 * CHECK_BITS + 40, 4 * CHECK_BITS + 80, 8 * CHECK_BITS + 160):
        ball = at(prec)
        if ball.is_finite() and (ball.rel_accuracy_bits() >= CHECK_BITS
                                 or ball.rad() < arb(2) ** -CHECK_BITS):
            return ball
    return None


def sample_points() -> list[Fraction]:
    """omega = 1 and two omega drawn at random in this process (from the system's random
    source, so a forger cannot know them): one in (1/4, 2/3), one in (3/2, 4), log-uniform,
    as exact dyadic fractions.  Away from 1 so a form whose A and B cancel at omega = 1 is
    still evaluated as it is used; within a factor 4 so the check stays near 10 ms each."""
    rng = random.SystemRandom()
    low, high = math.log(1.5), math.log(4)
    below = Fraction(math.exp(-rng.uniform(low, high)))
    above = Fraction(math.exp(rng.uniform(low, high)))
    return [Fraction(1), below, above]


def disagreement(forms: list[tuple[Callable[[arb], arb], bool]], integrand: Integrand, *,
                 exact_at_one: Fraction | None, even: bool = False,
                 points: list[Fraction] | None = None) -> str | None:
    """None when every form agrees with the certified integral of ``integrand`` at
    ``points`` (default :func:`sample_points`), else what disagreed.

    ``forms`` are (f, at_one): f(omega) over arb, compared at omega = 1 only when
    ``at_one``.  Both sides are certified to :data:`CHECK_BITS` bits (about 20 digits;
    relative, or absolute at a zero) and must overlap: both enclose the same number when
    the form is right, so a genuine form never fails.  ``exact_at_one``, when known, must
    be in the integral's ball at omega = 1 (it checks the integrand itself there).  A side
    that cannot be certified counts as a disagreement: an entry that cannot be checked is
    not used.  ``even`` integrates over [0, 1] only (see :func:`u_integral`).
    """
    for w in points or sample_points():
        where = f"omega = {float(w):.6g}"
        integral = _tight(lambda prec: u_integral(integrand, w, prec, even=even))
        if integral is None:
            return f"acb.integral of the integrand not certified at {where}"
        if w == 1 and exact_at_one is not None:
            if not integral.contains(arb(fmpq(exact_at_one.numerator, exact_at_one.denominator))):
                return f"the integrand's integral at omega = 1 is not {exact_at_one}"
        x = fmpq(w.numerator, w.denominator)
        for f, at_one in forms:
            if w == 1 and not at_one:
                continue

            def at(prec: int, f: Callable[[arb], arb] = f) -> arb:
                with ctx.workprec(prec):
                    return f(arb(x))
            ball = _tight(at)
            if ball is None:
                return f"the form is not certified at {where}"
            if not ball.overlaps(integral):
                return f"the form differs from acb.integral of the integrand at {where}"
    return None


__all__ = ["CHECK_BITS", "FUNCTIONS", "MAX_EXPONENT", "ProgramError", "build", "build_integrand",
           "disagreement", "fold", "sample_points", "u_integral"]
