"""Mission + world + horizon -> solver-neutral model (docs/encoding.md explains each part).

``Encoding`` puts the parts together: the state and dynamics (dynamics.py), the obstacles' side rule
(obstacles.py), the objectives (objectives.py) and the formula (formula.py), and reads plans back
(readback.py). It keeps the handles a planner needs and nothing else.
"""

from __future__ import annotations

from ..plan import FORMULATIONS, Waypoint
from ..spec import ast
from ..spec.handling import pickup_limits
from ..world import World
from .auxiliaries import Auxiliaries
from .chance import Chance
from .core import LinExpr, Model, Var, eq
from .dynamics import Fleet, step_kind
from .formula import FormulaEncoder
from .objectives import EuclideanLengths, makespan, manhattan, moving_steps
from .obstacles import Obstacles
from .readback import Traces, start_from, steps_of, traces

SLIDES_BIG_M = 1e6


class Encoding:
    """The model of one horizon, with handles to read a plan back from a solution."""

    def __init__(
        self,
        formula: ast.Formula,
        world: World,
        horizon: int,
        objects: list[int],
        formulation: str = "tight",
        chance: bool = False,
    ):
        """``chance``: model the chance of success (doors, deadline) for an objective or constraint on it."""
        if horizon < 1:
            raise ValueError("the horizon must be at least 1")
        if formulation not in FORMULATIONS:
            raise ValueError(f"unknown formulation {formulation!r}")
        self.formulation, self.world, self.K, self.objects = formulation, world, horizon, objects
        self.model = Model(global_big_m=SLIDES_BIG_M if formulation == "slides" else None, grid_exact=True)
        self.auxiliaries = Auxiliaries()
        self.fleet = Fleet(self.model, world, horizon, objects, allowed_pickups(formula, world, objects)).build()
        self.obstacle_rows = Obstacles(self.model, world, self.fleet, self.auxiliaries)
        self.obstacle_rows.add_moving()
        self.obstacle_rows.add_separation()
        if formulation != "tight" or len(world.robots) > 1:
            # With several robots, every obstacle at once: a relaxation that lets robots through walls
            # makes CP-SAT search the robots' orders at length (docs/encoding.md, "Several robots").
            self.obstacle_rows.add_all()
        self.motion: LinExpr = manhattan(self.model, self.fleet, self.auxiliaries)
        """The Manhattan length of the plan (all robots together)."""
        self.chance: Chance | None = Chance(self.model, world, self.fleet, self.auxiliaries, self.motion) if chance else None
        """The chance-of-success rows, when asked for; without them doors are free to cross."""
        self._makespan: LinExpr | None = None
        self.euclidean: EuclideanLengths | None = None
        self.start_plan: Traces | None = None
        """A plan of this horizon to start the solver from (kept to rebuild the start as rows are added)."""
        FormulaEncoder(self.model, world, self.fleet, self.auxiliaries).assert_mission(formula)

    @property
    def obstacles(self):
        """The inflated obstacles by name."""
        return self.obstacle_rows.rects

    def add_obstacle(self, name: str) -> None:
        self.obstacle_rows.add(name)

    def collisions(self, values: dict[Var, float]) -> list[str]:
        return self.obstacle_rows.collisions(values)

    def refine_chance(self, values: dict[Var, float]) -> bool:
        """Tighten the deadline's linearisation at this solution; False when it is exact there already."""
        return self.chance is not None and self.chance.refine(values)

    def fix_prefix(self, waypoints: list[Waypoint]) -> None:
        """Rows that make instants 0..n−1 of the plan the given waypoints (pose, heading, carried object) and
        its steps 1..n−1 their primitives: a fallback plan continues the plan it replaces from there."""
        st = self.fleet.robots[0]
        m = self.model
        for w in waypoints:
            m.add(eq(st.x[w.k], w.x))
            m.add(eq(st.y[w.k], w.y))
            m.add(eq(st.h[w.k][st.headings.index(w.theta)], 1))
            for j in st.objects:
                m.add(eq(st.carry[j][w.k], 1 if w.carrying == j else 0))
            if w.k > 0:
                m.add(eq(st.step[w.k][step_kind(w.primitive, w.object)], 1))

    def moving_steps(self) -> LinExpr:
        return moving_steps(self.fleet)

    def makespan(self) -> LinExpr:
        """The last step in which some robot acts (objectives.makespan), added to the model on first use."""
        if self._makespan is None:
            self._makespan = makespan(self.model, self.fleet, self.auxiliaries)
        return self._makespan

    def euclidean_lengths(self, directions: int) -> LinExpr:
        """Σ of the steps' polygonal lengths (objectives.EuclideanLengths), now part of the model."""
        self.euclidean = EuclideanLengths(self.model, self.fleet, directions)
        return self.euclidean.total

    def add_length_cut(self, angle: float) -> bool:
        assert self.euclidean is not None, "euclidean_lengths() first"
        return self.euclidean.cut(angle)

    def steps_of(self, values: dict[Var, float]) -> list[tuple[float, float]]:
        return steps_of(self.fleet, values)

    def trace(self, values: dict[Var, float]) -> Traces:
        """The plan a solution stands for: the waypoints, or with several robots each one's by id."""
        return traces(self.fleet, values)

    def start_from(self, plan: Traces) -> dict[Var, float] | None:
        return start_from(self.model, self.fleet, self.auxiliaries, plan)


def allowed_pickups(formula: ast.Formula, world: World, objects: list[int]) -> dict[int, int | None]:
    """How often a plan may pick each modelled object up: as the mission asks (spec/handling.py), or as
    often as it likes (None) for an object the world marks ``movable``."""
    limits = pickup_limits(formula)
    return {j: None if world.object(j).movable else limits.get(j, 0) for j in objects}
