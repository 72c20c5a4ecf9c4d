"""Every SymPy symbol the package uses, defined once with one set of assumptions.

Two symbols with the same name but different assumptions are different to SymPy, so
an expression built with one does not simplify against the other; defining each
here keeps derivations, checks and tests talking about the same variables.
"""

from __future__ import annotations

import sympy as sp

#: Spherical coordinates of Eq. 4; theta and phi are only real (they are shifted and reflected).
r = sp.Symbol("r", positive=True)
theta = sp.Symbol("theta", real=True)
phi = sp.Symbol("phi", real=True)
#: u = cos(theta), the variable of the axisymmetric theta integrals.
u = sp.Symbol("u", real=True)
#: q = r/h, the argument of the kernel profile.
q = sp.Symbol("q", nonnegative=True)
#: The size scale h_0 of the kernel and the axis ratio omega of Eq. 15.
h0 = sp.Symbol("h_0", positive=True)
omega = sp.Symbol("omega", positive=True)
#: The adiabatic index of p = (gamma - 1) u rho.
gamma = sp.Symbol("gamma", positive=True)
#: Cartesian coordinates, for the route that never uses spherical coordinates.
X = sp.symbols("x y z", real=True)
#: s = 1/omega^3 (= 1 + t), the argument of the elementary basis functions L(s), K(s).
sigma = sp.Symbol("sigma", positive=True)

__all__ = ["X", "gamma", "h0", "omega", "phi", "q", "r", "sigma", "theta", "u"]
