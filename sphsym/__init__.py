"""sphsym: equation-by-equation verification of Selhammar's non-spherical SPH kernels.

A spherical kernel (omega = 1) satisfies the momentum equation under every
convention, dv/dt = -(gamma - 1) C = -2/3 for gamma = 5/3 (Eq. 5):

>>> import sphsym
>>> r = sphsym.value("dvx", "1", digits=15)
>>> r.value, r.rigorous
('-0.666666666666667', True)
"""

from sphsym.api.analysis import limits, roots
from sphsym.api.quantities import QUANTITIES
from sphsym.api.result import Result
from sphsym.api.values import value, values
from sphsym.errors import InputError, NotCertified, SphsymError, Unsupported
from sphsym.evaluation.estimate import Estimate
from sphsym.evaluation.methods import METHODS
from sphsym.model.conventions import PRESETS, Convention
from sphsym.version import __version__

__all__ = ["METHODS", "PRESETS", "QUANTITIES", "Convention", "Estimate", "InputError", "NotCertified", "Result",
           "SphsymError", "Unsupported", "__version__", "limits", "roots", "value", "values"]
