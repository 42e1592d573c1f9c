"""A lower bound on the Manhattan length of every plan of a fleet mission of tasks: a path cover over
exact leg lengths (the missions: ``allocation.py``).

Call an *event* a step of some robot that the mission makes certain: the first pick-up of
every object it handles (objects move only when carried, and a drop-off needs a pick-up before it, so the
first pick-up happens where the object lies at the start, from one of its approach poses), each drop-off
at a target, each go-to place, and each robot's arrival home. Two events are different steps (different
primitives, or one robot's step for each) except where one GoTo step can be both (two places at one
point) or one drop-off both (one object, one point). On every robot's path, each event is preceded by the
robot's start or by its previous event, and each start and each event precedes at most one event: the
events and starts of every plan form a path cover, robot by robot. The path between two consecutive
events is at least the exact shortest path between the poses the robot can have there (the minimum over
the pose pairs; the triangle inequality of exact shortest paths covers whatever happens in between: a
handover's drop and pick-up, an object set down on the way, waiting, detours round another robot). So
the Manhattan length of every plan of every horizon is at least the cheapest assignment of a successor
to every start and event: rows = starts + events, columns = events + ends, an end being the robot's home
when every event is certain to come before an instant at which all robots go home, else a free end of
cost 0. An arc between events is costed by the robot with the shortest path among those that may do
both (only ``r`` for a task ``@r``); an arc is left out where no plan can have it: an event to itself, an
event to one the mission orders no later (a successor on a robot's path comes at a later instant; two
events that may be one step excepted), a start or an end of another robot. Keeping robots apart,
handling objects and the rest of the mission only add constraints. Solved by
``scipy.optimize.linear_sum_assignment``. The relaxation allows cycles among events and robots that do
no events; the gap says what that costs.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..spec import ast
from ..world import Pt, Robot, World
from .legs import INF, LegLengths
from .plane import as_point

MAX_EXACT = 12
"""The exact path cover is O(2^n n² c²) per robot for n events of c poses each, plus 3^n per robot to split them:
12 events stay near a second."""


@dataclass(frozen=True)
class Event:
    """A step the mission makes certain: its kind, what it handles, who may do it, and where each robot is then."""

    kind: str
    """``pick``, ``drop``, ``goto`` or ``home``."""
    key: tuple
    robots: tuple[str, ...]
    poses: dict[str, tuple[Pt, ...]]
    """For each robot that may do it, the points its reference point may be at (one per approach heading)."""


# --------------------------------------------------------------------------- events and their order


class Events:
    """The events of a mission, the order the mission puts them in, and whether all robots end at home."""

    def __init__(self, sequences: list[list[ast.Task]], world: World):
        self.world = world
        self.events: list[Event] = []
        self.index: dict[tuple, int] = {}
        # Every event comes before an instant at which all robots complete their GoTo home: the homes are the ends.
        self.homes_last = all(s and isinstance(s[-1], ast.GoHome) and s[-1].robot is None for s in sequences)
        occurrences: list[list[tuple[int, bool]]] = []  # per sequence: (event, whether this occurrence is its own)
        for tasks in sequences:
            seen = []
            for n, task in enumerate(tasks):
                if self.homes_last and n == len(tasks) - 1:
                    continue  # the final GoHome is the ends, not events
                for e, exact in self._of(task):
                    seen.append((e, exact))
            occurrences.append(seen)
        size = len(self.events)
        before = np.zeros((size, size), dtype=bool)  # before[a, b]: a's instant is no later than b's
        for seen in occurrences:
            for i, (a, own_a) in enumerate(seen):
                if not (own_a or self.events[a].kind == "pick"):
                    continue  # a's instant is another occurrence's, unrelated to this sequence
                for b, own_b in seen[i + 1 :]:
                    if own_b and a != b:
                        before[a, b] = True
        for e, event in enumerate(self.events):
            if event.kind == "drop":  # the first pick-up comes before every drop-off of the object
                before[self.index[("pick", event.key[1])], e] = True
        for m in range(size):  # transitive closure
            before |= before[:, m : m + 1] & before[m : m + 1, :]
        self.before = before

    def _of(self, task: ast.Task) -> list[tuple[int, bool]]:
        """The events a task's occurrence brings, each with whether it is the event's own occurrence (the
        first met: later ones of the same key may be other steps). A pick-up event is the first pick-up,
        never an occurrence's own step: no later than any occurrence, but maybe earlier."""
        world = self.world
        match task:
            case ast.PickUp(obj) | ast.DropOff(obj, None):
                return [(self._pick(obj), False)]
            case ast.DropOff(obj, target, robot):
                point = world.point(ast.place(target))
                poses = {r.name: tuple(p for _, p in world.poses_in_front(obj, point, r)) for r in self._doers(robot)}
                return [(self._pick(obj), False), self._add(Event("drop", ("drop", obj, point, robot), tuple(poses), poses))]
            case ast.GoTo(target, robot):
                place = ast.place(target)
                poses = {r.name: (world.point(place, r),) for r in self._doers(robot)}
                return [self._add(Event("goto", ("goto", place, robot), tuple(poses), poses))]
            case ast.GoHome(robot):
                return [
                    self._add(Event("home", ("home", r.name), (r.name,), {r.name: (r.home_point,)})) for r in self._doers(robot)
                ]
        raise AssertionError(task)

    def _doers(self, robot: str | None) -> list[Robot]:
        return list(self.world.robots) if robot is None else [self.world.robot_named(robot)]

    def _pick(self, obj: int) -> int:
        """The first pick-up of ``obj``: where it lies at the start, by any robot (a ``@r`` pick-up may be a later one)."""
        world = self.world
        at = world.object(obj).position
        poses = {r.name: tuple(p for _, p in world.poses_in_front(obj, at, r)) for r in world.robots}
        return self._add(Event("pick", ("pick", obj), tuple(poses), poses))[0]

    def _add(self, event: Event) -> tuple[int, bool]:
        if event.key in self.index:
            return self.index[event.key], False
        self.index[event.key] = len(self.events)
        self.events.append(event)
        return self.index[event.key], True

    def may_share_a_step(self, a: Event, b: Event) -> bool:
        """Whether one robot's one step can be both events: one GoTo at both places, or one drop-off at both."""
        same_primitive = {a.kind, b.kind} <= {"goto", "home"} or (a.kind == b.kind == "drop" and a.key[1] == b.key[1])
        return same_primitive and any(set(a.poses[r]) & set(b.poses[r]) for r in set(a.robots) & set(b.robots))


