"""Tasks in no fixed order: the best order over exact leg lengths, by dynamic programming over what is done.

Which missions: conjunctions (any other conjuncts beside) with at least two conjuncts of the forms

- ``F T``, where T is ``GoTo(p)``, ``GoHome``, ``PickUp[j]`` or ``DropOff[j, t]``;
- a job ``F (PickUp[j] & F DropOff[j, t])``, also written ``PickUp[j] U DropOff[j, t]`` (under ``F`` or not);
- either of them followed by home: ``F (T & F GoHome)``, ``F (PickUp[j] & F (DropOff[j, t] & F GoHome))``,
  ``T U GoHome``, ``PickUp[j] U DropOff[j, t] U GoHome``;

each object in at most one drop-off. Every plan then completes, at some instants and in some order, one
pose of each visit: the tasks, one pick-up per dropped object (its first pick-up, where the object lies at
the start: objects move only when carried), and one visit home after every task a conjunct sends home
before it (the last time home serves them all, and ``F GoHome`` too). A drop-off comes after its object's
pick-up. Between two consecutive visits the plan travels at least the exact shortest distance.

The rule (docs/semantics.md, "Objects move when the mission asks") says more: an object that is not
``movable`` and whose pick-up limit is 1 (spec/handling.py) is picked up once, so it is carried from that
pick-up to its drop-off without a break (Visit.held); a pick-up needs empty hands, so nothing else is
picked up or dropped in between, and only go-to visits may come between the two. The least total over
every order that keeps these rules and every choice of pose is then a lower bound on the Manhattan length
of every plan of every horizon; the rest of the mission only removes plans. An object that is movable or
may be picked up more often may be set down on the way and fetched later, so its visits keep only their
precedence. When every job is held, the cheapest order is one a one-object robot follows: the first plan
(oracle/firstplan.py) walks it along the same exact legs, so its length is the bound and, once the checker
accepts it for the whole mission, it is globally optimal with no solver.

The dynamic programme's states are (visits done, the held object in hand, last point), processed by the
number of visits done; per layer, one min-plus product over the exact distance table (geometry.distance_table:
one search over the Hanan grid per point, on arrays where the grid is large) gives every next point of every state at once, in numpy. Held jobs keep
the states few: 8 jobs, home and 3 go-tos have 20 480 sets of visits. Polygons are left out of the legs (as
fewer obstacles, a bound still), so there the first plan, which goes round them, may be longer.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

from ..spec import ast
from ..spec.handling import pickup_limits
from ..spec.sequences import forced_tasks
from ..world import World
from .geometry import Pt, distance_table, free

if TYPE_CHECKING:
    import numpy as np

MAX_STATES = 120_000
"""The most sets of visits (counted as in ``_state_count``) the dynamic programme takes on: 12 jobs, home and a
go-to (114 688). Measured with ``best_tour`` on pickdrop-N worlds (4 approach poses per object), one run on
a shared 2-core machine: 8 jobs, home and 3 go-tos (20 480 sets) 0.19 s; 8 jobs, home and 5 go-tos
(81 920) 0.7 s; 12 jobs and home (57 344) 0.48 s; 12 jobs, home and a go-to (114 688) 1.06 s and 130 MB.
Before the rule (every object movable), 12 visits of any kind fit (at most 4 096 sets)."""


@dataclass(frozen=True)
class Visit:
    """A task the plan must complete, where it can complete it, and which visits must come first."""

    task: ast.Task
    poses: tuple[tuple[float | None, Pt], ...]
    after: tuple[int, ...] = ()
    """Indices of the visits that come no later than this one (a drop-off's pick-up, what a conjunct sends home after)."""
    carries: int | None = None
    """For a pick-up: the object it takes."""
    held: bool = False
    """For a pick-up: the rule keeps the object in hand until its drop-off visit (module docstring)."""


@dataclass(frozen=True)
class Tour:
    cost: float
    order: tuple[int, ...]
    """Indices of the visits in the order travelled."""


def unordered_visits(formula: ast.Formula, world: World) -> list[Visit] | None:
    """The visits of a conjunction of tasks in no fixed order (module docstring), or None when the mission
    has fewer than two such conjuncts or visits, an object dropped at two places, or more states than MAX_STATES."""
    limits = pickup_limits(formula)
    sequences = [forced_tasks(c) for c in ast.conjuncts(formula)]
    shapes = [s for s in map(_shape, filter(None, sequences)) if s is not None]
    if len(shapes) < 2:
        return None  # one conjunct orders its own tasks: nothing to order (a chain is bounds.py's)
    visits: list[Visit] = []
    index: dict[tuple, int] = {}
    after: dict[int, set[int]] = {}

    def visit(task: ast.Task) -> int | None:
        """The index of the task's visit, added if new; None for a second drop-off of one object."""
        key = _key(task)
        if key in index:
            return index[key] if key[0] != "drop" or visits[index[key]].task == task else None
        match task:
            case ast.GoTo(target):
                poses = ((None, world.point(ast.place(target))),)
            case ast.GoHome():
                poses = ((None, world.robot.home_point),)
            case ast.PickUp(obj):
                poses = tuple(world.poses_in_front(obj, world.object(obj).position))
            case ast.DropOff(obj, target):
                poses = tuple(world.poses_in_front(obj, world.point(ast.place(target))))
        index[key] = len(visits)
        visits.append(Visit(task, poses, carries=task.obj if isinstance(task, ast.PickUp) else None))
        after[index[key]] = set()
        if isinstance(task, ast.DropOff):
            after[index[key]].add(visit(ast.PickUp(task.obj)))
        return index[key]

    for tasks, home in shapes:
        found = [visit(t) for t in tasks]  # a drop-off's visit comes after its object's pick-up
        if None in found:
            return None
        if home:
            done = visit(ast.GoHome())
            if done != found[-1]:
                after[done].add(found[-1])
    if len(visits) < 2:
        return None
    dropped = {v.task.obj for v in visits if isinstance(v.task, ast.DropOff)}
    visits = [
        Visit(
            v.task,
            v.poses,
            tuple(sorted(after[i])),
            v.carries,
            v.carries in dropped and not world.object(v.carries).movable and limits.get(v.carries, 0) == 1,
        )
        for i, v in enumerate(visits)
    ]
    return visits if _state_count(visits) <= MAX_STATES else None


def _shape(tasks: list[ast.Task]) -> tuple[list[ast.Task], bool] | None:
    """The visit tasks of a conjunct that forces ``tasks`` in this order (one task, or a pick-up and the
    drop-off of its object) and whether it then sends the robot home; None for any other sequence."""
    home = len(tasks) > 1 and isinstance(tasks[-1], ast.GoHome)
    body = tasks[:-1] if home else tasks
    match body:
        case [ast.GoTo() | ast.GoHome() | ast.PickUp()]:
            return body, home
        case [ast.DropOff(_, target)] if target is not None:
            return body, home
        case [ast.PickUp(obj), ast.DropOff(dropped, target)] if obj == dropped and target is not None:
            return body, home
    return None


def _key(task: ast.Task) -> tuple:
    """What makes two tasks one visit: a place, home, an object's pick-up, an object's drop-off."""
    match task:
        case ast.GoTo(target):
            return ("goto", target)
        case ast.GoHome():
            return ("home",)
        case ast.PickUp(obj):
            return ("pick", obj)
        case ast.DropOff(obj):
            return ("drop", obj)
    raise AssertionError(task)


def _state_count(visits: list[Visit]) -> int:
    """An upper bound on the sets of visits the dynamic programme meets: each of J held jobs not begun, in hand
    (one at most) or done; each other job's pick-up and drop-off in order; every other visit done or not."""
    held = sum(v.held for v in visits)
    relaxed = sum(v.carries is not None and not v.held for v in visits if _dropped(visits, v))
    singles = len(visits) - 2 * held - 2 * relaxed
    return (2**held + held * 2 ** max(held - 1, 0)) * 3**relaxed * 2**singles


def _dropped(visits: list[Visit], pickup: Visit) -> bool:
    return any(isinstance(v.task, ast.DropOff) and v.task.obj == pickup.carries for v in visits)


def all_held(visits: list[Visit]) -> bool:
    """Whether the rule keeps every dropped object in hand from its pick-up to its drop-off: the bound's
    cheapest order is then one a one-object robot follows."""
    return all(v.held for v in visits if v.carries is not None and _dropped(visits, v))


def best_tour(visits: list[Visit], world: World, one_object: bool) -> Tour | None:
    """The cheapest order of the visits from the robot's start, over every choice of pose; None when no order
    reaches them all. Held objects (Visit.held; with ``one_object``, every dropped object) go from their
    pick-up to their drop-off with only go-to visits between (module docstring). A pick-up of an object no
    visit drops leaves the hands free: the plan may set it down where it took it up."""
    import numpy as np

    obstacles = [r for _, r in world.inflated_obstacles()]
    start = (float(world.robot.start[0]), float(world.robot.start[1]))
    if not free(start, world.workspace, obstacles):
        return None
    poses = [[(float(p[0]), float(p[1])) for _, p in v.poses if free(p, world.workspace, obstacles)] for v in visits]
    points = list(dict.fromkeys([start, *(p for ps in poses for p in ps)]))
    table = distance_table(points, world.workspace, obstacles)
    legs = np.array([[table[p].get(q, math.inf) for q in points] for p in points])
    at = [np.array([points.index(p) for p in ps], dtype=np.int64) for ps in poses]
    n, size = len(visits), len(points)
    drop_of = {v.task.obj: i for i, v in enumerate(visits) if isinstance(v.task, ast.DropOff)}
    # a state is (visits done as a bit mask, the drop-off visit its held object waits for or -1), coded as one
    # integer; per state and point, the least cost of ending there and the step that reached it
    codes = np.array([_code(0, -1, n)])
    cost = np.full((1, size), math.inf)
    cost[0, 0] = 0.0
    back: list[tuple[np.ndarray, ...]] = []
    for _ in range(n):
        masks, hands = codes // (n + 1), codes % (n + 1) - 1
        moves: list[tuple[int, np.ndarray, np.ndarray]] = []  # per visit: the states that may take it next, and where they go
        for v, visit in enumerate(visits):
            may = ((masks >> v) & 1 == 0) & ((masks & _bits(visit.after)) == _bits(visit.after))
            travels = isinstance(visit.task, (ast.GoTo, ast.GoHome))
            may &= (hands == -1) | (hands == v) | travels
            rows = np.flatnonzero(may)
            if not rows.size:
                continue
            if travels:
                pending = hands[rows]
            else:
                takes = drop_of.get(visit.carries, -1) if visit.held or (one_object and visit.carries is not None) else -1
                pending = np.where(hands[rows] == v, -1, takes)
            moves.append((v, rows, _code(masks[rows] | 1 << v, pending, n)))
        if not moves:
            return None
        # the least cost to every point a next visit may take, from the points some state ends at
        ends = np.flatnonzero(np.isfinite(cost).any(axis=0))
        targets = np.unique(np.concatenate([at[v] for v, _, _ in moves]))
        reach, origin = _min_plus(cost[:, ends], legs[np.ix_(ends, targets)])
        codes = np.unique(np.concatenate([c for _, _, c in moves]))
        cost = np.full((len(codes), size), math.inf)
        # the visit, the state before and the point before, in the smallest types that hold them (memory)
        came = tuple(np.full((len(codes), size), -1, dtype=kind) for kind in (np.int8, np.int32, np.int16))
        for v, rows, reached in moves:
            states, columns = np.searchsorted(codes, reached), np.searchsorted(targets, at[v])
            value = reach[rows[:, None], columns[None, :]]
            better = np.nonzero(value < cost[states[:, None], at[v][None, :]])
            state, point = states[better[0]], at[v][better[1]]
            cost[state, point] = value[better]
            came[0][state, point] = v
            came[1][state, point] = rows[better[0]]
            came[2][state, point] = ends[origin[rows[better[0]], columns[better[1]]]]
        back.append(came)
    done = np.searchsorted(codes, _code((1 << n) - 1, -1, n))
    if done == len(codes) or codes[done] != _code((1 << n) - 1, -1, n) or not np.isfinite(cost[done]).any():
        return None
    point = int(cost[done].argmin())
    total = float(cost[done, point])
    order: list[int] = []
    state = int(done)
    for came in reversed(back):
        v, state, point = (int(a[state, point]) for a in came)
        order.append(v)
    return Tour(total, tuple(reversed(order)))


def _code(mask, pending, n: int):
    """One integer for a state (a bit mask of the visits done, the pending drop-off visit or -1)."""
    return mask * (n + 1) + pending + 1


def _bits(indices: tuple[int, ...]) -> int:
    return sum(1 << i for i in indices)


def _min_plus(cost: np.ndarray, legs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """For every state s and column q of ``legs``, the least ``cost[s, p] + legs[p, q]`` over p, and that p
    (the first on a tie). One pass per point p over the states that end there: most states end at few points."""
    import numpy as np

    reach = np.full((len(cost), legs.shape[1]), math.inf)
    origin = np.zeros(reach.shape, dtype=np.int64)
    for p in range(cost.shape[1]):
        rows = np.flatnonzero(cost[:, p] < math.inf)
        if not rows.size:
            continue
        value = cost[rows, p, None] + legs[p]
        current = reach[rows]
        better = value < current
        reach[rows] = np.where(better, value, current)
        origin[rows] = np.where(better, p, origin[rows])
    return reach, origin


def ordered_chain(visits: list[Visit], tour: Tour) -> ast.Formula:
    """The tour as a task chain ``T1 U T2 U ... U Tn``: the form a first plan is built from."""
    tasks = [visits[i].task for i in tour.order]
    chain: ast.Formula = tasks[-1]
    for task in reversed(tasks[:-1]):
        chain = ast.Until(task, chain, None)
    return chain
