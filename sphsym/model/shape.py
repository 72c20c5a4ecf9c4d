"""Kernel shapes: the smoothing length h(theta, phi) as a SymPy expression.

A shape is the only geometric input of the engine.  Ellipsoids are built from the
ellipsoid equation (the paper's Eq. 13) so that h(theta, phi) is derived, not typed.
"""

from __future__ import annotations

import random
from dataclasses import dataclass, field
from functools import lru_cache

import sympy as sp

from sphsym.errors import InputError
from sphsym.model.conventions import ConventionError
from sphsym.model.symbols import h0, omega, phi, theta

#: The radial unit vector in the paper's spherical coordinates (Eq. 4).
UNIT = (sp.sin(theta) * sp.cos(phi), sp.sin(theta) * sp.sin(phi), sp.cos(theta))
AXES = ("x", "y", "z")
#: Each axis name's index in a position or gradient vector.
AXIS_INDEX = {a: i for i, a in enumerate(AXES)}


def _refuted(lhs: sp.Expr, rhs: sp.Expr, scale: sp.Expr, *, samples: int, seed: int) -> bool:
    """lhs != rhs at one of ``samples`` seeded random directions (h0 = 1, each other parameter in
    [0.3, 3]), to 30 digits relative to max(1, |scale|): a refutation of the identity lhs = rhs.
    False proves nothing; a point where either side is not a finite number is passed over."""
    rng = random.Random(seed)
    params = sorted((lhs.free_symbols | rhs.free_symbols) - {theta, phi, h0}, key=str)
    for _ in range(samples):
        point = {theta: rng.uniform(0.05, 3.1), phi: rng.uniform(0, 6.28), h0: 1}
        point.update({p: rng.uniform(0.3, 3.0) for p in params})
        a, b = lhs.evalf(30, subs=point), rhs.evalf(30, subs=point)
        if not all(v.is_number and v.is_finite for v in (a, b)):
            continue
        size = abs(complex(scale.evalf(30, subs=point)))
        if abs(complex(a) - complex(b)) > 1e-20 * max(1.0, size):
            return True
    return False


@lru_cache(maxsize=256)
def _axisymmetric(h: sp.Expr) -> bool:
    """dh/dphi == 0 identically. A nonzero value at one point refutes it, so a few 30-digit
    samples come first (a rotated tensor's simplify took tens of seconds to say no); only an
    h that passes them is proved by simplify."""
    if phi not in h.free_symbols:
        return True
    slope = sp.diff(h, phi)
    if _refuted(slope, sp.Integer(0), h, samples=4, seed=11):
        return False
    return sp.simplify(slope) == 0


class ShapeError(InputError):
    """A shape that the engine cannot use, with what would be accepted."""


@dataclass(frozen=True)
class Shape:
    """A kernel shape h(theta, phi) > 0.

    ``params`` maps the free parameters of ``h`` (other than ``h_0``) to a short
    description; a shape may keep them symbolic (``omega`` for the paper's ellipsoid).
    """

    name: str
    h: sp.Expr
    params: dict[sp.Symbol, str] = field(default_factory=dict, compare=False, hash=False)
    #: <h^3> = (1/4 pi) oint h^3 dOmega where the construction knows it (an ellipsoid: the product
    #: of its semi-axes; a tensor: h_0^3 / det G); a function of h, so not part of equality.
    volume_cube: sp.Expr | None = field(default=None, compare=False, hash=False)

    def __post_init__(self) -> None:
        allowed = {theta, phi, h0, *self.params}
        extra = self.h.free_symbols - allowed
        if extra:
            names = ", ".join(sorted(map(str, extra)))
            raise ShapeError(
                f"shape {self.name!r} has unknown symbols {names}; use theta, phi, h_0 "
                "or declare them in params"
            )

    def substitute(self, values: dict[sp.Symbol, sp.Expr]) -> Shape:
        """The same shape with some parameters given values."""
        params = {s: d for s, d in self.params.items() if s not in values}
        cube = None if self.volume_cube is None else self.volume_cube.subs(values)
        return Shape(self.name, self.h.subs(values), params, cube)

    @property
    def reference_cube(self) -> sp.Expr:
        """h_0^3: the volume normalisation's cube (det H only where the shape keeps h_0^3 = abc)."""
        return h0**3

    @property
    def mean_cube(self) -> sp.Expr:
        """<h^3> = (1/4 pi) oint h^3 dOmega, exact: the det normalisation's cube (N = 1 for every shape).

        Known by construction for the sphere, ellipsoids and tensors; otherwise integrated by
        SymPy when h^3 is a polynomial in cos/sin of theta and phi (an egg h_0 (1 + a cos theta)),
        and refused, with what is accepted, for any other shape (no general integral is attempted:
        SymPy's integrator has no time bound)."""
        return self.volume_cube if self.volume_cube is not None else _mean_cube(self.h, self.name)

    @property
    def is_axisymmetric(self) -> bool:
        """True when h does not depend on phi (checked symbolically, once per expression: a
        value asks it every time, and the derivative cost a third of a 15-digit value)."""
        return _axisymmetric(self.h)

    def is_even(self, *, samples: int = 24, seed: int = 1) -> bool:
        """h(-x) == h(x) at random directions and parameter values (Eq. 10's premise).

        A numerical test: it can only refute evenness, which is what the property
        tests need; a symbolic proof is attempted first.
        """
        flipped = self.h.subs({theta: sp.pi - theta, phi: phi + sp.pi}, simultaneous=True)
        if sp.simplify(flipped - self.h) == 0:
            return True
        return not _refuted(self.h, flipped, self.h, samples=samples, seed=seed)


