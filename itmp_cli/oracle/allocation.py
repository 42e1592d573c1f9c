"""Exact geometry for several robots: the path-cover bound (``cover.py``) and a first plan.

Which missions: conjunctions whose parts force tasks in an order, ``F (PickUp[j] & F DropOff[j, t])``,
``F GoTo(p)``, chains ``T1 U T2 U ...``, nested ``F (T & F ψ)``, each task unqualified or ``@r``, possibly
ending in ``GoHome``; any other conjunct beside is ignored by the bound (it only removes plans) and judged
by the checker for the first plan.

**The first plan.** Each conjunct's tasks are a job for one robot; the cheapest split of the jobs over
the robots and order of each robot's jobs (dynamic programming over subsets, every robot alone, one job
at a time) gives each robot a task chain, planned along its own fewest-step shortest legs
(``firstplan.geometric_plan`` in a world of that robot alone), the robots padded with Stay steps to one
horizon (a common last step home when the mission sends every robot home). It is used only if the
independent checker accepts it against the whole mission; robots may meet, so if they do, the robots are
tried once more one after the other.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from ..check.verify import verify_plan
from ..plan import Objective, Primitive, Waypoint, manhattan_length
from ..spec import ast
from ..world import Pt, Robot, World, normalise_heading
from .cover import MAX_EXACT, Events, best_split, partition_bound, path_cover_bound
from .firstplan import geometric_plan
from .legs import INF, LegLengths
from .plane import as_point

MAX_JOBS = 10
"""The first plan's split of jobs over robots is exact over subsets (3^n per robot): more jobs get no first plan."""


@dataclass(frozen=True)
class Allocation:
    bound: float
    """A lower bound on the Manhattan length of every plan of the mission."""
    first: dict[str, list[Waypoint]] | None
    """A checked plan: each robot's waypoints by id; None when no plan built from the jobs passes the check."""


# --------------------------------------------------------------------------- which missions


def task_sequences(formula: ast.Formula) -> tuple[list[list[ast.Task]], bool] | None:
    """The tasks of each conjunct that forces some, in the order it forces them (instants never
    decreasing), and whether another conjunct was left out; None when no conjunct forces a task."""
    found, other = [], False
    for part in ast.conjuncts(formula):
        tasks = _top(part)
        if tasks is None:
            other = True
        else:
            found.append(tasks)
    return (found, other) if found else None


def _top(f: ast.Formula) -> list[ast.Task] | None:
    """A conjunct's tasks, evaluated at instant 0 (a bare task there can never hold: not recognised)."""
    match f:
        case ast.Eventually(arg, None):
            return _later(arg)
        case ast.Until(left, right, None) if isinstance(left, ast.Task):
            rest = _later(right)
            return None if rest is None else [left, *rest]
    return None


def _later(f: ast.Formula) -> list[ast.Task] | None:
    """The tasks ``f`` forces at some instant from now on, in order: a task now, then the rest later."""
    match f:
        case ast.Task():
            return [f]
        case ast.Eventually(arg, None):
            return _later(arg)
        case ast.Until(left, right, None) if isinstance(left, ast.Task):
            rest = _later(right)
            return None if rest is None else [left, *rest]
        case ast.And(left, ast.Eventually(arg, None)) if isinstance(left, ast.Task):
            rest = _later(arg)
            return None if rest is None else [left, *rest]
        case ast.And(ast.Eventually(arg, None), right) if isinstance(right, ast.Task):
            rest = _later(arg)
            return None if rest is None else [right, *rest]
    return None


# --------------------------------------------------------------------------- the first plan


def allocation(mission: ast.Mission, world: World) -> Allocation | None:
    """The path-cover bound and a checked first plan for a fleet mission of tasks, else None."""
    parsed = task_sequences(mission.formula)
    if parsed is None:
        return None
    sequences, _ = parsed
    found = Events(sequences, world)
    if not found.events and not found.homes_last:
        return None
    distances = LegLengths(world, [e.poses for e in found.events])
    bound = path_cover_bound(found, distances)
    if bound is None:
        return None
    if len(found.events) <= MAX_EXACT:
        exact = partition_bound(found, distances)
        bound = bound if exact is None else max(bound, exact)
    return Allocation(bound, _first_plan(mission, world, sequences, distances))


@dataclass(frozen=True)
class _Job:
    tasks: tuple[ast.Task, ...]
    robot: str | None
    """The robot its tasks name, if any."""


