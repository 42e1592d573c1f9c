"""Which robot a formula's atoms are about: those that name none, which a world of several robots refuses
(docs/semantics.md, "Several robots"). Both the binding of names and the checker ask."""

from __future__ import annotations

from . import ast
from .format import format_formula


def unqualified(formula: ast.Formula) -> set[str]:
    """The state atoms and pose variables of a formula that name no robot (each as the mission spells it)."""
    found = set()
    for node in formula.walk():
        if isinstance(node, ast.STATE_ATOMS) and node.robot is None:
            found.add(format_formula(node))
        elif isinstance(node, ast.Relation):
            found.update(str(v.var) for v, _ in node.lhs.coefs + node.rhs.coefs if v.var.obj is None and not v.var.robot)
    return found
