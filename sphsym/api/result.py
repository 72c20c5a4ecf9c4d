"""What a user gets back: the estimate rendered to a decimal with a bound on that decimal.

Only digits the bound certifies are printed: the value is rounded to the requested
number of significant digits from an exact midpoint whose radius is far smaller, and
``error_bound`` bounds |printed value - true value| (radius plus the rounding),
rounded up.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields

from sphsym.evaluation.estimate import Estimate

#: The keys of ``sphsym value --json``, in order.
JSON_KEYS = ("quantity", "omega", "gamma", "convention", "digits", "value", "error_bound", "method", "bound",
             "rigorous")


@dataclass(frozen=True)
class Result:
    """One value as printed.

    Attributes
    ----------
    value : str
        Decimal string, ``digits`` significant digits (``bound == "relative"``), or
        ``digits`` decimal places (``bound == "absolute"``, used at a zero), or the
        exact value (``bound == "exact"``).
    error_bound : str
        Upper bound on |value - true value|, two digits, rounded up.  For a method
        that is not rigorous (``rigorous`` False) it is that method's own estimate.
    method : str
        What produced the estimate.
    estimate : Estimate
        The unrounded estimate behind the printed value (exact midpoint and radius).
    """

    quantity: str
    omega: str
    gamma: str
    convention: str
    digits: int
    value: str
    error_bound: str
    method: str
    bound: str = "relative"
    rigorous: bool = True
    estimate: Estimate | None = field(default=None, repr=False, compare=False)

    def as_dict(self) -> dict:
        return {f.name: getattr(self, f.name) for f in fields(self) if f.name != "estimate"}

    def __float__(self) -> float:
        return float(self.value)


def result_of(quantity: str, omega: str, gamma: str, convention: str, digits: int, est: Estimate) -> Result:
    """``est`` rendered to ``digits`` digits as the Result a user gets (the one place a Result is made)."""
    from sphsym.evaluation.estimate import render

    text, bound, status = render(est, digits)
    return Result(quantity=quantity, omega=omega, gamma=gamma, convention=convention, digits=digits, value=text,
                  error_bound=bound, method=est.method, bound=status, rigorous=est.rigorous, estimate=est)


__all__ = ["JSON_KEYS", "Result", "result_of"]
