"""Independent plan checker: re-derives from docs/semantics.md, without the encoder, that a plan is sound.

Nothing here is shared with the MILP encoder on purpose: the checker reads the printed waypoints
(check/trace.py), replays every step against the primitives' rules and the exact obstacle geometry
(check/motion.py), evaluates the mission by direct recursion over the instants 0..K (check/formula.py),
and holds what the plan says about itself against its waypoints (check/claims.py). This module is the
entry points.
"""

from __future__ import annotations

from typing import Any

from ..plan import Objective
from ..spec import ast
from ..spec.robots import unqualified
from ..world import HOME, World
from .claims import check_report, criterion
from .formula import Evaluator, check_spec, tasks_on
from .motion import check_motion, check_pickups
from .trace import PlanFormatError, Trace, Violation, read_trace


def verify_plan(formula: ast.Formula, world: World, plan: dict) -> list[Violation]:
    """Every way the plan breaks the world's rules or the mission, sorted; empty means the plan is valid."""
    try:
        trace = read_trace(plan, world)
    except PlanFormatError as e:
        return [Violation(e.k, "format", str(e))]
    blocking = _blocking_problems(formula, world, trace)
    if blocking:
        return sorted(blocking)
    return sorted(
        [
            *check_motion(trace, world),
            *check_pickups(formula, trace, world),
            *check_spec(formula, trace, world),
            *check_report(formula, world, trace, plan, judge=verify_plan),
        ]
    )


def _blocking_problems(formula: ast.Formula, world: World, trace: Trace) -> list[Violation]:
    """Mismatches between plan, world and mission under which the other checks cannot even look things up."""
    ids = {o.id for o in world.objects}
    found = [
        Violation(s.k, "object", f"waypoint {s.k} lists objects {sorted(s.objects)}, the world has {sorted(ids)}")
        for states in trace.robots.values()
        for s in states
        if set(s.objects) != ids
    ]
    found += [
        Violation(s.k, "object", f"waypoint {s.k} carries object {s.carrying}, which the world does not have")
        for states in trace.robots.values()
        for s in states
        if s.carrying is not None and s.carrying not in ids
    ]
    mission = ast.Mission(formula)
    locations, regions = mission.names()
    found += [
        Violation(-1, "spec", f"the mission mentions object {j}, which the world does not have")
        for j in sorted(mission.objects() - ids)
    ]
    found += [
        Violation(-1, "spec", f"the mission mentions location '{name}', which the world does not have")
        for name in sorted(locations - set(world.locations) - {HOME})
    ]
    found += [
        Violation(-1, "spec", f"the mission mentions region '{name}', which the world does not have")
        for name in sorted(regions - set(world.regions))
    ]
    found += [
        Violation(-1, "spec", f"the mission mentions robot '{name}', which the world does not have")
        for name in sorted(mission.robots() - {r.name for r in world.robots})
    ]
    if len(world.robots) > 1:
        found += [
            Violation(-1, "spec", f"'{text}' does not say which robot it is about, and the world has several")
            for text in sorted(unqualified(formula))
        ]
    return found


def _readable_trace(formula: ast.Formula, world: World, plan: dict) -> Trace:
    """The plan's trace, or a ValueError saying why the mission cannot be evaluated on it."""
    trace = read_trace(plan, world)
    blocking = _blocking_problems(formula, world, trace)
    if blocking:
        raise ValueError("; ".join(v.message for v in blocking))
    return trace


def truth_values(formula: ast.Formula, world: World, plan: dict) -> list[bool]:
    """The formula's truth at each instant 0..K of the plan; raises ValueError on a plan it cannot read."""
    trace = _readable_trace(formula, world, plan)
    evaluator = Evaluator(trace, world)
    return [evaluator.holds(formula, k) for k in range(trace.horizon + 1)]


def trace_tasks(formula: ast.Formula, world: World, plan: dict) -> list[tuple[int, str]]:
    """Each task atom of the mission with every instant at which it holds, for the plan's ``tasks`` list."""
    return tasks_on(formula, _readable_trace(formula, world, plan), world)


def recomputed(formula: ast.Formula, world: World, plan: dict) -> dict[str, Any]:
    """What the checker derives from the waypoints alone: the horizon, every objective's value, and the tasks
    with their instants (what ``itmp verify`` prints, so a plain trace gets them too)."""
    trace = _readable_trace(formula, world, plan)
    return {
        "horizon": trace.horizon,
        "objective": {
            kind: round(criterion(trace, kind), 3)
            for kind in (Objective.MANHATTAN, Objective.EUCLIDEAN, Objective.WAYPOINTS)
            + ((Objective.MAKESPAN,) if len(trace.robots) > 1 else ())
        },
        "tasks": [{"k": k, "task": task} for k, task in tasks_on(formula, trace, world)],
    }
