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


__all__ = ["JSON_KEYS", "Result"]
