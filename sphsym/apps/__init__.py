"""Stage 6, applications: the command line, reference tables, the benchmark runner and check rendering."""
