"""Doubles within one ulp, fast: a closed form as piecewise polynomials fitted to arb.

Each binade [2^e, 2^(e+1)) of omega is cut into :data:`PIECES` pieces.  With
m = omega / 2^e in [1, 2) and t = m - centre (exact in double), a piece holds

    F(omega) = c0 + r(t),   c0 = F(centre) as a double-double (from arb),

and r, the residual F - c0, as a polynomial of degree :data:`DEGREE` fitted (least
squares at Chebyshev nodes, in double) to residuals that arb computes exactly and rounds
once.  |r| is at most a few per cent of |F| on a piece, so its own rounding stays far
below an ulp of F.  Around a zero omega0 of F (within a factor :data:`ROOT_ZONE`)
the piece holds Q = F / (omega - omega0) instead, and F = delta Q with
delta = omega - omega0 exact as a double-double (Sterbenz), so relative accuracy holds
right up to the root.  The final (gamma - 1) F is summed in double-double and rounded
once: about 0.5 ulp plus the fit's error, which the tests measure against arb over
every binade, the roots' neighbourhoods, 1 +- tiny and a stride through the
cancelling window.  Binades are fitted on first use (about 5 ms each) and kept.

Fails (returns NaN, and the caller falls back) outside 1e-100 <= omega <= 1e100 or
where arb cannot evaluate the form at the nodes.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from fractions import Fraction
from functools import lru_cache
from typing import Any

import numpy as np
from flint import arb, ctx

from sphsym.evaluation.closed import compiled
from sphsym.evaluation.estimate import exact, to_arb

PIECES = 64
DEGREE = 8
NODES = DEGREE + 3
#: A zero omega0 is factored out on the pieces inside [omega0 / ROOT_ZONE, omega0 * ROOT_ZONE].
ROOT_ZONE = 1.8
E_MIN, E_MAX = -333, 332  # binades covering 1e-100 .. 1e100
_PREC = 160
_SPLIT = 134217729.0  # 2^27 + 1, Dekker's splitter


def _two_sum(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    s = a + b
    bb = s - a
    return s, (a - (s - bb)) + (b - bb)


def _split(a: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    c = _SPLIT * a
    hi = c - (c - a)
    return hi, a - hi


def _two_prod(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    big = np.abs(a) > 2.0**995  # Dekker's split would overflow: split a * 2^-53, scale the error back
    a = np.where(big, a * 2.0**-53, a)
    p = a * b
    ah, al = _split(a)
    bh, bl = _split(b)
    scale = np.where(big, 2.0**53, 1.0)
    return p * scale, (((ah * bh - p) + ah * bl + al * bh) + al * bl) * scale


def _dd(x: Any) -> tuple[float, float]:
    """An arb ball's midpoint as hi + lo (hi the nearest double)."""
    hi = float(x.mid())
    return hi, float((x - arb(hi)).mid())


