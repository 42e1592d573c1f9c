"""The horizon search: the fixed horizon, or the smallest feasible one raised while the optimum improves."""

from __future__ import annotations

from dataclasses import dataclass

from ..backends import Result, Status
from ..errors import SolverError
from ..plan import Objective
from ..spec.format import format_number
from .attempt import Attempt, HorizonSolver, tolerance
from .prior import no_plan


@dataclass
class Outcome:
    best: Attempt
    cut_short: int | None = None
    """The horizon at which the time limit stopped the search for a better plan, if it did."""
    ran_out: bool = False
    """The search reached the largest horizon allowed while its plans were still improving."""


def search(horizons: HorizonSolver, fixed: int | None, max_horizon: int) -> Outcome:
    """The plan of the fixed horizon, or of the best horizon up to ``max_horizon``."""
    if fixed is not None:
        found = horizons.attempt(fixed)
        _report(horizons, found, None)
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
    ran_out = False
    for horizon in range(lowest, max_horizon + 1):
        if best is not None and horizons.solving.out_of_time():
            cut_short = horizon  # no time left to ask this horizon for a better plan
            break
        current = horizons.attempt(horizon, None if best is None else best.scores[0])
        status = current.result.status
        _report(horizons, current, best)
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
        if horizons.kinds == (Objective.FEASIBLE,):
            break
        if horizons.meets_bound(current.result):
            horizons.solving.progress(
                f"the plan meets the lower bound {format_number(horizons.prior.bound)}: no horizon does better"
            )
            break
    else:
        ran_out = best is not None and best.encoding.K == max_horizon
    if best is None:
        _raise_for(horizons, Result(Status.INFEASIBLE), max_horizon, fixed=False)
    return Outcome(best, cut_short, ran_out)


def _report(horizons: HorizonSolver, current: Attempt, best: Attempt | None) -> None:
    """One progress line per horizon: its answer, the best value so far, the bound, the time so far."""
    result, parts = current.result, [f"horizon {current.encoding.K}: {current.result.status.value}"]
    if result.status.has_plan:
        parts.append(f"value {format_number(current.scores[0])}")
        if current.settled:
            parts.append("by exact geometry, no solver")
    if best is not None:
        parts.append(f"best so far {format_number(best.scores[0])}")
    if horizons.prior.bound is not None:
        parts.append(f"bound {format_number(horizons.prior.bound)}")
    parts.append(f"{horizons.solving.elapsed():.2f} s")
    horizons.solving.progress(", ".join(parts))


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
        raise no_plan(
            horizons.mission,
            horizons.world,
            f"no plan satisfies the mission within {scope} (steps keep to the side rule of docs/encoding.md)",
        )
    raise SolverError(f"{horizons.solving.solver} reached the time limit at horizon {horizon} without finding a plan")
