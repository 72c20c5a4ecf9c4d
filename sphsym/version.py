"""The package version, kept apart so that low modules (the cache key) need not import the package face."""

__version__ = "0.1.0"