# --------------------------------------------------------------------------- the bounds


def path_cover_bound(found: Events, distances: LegLengths) -> float | None:
    """The cheapest assignment of a successor to every start and event (the module's docstring); None
    when it has none, which no plan then has either."""
    from scipy.optimize import linear_sum_assignment  # only for such missions

    robots, events = found.world.robots, found.events
    n, m = len(robots), len(events)
    cost = np.full((n + m, m + n), INF)
    for i, r in enumerate(robots):
        here = (r.start,)
        for e, event in enumerate(events):
            if r.name in event.robots:
                cost[i, e] = distances.between(r.name, here, event.poses[r.name])
        cost[i, m + i] = distances.between(r.name, here, (r.home_point,)) if found.homes_last else 0.0
    for a, first in enumerate(events):
        for b, second in enumerate(events):
            if a == b or (found.before[b, a] and not found.may_share_a_step(first, second)):
                continue  # b is no later than a: it cannot be a's successor on a robot's path
            both = [r for r in first.robots if r in second.robots]
            cost[n + a, b] = min((distances.between(r, first.poses[r], second.poses[r]) for r in both), default=INF)
        for i, r in enumerate(robots):
            if r.name in first.robots:
                home = (r.home_point,)
                cost[n + a, m + i] = distances.between(r.name, first.poses[r.name], home) if found.homes_last else 0.0
    try:
        rows, cols = linear_sum_assignment(cost)
    except ValueError:  # no assignment avoids every left-out arc
        return None
    total = float(cost[rows, cols].sum())
    return None if not math.isfinite(total) else total


