"""Between solutions and plans: the waypoints a solution stands for, and the full assignment a plan
stands for (a solver start)."""

from __future__ import annotations

from ..plan import Primitive, Waypoint
from .auxiliaries import Auxiliaries
from .core import Model, Var
from .dynamics import Fleet, State, step_kind

Traces = list[Waypoint] | dict[str, list[Waypoint]]
"""A plan's waypoints: one list in a one-robot world, else each robot's list by its id."""


def traces(fleet: Fleet, values: dict[Var, float]) -> Traces:
    """Read the plan back from a solution: the one robot's waypoints, or each robot's by id."""
    if len(fleet.robots) == 1:
        return trace(fleet.robots[0], values)
    return {st.robot.name: trace(st, values) for st in fleet.robots}


def trace(state: State, values: dict[Var, float]) -> list[Waypoint]:
    """Read one robot's waypoints back from a solution (``objects`` is where every object lies)."""
    points: list[Waypoint] = []
    headings = state.headings
    for k in range(state.K + 1):
        heading = headings[max(range(len(headings)), key=lambda i: values[state.h[k][i]])]
        carrying = next((j for j in state.objects if values[state.carry[j][k]] > 0.5), None)
        objects = {j: (values[state.ox[j][k]], values[state.oy[j][k]]) for j in state.objects}
        for o in state.world.objects:
            objects.setdefault(o.id, o.position)
        pose = (values[state.x[k]], values[state.y[k]])
        primitive, obj, target = Primitive.START, None, None
        if k > 0:
            kind = max(state.step[k], key=lambda name: values[state.step[k][name]])
            name, _, suffix = kind.partition("_")
            primitive, obj = Primitive(name), (int(suffix) if suffix else None)
            if primitive == Primitive.GOTO:
                target = pose
            elif obj is not None:
                target = objects[obj]
        points.append(Waypoint(k, primitive, pose[0], pose[1], heading, carrying, objects, obj, target))
    return points


def steps_of(fleet: Fleet, values: dict[Var, float]) -> list[tuple[float, float]]:
    """The displacement (Δx, Δy) of every step of a solution, robot after robot."""
    return [
        (values[st.x[s]] - values[st.x[s - 1]], values[st.y[s]] - values[st.y[s - 1]])
        for st in fleet.robots
        for s in range(1, st.K + 1)
    ]


def start_from(model: Model, fleet: Fleet, auxiliaries: Auxiliaries, plan: Traces) -> dict[Var, float] | None:
    """A full assignment of the model that realises the plan's waypoints, or None if the model rejects it.

    Primary variables come from the trace; every auxiliary one is set to what it stands for.
    """
    by_robot = plan if isinstance(plan, dict) else {fleet.robots[0].robot.name: plan}
    if set(by_robot) != {st.robot.name for st in fleet.robots}:
        return None
    values: dict[Var, float] = {v: 0.0 for v in model.variables}
    for st in fleet.robots:
        if not _set_state(values, st, by_robot[st.robot.name]):
            return None
    for (j, k), held in fleet.held.items():
        values[held] = sum(values[st.carry[j][k]] for st in fleet.robots)
    if not auxiliaries.complete(values):
        return None
    return values if model.satisfied_by(values) else None


def _set_state(values: dict[Var, float], state: State, waypoints: list[Waypoint]) -> bool:
    """Set one robot's primary variables from its waypoints; False if the model cannot represent them."""
    if len(waypoints) != state.K + 1:
        return False
    for k, w in enumerate(waypoints):
        values[state.x[k]], values[state.y[k]] = w.x, w.y
        if w.theta not in state.headings:
            return False
        values[state.h[k][state.headings.index(w.theta)]] = 1.0
        for j in state.objects:
            values[state.carry[j][k]] = 1.0 if w.carrying == j else 0.0
            values[state.ox[j][k]], values[state.oy[j][k]] = w.objects[j]
        if k > 0:
            kind = step_kind(w.primitive, w.object)
            if kind not in state.step[k]:
                return False
            values[state.step[k][kind]] = 1.0
    return True
