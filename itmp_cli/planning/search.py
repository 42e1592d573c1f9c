"""The horizon search: the fixed horizon, or the smallest feasible one raised while the optimum improves."""

from __future__ import annotations

from dataclasses import dataclass

from ..backends import Result, Status
from ..errors import SolverError
from ..plan import Objective
from .attempt import Attempt, HorizonSolver, tolerance
from .prior import no_plan


@dataclass
class Outcome:
    best: Attempt
    cut_short: int | None = None
    """The horizon at which the time limit stopped the search for a better plan, if it did."""


def search(horizons: HorizonSolver, fixed: int | None, max_horizon: int) -> Outcome:
    """The plan of the fixed horizon, or of the best horizon up to ``max_horizon``."""
    if fixed is not None:
        found = horizons.attempt(fixed)
        _raise_for(horizons, found.result, fixed, fixed=True)
        return Outcome(found)
    first = horizons.prior.first
    best: Attempt | None = None
    cut_short = None
    lowest = 1
    if first is not None and len(first) - 1 <= max_horizon:
        # A plan exists at the first plan's horizon, and padding with Stay steps never makes a
        # length or a waypoint count worse: start there (for Manhattan it is globally optimal).
        lowest = len(first) - 1
    for horizon in range(lowest, max_horizon + 1):
        current = horizons.attempt(horizon, None if best is None else best.scores[0])
        status = current.result.status
        if status is Status.CUTOFF:
            break
        if status is Status.INFEASIBLE:
            continue
        if not status.has_plan:  # a limit was reached
            if best is not None:
                cut_short = horizon
                break
            _raise_for(horizons, current.result, horizon, fixed=False)
        if best is not None and not improves(current.scores, best.scores):
            if status is not Status.OPTIMAL and horizons.solving.deadline is not None:  # a limit left this horizon unproven
                cut_short = horizon
            break
        best = current
        if horizons.kinds == (Objective.FEASIBLE,) or horizons.meets_bound(current.result):
            break
    if best is None:
        _raise_for(horizons, Result(Status.INFEASIBLE), max_horizon, fixed=False)
    return Outcome(best, cut_short)


def improves(new: tuple[float, ...], old: tuple[float, ...]) -> bool:
    """Lexicographically better by more than the tolerance."""
    for a, b in zip(new, old):
        if a < b - tolerance(b):
            return True
        if a > b + tolerance(b):
            return False
    return False


def _raise_for(horizons: HorizonSolver, result: Result, horizon: int, fixed: bool) -> None:
    if result.status.has_plan:
        return
    if result.status in (Status.INFEASIBLE, Status.CUTOFF):
        scope = f"horizon {horizon}" if fixed else f"any horizon up to {horizon}"
        raise no_plan(horizons.mission, horizons.world, f"no plan satisfies the mission within {scope} (steps keep to the side rule of docs/encoding.md)")
    raise SolverError(f"{horizons.solving.backend.name} reached the time limit at horizon {horizon} without finding a plan")
