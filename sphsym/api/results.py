"""What :func:`sphsym.values` returns: one sequence of :class:`~sphsym.api.result.Result`, whichever path made it.

The certified batch (``digits=D``) holds its Results; the double-precision path holds
only its arrays (a million doubles in a few tens of milliseconds: building a Result per
double would cost a hundred times that) and makes the Result of an entry when that entry
is asked for.  Either way an entry carries its method, its bound and whether the bound is
rigorous: a double entry's bound is the path's own estimate (``rigorous=False``) and it
prints only the digits that estimate supports.  The array views ``.value`` and ``.error``
(floats) are what a plot or a numpy expression wants; ``.to_pandas()`` gives the same
columns on both paths.
"""

from __future__ import annotations

import html
import math
from collections.abc import Callable, Iterator, Sequence
from fractions import Fraction
from typing import TYPE_CHECKING, Any, overload

import numpy as np

from sphsym.api.result import JSON_KEYS, Result, html_number, html_table, result_of
from sphsym.errors import InputError
from sphsym.evaluation.estimate import Estimate
from sphsym.model import inputs

if TYPE_CHECKING:
    import pandas  # for the annotations only: no import at run time

#: The columns of :meth:`Results.to_pandas` (``sphsym value --json``'s keys, then the two floats).
COLUMNS = (*JSON_KEYS, "value_float", "error_float")
#: Entries shown by the Jupyter displays (``.to_pandas()`` has them all).
SHOWN = 20
#: Significant digits a double entry prints at most (:func:`supported_digits`: fewer where its bound says so).
DOUBLE_DIGITS = 17
PANDAS_MISSING = "pandas is not installed; pip install 'sphsym[notebook]'"


