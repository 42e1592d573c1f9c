"""What every back end returns: an explicit status that tells a proven optimum from a mere plan."""

from __future__ import annotations

import enum
import time
from dataclasses import dataclass, field
from typing import Protocol

from ..model.core import Model, Var


class Status(enum.Enum):
    OPTIMAL = "optimal"
    """A plan, proven optimal for the model."""
    FEASIBLE = "feasible"
    """A plan whose optimality was not proven (a limit was reached, or none was asked for)."""
    INFEASIBLE = "infeasible"
    """Proven: no plan exists for the model."""
    CUTOFF = "cutoff"
    """Proven: no plan better than the cutoff the caller asked to beat (a better plan, not any plan)."""
    UNKNOWN = "unknown"
    """A limit was reached before any plan was found, or the solver could not decide."""
    ERROR = "error"

    @property
    def has_plan(self) -> bool:
        return self in (Status.OPTIMAL, Status.FEASIBLE)


@dataclass
class Result:
    status: Status
    values: dict[Var, float] = field(default_factory=dict)
    objective: float | None = None
    solve_ms: float = 0.0
    message: str = ""


def elapsed_ms(started: float) -> float:
    """Milliseconds since ``started``, a ``time.perf_counter()`` reading."""
    return (time.perf_counter() - started) * 1000.0


class Backend(Protocol):
    """One lowering of the planning model to one kind of solver.

    Each back end is split the same way: ``lower`` (the model in the solver's terms), ``run`` (the
    solver, under the time limit) and ``read_back`` (the answer as a ``Result`` over model variables).
    """

    name: str
    export_suffixes: tuple[str, ...]
    """File name endings ``export`` writes, e.g. ``(".lp", ".mps")``."""

    def decline_reason(self, model: Model) -> str | None:
        """Why this back end cannot solve ``model`` exactly, or None when it can."""
        ...

    def solve(self, model: Model, *, time_limit: float | None, optimise: bool) -> Result:
        """Solve ``model``; with ``optimise`` false, any plan will do."""
        ...

    def export(self, model: Model, path: str) -> None:
        """Write the lowered model in a format chosen by the file's suffix."""
        ...
