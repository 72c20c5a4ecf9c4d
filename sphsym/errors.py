"""One family of errors, so the command line can turn every one into one line.

``SphsymError`` is the base.  Its subclasses say what went wrong in the user's terms:

* :class:`InputError` -- bad input (a number, a name, an option); the message names
  what is wrong and what is accepted.  Exit status 2.
* :class:`Unsupported` -- well-formed input that a quantity or method does not
  support (an option that does not apply, a convention without a closed form).
  Exit status 2.
* :class:`NotCertified` -- a rigorous method could not reach the requested accuracy
  within its precision cap.  Exit status 3, so scripts can tell it from bad input.
"""

from __future__ import annotations


class SphsymError(Exception):
    """Base of every error sphsym raises on purpose."""

    exit_status = 2


class InputError(SphsymError, ValueError):
    """Bad user input; the message names what is wrong and what is accepted."""


class Unsupported(SphsymError, ValueError):
    """Valid input that the requested quantity, method or convention does not support."""


class NotCertified(SphsymError, ArithmeticError):
    """A rigorous method could not reach the requested accuracy within its cap."""

    exit_status = 3




class BudgetExceeded(BaseException):
    """The command ran past its ``--budget`` (:mod:`sphsym.deadline`): exit status 4.

    A BaseException, like KeyboardInterrupt, so that no ``except Exception`` on the way
    (a check that treats any failure as a disagreement) mistakes it for a result."""

    exit_status = 4


__all__ = ["BudgetExceeded", "InputError", "NotCertified", "SphsymError", "Unsupported"]