@lru_cache(maxsize=64)
def _mean_cube(h: sp.Expr, name: str) -> sp.Expr:
    trig = (sp.cos(theta), sp.sin(theta), sp.cos(phi), sp.sin(phi))
    cube = sp.expand(h**3)
    poly = cube.as_poly(*trig) if cube.free_symbols & {theta, phi} else None
    if cube.free_symbols & {theta, phi} and (poly is None or any(c.has(theta, phi) for c in poly.coeffs())):
        raise ConventionError(f"the det normalisation needs <h^3> = (1/4 pi) oint h^3 dOmega of shape {name!r} in closed "
                         "form; accepted: the sphere, ellipsoids and tensors (presets, [shape] tensor) and shapes whose "
                         "h^3 is a polynomial in cos and sin of theta and phi; or use the angular or volume "
                         "normalisation")
    total = sp.integrate(sp.integrate(cube * sp.sin(theta), (theta, 0, sp.pi)), (phi, 0, 2 * sp.pi))
    return sp.simplify(total / (4 * sp.pi))


def sphere() -> Shape:
    return Shape("sphere", h0, {}, h0**3)


def ellipsoid_from_axes(name: str, axes: tuple[sp.Expr, sp.Expr, sp.Expr],
                        params: dict[sp.Symbol, str] | None = None,
                        rotation: sp.Matrix | None = None) -> Shape:
    """h(theta, phi) of the ellipsoid with semi-axes ``axes`` (after ``rotation``).

    A point r * x_hat lies on the surface when sum (r x'_i / a_i)**2 = 1, with
    x' = R^T x_hat the direction in the ellipsoid's own frame; solving for r gives h.
    """
    frozen = None if rotation is None else sp.ImmutableMatrix(rotation)
    return Shape(name, _surface(tuple(axes), frozen), params or {}, sp.Mul(*axes))


@lru_cache(maxsize=64)
def _surface(axes: tuple[sp.Expr, sp.Expr, sp.Expr], rotation: sp.ImmutableMatrix | None) -> sp.Expr:
    """h = 1/sqrt(sum (x'_i/a_i)^2); trigsimp takes 0.3 s, and the same ellipsoid is asked for often."""
    xhat = sp.Matrix(UNIT)
    if rotation is not None:
        xhat = rotation.T * xhat
    quad = sp.trigsimp(sp.expand(sum((xhat[i] / axes[i]) ** 2 for i in range(3))))
    return 1 / sp.sqrt(quad)


def paper_ellipsoid(w: sp.Expr = omega) -> Shape:
    """The paper's axisymmetric ellipsoid: chi_x = chi_y = 1/sqrt(omega), chi_z = omega.

    Eqs. 14-15: semi-axes h_0 chi_i with chi_x chi_y chi_z = 1 (volume of the sphere h_0).
    """
    chi = 1 / sp.sqrt(w)
    params = {omega: "axis ratio chi_z"} if w == omega else {}
    return ellipsoid_from_axes("paper-ellipsoid", (h0 * chi, h0 * chi, h0 * w), params)


