"""The command line (``itmp``): ``app.py`` holds the commands, ``mission.py`` reads their inputs,
``runs.py`` the batch and bench commands, ``terminal.py`` what every command shares (messages on
stderr, errors to exit codes, option checks, writing the result).

Each command imports what it needs when it runs: ``itmp --version`` and ``itmp check`` should not pay
for the solvers, the geometry or the planner.
"""

from .app import app, main

__all__ = ["app", "main"]
