"""The mission in the core language the encoder knows: tasks and places become steps and relations.

A second pass over the syntax tree, kept apart from the encoding so that what a task means (which
step, which pose) is written once.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..plan import Primitive
from ..spec import ast
from ..world import World


@dataclass(frozen=True)
class StepIs(ast.Formula):
    """Internal atom: the step that ends at the instant is primitive ``kind`` (on ``obj``)."""

    kind: Primitive
    obj: int | None = None


def _rel(var: str, obj: int | None, op: str, value: float, shift: int = 0) -> ast.Relation:
    term = ast.LinTerm.of({ast.Shifted(ast.StateVar(var, obj), (shift,) if shift else ()): 1.0})
    return ast.Relation(term, op, ast.LinTerm.constant(value))


def _at(x_var: str, y_var: str, obj: int | None, p: tuple[float, float]) -> ast.Formula:
    return ast.And(_rel(x_var, obj, "=", p[0]), _rel(y_var, obj, "=", p[1]))


def desugar(f: ast.Formula, world: World) -> ast.Formula:
    """Rewrite to the core language: tasks and places become steps and relations, chains become F."""
    d = lambda g: desugar(g, world)  # noqa: E731
    match f:
        case ast.PickUp(obj):
            return StepIs(Primitive.PICKUP, obj)
        case ast.DropOff(obj, None):
            return StepIs(Primitive.DROPOFF, obj)
        case ast.DropOff(obj, target):
            return ast.And(StepIs(Primitive.DROPOFF, obj), _at("obj.x", "obj.y", obj, world.point(ast.place(target))))
        case ast.GoTo(target):
            return ast.And(StepIs(Primitive.GOTO), _at("x", "y", None, world.point(ast.place(target))))
        case ast.GoHome():
            return ast.And(StepIs(Primitive.GOTO), _at("x", "y", None, world.robot.home_point))
        case ast.At(target):
            return _at("x", "y", None, world.point(ast.place(target)))
        case ast.Home():
            return _at("x", "y", None, world.robot.home_point)
        case ast.Through(name):
            # Required false only (spec/parser.py): "not through" is then the side rule of the step
            # against the region, which keeps the segment out of its interior (docs/semantics.md).
            r = world.regions[name]
            sides = [
                ast.And(_rel("x", None, "<=", r.x.lo, shift=-1), _rel("x", None, "<=", r.x.lo)),
                ast.And(_rel("x", None, ">=", r.x.hi, shift=-1), _rel("x", None, ">=", r.x.hi)),
                ast.And(_rel("y", None, "<=", r.y.lo, shift=-1), _rel("y", None, "<=", r.y.lo)),
                ast.And(_rel("y", None, ">=", r.y.hi, shift=-1), _rel("y", None, ">=", r.y.hi)),
            ]
            side_rule = ast.Or(ast.Or(sides[0], sides[1]), ast.Or(sides[2], sides[3]))
            return ast.And(ast.Prev(ast.Const(True)), ast.Not(side_rule))
        case ast.In(name):
            r = world.regions[name]
            return ast.And(
                ast.And(_rel("x", None, ">=", r.x.lo), _rel("x", None, "<=", r.x.hi)),
                ast.And(_rel("y", None, ">=", r.y.lo), _rel("y", None, "<=", r.y.hi)),
            )
        case ast.Until(left, right, None) if isinstance(left, ast.Task):
            return ast.Eventually(ast.And(d(left), ast.Next(ast.Eventually(d(right)))))
        case ast.Until(left, right, bound) if isinstance(left, ast.Task):
            # The window counts from the first time the task is done: not it until it, and then right within.
            task = d(left)
            return ast.Until(ast.Not(task), ast.And(task, ast.Eventually(d(right), bound)))
        case ast.Implies(a, b):
            return ast.Or(ast.Not(d(a)), d(b))
        case ast.Iff(a, b):
            da, db = d(a), d(b)
            return ast.Or(ast.And(da, db), ast.And(ast.Not(da), ast.Not(db)))
        case ast.Unary():
            return type(f)(**{**f.__dict__, "arg": d(f.arg)})
        case ast.Binary():
            return type(f)(**{**f.__dict__, "left": d(f.left), "right": d(f.right)})
    return f