def triaxial(chi_x: sp.Expr, chi_y: sp.Expr, chi_z: sp.Expr) -> Shape:
    """Semi-axes h_0 chi_i; the volume is that of the sphere h_0 when chi_x chi_y chi_z = 1."""
    return ellipsoid_from_axes("triaxial", (h0 * chi_x, h0 * chi_y, h0 * chi_z))


def rotation_matrix(alpha: sp.Expr, beta: sp.Expr, gamma_: sp.Expr) -> sp.Matrix:
    """z-y-z Euler rotation."""
    def rz(a):
        return sp.Matrix([[sp.cos(a), -sp.sin(a), 0], [sp.sin(a), sp.cos(a), 0], [0, 0, 1]])

    def ry(a):
        return sp.Matrix([[sp.cos(a), 0, sp.sin(a)], [0, 1, 0], [-sp.sin(a), 0, sp.cos(a)]])

    return rz(alpha) * ry(beta) * rz(gamma_)


def rotated(chi: tuple[sp.Expr, sp.Expr, sp.Expr],
            rotation: tuple[sp.Expr, sp.Expr, sp.Expr] | sp.Matrix) -> Shape:
    """A triaxial ellipsoid turned by z-y-z Euler angles or a rotation matrix (non-diagonal H)."""
    axes = tuple(h0 * c for c in chi)
    matrix = rotation if isinstance(rotation, sp.Matrix) else rotation_matrix(*rotation)
    return ellipsoid_from_axes("rotated-ellipsoid", axes, rotation=matrix)


def pythagorean_rotation(a: tuple[int, int, int] = (3, 4, 5), b: tuple[int, int, int] = (5, 12, 13)) -> sp.Matrix:
    """A rotation with rational entries (R_z(b) R_y(a) from Pythagorean triples): exact and small."""
    ca, sa = sp.Rational(a[0], a[2]), sp.Rational(a[1], a[2])
    cb, sb = sp.Rational(b[0], b[2]), sp.Rational(b[1], b[2])
    ry = sp.Matrix([[ca, 0, sa], [0, 1, 0], [-sa, 0, ca]])
    rz = sp.Matrix([[cb, -sb, 0], [sb, cb, 0], [0, 0, 1]])
    return rz * ry


def custom(name: str, h: sp.Expr, params: dict[sp.Symbol, str] | None = None) -> Shape:
    """Any SymPy expression in theta, phi (and h_0).  Built by the caller, never parsed."""
    if not isinstance(h, sp.Expr):
        raise ShapeError("a custom shape needs a SymPy expression built in code; strings are not parsed")
    return Shape(name, h, params or {})


#: A leading minor of a tensor counts as positive only above 10^-MINOR_DIGITS, decided to
#: MINOR_DIGITS + 10 digits: a minor this small (diag(1, 1, 1e-100)) is a support 1e100 h_0
#: long, beyond what the integrals resolve, and an algebraic one may be 0 in disguise.
MINOR_DIGITS = 50


