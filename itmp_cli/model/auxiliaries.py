"""What each auxiliary variable of a model stands for, so a plan can be completed into a full assignment.

A solver start (from the geometric first plan, or a plan of an earlier round) fixes only the state
and the primitives; every auxiliary the builders added (absolute values, obstacle sides, the
formula's connectives) is set here to the value its definition gives, in creation order.
"""

from __future__ import annotations

from collections.abc import Callable

from .core import Constraint, LinExpr, Var


class Auxiliaries:
    """The definitions the model's builders recorded, applied in the order they were recorded."""

    def __init__(self) -> None:
        self.absolute: list[tuple[Var, LinExpr]] = []
        """``d = |expr|`` (the Manhattan length's per-axis auxiliaries)."""
        self.sides: list[list[tuple[Var, list[Constraint]]]] = []
        """Per obstacle and step: each side's literal and the rows it implies; one side must hold."""
        self.derived: list[tuple[Var, Callable[[dict[Var, float]], bool]]] = []
        """Literals of the formula, true exactly when what they stand for holds."""
        self.derived_values: list[tuple[Var, Callable[[dict[Var, float]], float]]] = []
        """Continuous auxiliaries set to a value computed from the others (the makespan)."""

    def complete(self, values: dict[Var, float]) -> bool:
        """Set every auxiliary in ``values`` from the primary variables; False if some step has no free side."""
        for d, expr in self.absolute:
            values[d] = abs(expr.value(values))
        for sides in self.sides:
            chosen = next((b for b, ends in sides if all(c.holds(values) for c in ends)), None)
            if chosen is None:
                return False
            values[chosen] = 1.0
        for var, holds in self.derived:
            values[var] = 1.0 if holds(values) else 0.0
        for var, value in self.derived_values:
            values[var] = value(values)
        return True
