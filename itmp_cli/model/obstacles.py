"""The side rule per obstacle, robot and step, added lazily: only the obstacles a plan runs into; and the
rule that keeps every two robots apart, added at once.

Leaving out rows only relaxes the model, so a plan that breaks no left-out obstacle's side rule is
a plan of the full model too (docs/encoding.md, "Lazy obstacles").
"""

from __future__ import annotations

import itertools

from ..oracle.geometry import side_rule_holds
from ..world import Rect, World
from .auxiliaries import Auxiliaries
from .core import LinExpr, Literal, Model, Var, ge, le
from .dynamics import Fleet, State


class Obstacles:
    """The world's inflated obstacles (per robot: inflated by its own clearance), and which of them have
    side-rule rows in the model. An obstacle is added for every robot at once."""

    def __init__(self, model: Model, world: World, fleet: Fleet, auxiliaries: Auxiliaries):
        self.model, self.world, self.fleet, self.auxiliaries = model, world, fleet, auxiliaries
        self.rects_of: list[dict[str, Rect]] = [self._rects(st) for st in fleet.robots]
        self.rects: dict[str, Rect] = self.rects_of[0]
        """The first robot's inflated obstacles by name (every robot has the same names)."""
        self.active: set[str] = set()
        """Obstacles whose side-rule rows are in the model."""

    def _rects(self, st: State) -> dict[str, Rect]:
        """Every blocking object is modelled (planning/attempt.py), so the fixed ones are the world's."""
        return dict(self.world.inflated_obstacles(st.robot))

    def add(self, name: str) -> None:
        """Side rule for one obstacle: both ends of every step of every robot on one side of it, inflated."""
        if name in self.active:
            return
        self.active.add(name)
        for st, rects in zip(self.fleet.robots, self.rects_of):
            self._add_for(st, name, rects[name])

    def _add_for(self, st: State, name: str, r: Rect) -> None:
        m, ws = self.model, self.world.workspace
        if r.x.hi <= ws.x.lo or r.x.lo >= ws.x.hi or r.y.hi <= ws.y.lo or r.y.lo >= ws.y.hi:
            return  # entirely outside the workspace: no pose can reach its interior
        x, y = st.x, st.y
        for s in range(1, st.K + 1):
            sides = []
            for side, (coords, bound, below) in {
                "left": (x, r.x.lo, True),
                "right": (x, r.x.hi, False),
                "below": (y, r.y.lo, True),
                "above": (y, r.y.hi, False),
            }.items():
                ends = (
                    [le(coords[s - 1], bound), le(coords[s], bound)]
                    if below
                    else [ge(coords[s - 1], bound), ge(coords[s], bound)]
                )
                if any(c.never_true() for c in ends):
                    continue
                b = m.binary(f"{st.prefix}side_{name}_{side}_{s}")
                for c in ends:
                    m.implies(Literal(b), c)
                sides.append((b, ends))
            m.clause(Literal(b) for b, _ in sides)
            self.auxiliaries.sides.append(sides)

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
                for s in range(1, fleet.K + 1):
                    sides = []
                    for side, (coords, centre, below) in {
                        "left": (st.x, ox[s], True),
                        "right": (st.x, ox[s], False),
                        "below": (st.y, oy[s], True),
                        "above": (st.y, oy[s], False),
                    }.items():
                        ends = [le(coords[t], centre - half) if below else ge(coords[t], centre + half) for t in (s - 1, s)]
                        b = m.binary(f"{st.prefix}clear_{j}_{side}_{s}")
                        for c in ends:
                            m.implies(Literal(b), c)
                        sides.append((b, ends))
                    # or some robot holds it before or after the step: then it is no obstacle
                    held = ge(LinExpr.build([(v, 1.0) for v, k in carries if k in (s - 1, s)]), 1)
                    excused = m.binary(f"{st.prefix}held_{j}_{s}")
                    m.implies(Literal(excused), held)
                    sides.append((excused, [held]))
                    m.clause(Literal(b) for b, _ in sides)
                    self.auxiliaries.sides.append(sides)

    def add_separation(self) -> None:
        """Every two robots, at both ends of every step, apart along one axis by half the sum of their sizes,
        the same axis and order at both ends: their relative position moves linearly during the step (both
        move in a straight line in the same time), so it then stays on that side throughout."""
        m = self.model
        for a, b in itertools.combinations(self.fleet.robots, 2):
            gap = (a.robot.size + b.robot.size) / 2
            for s in range(1, self.fleet.K + 1):
                sides = []
                for side, (ca, cb, sign) in {
                    "left": (a.x, b.x, 1.0),
                    "right": (a.x, b.x, -1.0),
                    "below": (a.y, b.y, 1.0),
                    "above": (a.y, b.y, -1.0),
                }.items():
                    # left: a's x at most b's x - gap (sign 1); right: a's x at least b's x + gap (sign -1)
                    ends = [le((ca[t] - cb[t]) * sign, -gap) for t in (s - 1, s)]
                    if any(c.never_true() for c in ends):
                        continue
                    v = m.binary(f"apart_{a.robot.name}_{b.robot.name}_{side}_{s}")
                    for c in ends:
                        m.implies(Literal(v), c)
                    sides.append((v, ends))
                m.clause(Literal(v) for v, _ in sides)
                self.auxiliaries.sides.append(sides)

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
            for s in range(1, st.K + 1):
                a = (values[x[s - 1]], values[y[s - 1]])
                b = (values[x[s]], values[y[s]])
                hits.update(name for name, r in rects.items() if name not in self.active and not side_rule_holds(a, b, r))
        return sorted(hits)
