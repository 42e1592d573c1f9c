"""Linear expressions the planner can minimise: Manhattan length, a Euclidean lower approximation,
the number of GoTo steps, and the makespan (docs/encoding.md, "Objectives"); each summed over the
robots of the fleet, the makespan the last step any of them acts in."""

from __future__ import annotations

import math

from ..plan import Primitive
from .auxiliaries import Auxiliaries
from .core import LinExpr, Model, Var, ge
from .dynamics import Fleet


def manhattan(model: Model, fleet: Fleet, auxiliaries: Auxiliaries) -> LinExpr:
    """Σ |Δx| + |Δy| over the robots through one auxiliary per robot, axis and step."""
    ws = fleet.world.workspace
    total = LinExpr()
    for state in fleet.robots:
        for s in range(1, state.K + 1):
            for axis, coords, span in (("x", state.x, ws.x.hi - ws.x.lo), ("y", state.y, ws.y.hi - ws.y.lo)):
                d = model.var(f"{state.prefix}d{axis}_{s}", 0.0, span)
                auxiliaries.absolute.append((d, coords[s] - coords[s - 1]))
                model.add(ge(d, coords[s] - coords[s - 1]))
                model.add(ge(d, coords[s - 1] - coords[s]))
                total = total + d
    return total


def moving_steps(fleet: Fleet) -> LinExpr:
    """Number of GoTo steps of all robots: the waypoints of the plan."""
    return LinExpr.build((st.step[s][Primitive.GOTO], 1.0) for st in fleet.robots for s in range(1, st.K + 1))


def makespan(model: Model, fleet: Fleet, auxiliaries: Auxiliaries) -> LinExpr:
    """The last step in which some robot does anything but Stay (0 if none does): ``M ≥ s·(1 − Stay_r,s)``
    for every robot and step, so at the optimum M is that step."""
    m = model.var("makespan", 0.0, float(fleet.K))
    stays = [(st.step[s][Primitive.STAY], s) for st in fleet.robots for s in range(1, fleet.K + 1)]
    for stay, s in stays:
        model.add(ge(m + stay * float(s), float(s)))
    auxiliaries.derived_values.append((m, lambda values: float(max((s for stay, s in stays if values[stay] < 0.5), default=0))))
    return LinExpr.of(m)


class EuclideanLengths:
    """Σ L_s with each L_s an outer polygonal approximation of the step's Euclidean length.

    ``L_s ≥ u·Δp`` for unit vectors u at ``directions`` evenly spaced angles: then
    ``cos(π/directions)·‖Δp‖ ≤ L_s ≤ ‖Δp‖`` at the optimum, so Σ L_s is a lower bound;
    ``cut`` tightens it along any further direction.
    """

    def __init__(self, model: Model, fleet: Fleet, directions: int):
        ws = fleet.world.workspace
        span = math.hypot(ws.x.hi - ws.x.lo, ws.y.hi - ws.y.lo)
        self.model, self.fleet = model, fleet
        self.steps = [(st, s) for st in fleet.robots for s in range(1, st.K + 1)]
        self.lengths: list[Var] = [model.var(f"{st.prefix}len_{s}", 0.0, span) for st, s in self.steps]
        model.grid_exact = False  # the cuts' cos/sin coefficients put the optimum off any grid
        self._angles: set[float] = set()
        for i in range(directions):
            self.cut(2 * math.pi * i / directions)
        self.total = LinExpr.build((v, 1.0) for v in self.lengths)

    def cut(self, angle: float) -> bool:
        """Add ``L_s ≥ (cos a, sin a)·Δp_s`` for every step; False if that direction is already cut."""
        key = round(math.fmod(angle + 2 * math.pi, 2 * math.pi), 9)
        if key in self._angles:
            return False
        self._angles.add(key)
        c, sn = math.cos(angle), math.sin(angle)
        for (st, s), length in zip(self.steps, self.lengths):
            x, y = st.x, st.y
            self.model.add(ge(length, (x[s] - x[s - 1]) * c + (y[s] - y[s - 1]) * sn))
        return True
