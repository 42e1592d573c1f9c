"""What ``itmp check`` says of a mission in its world before any solve, by exact geometry and the checker's
evaluator: warnings of legal missions that are probably not meant, the parts that certainly cannot hold
(false at instant 0, headings outside the set, deadlines nearer than the fewest steps, places inside a
region kept out of), and the tasks that can never complete; the reasons of "no plan"."""

from __future__ import annotations

from ..check.verify import truth_values
from ..spec import ast
from ..spec.format import format_formula, format_point
from ..world import World, normalise_heading
from .geometry import manhattan_shortest_path


def warnings_for(mission: ast.Mission, world: World | None = None, foresee: bool = False) -> list[str]:
    """Legal missions that are probably not what the user meant; with ``foresee`` and the world, also
    the parts that cannot hold there (certain_failures), which would end in "no plan"."""
    found = []
    if isinstance(mission.formula, ast.Task):
        text = format_formula(mission.formula)
        found.append(
            f"{mission.source}: the mission is the bare task '{text}', which would have to hold at instant 0, "
            f"before any step; did you mean 'F {text}'?"
        )
    kept_out = set() if world is None else {name for name, r in world.regions.items() if r.keep_out}
    for region in sorted({n.arg.arg.region for n in mission.formula.walk() if _always_outside(n)} - kept_out):
        found.append(
            f"{mission.source}: 'G !in({region})' keeps the robot out of {region} at every instant, but a step may still "
            f"cross it between two instants; to keep the whole path out, write 'G !through({region})' (or mark the "
            "region keep_out: true in the world)"
        )
    if foresee and world is not None and len(world.robots) == 1 and not isinstance(mission.formula, ast.Task):
        fatal = certain_failures(mission, world)
        found.extend(f"{mission.source}: {reason}, so no plan exists" for reason in fatal)
        facts = [*infeasibility_reasons(mission, world), *_impossible_headings(mission, world).values()]
        found.extend(f"{mission.source}: {r}" for r in dict.fromkeys(facts) if r not in fatal)
    return found


def _unreachable(world: World, p: tuple[float, float]) -> str | None:
    """Why the robot's reference point can never be at ``p``, or None."""
    if not world.workspace.contains(p):
        return "outside the workspace"
    obstacles = world.inflated_obstacles()
    for name, r in [*obstacles, *world.inflated_polygons()]:
        if r.strictly_contains(p):
            return f"inside {world.describe_obstacle(name)} (inflated by the clearance {world.robot.clearance:g})"
    # among the rectangles only: a relaxation of a world with polygons, so "walled off" is never wrong
    if manhattan_shortest_path(world.robot.start, p, world.workspace, [r for _, r in obstacles]) is None:
        return "walled off: no path from the start reaches it"
    return None


def infeasibility_reasons(mission: ast.Mission, world: World) -> list[str]:
    """Certain facts that explain a missing plan: parts that cannot hold (certain_failures), tasks that can never complete."""
    if len(world.robots) > 1:
        return []  # the reasons below follow one robot from its start (docs/semantics.md, "Several robots")
    reasons = certain_failures(mission, world)
    for node in sorted({n for n in mission.formula.walk() if isinstance(n, ast.Task)}, key=format_formula):
        text = format_formula(node)
        if isinstance(node, (ast.GoTo, ast.GoHome)):
            p = world.robot.home_point if isinstance(node, ast.GoHome) else world.point(ast.place(node.target))
            why = _unreachable(world, p)
            if why:
                reasons.append(f"{text} can never complete: the point {format_point(p)} is {why}")
            continue
        if isinstance(node, ast.PickUp):
            target = world.object(node.obj).position
        elif node.target is not None:
            target = world.point(ast.place(node.target))
        else:
            continue
        poses = [(h, p, _unreachable(world, p)) for h, p in world.poses_in_front(node.obj, target)]
        if all(why for _, _, why in poses):
            detail = "; ".join(f"facing {h:g}° from {format_point(p)} is {why}" for h, p, why in poses)
            reasons.append(f"{text} can never complete: no pose in front of {format_point(target)} is reachable: {detail}")
    return reasons


