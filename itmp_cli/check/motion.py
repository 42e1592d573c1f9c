"""The motion rules the checker replays on every step (docs/semantics.md): the start, the workspace, the
exact segment test against obstacles, blocking objects and carried loads, the robots' separation, each
primitive's precondition and effect, and where the objects are and who holds them."""

from __future__ import annotations

from collections import Counter
from collections.abc import Callable

from ..plan import HANDLING, Primitive
from ..spec import ast
from ..spec.format import format_number, format_point
from ..spec.handling import pickup_limits
from ..world import Pt, Rect, Robot, World
from .polygons import overlaps_interior
from .segments import enters_open_box
from .trace import TOLERANCE, State, Trace, Violation, close, front_of, heading_in, same_heading


def check_motion(trace: Trace, world: World) -> list[Violation]:
    """Every way the trace breaks the rules of motion, unsorted."""
    return [
        *_per_robot(trace, world, _check_start),
        *_per_robot(trace, world, _check_workspace),
        *_per_robot(trace, world, _check_collisions),
        *_check_blocking(trace, world),
        *_check_loads(trace, world),
        *_check_separation(trace, world),
        *_per_robot(trace, world, _check_steps),
        *_per_robot(trace, world, _check_objects),
        *_check_custody(trace, world),
    ]


def _front(state: State, world: World, obj: int, robot: Robot) -> Pt:
    """Where the robot holds object ``obj`` in ``state``."""
    return front_of(state.x, state.y, state.theta, world, obj, robot)


def _deg(heading: float) -> str:
    return format_number(round(heading, 3))


def _holding(obj: int | None) -> str:
    return "empty-handed" if obj is None else f"carrying object {obj}"


def _label(world: World, robot: Robot) -> str:
    """How messages name a robot: nothing in a one-robot world, ``robot r1: `` with several."""
    return f"robot {robot.name}: " if len(world.robots) > 1 else ""


def _per_robot(trace: Trace, world: World, check: Callable[..., list[Violation]]) -> list[Violation]:
    """A one-robot check run on every robot's states, its messages naming the robot where there are several."""
    found = []
    for name, states in trace.robots.items():
        robot = world.robot_named(name)
        found += [Violation(v.k, v.kind, _label(world, robot) + v.message) for v in check(states, world, robot)]
    return found


def _check_start(states: tuple[State, ...], world: World, robot: Robot) -> list[Violation]:
    """Waypoint 0 must be the world's initial state, or the plan solves another problem."""
    first = states[0]
    found: list[Violation] = []
    if not close(first.position, robot.start) or not same_heading(first.theta, robot.heading):
        found.append(
            Violation(
                0,
                "primitive",
                f"waypoint 0 is {format_point(first.position)} facing {_deg(first.theta)}, "
                f"not the start {format_point(robot.start)} facing {_deg(robot.heading)}",
            )
        )
    if first.carrying is not None:
        found.append(Violation(0, "primitive", f"waypoint 0 is {_holding(first.carrying)}; the robot starts empty-handed"))
    for o in world.objects:
        if not close(first.objects[o.id], o.position):
            found.append(
                Violation(
                    0,
                    "object",
                    f"object {o.id} starts at {format_point(first.objects[o.id])}, "
                    f"not at its world position {format_point(o.position)}",
                )
            )
    return found


def _check_workspace(states: tuple[State, ...], world: World, robot: Robot) -> list[Violation]:
    ws = world.workspace
    return [
        Violation(
            s.k,
            "workspace",
            f"the robot at {format_point(s.position)} (k={s.k}) is outside the workspace "
            f"x in [{ws.x.lo:g}, {ws.x.hi:g}], y in [{ws.y.lo:g}, {ws.y.hi:g}]",
        )
        for s in states
        if not ws.contains(s.position, margin=TOLERANCE)
    ]


def _check_blocking(trace: Trace, world: World) -> list[Violation]:
    """Exact segment test of every robot's steps against every blocking object that no robot holds before
    or after the step, at the object's place, its footprint grown by half the robot's side, shrunk by τ."""
    found: list[Violation] = []
    held = [{s.carrying for s in instant} for instant in zip(*trace.robots.values())]
    for name, states in trace.robots.items():
        robot = world.robot_named(name)
        for prev, cur in zip(states, states[1:]):
            for o in world.objects:
                if not o.blocks or o.id in held[prev.k] | held[cur.k] or o.id not in cur.objects:
                    continue
                (ox, oy), half = cur.objects[o.id], (o.size or 0.0) / 2 + robot.size / 2 - TOLERANCE
                if enters_open_box(prev.position, cur.position, (ox - half, oy - half), (ox + half, oy + half)):
                    found.append(
                        Violation(
                            cur.k,
                            "collision",
                            f"{_label(world, robot)}step {prev.k} -> {cur.k} ({cur.primitive}) from {format_point(prev.position)} "
                            f"to {format_point(cur.position)} runs into object {o.id}, which blocks, at {format_point((ox, oy))}",
                        )
                    )
    return found


