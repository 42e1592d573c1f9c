"""From a parsed mission and a world to a checked plan.

``Planner`` is the façade: ``prepare()`` asks exact geometry what it knows (prior.py), ``plan()``
runs the horizon search (search.py) over single-horizon attempts (attempt.py), then reads the plan
back and has the independent checker judge it before anything is returned.
"""

from __future__ import annotations

from collections.abc import Callable

from ..backends import Backend, Result, Status
from ..check.verify import trace_tasks, verify_plan
from ..errors import VerificationError
from ..model.core import Model
from ..plan import Objective, Plan
from ..spec import ast
from ..world import World
from .attempt import Attempt, HorizonSolver, steps
from .lazy import Solving, interrupted_at
from .prior import Prior, compute_prior
from .request import DEFAULT_MAX_HORIZON, Request
from .search import search
from .tidy import tidy_plan


class Planner:
    """One planning run over (mission, world, request). Construction only checks the request."""

    def __init__(
        self,
        mission: ast.Mission,
        world: World,
        request: Request,
        progress: Callable[[str], None] | None = None,
        started: float | None = None,
    ):
        """``started``: a ``time.monotonic()`` reading from which the time limit counts (default: now)."""
        self.kinds = request.objectives()
        self.mission, self.world, self.request = mission, world, request
        self.progress = progress or (lambda _msg: None)
        self.started = started
        self.horizons: HorizonSolver | None = None
        self.chosen: Attempt | None = None
        """The attempt whose plan was printed."""
        self.search_cut_short: int | None = None
        """The horizon at which the time limit stopped the search for a better plan, if it did."""
        self.search_ran_out = False
        """The search reached --max-horizon while its plans may still have improved."""
        self.search_global = False
        """The search covered the formula's temporal reach with a proven answer (search.py)."""

    def prepare(self) -> HorizonSolver:
        """Exact geometry before any solve (may raise NoPlanError); done once, by the first call."""
        if self.horizons is None:
            solving = Solving(self.request.solver, self.request.time_limit, self.progress, self.started)
            with interrupted_at(solving.deadline, "the time limit ran out in the exact geometry, before any horizon was solved"):
                prior = compute_prior(self.mission, self.world, self.kinds, self.request.formulation)
            self.horizons = HorizonSolver(self.mission, self.world, self.request, self.kinds, prior, solving)
        return self.horizons

    # Read by the bench and the CLI.
    @property
    def backend(self) -> Backend:
        return self.prepare().solving.backend

    @property
    def prior(self) -> Prior:
        return self.prepare().prior

    @property
    def last(self) -> Attempt | None:
        return None if self.horizons is None else self.horizons.last

    @property
    def build_ms(self) -> float:
        return 0.0 if self.horizons is None else self.horizons.prior.build_ms + self.horizons.build_ms

    @property
    def solve_ms(self) -> float:
        return 0.0 if self.horizons is None else self.horizons.solving.solve_ms

    @property
    def max_horizon(self) -> int:
        first = self.prior.first
        return self.request.max_horizon or max(DEFAULT_MAX_HORIZON, 0 if first is None else steps(first))

    def attempt(self, horizon: int, beat: float | None = None) -> Attempt:
        """One horizon alone (attempt.HorizonSolver.attempt)."""
        return self.prepare().attempt(horizon, beat)

    def plan(self) -> Plan:
        horizons = self.prepare()
        outcome = search(horizons, self.request.horizon, self.max_horizon)
        found = self.chosen = outcome.best
        self.search_cut_short, self.search_ran_out, self.search_global = outcome.cut_short, outcome.ran_out, outcome.global_
        traces = found.encoding.trace(found.result.values)
        robots = traces if isinstance(traces, dict) else None
        plan = Plan(
            waypoints=next(iter(robots.values())) if robots else traces,
            robots=robots,
            status=self._status(found.result).value,
            objective_kind=",".join(self.kinds),
            objective_value=found.scores[0],
            solver=horizons.solving.solver,
            solver_used=horizons.solving.used,
            chosen_by=horizons.solving.chosen_by,
            build_ms=self.build_ms,
            solve_ms=self.solve_ms,
            bound=horizons.prior.bound if found.euclidean is None or len(self.kinds) > 1 else found.euclidean["bound"],
            optimality=self._optimality(found.result),
            values=dict(zip(self.kinds, found.scores)),
            refinement=None if found.euclidean is None else {k: found.euclidean[k] for k in ("gap", "rounds")},
        )
        if robots is None:  # tidying knows one robot; a fleet's plan is printed as the solver gave it
            plan.waypoints = tidy_plan(plan, self.mission.formula, self.world)
        plan.tasks = trace_tasks(self.mission.formula, self.world, plan.to_json(timing=False))
        violations = verify_plan(self.mission.formula, self.world, plan.to_json(timing=False))
        if violations:
            raise VerificationError(
                "internal error: the solver's plan failed the independent check (please report this)",
                [str(v) for v in violations],
            )
        plan.verified = True
        return plan

    def export_model(self) -> Model:
        """The printed plan's model, completed for a solver where the geometry settled it (attempt.py)."""
        if self.chosen is None or self.horizons is None:
            raise ValueError("plan() has not chosen a plan yet")
        self.horizons.complete_for_export(self.chosen)
        return self.chosen.encoding.model

    def _status(self, result: Result) -> Status:
        """A Manhattan plan that meets the bound is optimal, proven by the bound, even if the solver stopped early."""
        if self.kinds == (Objective.MANHATTAN,) and self.horizons.meets_bound(result):
            return Status.OPTIMAL
        return result.status

    def _optimality(self, result: Result) -> str | None:
        if self._status(result) is not Status.OPTIMAL:
            return None
        return "global" if self.search_global or self.horizons.meets_bound(result) else "horizon"