SEARCHED_STEPS = 30
"""How many steps the fewest-steps search counts, to name the number a deadline misses."""


def _always_outside(node: ast.Formula) -> bool:
    """``G !in(r)``, unbounded: what a user writes to mean a keep-out region."""
    return (
        isinstance(node, ast.Always) and node.bound is None and isinstance(node.arg, ast.Not) and isinstance(node.arg.arg, ast.In)
    )


def certain_failures(mission: ast.Mission, world: World) -> list[str]:
    """Parts of the mission that cannot hold, known before any solve: each is a reason for "no plan"
    and a warning of ``itmp check``. Three kinds: what instant 0 decides, headings outside the
    world's heading set, and bounded deadlines nearer than the fewest steps the geometry needs."""
    if len(world.robots) > 1:
        return []
    found = _false_at_start(mission, world)
    impossible = _impossible_headings(mission, world)
    if impossible and _never(mission.formula, set(impossible)):
        found.extend(impossible.values())
    found.extend(_deadlines_too_near(mission.formula, world))
    found.extend(_kept_out(mission.formula, world))
    return found


def _never(f: ast.Formula, impossible: set[ast.Formula]) -> bool:
    """The formula holds at no instant of any trace, given atoms that never hold (sound, not complete)."""
    match f:
        case ast.Const(value):
            return not value
        case ast.And(left, right):
            return _never(left, impossible) or _never(right, impossible)
        case ast.Or(left, right):
            return _never(left, impossible) and _never(right, impossible)
        case ast.Eventually(arg, _) | ast.Next(arg) | ast.Prev(arg) | ast.Last(arg):
            return _never(arg, impossible)
        case ast.Always(arg, bound) if bound is None or bound.lo == 0:
            return _never(arg, impossible)
        case ast.Until(left, right, _) if isinstance(left, ast.Task):
            return _never(left, impossible) or _never(right, impossible)
        case ast.Until(_, right, _) | ast.Since(_, right, _):
            return _never(right, impossible)
    return f in impossible


def _start_plan(world: World) -> dict:
    """The one-instant trace of the start, for evaluating atoms at instant 0 with the checker."""
    x, y = world.robot.start
    waypoint = dict.fromkeys(("carrying", "object", "target"))
    waypoint |= {"k": 0, "primitive": "Start", "x": x, "y": y, "theta": normalise_heading(world.robot.heading)}
    waypoint["objects"] = {str(o.id): list(o.position) for o in world.objects}
    return {"horizon": 0, "objective": {"kind": "feasible", "value": 0.0}, "waypoints": [waypoint]}


def _at_start(f: ast.Formula, world: World, start: dict) -> bool | None:
    """The formula's truth at instant 0 where the start alone decides it, else None (three-valued)."""
    match f:
        case ast.Const(value):
            return value
        case ast.Task():
            return False  # no step has ended at instant 0
        case ast.Relation(lhs, _, rhs) if any(run > 0 for s, _ in lhs.coefs + rhs.coefs for run in s.shifts):
            return None  # reads a later instant
        case ast.In() | ast.At() | ast.Home() | ast.Carrying() | ast.Relation():
            try:
                return truth_values(f, world, start)[0]
            except ValueError:  # the checker cannot read it on this start: say nothing
                return None
        case ast.Not() | ast.And() | ast.Or() | ast.Implies():
            return _connective_at_start(f, world, start)
    return _temporal_at_start(f, world, start)


def _connective_at_start(f: ast.Formula, world: World, start: dict) -> bool | None:
    """Kleene's three-valued connectives over the operands' truth at instant 0."""

    def at(g: ast.Formula) -> bool | None:
        return _at_start(g, world, start)

    match f:
        case ast.Not(arg):
            value = at(arg)
            return None if value is None else not value
        case ast.And(left, right):
            a, b = at(left), at(right)
            return False if False in (a, b) else (True if a and b else None)
        case ast.Or(left, right):
            a, b = at(left), at(right)
            return True if True in (a, b) else (False if a is False and b is False else None)
        case ast.Implies(left, right):
            return at(ast.Or(ast.Not(left), right))
    return None