class Piecewise:
    """F(omega) fitted binade by binade; ``at(x)`` is F at the point x (an exact arb ball) at the
    current arb precision."""

    def __init__(self, at: Callable[[Any], Any], label: str) -> None:
        self.at, self.label = at, label
        n = (E_MAX - E_MIN + 1) * PIECES
        self.c0 = np.full((n, 2), np.nan)
        self.coef = np.full((n, DEGREE + 1), np.nan)
        self.root = np.full((n, 2), np.nan)  # omega0 as hi, lo where the piece is factored
        self.built: set[int] = set()
        self._roots: list[tuple[float, float]] | None = None
        self._tau = np.cos(np.pi * (np.arange(NODES) + 0.5) / NODES)

    # -- arb -------------------------------------------------------------------------
    def _ball(self, x: Any) -> Any:
        """F at x (a Fraction, or an arb ball that is exactly a point) to at least 115 bits."""
        prec = _PREC
        while True:
            with ctx.workprec(prec):
                v = self.at(x if not isinstance(x, Fraction) else to_arb(x))
                if v.is_finite() and (v == 0 or v.rel_accuracy_bits() >= 115):
                    return v
            prec *= 2
            if prec > 8192:
                raise ArithmeticError(f"{self.label}: arb cannot evaluate at omega = {float(x)!r}")

    def roots(self) -> list[tuple[float, float]]:
        """Every sign change of F for 2^E_MIN <= omega < 2^(E_MAX+1), located to 120 bits by arb bisection."""
        if self._roots is None:
            found = []
            edges = [Fraction(2) ** e * (1 + Fraction(j, 4)) for e in range(E_MIN, E_MAX + 1) for j in range(4)]
            signs = [self._sign(x) for x in edges]
            for (a, sa), (b, sb) in zip(zip(edges, signs), zip(edges[1:], signs[1:])):
                if sa * sb < 0:
                    found.append(self._bisect(a, b, sa))
            self._roots = found
        return self._roots

    def _sign(self, x: Fraction) -> int:
        v = self._ball(x)
        return 0 if v == 0 else (1 if v > 0 else -1)

    def _bisect(self, a: Fraction, b: Fraction, sa: int) -> tuple[float, float]:
        while b - a > a * Fraction(1, 2**125):
            mid = (a + b) / 2
            mid = Fraction(mid.numerator, mid.denominator)
            s = self._sign(mid)
            if s == 0:
                a = b = mid
                break
            if s == sa:
                a = mid
            else:
                b = mid
        with ctx.workprec(256):
            return _dd(to_arb((a + b) / 2))

    # -- fitting ---------------------------------------------------------------------
    def build(self, e: int) -> None:
        if e in self.built:
            return
        roots = self.roots()
        half = 0.5 / PIECES
        with ctx.workprec(_PREC):
            scale = arb(2) ** e  # exact: a power of two
            for j in range(PIECES):
                i = (e - E_MIN) * PIECES + j
                centre = 1.0 + (j + 0.5) / PIECES
                lo_edge, hi_edge = math.ldexp(centre - half, e), math.ldexp(centre + half, e)
                root = next(((h, low) for h, low in roots
                             if h / ROOT_ZONE <= lo_edge and hi_edge <= h * ROOT_ZONE), None)
                ms = centre + half * self._tau  # the node doubles; t = m - centre is exact
                r0 = None if root is None else arb(root[0]) + arb(root[1])
                c = self._piece_value(arb(centre) * scale, r0)
                residual = [float((self._piece_value(arb(float(m)) * scale, r0) - c).mid()) for m in ms]
                self.c0[i] = _dd(c)
                t = (ms - centre) / half  # the node doubles are not exactly centre + half * tau: fit on t itself
                b = np.linalg.lstsq(np.vander(t, DEGREE + 1, increasing=True), residual, rcond=None)[0]
                self.coef[i] = b / half ** np.arange(DEGREE + 1)
                if root is not None:
                    self.root[i] = root
        self.built.add(e)

    def _piece_value(self, x: Any, r0: Any) -> Any:
        """F(x), or F(x) / (x - r0) on a piece around the zero r0 (x an exact arb point)."""
        v = self._ball(x)
        return v if r0 is None else v / (x - r0)

    # -- evaluation ------------------------------------------------------------------
    def __call__(self, omega: np.ndarray, factor: Fraction) -> np.ndarray:
        """factor * F(omega) for a 1-d float array; NaN outside the covered range."""
        kernel = _kernels()
        g_hi = float(factor)
        g_lo = float(factor - Fraction(g_hi))
        w = np.ascontiguousarray(omega, dtype=float)
        if kernel is None:
            return self._numpy(w, g_hi, g_lo)
        needed = np.zeros(E_MAX - E_MIN + 1, dtype=np.bool_)
        kernel[0](w, needed)
        for k in np.nonzero(needed)[0]:
            self.build(int(k) + E_MIN)
        out = np.empty_like(w)
        kernel[1](w, self.c0, self.coef, self.root, g_hi, g_lo, out)
        return out

    def _numpy(self, omega: np.ndarray, g_hi: float, g_lo: float) -> np.ndarray:
        """The same arithmetic in numpy (where numba is not installed): about 5x slower."""
        m, e = np.frexp(omega)
        m, e = 2 * m, e - 1
        inside = (e >= E_MIN) & (e <= E_MAX) & np.isfinite(omega)
        for b in np.unique(e[inside]):
            self.build(int(b))
        j = np.minimum(((m - 1.0) * PIECES).astype(np.int64), PIECES - 1)
        idx = np.where(inside, (e - E_MIN) * PIECES + j, 0)
        t = m - (1.0 + (j + 0.5) / PIECES)
        coef = self.coef[idx]
        tail = coef[:, DEGREE]
        for k in range(DEGREE - 1, -1, -1):
            tail = tail * t + coef[:, k]
        c_hi, c_lo = self.c0[idx, 0], self.c0[idx, 1]
        rest = c_lo + tail
        r_hi = self.root[idx, 0]
        factored = ~np.isnan(r_hi)
        out = np.empty_like(omega)
        plain = ~factored
        if plain.any():
            p, pe = _two_prod(c_hi[plain], np.full(plain.sum(), g_hi))
            out[plain] = p + (pe + c_hi[plain] * g_lo + rest[plain] * g_hi)
        if factored.any():
            w = omega[factored]
            d_hi, d_lo = _two_sum(w - r_hi[factored], -self.root[idx[factored], 1])
            q_hi, q_rest = c_hi[factored], rest[factored]
            p, pe = _two_prod(d_hi, q_hi)
            low = pe + d_hi * q_rest + d_lo * q_hi
            p2, p2e = _two_prod(p, np.full(p.size, g_hi))
            out[factored] = p2 + (p2e + p * g_lo + low * g_hi)
        out[~inside] = np.nan
        return out


