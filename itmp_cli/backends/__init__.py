"""Solver back ends, by name."""

from __future__ import annotations

import subprocess
import warnings
from collections.abc import Callable
from dataclasses import dataclass
from importlib import metadata

from ..errors import InputError
from ..model.core import Model
from .base import Backend, Result, Status


@dataclass(frozen=True)
class Registered:
    """How to make one solver's back end, and how to tell its version; both load its library."""

    make: Callable[[str], Backend]
    version: Callable[[], str]


def _pulp(name: str) -> Backend:
    from .milp import MilpBackend

    return MilpBackend(name)


def _z3(name: str) -> Backend:
    from .smt import SmtBackend

    return SmtBackend()


def _cpsat(name: str) -> Backend:
    from .cpsat import CpSatBackend

    return CpSatBackend()


def _pulp_version() -> str:
    import pulp

    return pulp.__version__


def _z3_version() -> str:
    import z3

    return z3.get_version_string()


def _ortools_version() -> str:
    import ortools

    return ortools.__version__


REGISTRY = {
    "cbc": Registered(_pulp, lambda: _cbc_version() or f"bundled with PuLP {_pulp_version()}"),
    "highs": Registered(_pulp, lambda: metadata.version("highspy")),
    "z3": Registered(_z3, _z3_version),
    "cpsat": Registered(_cpsat, _ortools_version),
}
"""The solvers always installed with itmp, by canonical name; any other solver PuLP finds on the
machine works too, by its PuLP class name, through the PuLP back end."""
SOLVERS = tuple(REGISTRY)
AUTO = "auto"
"""The default: no solver when exact geometry settles the mission, else the one ``choose`` names."""

_PULP_NAMES = {"pulp_cbc_cmd": "cbc", "highs": "highs"}
"""PuLP's names for the solvers of SOLVERS (matched case-insensitively)."""
ALIASES = {
    "glpk": "GLPK_CMD",
    "scip": "SCIP_CMD",
    "gurobi": "GUROBI",
    "cplex": "CPLEX_CMD",
    "xpress": "XPRESS",
    "mosek": "MOSEK",
    "copt": "COPT",
}
"""Short names for PuLP's solver classes."""


def _other_pulp_solvers() -> list[str]:
    """PuLP solvers usable here besides those of SOLVERS, by PuLP class name."""
    import pulp

    return sorted({s for s in pulp.listSolvers(onlyAvailable=True) if s.lower() not in _PULP_NAMES})


def solver_name(name: str) -> str:
    """The canonical name of a solver: ``auto``, one of SOLVERS, or an available PuLP solver's class name.

    The one check of a solver's name. Only a name outside SOLVERS asks PuLP (and so loads it);
    InputError lists what is available.
    """
    key = name.strip().lower()
    key = _PULP_NAMES.get(key, key)
    if key == AUTO or key in SOLVERS:
        return key
    others = _other_pulp_solvers()
    wanted = ALIASES.get(key, key).lower()
    for pulp_name in others:
        if pulp_name.lower() == wanted:
            return pulp_name
    raise InputError(f"unknown or unavailable solver '{name}'; available here: {', '.join([AUTO, *SOLVERS, *others])}")


def get_backend(name: str) -> Backend:
    """The back end for a solver name (see ``solver_name``); its library is loaded now."""
    key = solver_name(name)
    if key == AUTO:
        raise ValueError("'auto' names a rule, not a back end: use choose(model)")
    registered = REGISTRY.get(key)
    return (_pulp if registered is None else registered.make)(key)


EXPORTERS = {".lp": "cbc", ".mps": "cbc", ".smt2": "z3", ".pb": "cpsat", ".pbtxt": "cpsat"}
"""The back end that writes each export format when the solver is ``auto``."""


def exporter(solver: str, suffix: str) -> Backend:
    """The back end that writes ``--export-model`` for a solver: the solver's own, or for ``auto`` the
    one whose format the suffix names; InputError when the suffix fits neither."""
    suffix, key = suffix.lower(), solver_name(solver)
    if key == AUTO:
        if suffix not in EXPORTERS:
            raise InputError(f"--export-model needs a file name ending in {', '.join(EXPORTERS)}")
        return get_backend(EXPORTERS[suffix])
    backend = get_backend(key)
    if suffix not in backend.export_suffixes:
        raise InputError(f"--export-model with {backend.name} needs a {' or '.join(backend.export_suffixes)} file name")
    return backend


AUTO_CHOICES = ("cpsat", "z3", "highs")
"""The solvers ``choose`` picks from; the last takes every model (the planner's fallback)."""


def choose(model: Model) -> tuple[str, str]:
    """The rule of ``--solver auto`` for a model: (solver name, why), the same for the same model.

    CP-SAT where it solves the model exactly (every grid-exact model whose numbers fit its integer
    grid: go-to and pick-and-drop missions, difference constraints). Among the rest, Z3 where every
    coefficient is a short decimal (slanted polygon edges, relations over several coordinates): it
    solves in exact rationals, which stay small then. HiGHS where some coefficient is not (Euclidean
    cuts' cosines, the chance tangents' slopes), which would make Z3's rationals long and its search
    slow. docs/benchmarks.md has the measurements.
    """
    from .cpsat import decline_reason

    reason = decline_reason(model)
    if reason is None:
        return "cpsat", "an exact integer model"
    long = _long_coefficient(model)
    if long is None:
        return "z3", f"CP-SAT declines the model: {reason}; every coefficient is a short decimal, which Z3 solves exactly"
    return "highs", f"CP-SAT declines the model: {reason}; {long}, too long a number for Z3's exact rationals"


def _long_coefficient(model: Model) -> str | None:
    """The first coefficient of the model (rows, implications, objective) that is no decimal of at most
    six places, as a phrase; None when there is none."""
    from .cpsat import MAX_EXPONENT, _decimal

    rows = [c.expr for c in model.constraints] + [i.constraint.expr for i in model.implications] + [model.objective]
    for expr in rows:
        for v, c in expr.terms:
            if _decimal(c) is None:
                return f"the coefficient {c!r} of {v.name} has more than {MAX_EXPONENT} decimal places"
    return None


def available_solvers() -> list[tuple[str, str]]:
    """(name, version) of every solver usable on this machine, sorted by name."""
    found = [(name, registered.version()) for name, registered in REGISTRY.items()]
    found += [(other, f"through PuLP {_pulp_version()}") for other in _other_pulp_solvers()]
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


__all__ = [
    "AUTO",
    "ALIASES",
    "Backend",
    "REGISTRY",
    "Result",
    "SOLVERS",
    "Status",
    "available_solvers",
    "choose",
    "exporter",
    "get_backend",
    "solver_name",
]
