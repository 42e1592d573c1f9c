"""The side rule per obstacle, robot and step, added lazily: only the obstacles a plan runs into; and the
rule that keeps every two robots apart, added at once.

Leaving out rows only relaxes the model, so a plan that breaks no left-out obstacle's side rule is
a plan of the full model too (docs/encoding.md, "Lazy obstacles").
"""

from __future__ import annotations

import itertools

from ..world import ConvexPolygon, Rect, World
from .auxiliaries import Auxiliaries
from .cargo import grown_at, growth
from .core import Constraint, LinExpr, Literal, Model, Var, ge, le
from .dynamics import Fleet, State
from .siderule import side_rule_holds


def one_side(
    model: Model,
    auxiliaries: Auxiliaries,
    sides: dict[str, list[Constraint]],
    named: tuple[str, str],
    unless: tuple[Var, list[Constraint]] | None = None,
) -> None:
    """The side rule's clause: one of ``sides`` holds, each a binary (named ``head + side + tail`` from
    ``named``) implying its rows (a
    side the bounds rule out gets none), or else ``unless``, a literal implying its own rows. Recorded for
    completing a start, ``unless`` last, so a start sets it only where no side holds."""
    options: list[tuple[Var, list[Constraint]]] = []
    for side, rows in sides.items():
        if any(c.never_true() for c in rows):
            continue
        options.append((model.binary(named[0] + side + named[1]), rows))
    if unless is not None:
        options.append(unless)
    for var, rows in options:
        for c in rows:
            model.implies(Literal(var), c)
    model.clause(Literal(var) for var, _ in options)
    auxiliaries.sides.append(options)


def box_sides(
    st: State, s: int, box: Rect | ConvexPolygon | tuple, grow: tuple[LinExpr, LinExpr] | None = None
) -> dict[str, list[Constraint]]:
    """The sides of the side rule for step ``s`` against a box (a Rect, or (x_lo, x_hi, y_lo, y_hi) whose
    bounds may be expressions): both ends left of it, right of it, below it or above it; or against a
    convex polygon: both ends in one edge's closed outer half-plane ``nx·x + ny·y >= offset``, a side per
    edge (``e0``, ``e1``, ... counter-clockwise). ``grow``: each end's extra inflation (the carrying
    envelope, model/cargo.py), by default none."""
    ends = (s - 1, s)
    g = dict(zip(ends, grow if grow is not None else (LinExpr(), LinExpr())))
    if isinstance(box, ConvexPolygon):
        return {
            f"e{i}": [ge(st.x[t] * nx + st.y[t] * ny - g[t] * (abs(nx) + abs(ny)), offset) for t in ends]
            for i, (nx, ny, offset) in enumerate(box.edges)
        }
    x_lo, x_hi, y_lo, y_hi = (box.x.lo, box.x.hi, box.y.lo, box.y.hi) if isinstance(box, Rect) else box
    return {
        "left": [le(st.x[t] + g[t], x_lo) for t in ends],
        "right": [ge(st.x[t] - g[t], x_hi) for t in ends],
        "below": [le(st.y[t] + g[t], y_lo) for t in ends],
        "above": [ge(st.y[t] - g[t], y_hi) for t in ends],
    }