def _temporal_at_start(f: ast.Formula, world: World, start: dict) -> bool | None:
    """A temporal operator at instant 0: what its window's first instant, or the lack of a past, decides."""

    def at(g: ast.Formula) -> bool | None:
        return _at_start(g, world, start)

    match f:
        case ast.Always(arg, bound) if bound is None or bound.lo == 0:
            return False if at(arg) is False else None
        case ast.Eventually(arg, bound) if bound is None or bound.lo == 0:
            return True if at(arg) else None
        case ast.Until(left, right, bound) if not isinstance(left, ast.Task):
            a, b = at(left), at(right)
            if bound is None or bound.lo == 0:
                return True if b else (False if a is False and b is False else None)
            return False if a is False else None
        case ast.Prev():
            return False  # strong previous: there is no instant before 0
        case ast.Since(_, right, bound):
            return at(right) if bound is None or bound.lo == 0 else False
    return None


def _false_at_start(mission: ast.Mission, world: World) -> list[str]:
    start = _start_plan(world)
    if _at_start(mission.formula, world, start) is not False:
        return []
    where = f"the start {format_point(world.robot.start)}"
    reasons = []
    for part in ast.conjuncts(mission.formula):
        if _at_start(part, world, start) is not False:
            continue
        text = format_formula(part)
        if isinstance(part, ast.Until) and any(isinstance(n, ast.Task) for n in part.left.walk()):
            reasons.append(
                f"'{text}' is false at instant 0: a standard U needs its left side at every instant before its right, "
                "and task atoms hold only at the instant a step ends, never at 0; for tasks in an order write a chain "
                "of bare tasks (T1 U T2), or put the left side under F"
            )
        elif isinstance(part, ast.Task):
            reasons.append(f"'{text}' is a bare task, which would have to hold at instant 0: write 'F {text}'")
        else:
            reasons.append(f"'{text}' is false at instant 0, at {where}")
    return reasons or [f"the mission is false at instant 0, at {where}"]


def _impossible_headings(mission: ast.Mission, world: World) -> dict[ast.Formula, str]:
    """Relations on theta alone that no heading of the world's heading set satisfies, each with its reason."""
    headings = world.headings()
    reasons = {}
    for node in sorted({n for n in mission.formula.walk() if isinstance(n, ast.Relation)}, key=format_formula):
        variables = {s.var.name for s, _ in node.lhs.coefs + node.rhs.coefs}
        if variables != {"theta"}:
            continue
        if not any(_holds_with_heading(node, world, h) for h in headings):
            listed = ", ".join(f"{h:g}" for h in headings)
            reasons[node] = f"'{format_formula(node)}' never holds: a heading is one of {{{listed}}} (the world's heading set)"
    return reasons


def _holds_with_heading(relation: ast.Relation, world: World, heading: float) -> bool:
    start = _start_plan(world)
    start["waypoints"][0]["theta"] = heading
    return truth_values(relation, world, start)[0]


def _deadlines_too_near(formula: ast.Formula, world: World) -> list[str]:
    """A place the mission must reach by a deadline, as a conjunct (``F[a,b] GoTo(p)``, ``φ U[a,b] in(r)``,
    ``at(p)``, ``home``), more steps away than the deadline; or a place it must reach at all
    (``F in(r)``), that no steps reach."""
    reasons = []
    obstacles = [r for _, r in world.inflated_obstacles()]
    for part in ast.conjuncts(formula):
        match part:
            case ast.Eventually(target, bound) | ast.Until(_, target, bound) if not _is_task_chain(part):
                place = _place_of(target, world)
            case _:
                continue
        if place is None:
            continue
        from .links import UNREACHABLE, fewest_steps_to  # numpy: only for missions with such a place

        deadline = None if bound is None else bound.hi
        most = SEARCHED_STEPS if deadline is None else max(deadline, SEARCHED_STEPS)
        needed = fewest_steps_to(world.robot.start, place, world.workspace, obstacles, most)
        if needed == UNREACHABLE and isinstance(target, ast.Task):
            continue  # a task that can never complete has its own reason (infeasibility_reasons)
        if needed == UNREACHABLE:
            reasons.append(
                f"{format_formula(target)} can never hold: no steps from the start reach it (walled off, or inside the clearance of obstacles)"
            )
        elif needed is not None and deadline is not None and needed > deadline:
            count = f"more than {most}" if needed > most else f"at least {needed}"
            reasons.append(
                f"{format_formula(target)} needs {count} steps from the start (straight steps that keep the "
                f"side rule), but {format_formula(part)} allows {deadline}"
            )
    reasons.extend(_chain_windows_too_short(formula, world, obstacles))
    return reasons