def partition_bound(found: Events, distances: LegLengths) -> float | None:
    """The cheapest split of the events over the robots with, for each robot, the cheapest order of its
    events from its start (Held–Karp over subsets and poses, keeping the order the mission fixes between
    two events of one robot), and its end: the exact least path cover, no cycles, at least the
    assignment's. None when no split reaches every event."""
    events, before = found.events, found.before
    m = len(events)
    later = [sum(1 << b for b in range(m) if before[a, b] and not found.may_share_a_step(events[a], events[b])) for a in range(m)]
    per_robot = []
    for r in found.world.robots:
        table = distances.tables[r.name]
        nodes = [(e, p) for e, event in enumerate(events) if r.name in event.robots for p in event.poses[r.name]]
        of_event = [[i for i, (e, _) in enumerate(nodes) if e == ee] for ee in range(m)]

        def far(p: Pt, q: Pt, table: dict[Pt, dict[Pt, float]] = table) -> float:
            return table.get(as_point(p), {}).get(as_point(q), INF)

        home = r.home_point
        moves = np.array([[far(p, q) if e != f else INF for f, q in nodes] for e, p in nodes]).reshape(len(nodes), len(nodes))
        finish = np.array([far(p, home) if found.homes_last else 0.0 for _, p in nodes])
        best = np.full((1 << m, len(nodes)), INF)
        for e in range(m):
            best[1 << e, of_event[e]] = [far(r.start, nodes[i][1]) for i in of_event[e]]
        for mask in range(1, 1 << m):
            row = best[mask]
            if not np.isfinite(row).any():
                continue
            for e in range(m):
                if mask >> e & 1 or mask & later[e] or not of_event[e]:
                    continue  # visited, or an event the mission puts no earlier than e is behind already
                columns = of_event[e]
                reached = np.min(row[:, None] + moves[:, columns], axis=0)
                grown = mask | 1 << e
                best[grown, columns] = np.minimum(best[grown, columns], reached)
        totals = np.min(best + finish[None, :], axis=1) if nodes else np.full(1 << m, INF)
        totals[0] = far(r.start, home) if found.homes_last else 0.0
        per_robot.append(totals)
    total, _ = best_split(per_robot, m)
    return total if math.isfinite(total) else None


def best_split(per_robot: list[np.ndarray], n: int) -> tuple[float, list[int]]:
    """The least total of one subset per robot (``per_robot[r][mask]``, the cost of robot r doing the
    subset ``mask`` of n items) over the splits of all n items, and the subsets: exact, every pair of
    disjoint subsets at once (3^n of them, each item in the one, the other or neither)."""
    a, b = np.zeros(1, dtype=np.int64), np.zeros(1, dtype=np.int64)
    for i in range(n):
        a, b = np.concatenate([a, a | 1 << i, a]), np.concatenate([b, b, b | 1 << i])
    union = a | b
    best = per_robot[0]
    choices = []
    for costs in per_robot[1:]:
        value = best[a] + costs[b]
        order = np.lexsort((b, value, union))  # per union, the least value first (ties: the smaller subset)
        first = order[np.r_[True, union[order][1:] != union[order][:-1]]]
        best = np.full(1 << n, INF)
        took = np.zeros(1 << n, dtype=np.int64)
        best[union[first]], took[union[first]] = value[first], b[first]
        choices.append(took)
    mask = (1 << n) - 1
    total, subsets = float(best[mask]), []
    for took in reversed(choices):
        subsets.append(int(took[mask]))
        mask ^= int(took[mask])
    return total, [mask, *subsets[::-1]]
