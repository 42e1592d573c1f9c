"""Solver back ends, by name."""

from __future__ import annotations

from ..errors import InputError
from .base import Backend, Result, Status

SOLVERS = ("cbc", "highs")


def get_backend(name: str) -> Backend:
    """The back end for a solver name of SOLVERS."""
    from .milp import MilpBackend

    if name in ("cbc", "highs"):
        return MilpBackend(name)
    raise InputError(f"unknown solver '{name}'; choose one of: {', '.join(SOLVERS)}")


__all__ = ["Backend", "Result", "Status", "SOLVERS", "get_backend"]
