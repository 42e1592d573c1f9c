"""Mission + world + horizon -> solver-neutral model (docs/encoding.md explains each part).

``Encoding`` puts the parts together: the state and dynamics (dynamics.py), the obstacles' side rule
(obstacles.py), the objectives (objectives.py) and the formula (formula.py), and reads plans back
(readback.py). It keeps the handles a planner needs and nothing else.
"""

from __future__ import annotations

from ..spec import ast
from ..world import World
from .auxiliaries import Auxiliaries
from .core import LinExpr, Model, Var
from .dynamics import Fleet
from .formula import FormulaEncoder
from .objectives import EuclideanLengths, makespan, manhattan, moving_steps
from .obstacles import Obstacles
from .readback import Traces, start_from, steps_of, traces

FORMULATIONS = ("tight", "eager", "slides")
"""``tight`` (default): obstacles added lazily, only those a plan runs into (docs/encoding.md).
``eager``: every obstacle-step pair up front. ``slides``: eager, with the source slides' one global
big-M for every implication; kept selectable so the benchmarks show what each improvement buys."""
SLIDES_BIG_M = 1e6


class Encoding:
    """The model of one horizon, with handles to read a plan back from a solution."""

    def __init__(self, formula: ast.Formula, world: World, horizon: int, objects: list[int], formulation: str = "tight"):
        if horizon < 1:
            raise ValueError("the horizon must be at least 1")
        if formulation not in FORMULATIONS:
            raise ValueError(f"unknown formulation {formulation!r}")
        self.formulation, self.world, self.K, self.objects = formulation, world, horizon, objects
        self.model = Model(global_big_m=SLIDES_BIG_M if formulation == "slides" else None, grid_exact=True)
        self.auxiliaries = Auxiliaries()
        self.fleet = Fleet(self.model, world, horizon, objects).build()
        self.obstacle_rows = Obstacles(self.model, world, self.fleet, self.auxiliaries)
        self.obstacle_rows.add_moving()
        self.obstacle_rows.add_separation()
        if formulation != "tight" or len(world.robots) > 1:
            # With several robots, every obstacle at once: a relaxation that lets robots through walls
            # makes CP-SAT search the robots' orders at length (docs/encoding.md, "Several robots").
            self.obstacle_rows.add_all()
        self.motion: LinExpr = manhattan(self.model, self.fleet, self.auxiliaries)
        """The Manhattan length of the plan (all robots together)."""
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
