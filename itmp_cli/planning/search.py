"""The horizon search: the fixed horizon, or the smallest feasible one raised while the optimum improves."""

from __future__ import annotations

from dataclasses import dataclass

from ..backends import Result, Status
from ..errors import SolverError
from ..model.cargo import load_reach
from ..plan import Objective, manhattan_length
from ..spec import ast
from ..spec.format import format_number
from ..spec.reach import patience, temporal_reach
from .attempt import Attempt, HorizonSolver, steps, tolerance
from .lazy import shown
from .prior import no_plan


@dataclass
class Outcome:
    best: Attempt
    cut_short: int | None = None
    """The horizon at which the time limit or a stop request ended the search for a better plan, if one did."""
    ran_out: bool = False
    """The search reached the largest horizon allowed while its plans may still have improved."""
    global_: bool = False
    """Every horizon from 1 to the formula's temporal reach has a proven answer: no horizon holds a better plan."""


def search(horizons: HorizonSolver, fixed: int | None, max_horizon: int) -> Outcome:
    """The plan of the fixed horizon, or of the best horizon up to ``max_horizon``.

    Raised from the smallest feasible horizon while the optimum improves, and then for as many
    horizons as the formula's bounded operators can keep it flat (spec/reach.py, ``patience``), one more
    while the plan is above the geometric bound or the chance of success is asked for; never
    beyond the formula's temporal reach, where no horizon can do better. A mission with a reach is
    searched at every horizon up to it: a proven answer at each, from horizon 1, makes the plan
    globally optimal (a larger horizon, cut at the reach, is a plan of the reach; a smaller one is
    not assumed to be no better, since a Stay appended can change what the mission's windows see).
    """
    if fixed is not None:
        found = horizons.attempt(fixed)
        _report(horizons, found, None)
        _raise_for(horizons, found.result, fixed, fixed=True)
        return Outcome(found)
    return _raised(horizons, max_horizon)


def _raised(horizons: HorizonSolver, max_horizon: int) -> Outcome:
    """The search over horizons (``search`` without a fixed horizon)."""
    formula = horizons.mission.formula
    reach = temporal_reach(formula)
    capped = reach is not None and reach <= max_horizon
    last = max(1, reach) if capped else max_horizon
    wait = max(1, patience(formula))
    if capped:
        horizons.solving.progress(f"the mission looks no further than instant {reach}: no larger horizon can do better")
    best: Attempt | None = None
    cut_short = None
    ran_out = False
    answered: set[int] = set()  # horizons whose answer is proven: their optimum, nothing better, or no plan
    told = False
    clock = horizons.solving.clock
    for horizon in range(_lowest(horizons, last), last + 1):
        if best is not None and clock.stopped():
            cut_short = horizon  # no time left, or asked to stop: this horizon is not asked for a better plan
            break
        current = horizons.attempt(horizon, None if best is None else best.scores[0])
        status = current.result.status
        _report(horizons, current, best)
        if status in (Status.OPTIMAL, Status.CUTOFF, Status.INFEASIBLE):
            answered.add(horizon)
        if status is Status.INFEASIBLE:
            continue
        if not status.has_plan and status is not Status.CUTOFF:  # a limit was reached
            if best is not None:
                cut_short = horizon
                break
            _raise_for(horizons, current.result, horizon, fixed=False)
        if best is not None and (status is Status.CUTOFF or not improves(current.scores, best.scores)):
            if status is Status.FEASIBLE and clock.limited():  # a limit or a stop left this horizon unproven
                cut_short = horizon
                break
            if not capped and _patience_spent(horizons, best, horizon, wait):
                if not horizons.below_ceiling(best):
                    break
                if not told:  # the likeliest plan may need more steps (a far door): patience is no reason to stop
                    told = True
                    horizons.solving.progress(
                        f"the plan is less likely than the chance ceiling ({horizons.ceiling.because}): "
                        f"the search goes on, at most to horizon {last}"
                    )
            continue
        best = current
        if _unbeatable(horizons, current):
            break
    else:
        ran_out = best is not None and not capped
    if best is None:
        _raise_for(horizons, Result(Status.INFEASIBLE), last, fixed=False, capped=capped)
    covered = capped and cut_short is None and answered >= set(range(1, last + 1))
    return Outcome(best, cut_short, ran_out, global_=covered)


def _lowest(horizons: HorizonSolver, last: int) -> int:
    """The horizon the search starts at: the first plan's, where the geometry has one and no chance is asked for.

    A plan exists at the first plan's horizon, and padding with Stay steps never makes a length or a
    waypoint count worse: start there (for Manhattan it is globally optimal).
    """
    first = horizons.prior.first
    if first is None or steps(first) > last or horizons.chance:
        return max(1, len(horizons.prefix))
    lowest = steps(first)
    bound = "" if horizons.prior.bound is None else f"; lower bound {shown(horizons.prior.bound)}"
    robots = first.values() if isinstance(first, dict) else [first]
    length = sum(manhattan_length(waypoints) for waypoints in robots)
    horizons.solving.progress(
        f"exact geometry: a checked plan of {lowest} steps, length {shown(length)}, where the search starts{bound}"
    )
    return lowest


