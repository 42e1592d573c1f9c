"""Solver back ends, by name."""

from __future__ import annotations

import subprocess
import warnings
from importlib import metadata
from typing import TYPE_CHECKING

from ..errors import InputError
from .base import Backend, Result, Status

if TYPE_CHECKING:
    from .milp import MilpBackend
    from .smt import SmtBackend

SOLVERS = ("cbc", "highs", "z3")
"""Always installed with itmp; any other solver PuLP finds on the machine works too, by its PuLP name."""

_PULP_NAMES = {"pulp_cbc_cmd": "cbc", "highs": "highs"}
"""PuLP's names for the solvers of SOLVERS (matched case-insensitively)."""
ALIASES = {"glpk": "GLPK_CMD", "scip": "SCIP_CMD", "gurobi": "GUROBI", "cplex": "CPLEX_CMD", "xpress": "XPRESS", "mosek": "MOSEK", "copt": "COPT"}
"""Short names for PuLP's solver classes."""


def _other_pulp_solvers() -> list[str]:
    """PuLP solvers usable here besides those of SOLVERS, by PuLP class name."""
    import pulp

    return sorted({s for s in pulp.listSolvers(onlyAvailable=True) if s.lower() not in _PULP_NAMES})


def get_backend(name: str) -> MilpBackend | SmtBackend:
    """The back end for a solver name: one of SOLVERS, an alias, or an available PuLP solver (any case)."""
    from .milp import MilpBackend

    key = name.strip().lower()
    key = _PULP_NAMES.get(key, key)
    if key == "z3":
        from .smt import SmtBackend

        return SmtBackend()
    if key in SOLVERS:
        return MilpBackend(key)
    others = _other_pulp_solvers()
    wanted = ALIASES.get(key, key).lower()
    for pulp_name in others:
        if pulp_name.lower() == wanted:
            return MilpBackend(pulp_name)
    raise InputError(f"unknown or unavailable solver '{name}'; available here: {', '.join([*SOLVERS, *others])}")


def available_solvers() -> list[tuple[str, str]]:
    """(name, version) of every solver usable on this machine, sorted by name."""
    import pulp
    import z3

    found = [
        ("cbc", _cbc_version() or f"bundled with PuLP {pulp.__version__}"),
        ("highs", metadata.version("highspy")),
        ("z3", z3.get_version_string()),
    ]
    found += [(other, f"through PuLP {pulp.__version__}") for other in _other_pulp_solvers()]
    return sorted(found, key=lambda entry: entry[0].lower())


def _cbc_version() -> str | None:
    """The version line of PuLP's bundled CBC banner; None if the binary cannot say."""
    import pulp

    with warnings.catch_warnings():  # PuLP 3 marks its bundled CBC deprecated; it is still what "cbc" runs
        warnings.simplefilter("ignore")
        path = pulp.PULP_CBC_CMD().path
    try:
        banner = subprocess.run([path, "-quit"], capture_output=True, text=True, stdin=subprocess.DEVNULL, timeout=10).stdout
    except (OSError, subprocess.SubprocessError):
        return None
    for line in banner.splitlines():
        if line.strip().lower().startswith("version:"):
            return line.split(":", 1)[1].strip()
    return None


__all__ = ["Backend", "Result", "Status", "SOLVERS", "ALIASES", "available_solvers", "get_backend"]
