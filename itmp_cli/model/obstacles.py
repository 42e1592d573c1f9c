"""The side rule per obstacle and step, added lazily: only the obstacles a plan runs into.

Leaving out rows only relaxes the model, so a plan that breaks no left-out obstacle's side rule is
a plan of the full model too (docs/encoding.md, "Lazy obstacles").
"""

from __future__ import annotations

from ..oracle.geometry import side_rule_holds
from ..world import Rect, World
from .auxiliaries import Auxiliaries
from .core import LinExpr, Literal, Model, Var, ge, le
from .dynamics import State


class Obstacles:
    """The world's inflated obstacles, and which of them have side-rule rows in the model."""

    def __init__(self, model: Model, world: World, state: State, auxiliaries: Auxiliaries):
        self.model, self.world, self.state, self.auxiliaries = model, world, state, auxiliaries
        self.rects: dict[str, Rect] = dict(world.inflated_obstacles())
        self.active: set[str] = set()
        """Obstacles whose side-rule rows are in the model."""

    def add(self, name: str) -> None:
        """Side rule for one obstacle: both ends of every step on one side of it, inflated."""
        m, ws, r = self.model, self.world.workspace, self.rects[name]
        if name in self.active:
            return
        self.active.add(name)
        if r.x.hi <= ws.x.lo or r.x.lo >= ws.x.hi or r.y.hi <= ws.y.lo or r.y.lo >= ws.y.hi:
            return  # entirely outside the workspace: no pose can reach its interior
        x, y = self.state.x, self.state.y
        for s in range(1, self.state.K + 1):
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
                b = m.binary(f"side_{name}_{side}_{s}")
                for c in ends:
                    m.implies(Literal(b), c)
                sides.append((b, ends))
            m.clause(Literal(b) for b, _ in sides)
            self.auxiliaries.sides.append(sides)

    def add_moving(self) -> None:
        """Blocking objects the mission handles: every step during which one is not carried keeps the side
        rule against its body box where it lies, which moves with the object's variables. All steps, at once:
        objects are few, and the lazy loop only knows fixed rectangles."""
        m, st = self.model, self.state
        for j in st.objects:
            o = self.world.object(j)
            if not o.blocks:
                continue
            half = (o.size or 0.0) / 2 + self.world.robot.size / 2
            for s in range(1, st.K + 1):
                ox, oy = st.ox[j][s], st.oy[j][s]
                sides = []
                for side, (coords, centre, below) in {
                    "left": (st.x, ox, True),
                    "right": (st.x, ox, False),
                    "below": (st.y, oy, True),
                    "above": (st.y, oy, False),
                }.items():
                    ends = [le(coords[t], centre - half) if below else ge(coords[t], centre + half) for t in (s - 1, s)]
                    b = m.binary(f"clear_{j}_{side}_{s}")
                    for c in ends:
                        m.implies(Literal(b), c)
                    sides.append((b, ends))
                held = ge(LinExpr.build([(st.carry[j][s - 1], 1.0), (st.carry[j][s], 1.0)]), 1)  # or carried: no box
                excused = m.binary(f"held_{j}_{s}")
                m.implies(Literal(excused), held)
                sides.append((excused, [held]))
                m.clause(Literal(b) for b, _ in sides)
                self.auxiliaries.sides.append(sides)

    def add_all(self) -> None:
        for name in self.rects:
            self.add(name)

    def collisions(self, values: dict[Var, float]) -> list[str]:
        """Obstacles not yet in the model whose side rule some step of the solution breaks, sorted.

        Testing the side rule, not mere contact, makes the lazy model converge to the eager one:
        the answer (a plan, or none) is then the eager model's whatever path the solver took.
        """
        x, y = self.state.x, self.state.y
        hits = set()
        for s in range(1, self.state.K + 1):
            a = (values[x[s - 1]], values[y[s - 1]])
            b = (values[x[s]], values[y[s]])
            hits.update(name for name, r in self.rects.items() if name not in self.active and not side_rule_holds(a, b, r))
        return sorted(hits)
