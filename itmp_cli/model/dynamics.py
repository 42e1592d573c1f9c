"""The robots' state per instant and what each primitive does to it (docs/encoding.md, "Dynamics").

``State`` holds one robot's arrays (pose, heading, the primitive of each step, what it carries);
``Fleet`` holds every robot's, on the same instants, and the objects they share. A one-robot world is
a fleet of one, whose variables keep their plain names (``x_3``); with several robots each name starts
with the robot's id (``r1_x_3``).
"""

from __future__ import annotations

from ..plan import Primitive
from ..world import Robot, World, normalise_heading
from .core import LinExpr, Literal, Model, Var, eq, le


def step_kind(primitive: str, obj: int | None) -> str:
    """The key of a step's primitive binary: ``GoTo``, ``Stay``, ``PickUp_3``, ``DropOff_3``."""
    return primitive if obj is None else f"{primitive}_{obj}"


class State:
    """Per-instant variables of one robot: ``x[k]``, ``y[k]``, ``h[k][i]`` (heading i), ``step[s][kind]``
    (the primitive of the step ending at s), ``carry[j][k]``; ``ox[j][k]``, ``oy[j][k]`` are the objects'
    positions, shared by the fleet. ``carriable``: the objects a pick-up may take (the others have no
    PickUp or DropOff binaries)."""

    def __init__(
        self, model: Model, world: World, horizon: int, objects: list[int], carriable: list[int], robot: Robot, prefix: str = ""
    ):
        self.model, self.world, self.K, self.objects, self.carriable = model, world, horizon, objects, carriable
        self.robot, self.prefix = robot, prefix
        self.headings = world.headings()
        self.x: list[Var] = []
        self.y: list[Var] = []
        self.h: list[list[Var]] = []
        self.theta: list[LinExpr] = []
        self.step: list[dict[str, Var] | None] = []
        self.carry: dict[int, list[Var]] = {}
        self.ox: dict[int, list[Var]] = {}
        self.oy: dict[int, list[Var]] = {}

    def add_pose(self) -> None:
        """Position within the workspace, one heading of the world's set per instant, the start pose."""
        m, w, K, p = self.model, self.world, self.K, self.prefix
        ws, start = w.workspace, self.robot.start
        self.x = [m.var(f"{p}x_{k}", ws.x.lo, ws.x.hi) for k in range(K + 1)]
        self.y = [m.var(f"{p}y_{k}", ws.y.lo, ws.y.hi) for k in range(K + 1)]
        m.add(eq(self.x[0], start[0]))
        m.add(eq(self.y[0], start[1]))
        self.h = [[m.binary(f"{p}heading_{k}_{int(t)}") for t in self.headings] for k in range(K + 1)]
        for k in range(K + 1):
            m.add(eq(LinExpr.build((v, 1.0) for v in self.h[k]), 1))
        m.add(eq(self.h[0][self.headings.index(normalise_heading(self.robot.heading))], 1))
        self.theta = [LinExpr.build(zip(self.h[k], self.headings)) for k in range(K + 1)]

    def add_primitives(self) -> None:
        """One primitive per step; only GoTo moves or turns the robot."""
        m, K = self.model, self.K
        kinds = [Primitive.GOTO, Primitive.STAY] + [
            step_kind(p, j) for j in self.carriable for p in (Primitive.PICKUP, Primitive.DROPOFF)
        ]
        self.step = [None] + [{str(kind): m.binary(f"{self.prefix}{kind}_{s}") for kind in kinds} for s in range(1, K + 1)]
        for s in range(1, K + 1):
            m.add(eq(LinExpr.build((v, 1.0) for v in self.step[s].values()), 1))
            not_moving = ~Literal(self.step[s][Primitive.GOTO])
            m.implies(not_moving, eq(self.x[s], self.x[s - 1]))
            m.implies(not_moving, eq(self.y[s], self.y[s - 1]))
            for i in range(len(self.headings)):
                m.implies(not_moving, eq(self.h[s][i], self.h[s - 1][i]))

    def front(self, j: int, k: int) -> tuple[LinExpr, LinExpr]:
        """Where this robot holds object ``j`` at instant ``k``: its reference point plus the heading's offset."""
        offsets = [self.world.front_offset(j, t, self.robot) for t in self.headings]
        fx = LinExpr.build([(self.x[k], 1.0)] + [(self.h[k][i], offsets[i][0]) for i in range(len(offsets))])
        fy = LinExpr.build([(self.y[k], 1.0)] + [(self.h[k][i], offsets[i][1]) for i in range(len(offsets))])
        return fx, fy


