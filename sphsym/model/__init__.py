"""Stage 1, the model: symbols, exact inputs, conventions, kernel profiles and shapes. Imports nothing above it."""
