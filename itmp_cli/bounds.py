"""Lower bounds on a mission's optimal Manhattan length from exact shortest paths.

A task chain ``T1 U T2 U ... U Tn`` (at the top level, under ``F``, or as a
conjunct) makes the robot visit, in this order, one pose per task. When those
poses are known in advance, the cheapest way to visit them — over every allowed
approach heading, along exact shortest paths — is a lower bound on the length of
every plan of every horizon. A horizon whose optimum meets it is globally optimal.
"""

from __future__ import annotations

from .geometry import Pt, chain_cost
from .spec import ast
from .world import World


def _poses_in_front(world: World, obj: int, target: Pt) -> list[Pt]:
    return [pose for _, pose in world.poses_in_front(obj, target)]


def _task_poses(task: ast.Task, world: World, first: bool) -> list[Pt] | None:
    """Where the robot must be when ``task`` completes, or None when that is not fixed in advance."""
    match task:
        case ast.GoTo(target):
            return [world.point(ast.place(target))]
        case ast.GoHome():
            return [world.robot.home_point]
        case ast.DropOff(obj, target) if target is not None:
            return _poses_in_front(world, obj, world.point(ast.place(target)))
        case ast.PickUp(obj) if first:
            # Only the first task: a later pick-up may find the object moved by an earlier, unasked one.
            return _poses_in_front(world, obj, world.object(obj).position)
    return None


def chain_stages(f: ast.Formula, world: World) -> list[list[Pt]]:
    """Candidate poses of the longest prefix of a task chain the formula forces, in order."""
    match f:
        case ast.And(a, b):
            return max(chain_stages(a, world), chain_stages(b, world), key=len)
        case ast.Eventually(arg, None):
            return _chain(arg, world, bare_task=True)
    return _chain(f, world, bare_task=False)  # a bare task at the top level can never hold


def _chain(node: ast.Formula, world: World, bare_task: bool) -> list[list[Pt]]:
    stages: list[list[Pt]] = []
    while True:
        if isinstance(node, ast.Until) and isinstance(node.left, ast.Task):
            task, rest = node.left, node.right
        elif isinstance(node, ast.Task) and (stages or bare_task):
            task, rest = node, None
        else:
            return stages
        poses = _task_poses(task, world, first=not stages)
        if poses is None:
            return stages
        stages.append(poses)
        if rest is None:
            return stages
        node = rest


def manhattan_lower_bound(mission: ast.Mission, world: World) -> float | None:
    """The exact cost of the forced chain of poses, or None when the mission forces none."""
    stages = chain_stages(mission.formula, world)
    if not stages:
        return None
    obstacles = [r for _, r in world.inflated_obstacles()]
    return chain_cost(world.robot.start, stages, world.workspace, obstacles, metric="manhattan")