class Fleet:
    """Every robot's ``State`` on shared instants, and the objects: where each lies, who carries it.

    ``pickups``: per object, how many pick-ups all robots together may make, None for as many as a plan
    likes (docs/semantics.md, "Objects move when the mission asks"); an object absent from it never."""

    def __init__(self, model: Model, world: World, horizon: int, objects: list[int], pickups: dict[int, int | None]):
        self.model, self.world, self.K, self.objects, self.pickups = model, world, horizon, objects, pickups
        self.headings = world.headings()
        several = len(world.robots) > 1
        self.carriable = [j for j in objects if pickups.get(j, 0) != 0]
        """The objects some pick-up may take."""
        self.robots = [
            State(model, world, horizon, objects, self.carriable, r, f"{r.name}_" if several else "") for r in world.robots
        ]
        self.ox: dict[int, list[Var]] = {}
        self.oy: dict[int, list[Var]] = {}
        self.held: dict[tuple[int, int], Var] = {}
        """With several robots, (object, instant) → whether some robot holds it then (the sum of their carries)."""

    def build(self) -> Fleet:
        for state in self.robots:
            state.add_pose()
            state.add_primitives()
        self.add_objects()
        self.add_pickup_limits()
        return self

    def robot(self, name: str) -> State:
        """The state of the robot with id ``name``; "" is the robot of a one-robot world."""
        if not name and len(self.robots) == 1:
            return self.robots[0]
        for state in self.robots:
            if state.robot.name == name:
                return state
        raise KeyError(name)

    def add_objects(self) -> None:
        """Objects lie still unless carried; a carried one is in front of its robot; a pick-up needs the robot
        posed in front of the object, facing it from an allowed heading, and nobody else holding it; one load
        per robot, one robot per object."""
        m, K = self.model, self.K
        for st in self.robots:
            st.carry = {j: [m.binary(f"{st.prefix}carry_{j}_{k}") for k in range(K + 1)] for j in self.objects}
        for j in self.objects:
            self._object_variables(j)
            if j not in self.carriable:  # never picked up: never carried, it lies where it lies
                self._lying_still(j)
                continue
            forbidden = [i for i, t in enumerate(self.headings) if t not in self.world.object(j).approach]
            for k in range(K + 1):
                for st in self.robots:
                    self._handling_rows(st, j, k, forbidden)
                if k < K:
                    self._still_unless_held(j, k)
        for st in self.robots:
            for k in range(K + 1):
                if self.objects:
                    m.add(le(LinExpr.build((st.carry[j][k], 1.0) for j in self.objects), 1))

    def _object_variables(self, j: int) -> None:
        """Object j's position per instant, bounded by where a carried load can be, starting where it lies."""
        m, w, K = self.model, self.world, self.K
        ws, o = w.workspace, w.object(j)
        c = max(r.size for r in w.robots) / 2 + (o.size or 0.0) / 2  # a carried object lies this far ahead of a pose
        px, py = o.position
        self.ox[j] = [m.var(f"obj_{j}_x_{k}", min(ws.x.lo - c, px), max(ws.x.hi + c, px)) for k in range(K + 1)]
        self.oy[j] = [m.var(f"obj_{j}_y_{k}", min(ws.y.lo - c, py), max(ws.y.hi + c, py)) for k in range(K + 1)]
        for st in self.robots:
            st.ox, st.oy = self.ox, self.oy
        m.add(eq(self.ox[j][0], px))
        m.add(eq(self.oy[j][0], py))
        for st in self.robots:
            m.add(eq(st.carry[j][0], 0))

    def _lying_still(self, j: int) -> None:
        """An object no plan may pick up: where it lies at every instant, carried by nobody."""
        m = self.model
        px, py = self.world.object(j).position
        for k in range(1, self.K + 1):
            m.add(eq(self.ox[j][k], px))
            m.add(eq(self.oy[j][k], py))
            for st in self.robots:
                m.add(eq(st.carry[j][k], 0))

    def _handling_rows(self, st: State, j: int, k: int, forbidden: list[int]) -> None:
        """At instant k: a carried j is in front of robot st; in the step after k, the carrying flow, and a
        pick-up posed in front of j from an allowed heading, of what no other robot holds."""
        m = self.model
        front_x, front_y = st.front(j, k)
        carried = Literal(st.carry[j][k])
        m.implies(carried, eq(self.ox[j][k], front_x))
        m.implies(carried, eq(self.oy[j][k], front_y))
        if k == self.K:
            return
        s = k + 1
        pick, drop = st.step[s][step_kind(Primitive.PICKUP, j)], st.step[s][step_kind(Primitive.DROPOFF, j)]
        # carrying flow: a pick-up adds j, a drop-off removes it; nothing else changes it
        m.add(eq(LinExpr.build([(st.carry[j][s], 1.0), (st.carry[j][k], -1.0), (pick, -1.0), (drop, 1.0)]), 0))
        # posed in front of j, facing it from an allowed heading
        m.implies(Literal(pick), eq(self.ox[j][k], front_x))
        m.implies(Literal(pick), eq(self.oy[j][k], front_y))
        if forbidden:
            m.add(le(LinExpr.build([(st.h[k][i], 1.0) for i in forbidden] + [(pick, 1.0), (drop, 1.0)]), 1))
        # a handover: a robot picks up only what no other robot holds
        for other in self.robots:
            if other is not st:
                m.add(le(LinExpr.build([(pick, 1.0), (other.carry[j][k], 1.0)]), 1))

    def _still_unless_held(self, j: int, k: int) -> None:
        """An object no robot holds after the step k -> k+1 did not move during it."""
        m, s = self.model, k + 1
        if len(self.robots) == 1:
            held = Literal(self.robots[0].carry[j][s])
        else:  # by whom: at most one robot holds it (custody), so the sum is 0 or 1
            held = Literal(m.binary(f"held_{j}_{s}"))
            self.held[j, s] = held.var
            m.add(eq(LinExpr.build([(held.var, 1.0)] + [(st.carry[j][s], -1.0) for st in self.robots]), 0))
        m.implies(~held, eq(self.ox[j][s], self.ox[j][k]))
        m.implies(~held, eq(self.oy[j][s], self.oy[j][k]))

    def add_pickup_limits(self) -> None:
        """All robots together pick each object up at most as often as ``pickups`` allows (a bound the steps
        cannot reach adds no row)."""
        for j in self.carriable:
            limit = self.pickups[j]
            if limit is None:
                continue
            picks = [(st.step[s][step_kind(Primitive.PICKUP, j)], 1.0) for st in self.robots for s in range(1, self.K + 1)]
            self.model.add(le(LinExpr.build(picks), limit))
