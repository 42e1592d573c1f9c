"""A first plan from exact geometry, for missions that force a task chain.

The cheapest visit of the chain's poses along exact shortest paths is a plan of
length equal to the lower bound, once each leg is cut into segments the side
rule accepts. When the independent checker accepts it against the whole mission,
it is globally optimal; the planner then uses its number of steps as the horizon
and hands it to the solver as a start, so the MILP only has to confirm it.
"""

from __future__ import annotations

from collections.abc import Sequence

from ..check.verify import verify_plan
from ..plan import Objective, Primitive, Waypoint
from ..spec import ast
from ..world import Rect, World, normalise_heading, pose_offset
from .bounds import Stage, chain_stages
from .geometry import Pt, chain_path, side_rule_holds


def shortcut(points: Sequence[Pt], obstacles: Sequence[Rect]) -> list[Pt]:
    """The points after the first, keeping only those needed so that every segment obeys the side rule.

    On a shortest path a valid straight segment between two of its points is as long as the part it
    replaces (no shorter, as the path is shortest; no longer, by the triangle inequality), so the
    length is kept while the number of steps drops.
    """
    kept: list[Pt] = []
    i = 0
    while i < len(points) - 1:
        j = next(
            j
            for j in range(len(points) - 1, i, -1)
            if j == i + 1 or all(side_rule_holds(points[i], points[j], r) for r in obstacles)
        )
        kept.append(points[j])
        i = j
    return kept


class _Trace:
    """Waypoints appended one step at a time, with the carried object kept in front of the robot."""

    def __init__(self, world: World):
        self.world = world
        self.points = [
            Waypoint(
                0,
                Primitive.START,
                *world.robot.start,
                normalise_heading(world.robot.heading),
                None,
                {o.id: o.position for o in world.objects},
            )
        ]

    @property
    def last(self) -> Waypoint:
        return self.points[-1]

    def step(self, primitive: str, pose: Pt, heading: float, carrying: int | None, obj: int | None = None) -> None:
        objects = dict(self.last.objects)
        if carrying is not None:
            dx, dy = pose_offset(self.world.robot.size, heading)
            objects[carrying] = (pose[0] + dx, pose[1] + dy)
        target = pose if primitive == Primitive.GOTO else (objects[obj] if obj is not None else None)
        self.points.append(Waypoint(len(self.points), primitive, pose[0], pose[1], heading, carrying, objects, obj, target))


def geometric_plan(mission: ast.Mission, world: World) -> tuple[list[Waypoint], float, list[Stage]] | None:
    """A plan along the exact shortest legs of the mission's forced chain, its Manhattan length and the
    chain's stages, when the checker accepts it for the whole mission."""
    stages = chain_stages(mission.formula, world, later_pickups=True)
    if not stages:
        return None
    obstacles = [r for _, r in world.inflated_obstacles()]
    chain = chain_path(world.robot.start, [s.points for s in stages], world.workspace, obstacles)
    if chain is None:
        return None
    trace = _Trace(world)
    for stage, choice, leg in zip(stages, chain.choices, chain.legs):
        heading, _ = stage.poses[choice]
        segments = shortcut(leg.points, obstacles)
        carrying = trace.last.carrying
        for n, point in enumerate(segments):
            last = n == len(segments) - 1
            trace.step(Primitive.GOTO, point, heading if last and heading is not None else trace.last.theta, carrying)
        here = (trace.last.x, trace.last.y)
        if isinstance(stage.task, (ast.GoTo, ast.GoHome)):
            if not segments:
                trace.step(Primitive.GOTO, here, trace.last.theta, carrying)  # the event needs a GoTo that ends here
            continue
        if heading is not None and heading != trace.last.theta:
            trace.step(Primitive.GOTO, here, heading, carrying)  # turn on the spot
        if isinstance(stage.task, ast.PickUp):
            trace.step(Primitive.PICKUP, here, trace.last.theta, stage.task.obj, stage.task.obj)
        else:
            trace.step(Primitive.DROPOFF, here, trace.last.theta, None, stage.task.obj)
    if len(trace.points) < 2:
        return None
    plan = {
        "horizon": len(trace.points) - 1,
        "objective": {"kind": Objective.MANHATTAN, "value": chain.cost},
        "waypoints": [w.to_json() for w in trace.points],
    }
    if verify_plan(mission.formula, world, plan):
        return None
    return trace.points, chain.cost, stages