class Obstacles:
    """The world's inflated obstacles (per robot: inflated by its own clearance), and which of them have
    side-rule rows in the model. An obstacle is added for every robot at once."""

    def __init__(self, model: Model, world: World, fleet: Fleet, auxiliaries: Auxiliaries):
        self.model, self.world, self.fleet, self.auxiliaries = model, world, fleet, auxiliaries
        self.rects_of: list[dict[str, Rect | ConvexPolygon]] = [self._rects(st) for st in fleet.robots]
        self.rects: dict[str, Rect | ConvexPolygon] = self.rects_of[0]
        """The first robot's inflated obstacles by name, rectangles and polygons (every robot has the same names)."""
        self.active: set[str] = set()
        """Obstacles whose side-rule rows are in the model."""
        if any(isinstance(r, ConvexPolygon) and not r.axis_aligned and self._meets_workspace(r) for r in self.rects.values()):
            # a slanted edge's row meets others off any grid the model's numbers span (docs/encoding.md)
            model.grid_exact = False

    def _rects(self, st: State) -> dict[str, Rect | ConvexPolygon]:
        """Every blocking object is modelled (planning/attempt.py), so the fixed ones are the world's."""
        return dict(self.world.inflated_obstacles(st.robot)) | dict(self.world.inflated_polygons(st.robot))

    def _meets_workspace(self, r: Rect | ConvexPolygon) -> bool:
        """Whether the obstacle's interior can meet the workspace (by its bounding box)."""
        ws = self.world.workspace
        x_lo, x_hi, y_lo, y_hi = r.box if isinstance(r, ConvexPolygon) else (r.x.lo, r.x.hi, r.y.lo, r.y.hi)
        return not (x_hi <= ws.x.lo or x_lo >= ws.x.hi or y_hi <= ws.y.lo or y_lo >= ws.y.hi)

    def add(self, name: str) -> None:
        """Side rule for one obstacle: both ends of every step of every robot on one side of it, inflated."""
        if name in self.active:
            return
        self.active.add(name)
        for st, rects in zip(self.fleet.robots, self.rects_of):
            self._add_for(st, name, rects[name])

    def _add_for(self, st: State, name: str, r: Rect | ConvexPolygon) -> None:
        m = self.model
        if not self._meets_workspace(r):
            return  # entirely outside the workspace: no pose can reach its interior
        grow = [growth(self.world, st, t, st.robot.clearance) for t in range(st.K + 1)]
        for s in range(1, st.K + 1):
            sides = box_sides(st, s, r, (grow[s - 1], grow[s]))
            one_side(m, self.auxiliaries, sides, (f"{st.prefix}side_{name}_", f"_{s}"))

    def add_moving(self) -> None:
        """Blocking objects: every step of every robot during which no robot holds the object keeps the side
        rule against its body box where it lies, which moves with the object's variables. All steps, at once:
        objects are few, and the lazy loop only knows fixed rectangles."""
        m, fleet = self.model, self.fleet
        for j in fleet.objects:
            o = self.world.object(j)
            if not o.blocks:
                continue
            ox, oy = fleet.ox[j], fleet.oy[j]
            carries = [(st.carry[j][k], k) for st in fleet.robots for k in range(fleet.K + 1)]
            for st in fleet.robots:
                half = (o.size or 0.0) / 2 + st.robot.size / 2
                # a load of its own keeps out too: its envelope beyond half the robot's side (no margin)
                grow = [growth(self.world, st, t, st.robot.size / 2) for t in range(fleet.K + 1)]
                for s in range(1, fleet.K + 1):
                    # the box round where the object lies at s (where it lay at s-1 unless someone held it)
                    box = (ox[s] - half, ox[s] + half, oy[s] - half, oy[s] + half)
                    # or some robot holds it before or after the step: then it is no obstacle
                    held = ge(LinExpr.build([(v, 1.0) for v, k in carries if k in (s - 1, s)]), 1)
                    one_side(
                        m,
                        self.auxiliaries,
                        box_sides(st, s, box, (grow[s - 1], grow[s])),
                        (f"{st.prefix}clear_{j}_", f"_{s}"),
                        (m.binary(f"{st.prefix}held_{j}_{s}"), [held]),
                    )

    def add_separation(self) -> None:
        """Every two robots, at both ends of every step, apart along one axis by half the sum of their sizes,
        the same axis and order at both ends: their relative position moves linearly during the step (both
        move in a straight line in the same time), so it then stays on that side throughout."""
        m = self.model
        for a, b in itertools.combinations(self.fleet.robots, 2):
            gap = (a.robot.size + b.robot.size) / 2
            for s in range(1, self.fleet.K + 1):
                sides = {
                    # left: a's x at most b's x - gap (sign 1); right: a's x at least b's x + gap (sign -1)
                    side: [le((ca[t] - cb[t]) * sign, -gap) for t in (s - 1, s)]
                    for side, (ca, cb, sign) in {
                        "left": (a.x, b.x, 1.0),
                        "right": (a.x, b.x, -1.0),
                        "below": (a.y, b.y, 1.0),
                        "above": (a.y, b.y, -1.0),
                    }.items()
                }
                one_side(m, self.auxiliaries, sides, (f"apart_{a.robot.name}_{b.robot.name}_", f"_{s}"))

    def add_all(self) -> None:
        for name in self.rects:
            self.add(name)

    def collisions(self, values: dict[Var, float]) -> list[str]:
        """Obstacles not yet in the model whose side rule some step of the solution breaks, sorted.

        Testing the side rule, not mere contact, makes the lazy model converge to the eager one:
        the answer (a plan, or none) is then the eager model's whatever path the solver took.
        """
        hits = set()
        for st, rects in zip(self.fleet.robots, self.rects_of):
            x, y = st.x, st.y
            grown = [grown_at(self.world, st, values, t, st.robot.clearance) for t in range(st.K + 1)]
            for s in range(1, st.K + 1):
                a = (values[x[s - 1]], values[y[s - 1]])
                b = (values[x[s]], values[y[s]])
                # a moving step holds one load throughout; a handling step stays put, so the larger envelope
                # of its two ends flags at least what its rows break (a flag too many only adds true rows)
                d = max(grown[s - 1], grown[s])
                hits.update(
                    name
                    for name, r in rects.items()
                    if name not in self.active and not side_rule_holds(a, b, r.inflated(d) if d else r)
                )
        return sorted(hits)
