"""The chance of success as rows: one "crossed" binary per door, and the deadline's chance as a lazily cut
concave function of the plan's length (docs/encoding.md, "Doors, deadlines and the chance of success").

log P(success) = Σ_d crossed_d · log p_open_d + log P(speed ≥ L / T). The door part is exact for
independent doors (each counted once however often it is crossed); the deadline part is a variable q kept
below tangents of its concave logarithm, added at the solution's length until q meets it there.
"""

from __future__ import annotations

import math

from ..world import World
from .auxiliaries import Auxiliaries
from .core import LinExpr, Model, Var, ge, le
from .dynamics import Fleet
from .obstacles import box_sides, one_side

LOG_FLOOR = math.log(1e-6)
"""The least log-chance the deadline part may take: a plan whose deadline chance is below 1e-6 is no plan
when the chance is asked for (its logarithm would be unbounded)."""
CUT_TOLERANCE = 1e-7
"""How far above the exact log-chance at the solution's length q may stay before another tangent is cut."""


def deadline_log_chance(world: World, length: float) -> float:
    """log P(speed ≥ length / deadline), or -inf when no speed is fast enough."""
    speed, deadline = world.robots[0].speed, world.deadline
    assert speed is not None and deadline is not None
    p = speed.p_at_least(length / deadline)
    return math.log(p) if p > 0 else -math.inf


class Chance:
    """The rows of the chance of success for one horizon's model; ``log_success`` is their linear value."""

    def __init__(self, model: Model, world: World, fleet: Fleet, auxiliaries: Auxiliaries, motion: LinExpr):
        self.model, self.world, self.motion = model, world, motion
        self.crossed: dict[str, Var] = {}
        for i, (door, rect) in enumerate(world.inflated_doors()):
            crossed = self.crossed[door.name] = model.binary(f"crossed_{i}")
            self._side_rule_unless(fleet, i, rect, crossed, auxiliaries)
        self.log_doors = LinExpr.build((self.crossed[d.name], math.log(d.p_open)) for d in world.doors)
        self.q: Var | None = None
        self._tangents: list[tuple[float, float]] = []
        """(slope, intercept) of each cut q ≤ slope·L + intercept."""
        if world.deadline is not None:
            self._add_deadline(auxiliaries)
        self.log_success: LinExpr = self.log_doors + (0.0 if self.q is None else self.q)

    def _side_rule_unless(self, fleet: Fleet, i: int, rect, crossed: Var, auxiliaries: Auxiliaries) -> None:
        """Every step keeps the side rule against the inflated door, unless the door is crossed: a clause
        of the four sides and ``crossed`` (last, so a start sets it only where no side holds)."""
        m, ws = self.model, self.world.workspace
        if rect.x.hi <= ws.x.lo or rect.x.lo >= ws.x.hi or rect.y.hi <= ws.y.lo or rect.y.lo >= ws.y.hi:
            return  # outside the workspace: never crossed
        st = fleet.robots[0]
        for s in range(1, st.K + 1):
            one_side(m, auxiliaries, box_sides(st, s, rect), (f"door_{i}_", f"_{s}"), (crossed, []))

    def _add_deadline(self, auxiliaries: Auxiliaries) -> None:
        """q ≤ 0 and q ≤ the tangents of log P(speed ≥ L/T) at the lengths where the chance is 1/2 and 9/10."""
        speed, deadline = self.world.robots[0].speed, self.world.deadline
        assert speed is not None and deadline is not None
        self.q = self.model.var("log_deadline", LOG_FLOOR, 0.0)
        self.model.grid_exact = False  # the tangents' slopes put the optimum off any grid
        self.longest = (speed.max - math.exp(LOG_FLOOR) * (speed.max - speed.min)) * deadline
        """The length at which the deadline's chance falls to the floor: no plan of the model is longer."""
        self.model.add(le(self.motion, self.longest))
        for p in (0.5, 0.9):
            self._cut((speed.max - p * (speed.max - speed.min)) * deadline)
        q = self.q
        auxiliaries.derived_values.append(
            (q, lambda values: max(LOG_FLOOR, min([0.0, *(a * self.motion.value(values) + b for a, b in self._tangents)])))
        )

    def _cut(self, length: float) -> None:
        """The tangent of log((v_max − L/T) / (v_max − v_min)) at L = ``length`` (inside (v_min·T, v_max·T))."""
        speed, deadline = self.world.robots[0].speed, self.world.deadline
        assert self.q is not None and speed is not None and deadline is not None
        reach = speed.max * deadline
        length = min(max(length, speed.min * deadline), self.longest)
        slope = -1.0 / (reach - length)
        intercept = deadline_log_chance(self.world, length) - slope * length
        self._tangents.append((slope, intercept))
        self.model.add(le(LinExpr.of(self.q) - self.motion * slope, intercept))

    def refine(self, values: dict[Var, float]) -> bool:
        """Cut the deadline's tangent at the solution's length when q claims more than the exact chance
        there; False when nothing was cut (q is exact, within CUT_TOLERANCE)."""
        if self.q is None:
            return False
        length = self.motion.value(values)
        exact = deadline_log_chance(self.world, length)
        if values[self.q] <= max(exact, LOG_FLOOR) + CUT_TOLERANCE:
            return False
        self._cut(length)
        return True

    def at_least(self, probability: float) -> None:
        """The chance constraint: log P(success) ≥ log ``probability``."""
        self.model.add(ge(self.log_success, math.log(probability)))
