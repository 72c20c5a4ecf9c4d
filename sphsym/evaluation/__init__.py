"""Stage 3, evaluation: translation tables to numeric backends, the estimate type, the methods that produce it."""
