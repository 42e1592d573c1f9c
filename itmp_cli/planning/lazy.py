"""Calling the back end: the solver of the run (chosen by ``auto`` or by the user) under the run's
clock, and the lazy rounds of obstacles."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace

from ..backends import AUTO, AUTO_CHOICES, Backend, Result, Status, choose, get_backend
from ..backends.base import Watch
from ..errors import SolverError
from ..model.core import Model
from ..model.encoder import Encoding
from ..plan import rounded
from ..spec.format import format_number
from .clock import Clock, Stop

FALLBACK = AUTO_CHOICES[-1]
"""What ``auto`` turns to when its choice fails on a model: HiGHS, which takes every model."""


class Solving:
    """The back end of a planning run, with the run's clock (whose deadline every solve shares) and the time spent.

    The back end's library is loaded at the first solve: a plan the geometry settles never loads it.
    With ``auto``, each model gets the solver ``backends.choose`` names for it (the same for every
    horizon of a mission, as the rule looks only at the kind of model).
    """

    def __init__(
        self,
        solver: str,
        time_limit: float | None,
        progress: Callable[[str], None],
        started: float | None = None,
        stop: Stop | None = None,
    ):
        """``started``: the ``time.monotonic()`` reading the time limit counts from (default: now); ``stop``:
        the request to end early that the command line's signal handlers make."""
        self.chosen_by = "auto" if solver == AUTO else "user"
        self.solver = "none" if solver == AUTO else solver
        """The solver that ran last; before any solve, the one asked for ("none" for auto)."""
        self._backend: Backend | None = None
        self.progress = progress
        self.clock = Clock(time_limit, started, stop)
        self.solve_ms = 0.0
        self.used = False
        """Whether the back end was called at all (exact geometry can settle a plan without it)."""

    @property
    def backend(self) -> Backend:
        """The back end in use; with ``auto`` only once a model has chosen it."""
        if self._backend is None:
            if self.chosen_by == "auto":
                raise ValueError("with solver auto, the back end is chosen by the first model solved")
            self._backend = get_backend(self.solver)
        return self._backend

    def backend_for(self, model: Model) -> Backend:
        """With ``auto``, the rule looks at the first model only: it depends on the kind of model, which
        every horizon of a mission shares, and a model the choice cannot solve falls back (``solve``)."""
        if self.chosen_by == "auto" and self._backend is None:
            name, why = choose(model)
            self.progress(f"solver: {name} (auto: {why})")
            self.solver, self._backend = name, get_backend(name)
        return self.backend

    def solve(self, encoding: Encoding, optimise: bool) -> Result:
        """Solve; while the plan runs into obstacles not yet in the model, add them and solve again.

        Leaving out rows only relaxes the model, so a plan that collides with nothing is optimal for
        the full model too, and an infeasible relaxation proves the full model infeasible.
        """
        solve_ms = 0.0
        self.used = True
        while True:
            backend = self.backend_for(encoding.model)
            result = self._run(backend, encoding, optimise)
            self.solve_ms += result.solve_ms
            solve_ms += result.solve_ms
            if result.status is Status.ERROR and self.chosen_by == "auto" and backend.name != FALLBACK:
                # The rule's choice could not answer: the general MILP solver takes this and later models.
                self.progress(f"{backend.name} failed ({result.message or 'no details'}); trying {FALLBACK}")
                self.solver, self._backend = FALLBACK, get_backend(FALLBACK)
                continue
            if result.status is Status.ERROR:
                raise SolverError(f"{backend.name} failed: {result.message or 'no details'}")
            if result.status is Status.UNKNOWN and encoding.model.start is not None:
                # The limit came first; the start is a checked plan of this very model.
                start = encoding.model.start
                result = Result(Status.FEASIBLE, dict(start), encoding.model.objective.value(start), result.solve_ms)
            hits = encoding.collisions(result.values) if result.status.has_plan else []
            if not hits and not (result.status.has_plan and encoding.refine_chance(result.values)):
                return replace(result, solve_ms=solve_ms)
            for name in hits:
                encoding.add_obstacle(name)
            encoding.model.start = None if encoding.start_plan is None else encoding.start_from(encoding.start_plan)

    def _run(self, backend: Backend, encoding: Encoding, optimise: bool) -> Result:
        """One call of the back end, which a stop request ends (none starts after one), with a progress
        line every few seconds while it runs."""
        model = encoding.model
        if self.clock.stop.reason is not None:
            return Result(Status.UNKNOWN, message=f"{self.clock.why()} stopped the search before this solve")
        start = model.start
        known = optimise and start is not None and all(v in start for v, _ in model.objective.terms)
        watch = Watch(model.objective.value(start) if known else None)  # the start is a plan: the first incumbent

        def tick(watch: Watch) -> None:
            self.progress(solving_line(encoding.K, watch, self.clock.elapsed()))

        with self.clock.stop.watching(watch):
            return backend.solve(model, time_limit=self.clock.remaining(), optimise=optimise, watch=watch, tick=tick)


def shown(value: float) -> str:
    """A number of a progress line, rounded as the plan's output is (plan.rounded): 26, not 25.999999999999996."""
    return format_number(rounded(value))


def solving_line(horizon: int, watch: Watch, seconds: float) -> str:
    """The progress of a running solve: its horizon, the best plan's objective, the bound, the gap, the time so far."""
    parts = [f"horizon {horizon}: solving"]
    incumbent, bound = watch.incumbent, watch.bound
    if incumbent is not None:
        parts.append(f"incumbent {shown(incumbent)}")
    if bound is not None:
        parts.append(f"bound {shown(bound)}")
    if incumbent is not None and bound is not None and incumbent > 0:
        parts.append(f"gap {max(incumbent - bound, 0.0) / incumbent:.1%}")
    parts.append(f"{seconds:.2f} s")
    return ", ".join(parts)
