"""Between solutions and plans: the waypoints a solution stands for, and the full assignment a plan
stands for (a solver start)."""

from __future__ import annotations

from ..plan import Primitive, Waypoint
from .auxiliaries import Auxiliaries
from .core import Model, Var
from .dynamics import State, step_kind


def trace(state: State, values: dict[Var, float]) -> list[Waypoint]:
    """Read the plan's waypoints back from a solution."""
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


def steps_of(state: State, values: dict[Var, float]) -> list[tuple[float, float]]:
    """The displacement (Δx, Δy) of every step of a solution."""
    x, y = state.x, state.y
    return [(values[x[s]] - values[x[s - 1]], values[y[s]] - values[y[s - 1]]) for s in range(1, state.K + 1)]


def start_from(model: Model, state: State, auxiliaries: Auxiliaries, waypoints: list[Waypoint]) -> dict[Var, float] | None:
    """A full assignment of the model that realises ``waypoints``, or None if the model rejects it.

    Primary variables come from the trace; every auxiliary one is set to what it stands for.
    """
    if len(waypoints) != state.K + 1:
        return None
    values: dict[Var, float] = {v: 0.0 for v in model.variables}
    for k, w in enumerate(waypoints):
        values[state.x[k]], values[state.y[k]] = w.x, w.y
        if w.theta not in state.headings:
            return None
        values[state.h[k][state.headings.index(w.theta)]] = 1.0
        for j in state.objects:
            values[state.carry[j][k]] = 1.0 if w.carrying == j else 0.0
            values[state.ox[j][k]], values[state.oy[j][k]] = w.objects[j]
        if k > 0:
            kind = step_kind(w.primitive, w.object)
            if kind not in state.step[k]:
                return None
            values[state.step[k][kind]] = 1.0
    if not auxiliaries.complete(values):
        return None
    return values if model.satisfied_by(values) else None
