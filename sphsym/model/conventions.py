"""The three steps of the paper's derivation that the print does not flag, as switches.

* ``jacobian``: ``chain`` uses the chain rule, d(theta)/dx^k = (d x_hat^k / d theta) / r;
  ``reciprocal`` is the step of Eqs. 20-21, d(theta)/d x_hat^k = 1 / (d x_hat^k / d theta).
* ``normalisation``: ``angular`` is the paper's 1/(pi h^3) with h = h(theta, phi);
  ``volume`` is 1/(pi h_0^3), the reference length cubed: det H only for shapes that keep
  h_0^3 = abc (the paper's ellipsoid does, a triaxial chi = (1, 1, 2) does not);
  ``det`` is 1/(pi <h^3>) with <h^3> = (1/4 pi) oint h^3 dOmega, the volume of the kernel's
  support over that of the unit ball (h_0^3 / det G for h = h_0/|G x_hat|), so that
  W = det G f(|G x|/h_0)/(pi h_0^3): the normalisation of adaptive-SPH codes (Spheral's
  ASPH, SPHinXsys), and N = 1 for every shape.
* ``gradient``: ``ratio`` differentiates w through r/h only (Eq. 9); ``full``
  differentiates the normalisation too.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from typing import Literal

from sphsym.errors import InputError

Jacobian = Literal["chain", "reciprocal"]
Normalisation = Literal["angular", "volume", "det"]
Gradient = Literal["ratio", "full"]

JACOBIANS: tuple[str, ...] = ("chain", "reciprocal")
NORMALISATIONS: tuple[str, ...] = ("angular", "volume", "det")
GRADIENTS: tuple[str, ...] = ("ratio", "full")


#: Each switch's value in words (headers of exported kernels, the report's convention table).
MEANINGS: dict[str, str] = {
    "chain": "the chain rule's d(theta)/dx^k = (d x_hat^k/d theta)/r",
    "reciprocal": "the printed step d(theta)/d x_hat^k = 1/(d x_hat^k/d theta) (Eqs. 20-21)",
    "angular": "1/(pi h^3) with h = h(theta, phi) (the paper's)",
    "volume": "1/(pi h_0^3), the reference length cubed (det H only where h_0^3 = abc)",
    "det": "1/(pi <h^3>), <h^3> = (1/4 pi) oint h^3 dOmega: det G f(|G x|) for an ellipsoid or tensor G",
    "ratio": "w differentiated through r/h only (Eq. 9)",
    "full": "w differentiated in full, its normalisation too",
}


class ConventionError(InputError):
    """An unknown convention, or a convention that is undefined for a shape."""


@dataclass(frozen=True)
class Convention:
    jacobian: Jacobian
    normalisation: Normalisation
    gradient: Gradient

    def __post_init__(self) -> None:
        for value, allowed, what in (
            (self.jacobian, JACOBIANS, "jacobian"),
            (self.normalisation, NORMALISATIONS, "normalisation"),
            (self.gradient, GRADIENTS, "gradient"),
        ):
            if value not in allowed:
                raise ConventionError(f"{what} {value!r} is not one of {', '.join(allowed)}")

    @property
    def name(self) -> str:
        for preset, conv in CONVENTIONS.items():
            if conv == self:
                return preset
        return self.code

    @property
    def code(self) -> str:
        """The explicit spelling, e.g. ``chain-angular-ratio``."""
        return f"{self.jacobian}-{self.normalisation}-{self.gradient}"

    @property
    def is_vector_field(self) -> bool:
        """The gradient is a vector field (a particle sum, F^kl off the diagonal, int grad W exist)
        only under the chain rule; the reciprocal Jacobian is singular on a plane and gives the
        diagonal F^kk alone."""
        return self.jacobian == "chain"

    @property
    def differentiates_normalisation(self) -> bool:
        """``full``: the normalisation's direction dependence is differentiated too."""
        return self.gradient == "full"

    @property
    def normalised_per_direction(self) -> bool:
        """``angular``: the radial integral is 1/(4 pi) along every ray, so N = 1 exactly."""
        return self.normalisation == "angular"

    def normalisation_cube(self, shape) -> object:
        """The cube that W's constant kappa is divided by, for ``shape`` (a SymPy expression):
        h^3 (angular), h_0^3 (volume) or <h^3> (det, :attr:`Shape.mean_cube`)."""
        if self.normalisation == "angular":
            return shape.h ** 3
        if self.normalisation == "volume":
            return shape.reference_cube
        return shape.mean_cube

    def describe(self) -> str:
        """The convention in words, one clause per switch."""
        return "; ".join(f"{what} {value}: {MEANINGS[value]}" for what, value in
                         (("jacobian", self.jacobian), ("normalisation", self.normalisation),
                          ("gradient", self.gradient)))


CONVENTIONS: dict[str, Convention] = {
    "paper": Convention("reciprocal", "angular", "ratio"),
    "consistent": Convention("chain", "angular", "full"),
}

ALL: tuple[Convention, ...] = tuple(
    Convention(j, n, g) for j, n, g in itertools.product(JACOBIANS, NORMALISATIONS, GRADIENTS)  # type: ignore[arg-type]
)


def accepted_names() -> list[str]:
    return list(CONVENTIONS) + [c.code for c in ALL]


def parse(name: str | Convention) -> Convention:
    """A preset name (``paper``, ``consistent``) or ``JACOBIAN-NORMALISATION-GRADIENT``."""
    if isinstance(name, Convention):
        return name
    if name in CONVENTIONS:
        return CONVENTIONS[name]
    parts = str(name).split("-")
    if len(parts) == 3:
        try:
            return Convention(*parts)  # type: ignore[arg-type]
        except ConventionError:
            pass
    raise ConventionError(
        f"unknown convention {name!r}; accepted: paper, consistent, or "
        f"JACOBIAN-NORMALISATION-GRADIENT with JACOBIAN in {{{','.join(JACOBIANS)}}}, "
        f"NORMALISATION in {{{','.join(NORMALISATIONS)}}}, GRADIENT in {{{','.join(GRADIENTS)}}}"
    )
