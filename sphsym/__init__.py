"""sphsym: equation-by-equation verification of Selhammar's non-spherical SPH kernels.

A spherical kernel (omega = 1) satisfies the momentum equation under every
convention, dv/dt = -(gamma - 1) C = -2/3 for gamma = 5/3 (Eq. 5):

>>> import sphsym
>>> r = sphsym.value("dvx", "1", digits=15)
>>> r.value, r.rigorous
('-0.666666666666667', True)
"""

from importlib import import_module as _import_module

from sphsym.version import __version__

#: The package face, imported on first use (PEP 562): ``import sphsym`` alone costs no SymPy,
#: so the command line starts fast; ``sphsym.value`` etc. import what they need.
_FACE = {
    "limits": "sphsym.api.analysis", "roots": "sphsym.api.analysis", "QUANTITIES": "sphsym.api.quantities",
    "Result": "sphsym.api.result", "Results": "sphsym.api.results", "value": "sphsym.api.values", "values": "sphsym.api.values",
    "InputError": "sphsym.errors", "NotCertified": "sphsym.errors", "SphsymError": "sphsym.errors",
    "Unsupported": "sphsym.errors", "Estimate": "sphsym.evaluation.estimate", "METHODS": "sphsym.evaluation.methods",
    "CONVENTIONS": "sphsym.model.conventions", "Convention": "sphsym.model.conventions",
    "Setting": "sphsym.model.setting", "make_setting": "sphsym.model.setting", "PROFILES": "sphsym.model.profile",
    "SHAPES": "sphsym.model.shape", "run_scene": "sphsym.apps.notebook", "SceneResult": "sphsym.apps.notebook",
    "kernel_gradient": "sphsym.api.particles", "check_kernel": "sphsym.api.verdict",
    "KernelVerdict": "sphsym.api.verdict", "UserKernel": "sphsym.api.user_kernel",
    "clear_caches": "sphsym.caches", "cache_entries": "sphsym.caches", "export_kernel": "sphsym.api.export",
}


def __getattr__(name: str) -> object:
    if name in _FACE:
        return getattr(_import_module(_FACE[name]), name)
    raise AttributeError(f"module 'sphsym' has no attribute {name!r}")


def __dir__() -> list[str]:
    """The public face only: the names of ``__all__`` (and the module's dunders), no helpers."""
    return sorted({*__all__, *(n for n in globals() if n.startswith("__") and n.endswith("__"))})


__all__ = ["CONVENTIONS", "METHODS", "PROFILES", "QUANTITIES", "SHAPES", "Convention", "Estimate", "InputError",
           "KernelVerdict", "NotCertified", "Result", "Results", "SceneResult", "Setting", "SphsymError", "Unsupported",
           "UserKernel", "__version__", "cache_entries", "check_kernel", "clear_caches", "export_kernel",
           "kernel_gradient", "limits", "make_setting", "roots", "run_scene", "value", "values"]
