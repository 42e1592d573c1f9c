"""The Euclidean objective: a polygonal lower approximation refined along the plan's own directions."""

from __future__ import annotations

import math
from dataclasses import replace

from ..backends import Result, Status
from ..model.encoder import Encoding
from .lazy import Solving

EUCLIDEAN_DIRECTIONS = 8
"""Initial directions of the polygonal approximation: relative error at most 1 − cos(π/8) ≈ 7.6 %."""
EUCLIDEAN_MAX_ROUNDS = 40


def refine_euclidean(solving: Solving, encoding: Encoding, gap: float) -> tuple[Result, dict[str, float]]:
    """Minimise the polygonal lower approximation, cutting along the plan's own directions, until the
    true length of the plan and the proven bound agree within ``gap``."""
    encoding.model.minimise(encoding.euclidean_lengths(EUCLIDEAN_DIRECTIONS))
    encoding.start_plan = encoding.model.start = None  # a start would lack the new length variables
    rounds, solve_ms = 0, 0.0
    best: tuple[Result, dict[str, float]] | None = None
    while True:
        rounds += 1
        result = solving.solve(encoding, optimise=True)
        solve_ms += result.solve_ms
        if not result.status.has_plan:
            if best is not None and result.status is Status.UNKNOWN:  # a limit: keep the last round
                return replace(best[0], status=Status.FEASIBLE, solve_ms=solve_ms), best[1]
            return result, {}
        steps = encoding.steps_of(result.values)
        length = math.fsum(math.hypot(dx, dy) for dx, dy in steps)
        bound = result.objective if result.status is Status.OPTIMAL else 0.0
        relative = 0.0 if length <= 1e-9 else max(0.0, (length - bound) / length)
        best = (
            Result(result.status, result.values, length, solve_ms),
            {"length": length, "bound": bound, "gap": relative, "rounds": float(rounds)},
        )
        if relative <= gap or rounds >= EUCLIDEAN_MAX_ROUNDS:
            break
        new = [encoding.add_length_cut(math.atan2(dy, dx)) for dx, dy in steps if math.hypot(dx, dy) > 1e-9]
        if not any(new):
            break
    return best
