"""What a request will cost, estimated before it runs, and the budget that holds it.

Every command that can run for longer than a few minutes estimates its CPU time first and
refuses beyond ``--budget SECONDS`` (default :data:`DEFAULT_BUDGET`), saying the estimate
and how to raise the budget: a 10,000-point scene or ``roots --digits 5000`` is refused in
a second instead of running for hours.  The models are fits to measurements on the
reference machine (one core of the CI runner; ``sphsym bench`` measures the same methods)
and are estimates, labelled so: a faster machine finishes sooner, a loaded one later.

Measured (CPU seconds, one core, warm cache): dvx by quad-arb 0.04 s at 50 digits, 4.8 s
at 1000, 29.6 s at 2000 (about d^2.6); by the closed form under 0.01 s up to 2000 digits;
the certified roots of one quantity 1.5 s at 100 digits, 15.6 s at 500, 36.8 s at 1000
(about d^1.4).
"""

from __future__ import annotations

import math

from sphsym.errors import InputError
from sphsym.model import inputs

#: Seconds a command may take unless ``--budget`` says otherwise.
DEFAULT_BUDGET = 600.0
#: The most a budget can be (a week): a larger one is a typing error.
MAX_BUDGET = 7 * 24 * 3600.0

#: Methods that integrate numerically (their cost grows fastest with the digits).
QUADRATURE_METHODS = ("quad-arb", "quad-mpmath", "quad-mpmath-gl")


def budget_value(text: str | float | None) -> float:
    """``--budget`` as seconds: a plain positive decimal up to :data:`MAX_BUDGET`, read exactly
    (:func:`sphsym.model.inputs.exact`): ``float()`` alone would take ``1_0`` as 10, ``inf``
    and ``nan``, which a user did not mean as a number of seconds."""
    if text is None:
        return DEFAULT_BUDGET
    accepted = f"accepted: a plain decimal number of seconds, 0 < SECONDS <= {MAX_BUDGET:.0f} (e.g. --budget 600)"
    try:
        seconds = inputs.exact(text, "--budget")
    except InputError:
        raise InputError(f"--budget {inputs.short_input(text, 40)} is not a number of seconds; {accepted}") from None
    if not 0 < seconds <= MAX_BUDGET:
        raise InputError(f"--budget {inputs.short_input(text, 40)} is out of range; {accepted}")
    return float(seconds)


def value_seconds(digits: int, method: str | None = "auto", *, family: bool = True) -> float:
    """One certified value: a closed form is cheap at any digits, a quadrature is not."""
    d = digits / 1000
    if method in QUADRATURE_METHODS or not family:
        return 0.05 + 4.8 * d**2.6
    return 0.01 + 0.005 * d**2


def roots_seconds(digits: int, quantities: int = 2) -> float:
    """The certified sign changes of ``quantities`` quantities under one convention."""
    return quantities * (0.5 + 37.0 * (digits / 1000) ** 1.4)


def table_seconds(values: int, digits: int, *, family: bool = True, quadrature: int = 0) -> float:
    """A table of ``values`` certified cells, ``quadrature`` of them integrated numerically
    whatever the shape (E_z is an acb.integral of I_z^2)."""
    return (2.0 + (values - quadrature) * value_seconds(digits, "auto", family=family)
            + quadrature * value_seconds(digits, "quad-arb"))


def lattice_seconds(*, sums: list[float], realisations: int, sigmas: int, noise_reach: float,
                    glass: bool) -> float:
    """The particle study: ``sums`` are the support radii (in spacings) of the convergence sums,
    one per lattice x convention x h0/dx; the noise study sums ``realisations`` perturbed
    lattices per sigma.  Measured: about 1.5 microseconds per point of the covering cube, 0.05 s
    per realisation at h0/dx = 2, 15 s of fixed cost (imports, continuum values, figures)."""
    def cube(reach: float) -> float:
        return (2 * reach + 4) ** 3

    convergence = sum(0.02 + 1.5e-6 * cube(r) for r in sums)
    noise = sigmas * realisations * 0.05 * max(1.0, cube(noise_reach) / 8000)
    return 15.0 + (5.0 if glass else 0.0) + convergence + noise


def within(seconds: float, budget: float, what: str, fewer: str) -> None:
    """Refuse work estimated beyond ``budget``, with the estimate and the two ways on."""
    if seconds > budget:
        ask = 60 * math.ceil(seconds * 1.5 / 60)
        raise InputError(f"{what} is estimated at about {_duration(seconds)} (an estimate), beyond --budget "
                         f"{budget:g} s; give --budget {ask} to run it, or {fewer}")


def _duration(seconds: float) -> str:
    if seconds < 120:
        return f"{seconds:.0f} s"
    if seconds < 7200:
        return f"{seconds / 60:.0f} min"
    return f"{seconds / 3600:.1f} h"


__all__ = ["DEFAULT_BUDGET", "budget_value", "lattice_seconds", "roots_seconds", "table_seconds", "value_seconds", "within"]
