"""Benchmarks: measurements of time against accuracy, not tests.  Run by ``sphsym bench``."""
