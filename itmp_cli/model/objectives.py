"""Linear expressions the planner can minimise: Manhattan length, a Euclidean lower approximation,
and the number of GoTo steps (docs/encoding.md, "Objectives")."""

from __future__ import annotations

import math

from ..plan import Primitive
from .auxiliaries import Auxiliaries
from .core import LinExpr, Model, Var, ge
from .dynamics import State


def manhattan(model: Model, state: State, auxiliaries: Auxiliaries) -> LinExpr:
    """Σ |Δx| + |Δy| through one auxiliary per axis and step."""
    ws = state.world.workspace
    total = LinExpr()
    for s in range(1, state.K + 1):
        for axis, coords, span in (("x", state.x, ws.x.hi - ws.x.lo), ("y", state.y, ws.y.hi - ws.y.lo)):
            d = model.var(f"d{axis}_{s}", 0.0, span)
            auxiliaries.absolute.append((d, coords[s] - coords[s - 1]))
            model.add(ge(d, coords[s] - coords[s - 1]))
            model.add(ge(d, coords[s - 1] - coords[s]))
            total = total + d
    return total


def moving_steps(state: State) -> LinExpr:
    """Number of GoTo steps: the waypoints of the plan."""
    return LinExpr.build((state.step[s][Primitive.GOTO], 1.0) for s in range(1, state.K + 1))


class EuclideanLengths:
    """Σ L_s with each L_s an outer polygonal approximation of the step's Euclidean length.

    ``L_s ≥ u·Δp`` for unit vectors u at ``directions`` evenly spaced angles: then
    ``cos(π/directions)·‖Δp‖ ≤ L_s ≤ ‖Δp‖`` at the optimum, so Σ L_s is a lower bound;
    ``cut`` tightens it along any further direction.
    """

    def __init__(self, model: Model, state: State, directions: int):
        ws = state.world.workspace
        span = math.hypot(ws.x.hi - ws.x.lo, ws.y.hi - ws.y.lo)
        self.model, self.state = model, state
        self.lengths: list[Var] = [model.var(f"len_{s}", 0.0, span) for s in range(1, state.K + 1)]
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
        x, y = self.state.x, self.state.y
        for s, length in enumerate(self.lengths, start=1):
            self.model.add(ge(length, (x[s] - x[s - 1]) * c + (y[s] - y[s - 1]) * sn))
        return True