class Results(Sequence[Result]):
    """Values of one quantity at many omegas: a sequence of :class:`Result`, with array views.

    Attributes
    ----------
    value, error : numpy.ndarray of float
        The values and their bounds as doubles, in the shape of the omega given (the
        double path) or one per entry (the certified batch).  ``error`` is rigorous only
        where ``rigorous`` is True.
    omega : numpy.ndarray of float
        The omegas as doubles (each entry's ``omega`` string is its exact reading).
    condition : numpy.ndarray or None
        How much the final sum of ``path="direct"`` cancelled; None elsewhere.
    method : str
        What made the values (the distinct methods joined by "; " where entries differ).
    rigorous : bool
        True only when every entry's bound is rigorous (the certified batch).

    ``len``, indexing (an int gives a Result, a slice a Results) and iteration run over
    the entries in C order; ``numpy.asarray(results)`` is ``results.value``.
    """

    __slots__ = ("_arrays", "_items", "_labels", "_make", "condition", "method", "rigorous")
    __hash__ = None  # type: ignore[assignment]  # equality is by entries; mutable arrays inside

    def __init__(self, arrays: tuple[np.ndarray, np.ndarray, np.ndarray] | None, method: str, rigorous: bool, *,
                 condition: np.ndarray | None = None, items: Sequence[Result] | None = None,
                 make: Callable[[int], Result] | None = None, labels: tuple = ()) -> None:
        self._arrays, self.condition, self.method, self.rigorous = arrays, condition, method, rigorous
        self._items, self._make, self._labels = items, make, labels

    @classmethod
    def of(cls, items: Sequence[Result]) -> Results:
        """The certified batch: its Results (the float views are made on first read: a batch
        read entry by entry never parses its decimals back)."""
        items = list(items)
        methods = list(dict.fromkeys(r.method for r in items))
        return cls(None, "; ".join(methods), all(r.rigorous for r in items), items=items)

    def _views(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        if self._arrays is None:
            items = self._items or ()
            self._arrays = tuple(np.array([_float(getattr(r, k)) for r in items], dtype=float)  # type: ignore[assignment]
                                 for k in ("value", "error_bound", "omega"))
        return self._arrays  # type: ignore[return-value]

    @property
    def value(self) -> np.ndarray:
        """The values as doubles (the certified decimals rounded to the nearest double)."""
        return self._views()[0]

    @property
    def error(self) -> np.ndarray:
        """The bounds as doubles (a certified entry's ``error_bound``, a double entry's estimate)."""
        return self._views()[1]

    @property
    def omega(self) -> np.ndarray:
        """The omegas as doubles (each entry's ``omega`` is its exact reading)."""
        return self._views()[2]

    @classmethod
    def doubles(cls, est: Estimate, quantity: str, convention: str, gamma: Fraction, setting: Any) -> Results:
        """The double path's arrays (``est``: value, error, omega, condition); an entry's Result is
        made when it is read (:meth:`__getitem__`)."""
        flat_value, flat_error, flat_omega = (np.reshape(a, -1) for a in (est.mid, est.radius, est.omega))
        gamma_text = inputs.text(gamma)

        def make(i: int) -> Result:
            v, e, w = float(flat_value[i]), float(flat_error[i]), float(flat_omega[i])
            entry = Estimate(Fraction(v), Fraction(e), est.method, False, "relative" if v else "absolute")
            return result_of(quantity, inputs.text(Fraction(w)), gamma_text, convention, supported_digits(v, e),
                             entry, setting=setting)

        return cls((est.mid, est.radius, est.omega), est.method, False, condition=est.condition, make=make,
                   labels=(quantity, convention, gamma, setting))

    def __len__(self) -> int:
        return len(self._items) if self._items is not None else int(np.size(self.value))

    @overload
    def __getitem__(self, index: int) -> Result: ...

    @overload
    def __getitem__(self, index: slice) -> Results: ...

    def __getitem__(self, index: int | slice) -> Result | Results:
        if isinstance(index, slice):
            if self._items is not None:
                return Results.of(self._items[index])
            flat = [np.reshape(a, -1)[index] for a in (self.value, self.error, self.omega)]
            cond = None if self.condition is None else np.reshape(self.condition, -1)[index]
            est = Estimate(flat[0], flat[1], self.method, False, omega=flat[2], condition=cond)
            return Results.doubles(est, *self._labels)
        if isinstance(index, bool) or not isinstance(index, int | np.integer):
            raise InputError(f"a Results is indexed by an int or a slice, not {type(index).__name__}")
        n = len(self)
        i = int(index) + n if index < 0 else int(index)
        if not 0 <= i < n:
            raise IndexError(f"index {int(index)} is out of range for {n} values")
        return self._items[i] if self._items is not None else self._make(i)  # type: ignore[misc]

    def __iter__(self) -> Iterator[Result]:
        if self._items is not None:
            return iter(self._items)
        return (self._make(i) for i in range(len(self)))  # type: ignore[misc]

    def __eq__(self, other: object) -> bool:
        if isinstance(other, Results):
            return len(self) == len(other) and all(a == b for a, b in zip(self, other))
        if isinstance(other, list | tuple):
            return list(self) == list(other)
        return NotImplemented

    def __array__(self, dtype: Any = None, copy: bool | None = None) -> np.ndarray:
        return np.asarray(self.value, dtype=dtype)

    def as_dicts(self) -> list[dict]:
        """One flat record per entry: :data:`COLUMNS`."""
        return [_record(r) for r in self]

    def to_pandas(self) -> pandas.DataFrame:
        """The entries as a DataFrame, one row per omega, the columns :data:`COLUMNS` on both paths:
        the printed strings ``value`` and ``error_bound`` beside the numeric ``value_float`` and
        ``error_float``.  (For a million doubles the arrays ``.value``/``.error`` are the fast view:
        this makes a Result per entry.)

        Raises
        ------
        InputError
            When pandas is not installed (it is the optional extra ``sphsym[notebook]``).
        """
        try:
            import pandas as pd  # lazy and optional: 1.8 s (-X importtime); only to_pandas() needs it
        except ImportError:
            raise InputError(PANDAS_MISSING) from None
        return pd.DataFrame(self.as_dicts(), columns=list(COLUMNS))

    def _head(self) -> tuple[list[Result], int]:
        shown = [self[i] for i in range(min(len(self), SHOWN))]
        return shown, len(self) - len(shown)

    def __repr__(self) -> str:
        status = "rigorous" if self.rigorous else "estimate"
        name = self._labels[0] if self._labels else (self._items[0].quantity if self._items else "")
        return f"<Results {name}: {len(self)} values; {self.method}; {status}>"

    def _repr_pretty_(self, p: Any, cycle: bool) -> None:
        """IPython's text display: the summary line, then one line per shown entry."""
        if cycle:
            p.text("<Results ...>")
            return
        shown, more = self._head()
        lines = [repr(self)] + [f"  {r.quantity}(omega={r.omega}) = {r.value} +- {r.error_bound}" for r in shown]
        if more > 0:
            lines.append(f"  ... {more} more (.to_pandas(), .value)")
        p.text("\n".join(lines))

    def _repr_html_(self) -> str:
        """The first :data:`SHOWN` entries as an HTML table (every cell escaped), in the Result's columns."""
        shown, more = self._head()
        header = ["quantity", "omega", "gamma", "convention", "value", "error bound", "method", "status"]
        body = [[html.escape(r.quantity), html.escape(r.omega), html.escape(r.gamma), html.escape(r.convention),
                 f"<code>{html.escape(r.value)}</code>",
                 "exact" if r.bound == "exact" else "&plusmn; " + html_number(r.error_bound), html.escape(r.method),
                 r._status()] for r in shown]
        caption = (f"<p>{len(self)} values" + (f" ({more} more in <code>.to_pandas()</code>)" if more > 0 else "")
                   + "</p>")
        return caption + html_table(header, body, raw=True)


def supported_digits(value: float, error: float) -> int:
    """The significant digits of ``value`` whose last place, halved, still covers ``error``
    (at most :data:`DOUBLE_DIGITS`, at least 1): a double entry prints no digit its estimate
    does not support.  (:func:`~sphsym.evaluation.estimate.render` allows a radius up to
    half the value's leading unit scaled to the last place, which for a certified ball far
    below the last place never binds; a double's radius sits at the last place.)"""
    if value == 0 or not math.isfinite(value) or not math.isfinite(error):
        return DOUBLE_DIGITS
    if error <= 0:
        return DOUBLE_DIGITS
    lead = math.floor(math.log10(abs(value)))
    last = math.ceil(math.log10(2 * error))  # the last printed place: 10**last / 2 >= error
    if Fraction(10) ** last < 2 * Fraction(error):  # log10 rounded across a power of ten
        last += 1
    return max(1, min(DOUBLE_DIGITS, lead - last + 1))


def _float(text: str) -> float:
    """A printed decimal (or p/q) as the nearest double; NaN where there is none."""
    try:
        return float(Fraction(text))
    except (ValueError, ZeroDivisionError):
        return float("nan")


def _record(r: Result) -> dict:
    d = r.as_dict()
    return {**{k: d[k] for k in JSON_KEYS}, "value_float": _float(r.value), "error_float": _float(r.error_bound)}


__all__ = ["COLUMNS", "Results", "supported_digits"]
