"""Section 4: the per-volume contribution I_z (Eqs. 25-27) and the noise E_z (Eqs. 28-29).

I_z is the theta-integrand of dv_z/dt divided by the kernel volume in that direction,
-(3(gamma-1)C/2h_0^3) int_0^h dr int dphi r^2 sin(theta) = -pi (gamma-1) C h^3 sin(theta)/h_0^3
(Eq. 25).  E_z = [int_0^pi I_z,omega^2 dtheta / int_0^pi I_z,1^2 dtheta]^(1/2) (Eq. 29) and
E_z,corr = |S_zz,omega / S_zz,1| E_z (Eq. 28): the square root makes it a magnitude, so
the package reports E_z,corr >= 0 and gives the sign of S_zz (that of dv_z/dt's
reciprocal) separately.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import sympy as sp

from sphsym.errors import Unsupported
from sphsym.model.conventions import Convention
from sphsym.model.profile import KernelProfile, monaghan_lattanzio
from sphsym.model.shape import Shape, h0, omega, paper_ellipsoid, theta
from sphsym.symbolic.integrand import Integrand, simplify_once


@dataclass(frozen=True)
class Noise:
    convention: Convention
    contribution: sp.Expr  # I_z(theta) with C_z = 1, gamma - 1 cancelled
    second_moment: sp.Expr  # J(omega) = int_0^pi I_z^2 dtheta, closed form


# Not kept in the disk cache (issue 29): an entry would have to be checked against I_z derived
# again (exactly: only I_z^2 is used, so at every precision), which measured slower (2.0 s
# against 1.5 s CPU for E_z at omega = 2) than deriving it; a stored I_z could otherwise move
# every digit of E_z.  Entries named noise-* of earlier versions are never read.

@lru_cache(maxsize=16)
def derive(conv: Convention) -> Noise:
    """J(omega) = int_0^pi I_z^2 dtheta in closed form, derived in this process (memory, SymPy)."""
    return _derive(conv)


@lru_cache(maxsize=32)
def contribution(shape: Shape, conv: Convention, profile: KernelProfile | None = None) -> sp.Expr:
    """I_z(theta) of Eq. 25 for an axisymmetric ``shape`` (C_z = 1, gamma - 1 cancelled):
    the theta-integrand of dv_z/dt over the kernel volume in that direction (memory, SymPy)."""
    return _contribution(shape, conv, profile or monaghan_lattanzio())


def _contribution(shape: Shape, conv: Convention, profile: KernelProfile) -> sp.Expr:
    reduced = Integrand(shape, conv, profile).reduced(2, 2)
    volume = -sp.pi * shape.h**3 * sp.sin(theta) / h0**3
    return simplify_once(reduced / volume)  # the same I_z for every profile of the registry: once


def _derive(conv: Convention) -> Noise:
    # Through the remembered contribution: the engine asks the same one (the family, this
    # convention, the paper's profile) for E_z at a point, and each costs two simplifies.
    contribution_ = contribution(paper_ellipsoid(), conv, monaghan_lattanzio())
    square = sp.expand(sp.cancel(sp.expand_trig(contribution_**2)))
    second = sp.simplify(sp.integrate(square, (theta, 0, sp.pi)))
    if second.has(sp.Integral):
        raise Unsupported(f"no closed form for int I_z^2 under {conv.code}")
    return Noise(conv, contribution_, second)


def noise_expression(conv: Convention) -> sp.Expr:
    """E_z(omega) = sqrt(J(omega)/J(1))."""
    n = derive(conv)
    return sp.sqrt(n.second_moment / n.second_moment.subs(omega, 1))