def _check_collisions(states: tuple[State, ...], world: World, robot: Robot) -> list[Violation]:
    """Exact segment test against each inflated obstacle shrunk by τ: touching and τ-deep grazing are allowed;
    against a polygon, the footprint shrunk by τ and swept along the step (check/polygons.py)."""
    found: list[Violation] = []
    obstacles = world.inflated_obstacles(robot)
    for prev, cur in zip(states, states[1:]):
        for name, rect in obstacles:
            lo = (rect.x.lo + TOLERANCE, rect.y.lo + TOLERANCE)
            hi = (rect.x.hi - TOLERANCE, rect.y.hi - TOLERANCE)
            if enters_open_box(prev.position, cur.position, lo, hi):
                found.append(
                    Violation(
                        cur.k,
                        "collision",
                        f"step {prev.k} -> {cur.k} ({cur.primitive}) from {format_point(prev.position)} "
                        f"to {format_point(cur.position)} crosses {world.describe_obstacle(name)} inflated by "
                        f"the clearance {robot.clearance:g}",
                    )
                )
        for name, polygon in world.polygons():
            if overlaps_interior(prev.position, cur.position, max(robot.clearance - TOLERANCE, 0.0), polygon.vertices):
                found.append(
                    Violation(
                        cur.k,
                        "collision",
                        f"step {prev.k} -> {cur.k} ({cur.primitive}) from {format_point(prev.position)} "
                        f"to {format_point(cur.position)}: the footprint (half-side {robot.clearance:g}) runs into "
                        f"{world.describe_obstacle(name)}",
                    )
                )
    return found


def _envelope(world: World, robot: Robot, obj: int | None, body: float) -> float | None:
    """The half-side of the square holding the robot and its load ``obj`` at every heading, against things
    the footprint of half-side ``body`` keeps out of: the load's far side is h_j + size_j/2 from the
    reference point. None when there is no sized load (the footprint's own check covers it)."""
    held = world.object(obj) if obj is not None else None
    if held is None or not held.keep_clear or held.size is None:
        return None  # only a load marked keep_clear keeps out: the footprint's own check covers the rest
    size = held.size
    reach = (robot.size + size) / 2 + size / 2
    return max(body, reach)


def _check_loads(trace: Trace, world: World) -> list[Violation]:
    """The carrying envelope (docs/semantics.md, "Carried loads"): each step with a sized load held at its
    start, the envelope swept along it, and each pose with the sized load held there, kept out of every
    obstacle's interior (exact segment test, the polygons by separating axes) and every blocking object no
    robot holds before or after the step, each shrunk by τ."""
    found: list[Violation] = []
    held = [{s.carrying for s in instant} for instant in zip(*trace.robots.values())]
    for name, states in trace.robots.items():
        robot = world.robot_named(name)
        rects = world.blocking(robot)
        for prev, cur in zip(states, states[1:]):
            # the load during the step is the one held at its start; a pick-up's new load is seen at its pose
            step = (
                f"step {prev.k} -> {cur.k} ({cur.primitive}) from {format_point(prev.position)} to {format_point(cur.position)}"
            )
            tests = [(prev.carrying, prev.position, cur.position, step)]
            if cur.carrying != prev.carrying:
                tests.append((cur.carrying, cur.position, cur.position, f"at k={cur.k}, after {cur.primitive}"))
            for load, a, b, where in tests:
                e = _envelope(world, robot, load, robot.clearance)
                if e is None:
                    continue
                hits = [key for key, r in rects if enters_open_box(a, b, _corner(r, e, -1), _corner(r, e, 1))]
                hits += [key for key, p in world.polygons() if overlaps_interior(a, b, e - TOLERANCE, p.vertices)]
                named = [world.describe_obstacle(key) for key in hits]
                e_body = _envelope(world, robot, load, robot.size / 2) or 0.0
                for o in world.objects:
                    if not o.blocks or o.id in held[prev.k] | held[cur.k] or o.id not in cur.objects:
                        continue
                    (ox, oy), half = cur.objects[o.id], (o.size or 0.0) / 2 + e_body - TOLERANCE
                    if enters_open_box(a, b, (ox - half, oy - half), (ox + half, oy + half)):
                        named.append(f"object {o.id}, which blocks, at {format_point((ox, oy))}")
                found += [
                    Violation(
                        cur.k,
                        "collision",
                        f"{_label(world, robot)}{where}: the load of object {load} (envelope {format_number(e)}) enters {what}",
                    )
                    for what in named
                ]
    return found


