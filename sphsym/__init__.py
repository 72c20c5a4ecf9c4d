"""sphsym: equation-by-equation verification of Selhammar's non-spherical SPH kernels.

>>> import sphsym
>>> r = sphsym.value("dvx", "2", digits=15)
>>> r.value, r.error_bound, r.method
('-2.21231127510516', '2.2E-15', 'closed form (atan), arb')
"""

from sphsym.api.quantities import QUANTITIES
from sphsym.api.result import Result
from sphsym.api.values import value, values
from sphsym.model.conventions import PRESETS, Convention
from sphsym.version import __version__

__all__ = ["PRESETS", "QUANTITIES", "Convention", "Result", "__version__", "value", "values"]