def _jobs(sequences: list[list[ast.Task]]) -> tuple[list[_Job], bool] | None:
    """Each conjunct's tasks as a job for one robot, and whether all robots go home together at the end;
    None when that plan shape does not fit (tasks for two robots in one job, a GoHome of all robots
    before other tasks, a drop-off with no target, whose pose is not known)."""
    home = all(s and isinstance(s[-1], ast.GoHome) and s[-1].robot is None for s in sequences)
    jobs: list[_Job] = []
    for tasks in sequences:
        own = tasks[:-1] if home else tasks
        if any(isinstance(t, ast.GoHome) and t.robot is None for t in own):
            return None
        if any(isinstance(t, ast.DropOff) and t.target is None for t in own):
            return None
        robots = {t.robot for t in own if t.robot is not None}
        if len(robots) > 1:
            return None
        job = _Job(tuple(replace(t, robot=None) for t in own), next(iter(robots), None))
        if job.tasks and job not in jobs:
            jobs.append(job)
    return (jobs, home) if len(jobs) <= MAX_JOBS else None


def _task_points(task: ast.Task, world: World, robot: Robot, moved: dict[int, Pt]) -> tuple[Pt, ...]:
    """Where the robot may be as it completes the task (a pick-up where the job last left the object)."""
    match task:
        case ast.PickUp(obj):
            at = moved.get(obj, world.object(obj).position)
            return tuple(p for _, p in world.poses_in_front(obj, at, robot))
        case ast.DropOff(obj, target):
            point = world.point(ast.place(target))
            moved[obj] = point
            return tuple(p for _, p in world.poses_in_front(obj, point, robot))
        case ast.GoTo(target):
            return (world.point(ast.place(target), robot),)
        case ast.GoHome():
            return (robot.home_point,)
    raise AssertionError(task)


def _job_costs(job: _Job, world: World, robot: Robot, distances: LegLengths) -> tuple[tuple[Pt, ...], tuple[Pt, ...], np.ndarray]:
    """The job's entry points, exit points, and the least cost from each entry to each exit through its tasks."""
    moved: dict[int, Pt] = {}
    stages = [_task_points(t, world, robot, moved) for t in job.tasks]
    table = distances.tables[robot.name]
    cost = np.array([[0.0 if p == q else INF for q in stages[0]] for p in stages[0]])
    for a, b in zip(stages, stages[1:]):
        leg = np.array([[table.get(as_point(p), {}).get(as_point(q), INF) for q in b] for p in a])
        cost = np.min(cost[:, :, None] + leg[None, :, :], axis=1)
    return stages[0], stages[-1], cost


def _robot_subsets(
    jobs: list[_Job], world: World, robot: Robot, distances: LegLengths, home: bool
) -> tuple[np.ndarray, dict[int, list[int]]]:
    """For every subset of the jobs, the least length for this robot alone to do them one after another
    (and go home, with ``home``), and an order that achieves it."""
    table = distances.tables[robot.name]
    n = len(jobs)
    costs = [_job_costs(j, world, robot, distances) for j in jobs]
    nodes = [(j, p) for j, (_, exits, _) in enumerate(costs) for p in range(len(exits))]
    of_job = [[i for i, (j, _) in enumerate(nodes) if j == jj] for jj in range(n)]

    def enter(point: Pt, j: int) -> np.ndarray:
        entries, _, inner = costs[j]
        reach = np.array([table.get(as_point(point), {}).get(as_point(q), INF) for q in entries])
        return np.min(reach[:, None] + inner, axis=0)

    allowed = [job.robot in (None, robot.name) for job in jobs]
    moves = np.full((len(nodes), len(nodes)), INF)
    for a, (i, p) in enumerate(nodes):
        for j in range(n):
            if j != i and allowed[j]:
                moves[a, of_job[j]] = enter(costs[i][1][p], j)
    finish = np.array(
        [table.get(as_point(costs[j][1][p]), {}).get(as_point(robot.home_point), INF) if home else 0.0 for j, p in nodes]
    )
    best = np.full((1 << n, len(nodes)), INF)
    parent = np.full((1 << n, len(nodes)), -1)
    for j in range(n):
        if allowed[j]:
            best[1 << j, of_job[j]] = enter(robot.start, j)
    for mask in range(1, 1 << n):
        row = best[mask]
        if not np.isfinite(row).any():
            continue
        for j in range(n):
            if mask >> j & 1 or not allowed[j]:
                continue
            options = row[:, None] + moves[:, of_job[j]]
            pick = np.argmin(options, axis=0)
            value = options[pick, range(len(of_job[j]))]
            target = best[mask | 1 << j]
            better = value < target[of_job[j]]
            for col, node in enumerate(of_job[j]):
                if better[col]:
                    target[node] = value[col]
                    parent[mask | 1 << j, node] = pick[col]
    alone = table.get(as_point(robot.start), {}).get(as_point(robot.home_point), INF) if home else 0.0
    return _read_back(best + finish, parent, [job for job, _ in nodes], alone)


