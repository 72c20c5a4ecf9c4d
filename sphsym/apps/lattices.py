"""Particle distributions: computed in the API stage (:mod:`sphsym.api.lattices`), re-exported here."""

from sphsym.api.lattices import *  # noqa: F403
from sphsym.api.lattices import __all__  # noqa: F401
