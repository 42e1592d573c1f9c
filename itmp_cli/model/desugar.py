"""The mission in the core language the encoder knows: tasks and places become steps and relations.

A second pass over the syntax tree, kept apart from the encoding so that what a task means (which
step, which pose) is written once.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..errors import InputError
from ..plan import Primitive
from ..spec import ast
from ..spec.format import format_formula
from ..world import Robot, World


@dataclass(frozen=True)
class StepIs(ast.Formula):
    """Internal atom: the step of robot ``robot`` ("" in a one-robot world) that ends at the instant is
    primitive ``kind`` (on ``obj``)."""

    kind: Primitive
    obj: int | None = None
    robot: str = ""


def _rel(var: str, obj: int | None, op: str, value: float, shift: int = 0, robot: str = "") -> ast.Relation:
    term = ast.LinTerm.of({ast.Shifted(ast.StateVar(var, obj, robot), (shift,) if shift else ()): 1.0})
    return ast.Relation(term, op, ast.LinTerm.constant(value))


def _at(x_var: str, y_var: str, obj: int | None, p: tuple[float, float], robot: str = "") -> ast.Formula:
    return ast.And(_rel(x_var, obj, "=", p[0], robot=robot), _rel(y_var, obj, "=", p[1], robot=robot))


def _key(world: World, robot: Robot) -> str:
    """How the core language names a robot: "" in a one-robot world (its variables keep their names)."""
    return robot.name if len(world.robots) > 1 else ""


def _doers(f: ast.Formula, world: World) -> list[Robot]:
    """Who may make a task atom true: its robot, or, unqualified, any robot of the world."""
    return [world.robot_named(f.robot)] if f.robot is not None else list(world.robots)


def _one(f: ast.Formula, world: World) -> Robot:
    """The robot a state atom is about: its robot, or the only robot of a one-robot world."""
    if f.robot is not None:
        return world.robot_named(f.robot)
    if len(world.robots) > 1:
        raise InputError(f"'{format_formula(f)}' does not say which robot it is about (the world has several)")
    return world.robots[0]


def _any(parts: list[ast.Formula]) -> ast.Formula:
    result = parts[0]
    for p in parts[1:]:
        result = ast.Or(result, p)
    return result


def _all(parts: list[ast.Formula]) -> ast.Formula:
    result = parts[0]
    for p in parts[1:]:
        result = ast.And(result, p)
    return result


def desugar(f: ast.Formula, world: World) -> ast.Formula:
    """Rewrite to the core language: tasks and places become steps and relations, chains become F. An
    unqualified task becomes "some robot does it", unqualified GoHome "every robot goes home now"."""
    if isinstance(f, ast.Task):
        return _task(f, world)
    if isinstance(f, (*ast.STATE_ATOMS, ast.Relation)):
        return _state(f, world)
    return _connective(f, world)


def _task(f: ast.Task, world: World) -> ast.Formula:
    """A task: the step that completes it, by one of the robots that may do it, where it must end."""
    match f:
        case ast.PickUp(obj):
            return _any([StepIs(Primitive.PICKUP, obj, _key(world, r)) for r in _doers(f, world)])
        case ast.DropOff(obj, None):
            return _any([StepIs(Primitive.DROPOFF, obj, _key(world, r)) for r in _doers(f, world)])
        case ast.DropOff(obj, target):
            place = _at("obj.x", "obj.y", obj, world.point(ast.place(target)))
            return _any([ast.And(StepIs(Primitive.DROPOFF, obj, _key(world, r)), place) for r in _doers(f, world)])
        case ast.GoTo(target):
            return _any(
                [
                    ast.And(StepIs(Primitive.GOTO, None, k), _at("x", "y", None, world.point(ast.place(target), r), k))
                    for r in _doers(f, world)
                    for k in [_key(world, r)]
                ]
            )
        case ast.GoHome():
            go = [
                ast.And(StepIs(Primitive.GOTO, None, k), _at("x", "y", None, r.home_point, k))
                for r in _doers(f, world)
                for k in [_key(world, r)]
            ]
            return _all(go)
    return f


def _state(f: ast.Formula, world: World) -> ast.Formula:
    """A state atom or a relation: relations over the robot's (or an object's) coordinates."""
    match f:
        case ast.At(target):
            r = _one(f, world)
            return _at("x", "y", None, world.point(ast.place(target), r), _key(world, r))
        case ast.Home():
            r = _one(f, world)
            return _at("x", "y", None, r.home_point, _key(world, r))
        case ast.Carrying(obj):
            return ast.Carrying(obj, _key(world, _one(f, world)))
        case ast.Relation(lhs, op, rhs):
            return ast.Relation(_resolved(lhs, world), op, _resolved(rhs, world))
        case ast.Through(name):
            # Required false only (spec/parser.py): "not through" is then the side rule of the step
            # against the region, which keeps the segment out of its interior (docs/semantics.md).
            r, k = world.regions[name], _key(world, _one(f, world))
            sides = [
                ast.And(_rel("x", None, "<=", r.x.lo, -1, k), _rel("x", None, "<=", r.x.lo, robot=k)),
                ast.And(_rel("x", None, ">=", r.x.hi, -1, k), _rel("x", None, ">=", r.x.hi, robot=k)),
                ast.And(_rel("y", None, "<=", r.y.lo, -1, k), _rel("y", None, "<=", r.y.lo, robot=k)),
                ast.And(_rel("y", None, ">=", r.y.hi, -1, k), _rel("y", None, ">=", r.y.hi, robot=k)),
            ]
            side_rule = ast.Or(ast.Or(sides[0], sides[1]), ast.Or(sides[2], sides[3]))
            return ast.And(ast.Prev(ast.Const(True)), ast.Not(side_rule))
        case ast.In(name):
            r, k = world.regions[name], _key(world, _one(f, world))
            return ast.And(
                ast.And(_rel("x", None, ">=", r.x.lo, robot=k), _rel("x", None, "<=", r.x.hi, robot=k)),
                ast.And(_rel("y", None, ">=", r.y.lo, robot=k), _rel("y", None, "<=", r.y.hi, robot=k)),
            )
    return f


def _connective(f: ast.Formula, world: World) -> ast.Formula:
    """A connective: its operands rewritten; chains, implications and equivalences in core terms."""
    d = lambda g: desugar(g, world)  # noqa: E731
    match f:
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


def _resolved(term: ast.LinTerm, world: World) -> ast.LinTerm:
    """Pose variables named as the core language names robots: "" in a one-robot world, an id otherwise."""
    coefs: dict[ast.Shifted, float] = {}
    for s, c in term.coefs:
        v = s.var
        if v.obj is None:
            robot = world.robot_named(v.robot) if v.robot else None
            if robot is None and len(world.robots) > 1:
                raise InputError(f"'{v.name}' does not say which robot it is about (the world has several): write {v.name}@id")
            v = ast.StateVar(v.name, None, _key(world, robot or world.robots[0]))
        coefs[ast.Shifted(v, s.shifts)] = coefs.get(ast.Shifted(v, s.shifts), 0.0) + c
    return ast.LinTerm.of(coefs, term.const)
