"""The tasks a formula forces, conjunct by conjunct, in the order it forces them: a fact of the formula
alone, read by the exact geometry of one robot (oracle/tours.py) and of several (oracle/allocation.py)."""

from __future__ import annotations

from . import ast


def task_sequences(formula: ast.Formula) -> tuple[list[list[ast.Task]], bool] | None:
    """The tasks of each conjunct that forces some, in the order it forces them (instants never
    decreasing), and whether another conjunct was left out; None when no conjunct forces a task."""
    found, other = [], False
    for part in ast.conjuncts(formula):
        tasks = forced_tasks(part)
        if tasks is None:
            other = True
        else:
            found.append(tasks)
    return (found, other) if found else None


def forced_tasks(f: ast.Formula) -> list[ast.Task] | None:
    """The tasks a conjunct forces, in the order it forces them: ``F T``, ``F (T & F ψ)``, ``T U ψ``, evaluated at
    instant 0 (a bare task there can never hold: not recognised); None when it forces none this way."""
    match f:
        case ast.Eventually(arg, None):
            return _later(arg)
        case ast.Until(left, right, None) if isinstance(left, ast.Task):
            rest = _later(right)
            return None if rest is None else [left, *rest]
    return None


def _later(f: ast.Formula) -> list[ast.Task] | None:
    """The tasks ``f`` forces at some instant from now on, in order: a task now, then the rest later."""
    match f:
        case ast.Task():
            return [f]
        case ast.Eventually(arg, None):
            return _later(arg)
        case ast.Until(left, right, None) if isinstance(left, ast.Task):
            rest = _later(right)
            return None if rest is None else [left, *rest]
        case ast.And(left, ast.Eventually(arg, None)) if isinstance(left, ast.Task):
            rest = _later(arg)
            return None if rest is None else [left, *rest]
        case ast.And(ast.Eventually(arg, None), right) if isinstance(right, ast.Task):
            rest = _later(arg)
            return None if rest is None else [right, *rest]
    return None
