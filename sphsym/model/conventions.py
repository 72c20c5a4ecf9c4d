"""The three steps of the paper's derivation that the print does not flag, as switches.

* ``jacobian``: ``chain`` uses the chain rule, d(theta)/dx^k = (d x_hat^k / d theta) / r;
  ``reciprocal`` is the step of Eqs. 20-21, d(theta)/d x_hat^k = 1 / (d x_hat^k / d theta).
* ``normalisation``: ``angular`` is the paper's 1/(pi h^3) with h = h(theta, phi);
  ``volume`` is 1/(pi h_0^3) (det H, as adaptive-SPH codes normalise).
* ``gradient``: ``ratio`` differentiates w through r/h only (Eq. 9); ``full``
  differentiates the normalisation too.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from typing import Literal

from sphsym.errors import InputError

Jacobian = Literal["chain", "reciprocal"]
Normalisation = Literal["angular", "volume"]
Gradient = Literal["ratio", "full"]

JACOBIANS: tuple[str, ...] = ("chain", "reciprocal")
NORMALISATIONS: tuple[str, ...] = ("angular", "volume")
GRADIENTS: tuple[str, ...] = ("ratio", "full")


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
        for preset, conv in PRESETS.items():
            if conv == self:
                return preset
        return self.code

    @property
    def code(self) -> str:
        """The explicit spelling, e.g. ``chain-angular-ratio``."""
        return f"{self.jacobian}-{self.normalisation}-{self.gradient}"


PRESETS: dict[str, Convention] = {
    "paper": Convention("reciprocal", "angular", "ratio"),
    "consistent": Convention("chain", "angular", "full"),
}

ALL: tuple[Convention, ...] = tuple(
    Convention(j, n, g) for j, n, g in itertools.product(JACOBIANS, NORMALISATIONS, GRADIENTS)  # type: ignore[arg-type]
)


def accepted_names() -> list[str]:
    return list(PRESETS) + [c.code for c in ALL]


def parse(name: str | Convention) -> Convention:
    """A preset name (``paper``, ``consistent``) or ``JACOBIAN-NORMALISATION-GRADIENT``."""
    if isinstance(name, Convention):
        return name
    if name in PRESETS:
        return PRESETS[name]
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
