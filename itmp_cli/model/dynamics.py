"""The robot's state per instant and what each primitive does to it (docs/encoding.md, "Dynamics").

One method per part: the pose (position and heading), the primitive of each step, and the objects
(carried or lying still). The arrays are what every other part of the encoding reads.
"""

from __future__ import annotations

from ..plan import Primitive
from ..world import World, normalise_heading
from .core import LinExpr, Literal, Model, Var, eq, le


def step_kind(primitive: str, obj: int | None) -> str:
    """The key of a step's primitive binary: ``GoTo``, ``Stay``, ``PickUp_3``, ``DropOff_3``."""
    return primitive if obj is None else f"{primitive}_{obj}"


class State:
    """Per-instant variables of one robot and the objects: ``x[k]``, ``y[k]``, ``h[k][i]`` (heading i),
    ``step[s][kind]`` (the primitive of the step ending at s), ``carry[j][k]``, ``ox[j][k]``, ``oy[j][k]``."""

    def __init__(self, model: Model, world: World, horizon: int, objects: list[int]):
        self.model, self.world, self.K, self.objects = model, world, horizon, objects
        self.headings = world.headings()
        self.x: list[Var] = []
        self.y: list[Var] = []
        self.h: list[list[Var]] = []
        self.theta: list[LinExpr] = []
        self.step: list[dict[str, Var] | None] = []
        self.carry: dict[int, list[Var]] = {}
        self.ox: dict[int, list[Var]] = {}
        self.oy: dict[int, list[Var]] = {}

    def build(self) -> State:
        self.add_pose()
        self.add_primitives()
        self.add_objects()
        return self

    def add_pose(self) -> None:
        """Position within the workspace, one heading of the world's set per instant, the start pose."""
        m, w, K = self.model, self.world, self.K
        ws, start = w.workspace, w.robot.start
        self.x = [m.var(f"x_{k}", ws.x.lo, ws.x.hi) for k in range(K + 1)]
        self.y = [m.var(f"y_{k}", ws.y.lo, ws.y.hi) for k in range(K + 1)]
        m.add(eq(self.x[0], start[0]))
        m.add(eq(self.y[0], start[1]))
        self.h = [[m.binary(f"heading_{k}_{int(t)}") for t in self.headings] for k in range(K + 1)]
        for k in range(K + 1):
            m.add(eq(LinExpr.build((v, 1.0) for v in self.h[k]), 1))
        m.add(eq(self.h[0][self.headings.index(normalise_heading(w.robot.heading))], 1))
        self.theta = [LinExpr.build(zip(self.h[k], self.headings)) for k in range(K + 1)]

    def add_primitives(self) -> None:
        """One primitive per step; only GoTo moves or turns the robot."""
        m, K = self.model, self.K
        kinds = [Primitive.GOTO, Primitive.STAY] + [
            step_kind(p, j) for j in self.objects for p in (Primitive.PICKUP, Primitive.DROPOFF)
        ]
        self.step = [None] + [{str(kind): m.binary(f"{kind}_{s}") for kind in kinds} for s in range(1, K + 1)]
        for s in range(1, K + 1):
            m.add(eq(LinExpr.build((v, 1.0) for v in self.step[s].values()), 1))
            not_moving = ~Literal(self.step[s][Primitive.GOTO])
            m.implies(not_moving, eq(self.x[s], self.x[s - 1]))
            m.implies(not_moving, eq(self.y[s], self.y[s - 1]))
            for i in range(len(self.headings)):
                m.implies(not_moving, eq(self.h[s][i], self.h[s - 1][i]))

    def add_objects(self) -> None:
        """Objects lie still unless carried; a carried one is in front of the robot; pick-up and drop-off
        need the robot posed in front of the object, facing it from an allowed heading; one load at a time."""
        m, w, K = self.model, self.world, self.K
        ws = w.workspace
        self.carry = {j: [m.binary(f"carry_{j}_{k}") for k in range(K + 1)] for j in self.objects}
        for j in self.objects:
            o = w.object(j)
            offsets = [w.front_offset(j, t) for t in self.headings]
            c = (w.robot.size + (o.size or 0.0)) / 2  # a carried object lies this far ahead of a pose in the workspace
            px, py = o.position
            self.ox[j] = [m.var(f"obj_{j}_x_{k}", min(ws.x.lo - c, px), max(ws.x.hi + c, px)) for k in range(K + 1)]
            self.oy[j] = [m.var(f"obj_{j}_y_{k}", min(ws.y.lo - c, py), max(ws.y.hi + c, py)) for k in range(K + 1)]
            m.add(eq(self.ox[j][0], px))
            m.add(eq(self.oy[j][0], py))
            m.add(eq(self.carry[j][0], 0))
            forbidden = [i for i, t in enumerate(self.headings) if t not in o.approach]
            for k in range(K + 1):
                front_x = LinExpr.build([(self.x[k], 1.0)] + [(self.h[k][i], offsets[i][0]) for i in range(len(offsets))])
                front_y = LinExpr.build([(self.y[k], 1.0)] + [(self.h[k][i], offsets[i][1]) for i in range(len(offsets))])
                carried = Literal(self.carry[j][k])
                m.implies(carried, eq(self.ox[j][k], front_x))
                m.implies(carried, eq(self.oy[j][k], front_y))
                if k == K:
                    continue
                s = k + 1
                pick, drop = self.step[s][step_kind(Primitive.PICKUP, j)], self.step[s][step_kind(Primitive.DROPOFF, j)]
                # carrying flow: a pick-up adds j, a drop-off removes it; nothing else changes it
                m.add(eq(LinExpr.build([(self.carry[j][s], 1.0), (self.carry[j][k], -1.0), (pick, -1.0), (drop, 1.0)]), 0))
                # posed in front of j, facing it from an allowed heading
                m.implies(Literal(pick), eq(self.ox[j][k], front_x))
                m.implies(Literal(pick), eq(self.oy[j][k], front_y))
                if forbidden:
                    m.add(le(LinExpr.build([(self.h[k][i], 1.0) for i in forbidden] + [(pick, 1.0), (drop, 1.0)]), 1))
                # an object not carried after the step did not move during it
                m.implies(~Literal(self.carry[j][s]), eq(self.ox[j][s], self.ox[j][k]))
                m.implies(~Literal(self.carry[j][s]), eq(self.oy[j][s], self.oy[j][k]))
        for k in range(K + 1):
            if self.objects:
                m.add(le(LinExpr.build((self.carry[j][k], 1.0) for j in self.objects), 1))
