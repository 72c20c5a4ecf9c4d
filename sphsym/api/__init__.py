"""Stage 4, the public API: the quantity registry, value/values, results, roots and limits, the check record."""
