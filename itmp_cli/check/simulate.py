"""Monte Carlo runs of a plan with its fallbacks (``itmp simulate``): sample every door's state and the
robot's speed, follow the plan until the first door found closed, then that door's fallback; count the
runs that complete the mission within the deadline. An independent estimate of the analytic chance
(check/chance.py), with a Wilson interval."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..world import Pt, World
from .chance import crossings, length

Z95 = 1.959963984540054
"""The standard normal quantile of 0.975: a two-sided 95 % interval."""


@dataclass(frozen=True)
class Estimate:
    """A success rate over ``runs`` samples and its 95 % Wilson score interval."""

    successes: int
    runs: int

    @property
    def rate(self) -> float:
        return self.successes / self.runs

    def interval(self, z: float = Z95) -> tuple[float, float]:
        """Wilson's interval: unlike the normal one, it stays inside [0, 1] and is sound near 0 and 1."""
        n, p = self.runs, self.rate
        centre = (p + z * z / (2 * n)) / (1 + z * z / n)
        half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
        return max(0.0, centre - half), min(1.0, centre + half)


def simulate(
    world: World, points: Sequence[Pt], continuations: dict[str, Sequence[Pt] | None], runs: int, seed: int = 0
) -> tuple[Estimate, Estimate]:
    """(mission done with the fallbacks, plan done as planned) over ``runs`` sampled worlds; the same seed
    gives the same samples. A continuation starts at its door's approach instant; None means no fallback."""
    rng = np.random.default_rng(seed)
    names = [d.name for d in world.doors]
    is_open = rng.random((runs, len(names))) < np.array([d.p_open for d in world.doors])
    speed = world.robots[0].speed
    speeds = rng.uniform(speed.min, speed.max, runs) if speed is not None else None

    def in_time(travelled: float) -> np.ndarray:
        if world.deadline is None or speeds is None:
            return np.ones(runs, dtype=bool)
        return travelled / speeds <= world.deadline

    done = np.zeros(runs, dtype=bool)
    undisturbed = np.ones(runs, dtype=bool)
    """Runs that have found every door so far open."""
    passed: set[str] = set()
    for c in crossings(world, points):
        closed_here = undisturbed & ~is_open[:, names.index(c.door)]
        continuation = continuations.get(c.door)
        if continuation is not None:
            ok = closed_here.copy()
            approach = c.k - 1
            for later in crossings(world, continuation, approach):
                if later.door not in passed:  # a door passed before is open in this run
                    ok &= is_open[:, names.index(later.door)]
            done |= ok & in_time(length(points[: approach + 1]) + length(continuation))
        undisturbed &= ~closed_here
        passed.add(c.door)
    planned = undisturbed & in_time(length(points))
    done |= planned
    return Estimate(int(done.sum()), runs), Estimate(int(planned.sum()), runs)
