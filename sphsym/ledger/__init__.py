"""Stage 5, the ledger: runs the checks that ``derivations/`` declares and compares them with the record."""