_KERNELS: list = []


def _kernels() -> tuple[Callable, Callable] | None:
    """The compiled loops (numba, cached on disk after the first compilation), or None."""
    if _KERNELS:
        return _KERNELS[0]
    try:
        import numba  # lazy and optional: 1.0 s (-X importtime); only the double path's first call needs it
    except ImportError:
        _KERNELS.append(None)
        return None
    jit = numba.njit(cache=True, nogil=True)
    e_min, e_max, pieces, degree, splitter = E_MIN, E_MAX, PIECES, DEGREE, _SPLIT

    @jit
    def needed(omega, out):  # pragma: no cover - compiled
        for n in range(omega.size):
            m, e = math.frexp(omega[n])
            e -= 1
            if e_min <= e <= e_max:
                out[e - e_min] = True

    @jit
    def two_prod_unscaled(a, b):  # pragma: no cover - compiled
        p = a * b
        c = splitter * a
        ah = c - (c - a)
        al = a - ah
        c = splitter * b
        bh = c - (c - b)
        bl = b - bh
        return p, ((ah * bh - p) + ah * bl + al * bh) + al * bl

    @jit
    def two_prod(a, b):  # pragma: no cover - compiled
        if abs(a) > 2.0**995:  # Dekker's split would overflow: split a * 2^-53, scale the error back
            p, err = two_prod_unscaled(a * 2.0**-53, b)
            return p * 2.0**53, err * 2.0**53
        return two_prod_unscaled(a, b)

    @jit
    def evaluate(omega, c0, coef, root, g_hi, g_lo, out):  # pragma: no cover - compiled
        for n in range(omega.size):
            w = omega[n]
            if not math.isfinite(w):
                out[n] = np.nan
                continue
            m, e = math.frexp(w)
            m *= 2.0
            e -= 1
            if not (e_min <= e <= e_max):
                out[n] = np.nan
                continue
            j = int((m - 1.0) * pieces)
            if j > pieces - 1:
                j = pieces - 1
            i = (e - e_min) * pieces + j
            t = m - (1.0 + (j + 0.5) / pieces)
            tail = coef[i, degree]
            for k in range(degree - 1, -1, -1):
                tail = tail * t + coef[i, k]
            c_hi = c0[i, 0]
            rest = c0[i, 1] + tail
            r_hi = root[i, 0]
            if r_hi != r_hi:  # no zero nearby
                p, pe = two_prod(c_hi, g_hi)
                out[n] = p + (pe + c_hi * g_lo + rest * g_hi)
            else:  # F = delta Q, delta = w - omega0 exactly as hi + lo
                a = w - r_hi
                b = -root[i, 1]
                d_hi = a + b
                bb = d_hi - a
                d_lo = (a - (d_hi - bb)) + (b - bb)
                p, pe = two_prod(d_hi, c_hi)
                low = pe + d_hi * rest + d_lo * c_hi
                p2, p2e = two_prod(p, g_hi)
                out[n] = p2 + (p2e + p * g_lo + low * g_hi)

    _KERNELS.append((needed, evaluate))
    return _KERNELS[0]


@lru_cache(maxsize=32)
def for_form(cf: Any, ef: Any) -> Piecewise:
    """The piecewise fit of a closed form: its elementary form A + B L(s) in arb, the 2F1 form
    within 1/8 of omega = 1 where A and B have a pole that cancels."""
    fe = compiled(ef.expr, (ef.param,), "arb")
    f2 = compiled(cf.expr, (cf.param,), "arb")

    def at(x: Any) -> Any:
        return f2(x) if ef.pole and abs(x - 1) < 0.125 else fe(x)

    return Piecewise(at, f"{ef.basis.kind} form")


def ulp_error(value: float, reference: Fraction) -> float:
    """|value - reference| in units of the last place of the double nearest to the reference."""
    nearest = float(reference)
    spacing = math.ulp(nearest) if nearest != 0 else math.ulp(0.0)
    return float(abs(exact(value) - reference) / exact(spacing))


__all__ = ["DEGREE", "PIECES", "Piecewise", "for_form", "ulp_error"]
