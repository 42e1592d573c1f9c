"""Calling the back end: the clock, the time limit, and the lazy rounds of obstacles."""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import replace

from ..backends import Backend, Result, Status, get_backend
from ..errors import SolverError
from ..model.encoder import Encoding


class Solving:
    """One back end for a whole planning run, with the deadline every solve shares and the time spent.

    The back end's library is loaded at the first solve: a plan the geometry settles never loads it.
    """

    def __init__(self, solver: str, time_limit: float | None, progress: Callable[[str], None]):
        self.solver = solver
        self._backend: Backend | None = None
        self.progress = progress
        self.deadline = None if time_limit is None else time.monotonic() + time_limit
        self.solve_ms = 0.0
        self.used = False
        """Whether the back end was called at all (exact geometry can settle a plan without it)."""

    @property
    def backend(self) -> Backend:
        if self._backend is None:
            self._backend = get_backend(self.solver)
        return self._backend

    def remaining(self) -> float | None:
        if self.deadline is None:
            return None
        return max(self.deadline - time.monotonic(), 0.01)

    def solve(self, encoding: Encoding, optimise: bool) -> Result:
        """Solve; while the plan runs into obstacles not yet in the model, add them and solve again.

        Leaving out rows only relaxes the model, so a plan that collides with nothing is optimal for
        the full model too, and an infeasible relaxation proves the full model infeasible.
        """
        solve_ms = 0.0
        self.used = True
        while True:
            result = self.backend.solve(encoding.model, time_limit=self.remaining(), optimise=optimise)
            self.solve_ms += result.solve_ms
            solve_ms += result.solve_ms
            if result.status is Status.ERROR:
                raise SolverError(f"{self.backend.name} failed: {result.message or 'no details'}")
            if result.status is Status.UNKNOWN and encoding.model.start is not None:
                # The limit came first; the start is a checked plan of this very model.
                start = encoding.model.start
                result = Result(Status.FEASIBLE, dict(start), encoding.model.objective.value(start), result.solve_ms)
            hits = encoding.collisions(result.values) if result.status.has_plan else []
            if not hits:
                return replace(result, solve_ms=solve_ms)
            self.progress(f"horizon {encoding.K}: adding {len(hits)} obstacle(s)")
            for name in hits:
                encoding.add_obstacle(name)
            encoding.model.start = None if encoding.start_plan is None else encoding.start_from(encoding.start_plan)
