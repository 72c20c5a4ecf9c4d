"""The commands of ``sphsym``, one module per group: each ``*_command(args)`` reads its parsed
options, calls the api and writes. :mod:`sphsym.apps.cli` holds the parser and the table that
names, for each command, the module and function here (imported only when that command runs)."""
