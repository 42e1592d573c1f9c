"""What a user asks the planner for: objectives, horizon, solver, limits (the options of ``itmp plan``)."""

from __future__ import annotations

from dataclasses import dataclass

from ..errors import InputError
from ..plan import FORMULATIONS, Objective

DEFAULT_MAX_HORIZON = 30


def parse_objectives(text: str) -> tuple[Objective, ...]:
    """``waypoints,manhattan`` → (WAYPOINTS, MANHATTAN); ``waypoints`` (or ``makespan``, ``success``) alone
    means fewest (soonest done, likeliest to succeed), then shortest."""
    parts = tuple(part.strip() for part in text.split(",") if part.strip())
    if not parts or any(p not in tuple(Objective) for p in parts):
        raise InputError(f"unknown objective '{text}'; choose from {', '.join(Objective)}, or a comma-separated sequence")
    kinds = tuple(Objective(p) for p in parts)
    if len(set(kinds)) != len(kinds):
        raise InputError(f"objective '{text}' names a criterion twice")
    if Objective.FEASIBLE in kinds and len(kinds) > 1:
        raise InputError("'feasible' cannot be combined with other objectives")
    if Objective.EUCLIDEAN in kinds[:-1]:
        raise InputError("'euclidean' can only be the last objective of a sequence")
    if kinds in (
        (Objective.WAYPOINTS,),
        (Objective.MAKESPAN,),
        (Objective.SUCCESS,),
    ):  # a count has many optima: the shortest of them
        return (kinds[0], Objective.MANHATTAN)
    return kinds


@dataclass(frozen=True)
class Request:
    objective: str = Objective.MANHATTAN
    horizon: int | None = None
    max_horizon: int | None = None
    """Largest K the search tries; by default DEFAULT_MAX_HORIZON, or the first plan's horizon if larger."""
    solver: str = "auto"
    """A solver name, or ``auto`` (backends.choose)."""
    time_limit: float | None = None
    formulation: str = "tight"
    gap: float = 0.001
    """Relative gap at which the Euclidean refinement stops."""
    always_solve: bool = False
    """Call the solver even when the exact-geometry plan already meets the lower bound."""
    min_success: float | None = None
    """The chance constraint: P(success) at least this, on any objective."""

    def wants_chance(self) -> bool:
        """Whether the model needs the chance-of-success rows (an objective or a constraint on it)."""
        return self.min_success is not None or Objective.SUCCESS in parse_objectives(self.objective)

    def objectives(self) -> tuple[Objective, ...]:
        """The objective sequence, after checking every option; InputError names the bad one."""
        kinds = parse_objectives(self.objective)
        if not 0 < self.gap < 1:
            raise InputError("--gap must lie strictly between 0 and 1")
        if self.horizon is not None and self.horizon < 1:
            raise InputError("--horizon must be at least 1")
        if self.formulation not in FORMULATIONS:
            raise InputError(f"unknown formulation '{self.formulation}'; choose one of: {', '.join(FORMULATIONS)}")
        if self.min_success is not None and not 0 < self.min_success <= 1:
            raise InputError(f"--min-success is a probability in (0, 1], got {self.min_success:g}")
        if self.max_horizon is not None and self.max_horizon < 1:
            raise InputError("--max-horizon must be at least 1")
        return kinds
