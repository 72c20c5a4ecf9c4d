"""Stage 4, the public API: the quantity registry, value/values, results, roots and limits, the check record.

The applications (stage ``apps``) import the stages below through this face only: the names below
are the lower stages' objects the apps need, imported on first use (PEP 562) so that importing
``sphsym.api.result`` for the command line's fast start pulls in nothing else.
"""

from importlib import import_module as _import_module

#: Name -> the module that defines it (the derivation and evaluation stages' objects the apps use).
_LOWER = {
    "METHODS": "sphsym.evaluation.methods", "PRODUCT_GRIDS": "sphsym.evaluation.quadrature",
    "Estimate": "sphsym.evaluation.estimate", "render": "sphsym.evaluation.estimate",
    "round_significant": "sphsym.evaluation.estimate", "round_up": "sphsym.evaluation.estimate",
    "rounds_uniquely": "sphsym.evaluation.estimate", "prove_positive": "sphsym.evaluation.positivity",
    "single_valued_problem": "sphsym.evaluation.positivity",
    "coefficient": "sphsym.symbolic.twobody", "cartesian_check": "sphsym.symbolic.twobody",
    "cache": "sphsym.symbolic.cache",
}


def __getattr__(name: str) -> object:
    if name in _LOWER:
        module = _import_module(_LOWER[name])
        return module if module.__name__.endswith("." + name) else getattr(module, name)
    raise AttributeError(f"module 'sphsym.api' has no attribute {name!r}")


__all__ = sorted(_LOWER)
