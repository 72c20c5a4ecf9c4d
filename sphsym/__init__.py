"""sphsym: equation-by-equation verification of Selhammar's non-spherical SPH kernels.

>>> import sphsym
>>> r = sphsym.value("dvx", "2", digits=15)
>>> r.value, r.error_bound, r.method
('-2.21231127510516', '2.2E-15', 'closed form (atan), arb')
"""

from .conventions import PRESETS, Convention
from .quantities import QUANTITIES, value, values
from .result import Result

__version__ = "0.1.0"
__all__ = ["PRESETS", "QUANTITIES", "Convention", "Result", "__version__", "value", "values"]
