"""From a parsed mission and a world to a checked plan.

``Planner`` is the façade: ``prepare()`` asks exact geometry what it knows (prior.py), ``plan()``
runs the horizon search (search.py) over single-horizon attempts (attempt.py), then reads the plan
back and has the independent checker judge it before anything is returned.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace

from pydantic import ValidationError

from ..backends import Backend, Result, Status
from ..check.verify import trace_tasks, verify_plan
from ..errors import InputError, NoPlanError, SolverError, VerificationError
from ..model.core import Model
from ..model.readback import Traces
from ..plan import Objective, Plan, Waypoint
from ..spec import ast
from ..world import World
from .attempt import Attempt, HorizonSolver, steps
from .clock import Stop
from .lazy import Solving
from .prior import CHANCE_TIE, Ceiling, Prior, chance_ceiling, compute_prior, larger_bound, no_plan
from .request import DEFAULT_MAX_HORIZON, Request, parse_objectives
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
        prefix: list[Waypoint] | None = None,
        stop: Stop | None = None,
    ):
        """``started``: a ``time.monotonic()`` reading from which the time limit counts (default: now);
        ``prefix``: waypoints every plan begins with (a fallback's, which then gets no contingencies itself);
        ``stop``: the request to end early that signal handlers make (clock.py)."""
        self.kinds = request.objectives()
        if world.uncertain and len(world.robots) > 1:
            raise InputError("doors and deadlines are for one robot only")
        if request.wants_chance() and not world.uncertain:
            raise InputError(
                "--objective success and --min-success need doors or a deadline in the world: without them every plan succeeds"
            )
        if request.wants_chance() and self.kinds[0] == Objective.EUCLIDEAN:
            raise InputError("--min-success and the success objective cannot be combined with euclidean yet")
        self.prefix = prefix or []
        self.mission, self.world, self.request = mission, world, request
        self.progress = progress or (lambda _msg: None)
        self.started = started
        self.stop = Stop() if stop is None else stop
        self.horizons: HorizonSolver | None = None
        self.chosen: Attempt | None = None
        """The attempt whose plan was printed."""
        self.search_cut_short: int | None = None
        """The horizon at which the time limit or a stop request ended the search for a better plan, if one did."""
        self.stopped_by: str | None = None
        """What ended the search before it was done (``time limit``, ``SIGINT``, ``SIGTERM``), if anything did."""
        self.search_ran_out = False
        """The search reached --max-horizon while its plans may still have improved."""
        self.search_global = False
        """The search covered the formula's temporal reach with a proven answer (search.py)."""
        self.solved = self.kinds
        """The objectives the search optimises: ``kinds`` without success when no plan can succeed (``hopeless``)."""
        self.hopeless: Ceiling | None = None
        """The chance ceiling when it is 0: every plan fails, so the success criterion cannot tell plans apart."""

    def prepare(self) -> HorizonSolver:
        """Exact geometry before any solve (may raise NoPlanError); done once, by the first call."""
        if self.horizons is None:
            solving = Solving(self.request.solver, self.request.time_limit, self.progress, self.started, self.stop)
            request = self.request
            with solving.clock.interrupting("in the exact geometry, before any horizon was solved"):
                ceiling = self._ceiling()
                if ceiling is not None and ceiling.chance < CHANCE_TIE and Objective.SUCCESS in self.kinds:
                    # Every plan fails: success is 0 for all, and the remaining objectives decide (docs/semantics.md).
                    self.hopeless, ceiling, request = ceiling, None, without_success(request)
                    self.solved = request.objectives()
                    self.progress(f"no plan has a chance above 0 ({self.hopeless.because}): planning for {request.objective}")
                prior = compute_prior(self.mission, self.world, self.solved, request.formulation)
                if ceiling is not None and request.min_success is not None and self.solved[0] == Objective.MANHATTAN:
                    # only plans through doors likely enough are allowed: they are at least the least of their floors long
                    prior = replace(prior, bound=larger_bound(prior.bound, ceiling.floor(request.min_success)))
                safe = self._door_free_first() if request.wants_chance() else None
            if request.wants_chance():
                # The geometry ignores doors: its bound stays valid (doors only restrict), its first plan may cross
                # one; a plan with every door closed is a start that crosses none.
                prior = replace(prior, first=safe)
            if self.prefix:
                # A fallback continues the plan it replaces: the geometry's first plan starts afresh, so it can be
                # neither the answer nor a start (the bound, for every plan from the start, still holds).
                prior = replace(prior, first=None)
            self.horizons = HorizonSolver(
                self.mission,
                self.world,
                request,
                self.solved,
                prior,
                solving,
                prefix=self.prefix,
                at_least=0 if safe is None else steps(safe),
                ceiling=ceiling,
            )
        return self.horizons

    def _ceiling(self) -> Ceiling | None:
        """The chance no plan exceeds, when the chance is asked for; stops before any solve when
        --min-success is above it."""
        if not self.request.wants_chance() or self.prefix:
            return None
        ceiling = chance_ceiling(self.mission, self.world)
        wanted = self.request.min_success
        if wanted is not None and ceiling.chance < wanted:
            raise no_plan(
                self.mission,
                self.world,
                f"no plan meets --min-success {wanted}: no plan succeeds more often than {_apart(ceiling.chance, wanted)}",
                (f"the best any plan can do: {ceiling.because}",),
            )
        return ceiling

    def _door_free_first(self) -> Traces | None:
        """The exact geometry's first plan of the world with every door closed, if it has one."""
        if not self.world.doors or self.prefix:
            return None
        try:
            closed = self.world.with_doors_closed({d.name for d in self.world.doors})
            return compute_prior(self.mission, closed, self.kinds, self.request.formulation).first
        except (NoPlanError, ValidationError):
            return None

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
        clock = horizons.solving.clock
        unproven = self._status(found.result) is Status.FEASIBLE and self.kinds != (Objective.FEASIBLE,)
        if clock.stopped() and (outcome.cut_short is not None or unproven):  # not a gap a Euclidean refinement left
            self.stopped_by = clock.cause()
        traces = found.encoding.trace(found.result.values)
        robots = traces if isinstance(traces, dict) else None
        plan = Plan(
            waypoints=next(iter(robots.values())) if robots else traces,
            robots=robots,
            status=self._status(found.result).value,
            objective_kind=",".join(self.kinds),
            objective_value=found.scores[0],  # the success criterion's, when it is first: set by _report_chance
            solver=horizons.solving.solver,
            solver_used=horizons.solving.used,
            chosen_by=horizons.solving.chosen_by,
            build_ms=self.build_ms,
            solve_ms=self.solve_ms,
            bound=None
            if self.hopeless
            else horizons.prior.bound
            if found.euclidean is None or len(self.kinds) > 1
            else found.euclidean["bound"],
            optimality=self._optimality(found),
            values={**({Objective.SUCCESS: 0.0} if self.hopeless else {}), **dict(zip(self.solved, found.scores))},
            refinement=None if found.euclidean is None else {k: found.euclidean[k] for k in ("gap", "rounds")},
        )
        if robots is None and not self.prefix:  # tidying knows one robot; a fleet's plan is printed as the solver gave it
            plan.waypoints = tidy_plan(plan, self.mission.formula, self.world)
        if self.world.uncertain:
            self._report_chance(plan)
        plan.tasks = trace_tasks(self.mission.formula, self.world, plan.to_json(timing=False))
        violations = verify_plan(self.mission.formula, self.world, plan.to_json(timing=False))
        if violations:
            raise VerificationError(
                "internal error: the solver's plan failed the independent check (please report this)",
                [str(v) for v in violations],
            )
        plan.verified = True
        if self.world.uncertain and not self.prefix:
            self._report_contingencies(plan)
        return plan

    def _report_chance(self, plan: Plan) -> None:
        """The exact chance of success recomputed from the waypoints (not the model's linearisation), also as
        the success criterion's value."""
        from ..check import chance

        plan.success = chance.as_planned(self.world, [(w.x, w.y) for w in plan.waypoints])
        if Objective.SUCCESS in plan.values:
            plan.values[Objective.SUCCESS] = plan.success["probability"]
            plan.objective_value = plan.values[self.kinds[0]]

    def _report_contingencies(self, plan: Plan) -> None:
        """For each door the plan crosses, the fallback plan from its approach instant with the door closed."""
        from ..check import chance

        assert plan.success is not None
        points = [(w.x, w.y) for w in plan.waypoints]
        contingencies, continuations = [], {}
        for c in chance.crossings(self.world, points):
            if chance.p_open(self.world, c.door) == 1:
                continue  # never closed: nothing to fall back from
            approach = c.k - 1
            passed = {o.door for o in chance.crossings(self.world, points) if (o.k, o.t) < (c.k, c.t)}
            fallback, reason = self._fallback(plan.waypoints[: approach + 1], {c.door}, passed)
            continuations[c.door] = None if fallback is None else [(w.x, w.y) for w in fallback.waypoints[approach:]]
            contingencies.append(
                {
                    "door": c.door,
                    "from_k": approach,
                    "plan": "none" if fallback is None else [w.to_json() for w in fallback.waypoints[approach:]],
                    "probability": round(chance.fallback_chance(self.world, points, c, continuations[c.door]), 6),
                    **({} if reason is None else {"reason": reason}),
                }
            )
        plan.success["contingencies"] = contingencies
        plan.success["with_fallbacks"] = round(chance.with_fallbacks(self.world, points, continuations), 6)

    def _fallback(self, prefix: list[Waypoint], closed: set[str], opened: set[str]) -> tuple[Plan | None, str | None]:
        """The plan that continues ``prefix`` with the doors of ``closed`` obstacles and those of ``opened``
        known open: the same objective, without the chance constraint (a fallback takes what chance is left),
        and without the success criterion where that world is certain. None, with why where there is more to
        say than "no plan avoids the door", when there is no fallback: the main plan never fails for it."""
        try:
            world = self.world.with_doors_closed(closed, opened)
        except ValidationError:
            return None, "closed, it covers the robot's start or home"
        request = replace(self.request, min_success=None, horizon=None)
        if not world.uncertain:
            request = without_success(request)  # every plan of a certain world succeeds
        elif request.wants_chance():
            ceiling = chance_ceiling(self.mission, world)
            if ceiling.chance < CHANCE_TIE:  # no sets: no plan at all, the usual "no plan avoids it"
                return None, f"no fallback has a chance above 0 ({ceiling.because})" if ceiling.sets else None
        try:
            fallback = Planner(self.mission, world, request, prefix=prefix, stop=self.stop).plan()
        except NoPlanError:
            return None, None
        except SolverError as e:
            return None, f"no fallback found: {e}"
        if [(w.x, w.y, w.theta) for w in fallback.waypoints[: len(prefix)]] != [(w.x, w.y, w.theta) for w in prefix]:
            raise VerificationError(
                "internal error: a fallback plan does not continue the plan it replaces (please report this)", []
            )
        return fallback, None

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

    def _optimality(self, found: Attempt) -> str | None:
        if self._status(found.result) is not Status.OPTIMAL:
            return None
        proven = self.search_global or self.horizons.meets_bound(found.result) or self.horizons.meets_ceiling(found)
        return "global" if proven else "horizon"


def without_success(request: Request) -> Request:
    """The request without the chance of success, for a run where it tells no plans apart (a world without
    doors and deadline, or one where every plan fails): the remaining objectives, Manhattan if none."""
    rest = [k for k in parse_objectives(request.objective) if k != Objective.SUCCESS]
    return replace(request, objective=",".join(rest) or Objective.MANHATTAN, min_success=None)


def _apart(chance: float, wanted: float) -> str:
    """``chance`` as a percentage with as many decimals as it takes to tell it from ``wanted`` (two at least)."""
    for decimals in range(2, 12):
        if round(chance * 100, decimals) != round(wanted * 100, decimals):
            break
    return f"{chance * 100:.{decimals}f}%"
