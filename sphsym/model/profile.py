"""Radial kernel profiles f(q), q = r/h, and the constants derived from them.

A kernel is w(x) = N f(r/h) with N chosen so that w integrates to one.  Everything
the engine needs from a profile -- its normalisation and its radial moments -- is
derived here by SymPy from the piecewise definition; nothing is typed in.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property, lru_cache

import sympy as sp

from sphsym.model.symbols import q


@dataclass(frozen=True)
class KernelProfile:
    """A compactly supported radial profile f(q) on 0 <= q <= ``support``.

    ``pieces`` are (expression in ``q``, upper end of its interval), in order; the
    profile is zero beyond the last end.  Polynomials keep every moment rational; other
    elementary pieces (the truncated Gaussian) give moments in closed form by SymPy.
    """

    name: str
    pieces: tuple[tuple[sp.Expr, sp.Rational], ...]

    @property
    def support(self) -> sp.Rational:
        return self.pieces[-1][1]

    @cached_property
    def expr(self) -> sp.Piecewise:
        """f(q) as a SymPy Piecewise."""
        args = [(p, q <= b) for p, b in self.pieces]
        return sp.Piecewise(*args, (0, True))

    def _integrate(self, integrand_of) -> sp.Rational:
        total = sp.Integer(0)
        lower = sp.Integer(0)
        for poly, upper in self.pieces:
            total += sp.integrate(integrand_of(poly), (q, lower, upper))
            lower = upper
        return sp.nsimplify(sp.simplify(total))

    def moment(self, n: int) -> sp.Rational:
        """m_n = integral of q**n f(q) dq over the support."""
        return self._integrate(lambda p: q**n * p)

    def derivative_moment(self, n: int) -> sp.Rational:
        """m'_n = integral of q**n f'(q) dq (integrated piece by piece, no parts)."""
        return self._integrate(lambda p: q**n * sp.diff(p, q))

    @cached_property
    def normalisation(self) -> sp.Expr:
        """kappa with w = kappa f(r/h) / h**3 normalised for a sphere: 1/(4 pi m_2)."""
        return sp.simplify(1 / (4 * sp.pi * self.moment(2)))

    def is_continuous(self) -> bool:
        """True when f is continuous and vanishes at the edge of its support.

        The radial moments of f' equal -n m_{n-1} only then; the engine relies on it.
        """
        for (left, end), (right, _) in zip(self.pieces, self.pieces[1:]):
            if sp.simplify(left.subs(q, end) - right.subs(q, end)) != 0:
                return False
        return sp.simplify(self.pieces[-1][0].subs(q, self.support)) == 0


@lru_cache(maxsize=1)  # one instance, so its derived moments (cached properties) are computed once
def monaghan_lattanzio() -> KernelProfile:
    """The cubic B-spline of Monaghan & Lattanzio (1985), the paper's Eq. 8."""
    return KernelProfile(
        name="monaghan-lattanzio",
        pieces=(
            (1 - sp.Rational(3, 2) * q**2 + sp.Rational(3, 4) * q**3, sp.Integer(1)),
            (sp.Rational(1, 4) * (2 - q) ** 3, sp.Integer(2)),
        ),
    )


def _profile(name: str, *pieces: tuple[sp.Expr, int]) -> KernelProfile:
    return KernelProfile(name, tuple((sp.expand(p) if p.is_polynomial(q) else p, sp.Integer(end)) for p, end in pieces))


@lru_cache(maxsize=1)
def quintic_spline() -> KernelProfile:
    """The quintic B-spline (Morris 1996), support q <= 3."""
    return _profile("quintic-spline", ((3 - q) ** 5 - 6 * (2 - q) ** 5 + 15 * (1 - q) ** 5, 1),
                    ((3 - q) ** 5 - 6 * (2 - q) ** 5, 2), ((3 - q) ** 5, 3))