def _patience_spent(horizons: HorizonSolver, best: Attempt, horizon: int, wait: int) -> bool:
    """Whether the horizons since the best plan are as many as the formula's patience allows.

    A plan above the geometric bound may be a detour standing in for a shorter one that needs more
    steps (a wall with a gap to thread), and the likeliest door may be farther off: one horizon more
    before giving up. (Not where nothing is known: a larger horizon is dearer, and could be hopeless.)
    """
    above_bound = horizons.prior.bound is not None and not horizons.meets_bound(best.result)
    gap = above_bound or Objective.SUCCESS in horizons.kinds
    return horizon - best.encoding.K >= wait + gap and horizon >= horizons.at_least


def _unbeatable(horizons: HorizonSolver, current: Attempt) -> bool:
    """No horizon holds a better plan than ``current``: any plan was asked for, or it meets the bound or the ceiling."""
    if horizons.kinds == (Objective.FEASIBLE,):
        return True
    if horizons.meets_bound(current.result):
        horizons.solving.progress(f"the plan meets the lower bound {shown(horizons.prior.bound)}: no horizon does better")
        return True
    if horizons.meets_ceiling(current):
        horizons.solving.progress(f"the plan is as likely as any can be ({horizons.ceiling.because}): no horizon does better")
        return True
    return False


def _report(horizons: HorizonSolver, current: Attempt, best: Attempt | None) -> None:
    """One progress line per horizon: its answer, the best value so far, the bound, the time so far."""
    result, parts = current.result, [f"horizon {current.encoding.K}: {current.result.status.value}"]
    if result.status.has_plan:
        parts.append(f"value {shown(current.scores[0])}")  # no float noise: 54600, not 54600.000000000146
        if current.settled:
            parts.append("by exact geometry, no solver")
    if best is not None:
        parts.append(f"best so far {shown(best.scores[0])}")
    if horizons.prior.bound is not None and (result.status.has_plan or best is not None):  # beside a value it bounds
        parts.append(f"bound {shown(horizons.prior.bound)}")
    parts.append(f"{horizons.solving.clock.elapsed():.2f} s")
    horizons.solving.progress(", ".join(parts))


def improves(new: tuple[float, ...], old: tuple[float, ...]) -> bool:
    """Lexicographically better by more than the tolerance."""
    for a, b in zip(new, old):
        if a < b - tolerance(b):
            return True
        if a > b + tolerance(b):
            return False
    return False


def _raise_for(horizons: HorizonSolver, result: Result, horizon: int, fixed: bool, capped: bool = False) -> None:
    if result.status.has_plan:
        return
    if result.status in (Status.INFEASIBLE, Status.CUTOFF):
        scope = f"horizon {horizon}" if fixed else f"any horizon up to {horizon}"
        if capped:
            scope = f"any horizon (the mission looks no further than instant {horizon})"
        first, more = horizons.prior.first, ()
        if first is not None and steps(first) > horizon:
            option = "--horizon" if fixed else "--max-horizon"
            more = (f"{option} {horizon} is below the {steps(first)} steps of a plan the geometry found: allow more steps",)
        more += _chance_hint(horizons) + _load_hint(horizons)
        raise no_plan(
            horizons.mission,
            horizons.world,
            f"no plan satisfies the mission within {scope} (among plans whose steps keep the side rule: docs/semantics.md)",
            more,
        )
    hint = "".join(f"; {h}" for h in _chance_hint(horizons))
    clock = horizons.solving.clock
    if clock.stop.reason is not None:
        raise SolverError(f"{clock.why()} stopped the search at horizon {horizon}, before any plan was found{hint}")
    raise SolverError(f"{horizons.solving.solver} reached the time limit at horizon {horizon} without finding a plan{hint}")


def _load_hint(horizons: HorizonSolver) -> tuple[str, ...]:
    """A load marked keep_clear needs more room than the robot: it may be what no plan gets past."""
    world = horizons.world
    handled = {t.obj for t in horizons.mission.formula.walk() if isinstance(t, ast.PickUp | ast.DropOff)}
    hints = []
    for o in (o for o in world.objects if o.id in handled or o.blocks):  # the ones a plan may carry
        reach = max((load_reach(world, robot, o.id) for robot in world.robots), default=0.0)
        if reach > 0:
            side = 2 * max(reach, max(r.clearance for r in world.robots))
            hints.append(
                f"object {o.name or o.id} keeps clear when carried: robot and load need a free square of side "
                f'{format_number(side)} at every step it is held (docs/semantics.md, "Carried loads")'
            )
    return tuple(hints)


def _chance_hint(horizons: HorizonSolver) -> tuple[str, ...]:
    """With --min-success, the constraint itself may be what no plan meets."""
    wanted = horizons.request.min_success
    if wanted is None:
        return ()
    return (
        f"--min-success {format_number(wanted)} may be above every plan's chance of success: --objective success finds "
        "the likeliest plan",
    )