def _corner(r: Rect, by: float, sign: int) -> Pt:
    """A corner of the rectangle grown by ``by`` and shrunk by τ: the low one for ``sign`` −1, the high one for 1."""
    d = by - TOLERANCE
    return (r.x.lo - d, r.y.lo - d) if sign < 0 else (r.x.hi + d, r.y.hi + d)


def _check_separation(trace: Trace, world: World) -> list[Violation]:
    """Every two robots apart over continuous time: both move along straight segments in the same time, so
    their relative position moves along the segment from its value at k-1 to its value at k, which must not
    enter the open square of half-side (size_a + size_b)/2 around the origin, shrunk by τ."""
    found: list[Violation] = []
    names = list(trace.robots)
    for i, a in enumerate(names):
        for b in names[i + 1 :]:
            half = (world.robot_named(a).size + world.robot_named(b).size) / 2 - TOLERANCE
            sa, sb = trace.robots[a], trace.robots[b]
            for k in range(len(sa)):
                before = k - 1 if k > 0 else 0
                rel0 = (sa[before].x - sb[before].x, sa[before].y - sb[before].y)
                rel1 = (sa[k].x - sb[k].x, sa[k].y - sb[k].y)
                if (k > 0 or len(sa) == 1) and enters_open_box(rel0, rel1, (-half, -half), (half, half)):
                    what = f"in step {before} -> {k}" if k > 0 else "at k=0"
                    found.append(
                        Violation(
                            k,
                            "robots",
                            f"robots {a} and {b} come closer than {format_number(half + TOLERANCE)} along both x and y "
                            f"{what} (from {format_point(sa[before].position)} and {format_point(sb[before].position)} "
                            f"to {format_point(sa[k].position)} and {format_point(sb[k].position)})",
                        )
                    )
    return found


def _step_problems(prev: State, cur: State, world: World, robot: Robot) -> list[str]:
    """What step cur.k breaks of its primitive's precondition (at prev) and effect (at cur)."""
    problems: list[str] = []
    if cur.primitive == Primitive.GOTO:
        if not heading_in(cur.theta, world.headings()):
            problems.append(
                f"ends facing {_deg(cur.theta)}, outside the heading set {{{', '.join(_deg(h) for h in world.headings())}}}"
            )
        if cur.target is not None and not close(cur.target, cur.position):
            problems.append(f"names target {format_point(cur.target)} but ends at {format_point(cur.position)}")
    else:
        if not close(prev.position, cur.position):
            problems.append(
                f"moves the robot from {format_point(prev.position)} to {format_point(cur.position)}; only GoTo moves"
            )
        if not same_heading(prev.theta, cur.theta):
            problems.append(f"turns the robot from {_deg(prev.theta)} to {_deg(cur.theta)}; only GoTo turns")
    if cur.primitive in (Primitive.GOTO, Primitive.STAY) and prev.carrying != cur.carrying:
        problems.append(f"changes what the robot holds: {_holding(prev.carrying)} before, {_holding(cur.carrying)} after")
    if cur.primitive in HANDLING:
        problems += _handling_problems(prev, cur, world, robot)
    return problems


def _handling_problems(prev: State, cur: State, world: World, robot: Robot) -> list[str]:
    """What a PickUp or DropOff step breaks: the approach heading, what the robot holds before and after,
    the pick-up pose in front of the object, the target it names."""
    j = cur.object
    if j not in prev.objects:
        return [f"handles object {j}, which the world does not have"]
    problems: list[str] = []
    approach = world.object(j).approach
    if not heading_in(prev.theta, approach):
        problems.append(
            f"faces {_deg(prev.theta)}, not a heading of object {j}'s approach list [{', '.join(_deg(h) for h in approach)}]"
        )
    if cur.primitive == Primitive.PICKUP:
        if prev.carrying is not None:
            problems.append(f"starts {_holding(prev.carrying)}, not empty-handed")
        if not close(_front(prev, world, j, robot), prev.objects[j]):
            problems.append(
                f"is not posed in front of object {j}: the robot faces {format_point(_front(prev, world, j, robot))} "
                f"but the object is at {format_point(prev.objects[j])}"
            )
        if cur.carrying != j:
            problems.append(f"ends {_holding(cur.carrying)} instead of carrying object {j}")
        put = prev.objects[j]
    else:
        if prev.carrying != j:
            problems.append(f"starts {_holding(prev.carrying)}, not carrying object {j}")
        if cur.carrying is not None:
            problems.append(f"ends {_holding(cur.carrying)}, not empty-handed")
        put = cur.objects[j]
    if cur.target is not None and not close(cur.target, put):
        problems.append(f"names target {format_point(cur.target)} but object {j} is at {format_point(put)}")
    return problems


