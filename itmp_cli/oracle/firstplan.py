"""A first plan from exact geometry, for missions that force a task chain.

The cheapest visit of the chain's poses along exact shortest paths is a plan of
length equal to the lower bound; among those visits it takes the fewest steps,
every step a straight segment the side rule accepts (geometry.fewest_step_chain).
When the independent checker accepts it against the whole mission, it is globally
optimal; the planner then uses its number of steps as the first horizon, settles
every horizon from there on with it (padded with Stay steps), and hands it to the
solver as a start where a solver runs.
"""

from __future__ import annotations

from ..check.verify import verify_plan
from ..plan import Objective, Primitive, Waypoint
from ..spec import ast
from ..world import World, normalise_heading
from .bounds import Stage, chain_stages
from .geometry import Pt, chain_path, fewest_step_chain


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
            dx, dy = self.world.front_offset(carrying, heading)
            objects[carrying] = (pose[0] + dx, pose[1] + dy)
        target = pose if primitive == Primitive.GOTO else (objects[obj] if obj is not None else None)
        self.points.append(Waypoint(len(self.points), primitive, pose[0], pose[1], heading, carrying, objects, obj, target))


def geometric_plan(
    mission: ast.Mission, world: World, chain_of: ast.Formula | None = None
) -> tuple[list[Waypoint], float, list[Stage]] | None:
    """A plan along the exact shortest legs of the mission's forced chain with the fewest steps, its
    Manhattan length and the chain's stages, when the checker accepts it for the whole mission.

    ``chain_of`` names another formula whose chain to follow (an order chosen for unordered tasks,
    oracle/tours.py); the plan is still judged against the mission itself."""
    stages = chain_stages(mission.formula if chain_of is None else chain_of, world, later_pickups=True)
    if not stages:
        return None
    obstacles = [r for _, r in world.inflated_obstacles()]
    moves = [isinstance(stage.task, (ast.GoTo, ast.GoHome)) for stage in stages]
    start_heading = normalise_heading(world.robot.heading)

    def in_place(s: int, previous: int | None, index: int) -> int:
        """Steps of stage s when the robot is already at its pose: a GoTo step that ends there, or the
        handling step, after a turn on the spot unless the heading is already right or free to be set
        (the last step of a GoTo stage may turn to it)."""
        if moves[s]:
            return 1
        heading = stages[s].poses[index][0]
        before = start_heading if previous is None else None if moves[s - 1] else stages[s - 1].poses[previous][0]
        return 1 + int(before is not None and heading is not None and heading != before)

    chain = fewest_step_chain(
        world.robot.start, [s.points for s in stages], world.workspace, obstacles, [0 if m else 1 for m in moves], in_place
    )
    found = None if chain is None else _traced(mission, world, stages, moves, chain.cost, chain.choices, chain.legs)
    polygons = [p for _, p in world.inflated_polygons()]
    if found is None and polygons:
        # The rectangles' legs run into a polygon: the exact L1 legs among everything instead (the visibility
        # graph's), each bend a step; free segments, though a diagonal one may not keep the side rule.
        around = chain_path(world.robot.start, [s.points for s in stages], world.workspace, [*obstacles, *polygons])
        if around is not None:
            legs = tuple(leg.points for leg in around.legs)
            found = _traced(mission, world, stages, moves, around.cost, around.choices, legs)
    return found


def _traced(
    mission: ast.Mission,
    world: World,
    stages: list[Stage],
    moves: list[bool],
    cost: float,
    choices: tuple[int, ...],
    legs: tuple[tuple[Pt, ...], ...],
) -> tuple[list[Waypoint], float, list[Stage]] | None:
    """The plan that follows ``legs`` (per stage: its start, then the end of each step) and does each
    stage's task, when the checker accepts it for the whole mission."""
    trace = _Trace(world)
    for s, (stage, choice, leg) in enumerate(zip(stages, choices, legs)):
        heading, _ = stage.poses[choice]
        segments = leg[1:]
        carrying = trace.last.carrying
        if moves[s]:
            # A GoTo stage's last step may turn to what the next stage needs, if that stage does not move.
            after = None
            if s + 1 < len(stages) and len(legs[s + 1]) == 1:
                after = stages[s + 1].poses[choices[s + 1]][0]
            ends = segments or [(trace.last.x, trace.last.y)]  # the event needs a GoTo that ends here
            for n, point in enumerate(ends):
                turn = after if n == len(ends) - 1 and after is not None else trace.last.theta
                trace.step(Primitive.GOTO, point, turn, carrying)
            continue
        for n, point in enumerate(segments):
            last = n == len(segments) - 1
            trace.step(Primitive.GOTO, point, heading if last and heading is not None else trace.last.theta, carrying)
        here = (trace.last.x, trace.last.y)
        if heading is not None and heading != trace.last.theta:
            trace.step(Primitive.GOTO, here, heading, carrying)  # turn on the spot
        if isinstance(stage.task, ast.PickUp):
            trace.step(Primitive.PICKUP, here, trace.last.theta, stage.task.obj, stage.task.obj)
            if _picks_up_next(stages, s):  # set down where it lay: the next pick-up needs empty hands
                trace.step(Primitive.DROPOFF, here, trace.last.theta, None, stage.task.obj)
        else:
            trace.step(Primitive.DROPOFF, here, trace.last.theta, None, stage.task.obj)
    if len(trace.points) < 2:
        return None
    plan = {
        "horizon": len(trace.points) - 1,
        "objective": {"kind": Objective.MANHATTAN, "value": cost},
        "waypoints": [w.to_json() for w in trace.points],
    }
    if verify_plan(mission.formula, world, plan):
        return None
    return trace.points, cost, stages


def _picks_up_next(stages: list[Stage], s: int) -> bool:
    """Whether the next stage after ``s`` that handles an object is a pick-up."""
    handling = [t.task for t in stages[s + 1 :] if isinstance(t.task, (ast.PickUp, ast.DropOff))]
    return bool(handling) and isinstance(handling[0], ast.PickUp)