def from_tensor(matrix: sp.Matrix, name: str = "tensor") -> Shape:
    """h(x_hat) = h_0 / |G x_hat| for a symmetric positive-definite smoothing tensor G (ASPH).

    This is the kernel W(|G x| / h_0 ...) that adaptive-SPH codes (Owen's ASPH, Spheral,
    SPHinXsys) use: the surface |G x| = h_0 is an ellipsoid whose semi-axes are h_0 over
    G's eigenvalues.  The paper's ellipsoid is G = diag(sqrt(omega), sqrt(omega), 1/omega).
    Refused, with the reason, unless G is 3 x 3, symmetric and positive definite (Sylvester's
    criterion on exact entries).
    """
    g = sp.Matrix(matrix)
    if g.shape != (3, 3):
        raise ShapeError(f"tensor must be 3 x 3, got {g.shape[0]} x {g.shape[1]}")
    if any(sp.simplify(g[i, j] - g[j, i]) != 0 for i in range(3) for j in range(i + 1, 3)):
        raise ShapeError("tensor is not symmetric (G[i][j] != G[j][i]); accepted: a symmetric positive-definite "
                         "3 x 3 matrix")
    accepted = (f"accepted: a symmetric positive-definite 3 x 3 matrix whose leading minors exceed "
                f"1e-{MINOR_DIGITS}")
    for n in (1, 2, 3):
        det = g[:n, :n].det()
        # An exact rational stays as it is (nsimplify turned 1e-100 into 0 and said "minor is 0").
        minor = det if det.is_Rational else sp.simplify(det)
        value = sp.N(minor, MINOR_DIGITS + 10)  # 60 digits decide what SymPy cannot sign exactly
        if minor.is_positive is False or (minor.is_Rational and minor <= 0) or (value.is_real and value <= 0):
            raise ShapeError(f"tensor is not positive definite (its leading {n} x {n} minor is "
                             f"{sp.N(minor, 6) if not minor.is_Rational else minor}); {accepted}")
        if not (value.is_real and value > sp.Rational(1, 10**MINOR_DIGITS)):
            raise ShapeError(f"tensor is not positive definite to the precision used (its leading {n} x {n} minor "
                             f"is {sp.N(value, 6)}, not above 1e-{MINOR_DIGITS}: minors are decided to "
                             f"{MINOR_DIGITS + 10} digits); {accepted}")
    xhat = sp.Matrix(UNIT)
    quad = sp.trigsimp(sp.expand((xhat.T * (g.T * g) * xhat)[0, 0]))
    return Shape(name, h0 / sp.sqrt(quad), {}, h0**3 / sp.Abs(g.det()))


def _degrees(x: sp.Expr) -> sp.Expr:
    return sp.pi * x / 180


@dataclass(frozen=True)
class Preset:
    """A named shape family: its parameters (exact values given per point) and how to build it."""

    parameters: tuple[str, ...]
    build: object  # Callable[[dict[str, sp.Expr]], Shape]; a plain attribute keeps the dataclass hashable
    description: str
    #: A family of :data:`sphsym.model.setting.FAMILIES` that is this preset with its one parameter
    #: kept symbolic (the engine's closed form in omega applies to it), or None.
    family: str | None = None


def _triaxial_ratios(v: dict[str, sp.Expr]) -> Shape:
    """Axis ratios chi_y/chi_x and chi_z/chi_x at the sphere's volume (chi_x chi_y chi_z = 1)."""
    chi_x = (v["ratio_y"] * v["ratio_z"]) ** sp.Rational(-1, 3)
    return triaxial(chi_x, chi_x * v["ratio_y"], chi_x * v["ratio_z"])


def _rotated(v: dict[str, sp.Expr]) -> Shape:
    angles = tuple(_degrees(v[k]) for k in ("alpha", "beta", "gamma_euler"))
    return rotated((v["chi_x"], v["chi_y"], v["chi_z"]), angles)


#: Shape presets (scenes' ``[shape] preset = NAME``, ``--shape NAME``); adding one is one entry.
#: Parameters are positive axis ratios, except the Euler angles of ``rotated`` (degrees, any sign).
SHAPES: dict[str, Preset] = {
    "sphere": Preset((), lambda v: sphere(), "the sphere h = h0"),
    "paper-ellipsoid": Preset(("omega",), lambda v: paper_ellipsoid(v["omega"]),
                              "the paper's ellipsoid (Eqs. 13-15): chi_x = chi_y = omega^(-1/2), chi_z = omega",
                              family="paper-ellipsoid"),
    "triaxial": Preset(("chi_x", "chi_y", "chi_z"), lambda v: triaxial(v["chi_x"], v["chi_y"], v["chi_z"]),
                       "semi-axes h0 chi_i"),
    "triaxial-ratios": Preset(("ratio_y", "ratio_z"), _triaxial_ratios,
                              "semi-axes in the ratios 1 : ratio_y : ratio_z at the sphere's volume"),
    "rotated": Preset(("chi_x", "chi_y", "chi_z", "alpha", "beta", "gamma_euler"), _rotated,
                      "semi-axes h0 chi_i turned by z-y-z Euler angles alpha, beta, gamma_euler (degrees)"),
}
#: Preset parameters that may be zero or negative (angles); every other one must be > 0.
SIGNED_PARAMETERS = frozenset({"alpha", "beta", "gamma_euler"})