def _chain_windows_too_short(formula: ast.Formula, world: World, obstacles: list) -> list[str]:
    """``PickUp[j] U[a,b] DropOff[j, p]`` as a conjunct (or under F): the first pick-up finds j where the
    world puts it, and the drop at p needs the GoTo steps between the two poses plus the drop itself."""
    reasons = []
    for part in ast.conjuncts(formula):
        chain = part.arg if isinstance(part, ast.Eventually) and part.bound is None else part
        if not (_is_task_chain(chain) and chain.bound is not None and isinstance(chain.left, ast.PickUp)):
            continue
        drop = chain.right.left if _is_task_chain(chain.right) else chain.right
        if not (isinstance(drop, ast.DropOff) and drop.obj == chain.left.obj and drop.target is not None):
            continue
        from .links import UNREACHABLE, fewest_steps_to  # numpy: only for such a window

        obj = chain.left.obj
        picks = [p for _, p in world.poses_in_front(obj, world.object(obj).position)]
        drops = [p for _, p in world.poses_in_front(obj, world.point(ast.place(drop.target)))]
        found = [
            fewest_steps_to(p, (q[0], q[0], q[1], q[1]), world.workspace, obstacles, chain.bound.hi) for p in picks for q in drops
        ]
        if None in found or not found or min(found) >= UNREACHABLE:  # an unreachable pose has its own reason
            continue
        needed = min(found) + 1  # and the drop-off step itself
        if needed > chain.bound.hi:
            reasons.append(
                f"{format_formula(drop)} needs at least {needed} steps after {format_formula(chain.left)} (the GoTo steps "
                f"between their poses and the drop itself), but the window [{chain.bound.lo}, {chain.bound.hi}] allows {chain.bound.hi}"
            )
    return reasons


def _is_task_chain(f: ast.Formula) -> bool:
    return isinstance(f, ast.Until) and isinstance(f.left, ast.Task)


def _kept_out(formula: ast.Formula, world: World) -> list[str]:
    """A place the mission must reach (a conjunct ``F ...``) inside a region it keeps out of (a conjunct
    ``G !in(r)``, or ``G !through(r)`` for a point in r's interior)."""
    parts = ast.conjuncts(formula)
    outside = {p.arg.arg.region: "in" for p in parts if _always_outside(p)}
    outside |= {
        p.arg.arg.region: "through"
        for p in parts
        if isinstance(p, ast.Always) and p.bound is None and isinstance(p.arg, ast.Not) and isinstance(p.arg.arg, ast.Through)
    }
    reasons = []
    for part in parts:
        if not isinstance(part, ast.Eventually) or (place := _place_of(part.arg, world)) is None:
            continue
        for name, how in outside.items():
            r = world.regions[name]
            if how == "in":  # every point of the place in the closed region
                inside = r.x.lo <= place[0] and place[1] <= r.x.hi and r.y.lo <= place[2] and place[3] <= r.y.hi
            else:  # every point of the place in the open region: reaching it enters the interior
                inside = r.x.lo < place[0] and place[1] < r.x.hi and r.y.lo < place[2] and place[3] < r.y.hi
            if inside:
                reasons.append(f"{format_formula(part.arg)} lies inside {name}, which 'G !{how}({name})' keeps the robot out of")
    return reasons


def _place_of(f: ast.Formula, world: World) -> tuple[float, float, float, float] | None:
    match f:
        case ast.GoTo(target) | ast.At(target):
            x, y = world.point(ast.place(target))
        case ast.GoHome() | ast.Home():
            x, y = world.robot.home_point
        case ast.In(region):
            r = world.regions[region]
            return (r.x.lo, r.x.hi, r.y.lo, r.y.hi)
        case _:
            return None
    return (x, x, y, y)