@lru_cache(maxsize=1)
def wendland_c2() -> KernelProfile:
    """Wendland's C2 function in 3D, (1 - q/2)^4 (1 + 2q), support q <= 2."""
    return _profile("wendland-c2", ((1 - q / 2) ** 4 * (1 + 2 * q), 2))


@lru_cache(maxsize=1)
def wendland_c4() -> KernelProfile:
    """Wendland's C4 function in 3D, (1 - q/2)^6 (1 + 3q + 35 q^2/12), support q <= 2."""
    return _profile("wendland-c4", ((1 - q / 2) ** 6 * (1 + 3 * q + sp.Rational(35, 12) * q**2), 2))


@lru_cache(maxsize=1)
def wendland_c6() -> KernelProfile:
    """Wendland's C6 function in 3D, (1 - q/2)^8 (1 + 4q + 25 q^2/4 + 4 q^3), support q <= 2."""
    return _profile("wendland-c6", ((1 - q / 2) ** 8 * (1 + 4 * q + sp.Rational(25, 4) * q**2 + 4 * q**3), 2))


@lru_cache(maxsize=1)
def gaussian_truncated() -> KernelProfile:
    """exp(-q^2) - exp(-9), cut at q = 3 (shifted so that it is continuous there)."""
    return _profile("gaussian-truncated", (sp.exp(-q**2) - sp.exp(-9), 3))


def from_pieces(name: str, pieces: list[tuple[str, str]]) -> KernelProfile:
    """A user's piecewise profile: (expression in q, upper end) pairs, ends increasing.

    The expressions come from scene files and are parsed by
    :func:`sphsym.model.expressions.parse` (never evaluated).  The profile is refused,
    with the reason, unless it is continuous, vanishes at the edge of its support
    (compact support) and has a positive normalisation integral.
    """
    from sphsym.errors import InputError
    from sphsym.model.expressions import parse

    if not isinstance(pieces, (list, tuple)) or not pieces or len(pieces) > 16:
        raise InputError(f"profile {name}: give 1..16 pieces as [expression in q, upper end]")
    out, last = [], sp.Integer(0)
    for i, piece in enumerate(pieces, 1):
        if not (isinstance(piece, (list, tuple)) and len(piece) == 2 and all(isinstance(x, str) for x in piece)):
            raise InputError(f"profile {name}: piece {i} must be [\"expression in q\", \"upper end\"]")
        expr = parse(piece[0], parameters={"q": q}, what=f"profile {name} piece {i}")
        if expr.free_symbols - {q}:
            raise InputError(f"profile {name} piece {i}: only q may appear (found "
                             f"{', '.join(sorted(map(str, expr.free_symbols - {q})))})")
        end = parse(piece[1], what=f"profile {name} end {i}")
        if not (end.is_Rational and end > last):
            raise InputError(f"profile {name}: end {i} = {piece[1]} must be a number above {last}")
        out.append((expr, end))
        last = end
    prof = KernelProfile(name, tuple(out))
    for (left, e), (right, _) in zip(out, out[1:]):
        if sp.simplify(left.subs(q, e) - right.subs(q, e)) != 0:
            raise InputError(f"profile {name} is not continuous at q = {e}: {left.subs(q, e)} against "
                             f"{right.subs(q, e)}")
    if sp.simplify(out[-1][0].subs(q, last)) != 0:
        raise InputError(f"profile {name} does not vanish at the edge of its support q = {last} "
                         f"(f = {out[-1][0].subs(q, last)}); compact support needs f = 0 there")
    m2 = prof.moment(2)
    if not (m2.is_real and m2 > 0):
        raise InputError(f"profile {name} is not normalisable: int q^2 f dq = {m2} must be > 0")
    return prof


#: Every profile by name (the factory's name with - for _; tested equal to the profile's own
#: name); adding one is one entry.  Built lazily: constructing all six costs 0.1 s of import.
PROFILES = {f.__name__.replace("_", "-"): f for f in (monaghan_lattanzio, quintic_spline, wendland_c2, wendland_c4,
                                                       wendland_c6, gaussian_truncated)}