def _read_back(ends: np.ndarray, parent: np.ndarray, job_of: list[int], alone: float) -> tuple[np.ndarray, dict[int, list[int]]]:
    """Per subset of the jobs, the least total (``ends[mask, node]``: ending at that exit node; ``alone``
    for no job) and the order of its jobs, followed back through ``parent`` from the best end."""
    totals = np.full(len(ends), INF)
    orders: dict[int, list[int]] = {0: []}
    totals[0] = alone
    for mask in range(1, len(ends)):
        node = int(np.argmin(ends[mask]))
        totals[mask] = ends[mask, node]
        if math.isfinite(totals[mask]):
            order, here, node_at = [], mask, node
            while node_at >= 0:
                job = job_of[node_at]
                order.append(job)
                node_at, here = int(parent[here, node_at]), here & ~(1 << job)
            orders[mask] = order[::-1]
    return totals, orders


def _first_plan(
    mission: ast.Mission, world: World, sequences: list[list[ast.Task]], distances: LegLengths
) -> dict[str, list[Waypoint]] | None:
    shaped = _jobs(sequences)
    if shaped is None:
        return None
    jobs, home = shaped
    subsets = [_robot_subsets(jobs, world, r, distances, home) for r in world.robots]
    total, split = best_split([totals for totals, _ in subsets], len(jobs))
    if not math.isfinite(total):
        return None
    traces: dict[str, list[Waypoint]] = {}
    for robot, sub, (_, orders) in zip(world.robots, split, subsets):
        tasks = [t for j in orders[sub] for t in jobs[j].tasks] + ([ast.GoHome()] if home else [])
        if not tasks:
            traces[robot.name] = [_start(world, robot)]
            continue
        chain: ast.Formula = tasks[-1]
        for task in reversed(tasks[:-1]):
            chain = ast.Until(task, chain, None)
        alone = world.model_copy(update={"robot": robot, "fleet": ()})
        found = geometric_plan(ast.Mission(ast.Eventually(chain)), alone)
        if found is None:
            return None
        traces[robot.name] = found[0]
    for layout in (_together, _one_after_another):
        plan = _shared_objects(layout(traces, home))
        if _accepted(mission, world, plan):
            return plan
    return None


def _start(world: World, robot: Robot) -> Waypoint:
    return Waypoint(
        0, Primitive.START, *robot.start, normalise_heading(robot.heading), None, {o.id: o.position for o in world.objects}
    )


def _stays(last: Waypoint, count: int) -> list[Waypoint]:
    return [replace(last, primitive=Primitive.STAY, object=None, target=None) for _ in range(count)]


def _together(traces: dict[str, list[Waypoint]], home: bool) -> dict[str, list[Waypoint]]:
    """Every robot at once; with ``home``, each one's last step (its GoTo home) at the one last instant."""
    horizon = max(len(ws) for ws in traces.values()) - 1
    out = {}
    for name, ws in traces.items():
        wait = horizon + 1 - len(ws)
        out[name] = ws[:-1] + _stays(ws[-2], wait) + ws[-1:] if home else ws + _stays(ws[-1], wait)
    return _renumbered(out)


def _one_after_another(traces: dict[str, list[Waypoint]], home: bool) -> dict[str, list[Waypoint]]:
    """Each robot in turn while the others stay; with ``home``, the last steps home together at the end."""
    body = {name: ws[1:-1] if home else ws[1:] for name, ws in traces.items()}
    out = {name: ws[:1] for name, ws in traces.items()}
    for name in traces:
        for other in traces:
            out[other] += body[name] if other == name else _stays(out[other][-1], len(body[name]))
    if home:
        for name, ws in traces.items():
            out[name].append(ws[-1])
    return _renumbered(out)


def _renumbered(traces: dict[str, list[Waypoint]]) -> dict[str, list[Waypoint]]:
    return {name: [replace(w, k=k) for k, w in enumerate(ws)] for name, ws in traces.items()}


def _shared_objects(traces: dict[str, list[Waypoint]]) -> dict[str, list[Waypoint]]:
    """Every robot's waypoints placing every object where the robot that moves it has it (each robot was
    planned alone, seeing only its own objects move)."""
    names = list(traces)
    horizon = len(traces[names[0]])
    start = traces[names[0]][0].objects
    owner = {j: name for name in names for w in traces[name] for j, p in w.objects.items() if p != start[j]}
    shared = [{j: traces[owner.get(j, names[0])][k].objects[j] for j in start} for k in range(horizon)]
    return {name: [replace(w, objects=shared[k]) for k, w in enumerate(ws)] for name, ws in traces.items()}


def _accepted(mission: ast.Mission, world: World, traces: dict[str, list[Waypoint]]) -> bool:
    length = sum(manhattan_length(ws) for ws in traces.values())
    plan = {
        "objective": {"kind": Objective.MANHATTAN, "value": length},
        "robots": [{"id": name, "waypoints": [w.to_json() for w in ws]} for name, ws in traces.items()],
    }
    return not verify_plan(mission.formula, world, plan)
