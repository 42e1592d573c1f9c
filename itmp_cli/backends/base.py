"""The back-end interface (lower, run, read back) and what every back end returns: an explicit status
that tells a proven optimum from a mere plan."""

from __future__ import annotations

import enum
import time
from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from typing import Generic, TypeVar

from ..model.core import Model, Var

Lowered = TypeVar("Lowered")
"""What ``lower`` makes of a model for one back end."""
Answer = TypeVar("Answer")
"""What ``run`` gets from the solver, for ``read_back``."""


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


class Backend(ABC, Generic[Lowered, Answer]):
    """One lowering of the planning model to one kind of solver, in three stages every back end has:
    ``lower`` (the model in the solver's terms), ``run`` (the solver, under the time limit) and
    ``read_back`` (the answer as a ``Result`` over model variables). ``solve`` chains them, times the
    solver (the lowering is not counted) and turns the solver's own failures into ``Status.ERROR``.
    """

    name: str
    export_suffixes: tuple[str, ...]
    """File name endings ``export`` writes, e.g. ``(".lp", ".mps")``."""
    failures: tuple[type[Exception], ...] = ()
    """The exceptions by which a stage says the solver failed on the model (an ERROR, not a crash)."""

    def decline_reason(self, model: Model, *, optimise: bool = True) -> str | None:
        """Why this back end cannot solve ``model`` exactly, or None when it can."""
        return None

    @abstractmethod
    def lower(self, model: Model, optimise: bool) -> Lowered:
        """The model in the solver's terms; with ``optimise`` false, any plan will do."""

    @abstractmethod
    def run(self, lowered: Lowered, time_limit: float | None) -> Answer:
        """The solver on the lowered model, stopped after ``time_limit`` seconds (None: no limit)."""

    @abstractmethod
    def read_back(self, lowered: Lowered, answer: Answer) -> Result:
        """The solver's answer as a status and values of the model's variables."""

    @abstractmethod
    def export(self, model: Model, path: str) -> None:
        """Write the lowered model in a format chosen by the file's suffix."""

    def solve(self, model: Model, *, time_limit: float | None, optimise: bool) -> Result:
        """Lower, run and read back ``model``; ``solve_ms`` is the solver's time (reading back included)."""
        started = time.perf_counter()
        try:
            lowered = self.lower(model, optimise)
            started = time.perf_counter()
            result = self.read_back(lowered, self.run(lowered, time_limit))
        except self.failures as e:
            return Result(Status.ERROR, solve_ms=elapsed_ms(started), message=str(e))
        result.solve_ms = elapsed_ms(started)
        return result