def _check_steps(states: tuple[State, ...], world: World, robot: Robot) -> list[Violation]:
    found: list[Violation] = []
    for prev, cur in zip(states, states[1:]):
        label = cur.primitive if cur.object is None else f"{cur.primitive}[{cur.object}]"
        found += [
            Violation(cur.k, "primitive", f"step {prev.k} -> {cur.k} ({label}) {problem}")
            for problem in _step_problems(prev, cur, world, robot)
        ]
    return found


def _check_custody(trace: Trace, world: World) -> list[Violation]:
    """With several robots: they agree on where every object lies, no two hold one object, a robot picks up
    only what no other robot holds, and an object moves only while one robot holds it throughout the step."""
    if len(trace.robots) == 1:
        return []
    found: list[Violation] = []
    fleet = list(trace.robots.items())
    for k in range(trace.horizon + 1):
        first = fleet[0][1][k]
        for name, states in fleet[1:]:
            differ = [j for j in first.objects if not close(first.objects[j], states[k].objects[j])]
            found += [
                Violation(k, "object", f"robots {fleet[0][0]} and {name} place object {j} differently at k={k}") for j in differ
            ]
        for o in world.objects:
            holders = [name for name, states in fleet if states[k].carrying == o.id]
            if len(holders) > 1:
                found.append(Violation(k, "object", f"object {o.id} is carried by {' and '.join(holders)} at once at k={k}"))
            if k == 0:
                continue
            for name, states in fleet:
                cur = states[k]
                others = [n for n, st in fleet if n != name and st[k - 1].carrying == o.id]
                if cur.primitive == Primitive.PICKUP and cur.object == o.id and others:
                    found.append(Violation(k, "object", f"robot {name} picks up object {o.id} while robot {others[0]} holds it"))
            kept = any(st[k - 1].carrying == o.id == st[k].carrying for _, st in fleet)
            if not kept and not close(first.objects[o.id], fleet[0][1][k - 1].objects[o.id]):
                found.append(
                    Violation(
                        k,
                        "object",
                        f"object {o.id} moves from {format_point(fleet[0][1][k - 1].objects[o.id])} to "
                        f"{format_point(first.objects[o.id])} in step {k - 1} -> {k} without one robot holding it",
                    )
                )
    return found


def _check_objects(states: tuple[State, ...], world: World, robot: Robot) -> list[Violation]:
    """A carried object sits in front of the robot; any other object stays where it is (with several robots,
    where they are moved by whom is _check_custody's)."""
    found: list[Violation] = []
    for s in states:
        if s.carrying is not None and not close(s.objects[s.carrying], _front(s, world, s.carrying, robot)):
            found.append(
                Violation(
                    s.k,
                    "object",
                    f"object {s.carrying} is carried at k={s.k}, so it must be at "
                    f"{format_point(_front(s, world, s.carrying, robot))}, but it is at "
                    f"{format_point(s.objects[s.carrying])}",
                )
            )
    if len(world.robots) > 1:
        return found
    for prev, cur in zip(states, states[1:]):
        for o in world.objects:
            held_throughout = prev.carrying == o.id == cur.carrying
            if not held_throughout and not close(prev.objects[o.id], cur.objects[o.id]):
                found.append(
                    Violation(
                        cur.k,
                        "object",
                        f"object {o.id} moves from {format_point(prev.objects[o.id])} to "
                        f"{format_point(cur.objects[o.id])} in step {prev.k} -> {cur.k} "
                        "without being carried",
                    )
                )
    return found


def check_pickups(formula: ast.Formula, trace: Trace, world: World) -> list[Violation]:
    """An object is picked up only as often as the mission asks it to be moved, unless the world marks it
    movable (docs/semantics.md, "Objects move when the mission asks")."""
    limits = pickup_limits(formula)
    movable = {o.id for o in world.objects if o.movable}
    pickups = sorted(
        (state.k, state.object)
        for states in trace.robots.values()
        for state in states[1:]
        if state.primitive == Primitive.PICKUP and state.object is not None and state.object not in movable
    )
    found: list[Violation] = []
    made: Counter[int] = Counter()
    for k, obj in pickups:
        made[obj] += 1
        allowed = limits.get(obj, 0)
        if made[obj] <= allowed:
            continue
        why = (
            f"the mission names no task or term of object {obj}, so it is never moved"
            if allowed == 0
            else f"it is pick-up {made[obj]} of object {obj}, and the mission asks for at most {allowed}"
        )
        found.append(Violation(k, "pickup", f"PickUp[{obj}]: {why} (mark it movable: true in the world to allow more)"))
    return found
