"""Stage 2, derivation: integrands, closed forms, the Cartesian route, noise and two-body terms, the disk cache."""
