"""Parse tree to syntax tree: a Lark transformer that builds the typed tree (spec/ast.py) and makes the
checks that need a position (step bounds, integer and number sizes, linearity)."""

from __future__ import annotations

import math

from lark import Transformer_NonRecursive, v_args

from ..errors import SourceLocation, SpecError
from ..io_util import MAX_INT_DIGITS
from . import ast

_COMPARATOR_ASCII = {"≤": "<=", "≥": ">=", "≠": "!="}
"""The mathematical spellings of comparisons; the tree (and so the formatter) keeps the ASCII ones."""


class TextLocator:
    """Maps positions of a text to SourceLocations."""

    def __init__(self, text: str, path: str):
        self.lines = text.splitlines() or [""]
        self.path = path

    def at(self, line: int, column: int) -> SourceLocation:
        text = self.lines[line - 1] if 0 < line <= len(self.lines) else ""
        return SourceLocation(self.path, line, column, text)


class _RobotRef(str):
    """The ``@id`` of an atom, told apart from a place name among a rule's children."""


@v_args(inline=True)
class ToAst(Transformer_NonRecursive):
    """Builds the typed tree; semantic checks that need a position happen here."""

    def __init__(self, where: TextLocator):
        super().__init__()
        self.where = where

    def _error(self, message: str, meta_or_token) -> SpecError:
        line = getattr(meta_or_token, "line", 1)
        column = getattr(meta_or_token, "column", 1)
        return SpecError(message, self.where.at(line, column))

    def start(self, formula):
        return formula

    def per_robot(self, *lines):
        """``r1: φ`` lines: each formula read as its robot's, all of them required."""
        formula = None
        for robot, f in lines:
            part = ast.qualified(f, robot)
            formula = part if formula is None else ast.And(formula, part)
        return formula

    def robot_formula(self, label, formula):
        return (str(label).rstrip(": \t"), formula)

    def robot(self, name):
        return _RobotRef(name)

    # ---- connectives
    def iff(self, left, _op, right):
        return ast.Iff(left, right)

    def implies(self, left, _op, right):
        return ast.Implies(left, right)

    def disj(self, left, _op, right):
        return ast.Or(left, right)

    def conj(self, left, _op, right):
        return ast.And(left, right)

    def until(self, left, op, *rest):
        bound, right = (rest[0], rest[1]) if len(rest) == 2 else (None, rest[0])
        if isinstance(left, ast.Task) and bound is not None and bound.lo < 1:
            raise self._error(
                f"a task chain's step bound must start at 1 or later ([{bound.lo}, {bound.hi}]): "
                "what follows a task comes strictly after it",
                op,
            )
        return ast.Until(left, right, bound)

    def since(self, left, _op, *rest):
        bound, right = (rest[0], rest[1]) if len(rest) == 2 else (None, rest[0])
        return ast.Since(left, right, bound)

    def negation(self, _op, arg):
        return ast.Not(arg)

    def next(self, _op, arg):
        return ast.Next(arg)

    def prev(self, _op, arg):
        return ast.Prev(arg)

    def always(self, _op, *rest):
        return ast.Always(rest[-1], rest[0] if len(rest) == 2 else None)

    def eventually(self, _op, *rest):
        return ast.Eventually(rest[-1], rest[0] if len(rest) == 2 else None)

    def last(self, _op, arg):
        return ast.Last(arg)

    @v_args(meta=True)
    def bound(self, meta, children):
        lo, hi = children
        if lo < 0 or hi < 0:
            raise self._error(f"a step bound cannot be negative: [{lo}, {hi}]", meta)
        if lo > hi:
            raise self._error(f"inverted step bound [{lo}, {hi}]: the first number must not exceed the second", meta)
        return ast.Bound(lo, hi)

    def signed_int(self, token):
        return self._integer(token)

    def neg_int(self, token):
        return -self._integer(token)

    def _object(self, token) -> int | str:
        """An object's id, or its name (resolved against the world: binding.py, name_objects)."""
        return self._integer(token) if getattr(token, "type", None) == "INT" else str(token)

    def _integer(self, token) -> int:
        """An integer literal (object id, step bound) of at most MAX_INT_DIGITS digits."""
        if len(token) > MAX_INT_DIGITS:
            raise self._error(f"the integer has {len(token)} digits; at most {MAX_INT_DIGITS} are allowed", token)
        return int(token)

    def signed_number(self, token):
        return self._finite(float(token), token)

    def neg_number(self, token):
        return -self._finite(float(token), token)

    def _finite(self, value: float, where) -> float:
        if not math.isfinite(value):
            raise self._error("the number is too large to be represented", where)
        return value

    def true(self):
        return ast.Const(True)

    def false(self):
        return ast.Const(False)

    # ---- atoms (a trailing _RobotRef is the robot the atom is about)
    def pickup(self, obj, robot=None):
        return ast.PickUp(self._object(obj), robot)

    def dropoff(self, obj, *rest):
        robot = rest[-1] if rest and isinstance(rest[-1], _RobotRef) else None
        target = rest[0] if rest and not isinstance(rest[0], _RobotRef) else None
        return ast.DropOff(self._object(obj), target, robot)

    def goto(self, target, robot=None):
        return ast.GoTo(target, robot)

    def gohome(self, robot=None):
        return ast.GoHome(robot)

    def carrying(self, obj, robot=None):
        return ast.Carrying(self._object(obj), robot)

    def at(self, target, robot=None):
        return ast.At(target, robot)

    def home(self, robot=None):
        return ast.Home(robot)

    def inside(self, name, robot=None):
        return ast.In(str(name), robot)

    def through(self, name, robot=None):
        return ast.Through(str(name), robot)

    def point(self, x, y):
        return ast.Point(x, y)

    coords = point

    def NAME(self, token):
        return str(token)

    @v_args(meta=True)
    def relation(self, meta, children):
        lhs, op, rhs = children
        self._representable(lhs - rhs, "difference of the two sides", meta)  # what the encoder and checker compute
        return ast.Relation(lhs, _COMPARATOR_ASCII.get(str(op), str(op)), rhs)

    # ---- linear terms
    def number(self, token):
        return ast.LinTerm.constant(self._finite(float(token), token))

    def neg(self, term):
        return term.scale(-1.0)

    @v_args(meta=True)
    def add(self, meta, children):
        a, b = children
        return self._representable(a + b, "sum", meta)

    @v_args(meta=True)
    def sub(self, meta, children):
        a, b = children
        return self._representable(a - b, "difference", meta)

    def _representable(self, term: ast.LinTerm, what: str, meta) -> ast.LinTerm:
        """Every coefficient and the constant finite: an overflow is the user's number, not ours."""
        if not all(math.isfinite(c) for _, c in term.coefs) or not math.isfinite(term.const):
            raise self._error(f"the {what} is too large to be represented", meta)
        return term

    @v_args(meta=True)
    def mul(self, meta, children):
        a, b = children
        if not a.is_constant and not b.is_constant:
            raise self._error("a product of two variables is not linear; one factor must be a number", meta)
        return self._representable(b.scale(a.const) if a.is_constant else a.scale(b.const), "product", meta)

    @v_args(meta=True)
    def div(self, meta, children):
        a, b = children
        if not b.is_constant:
            raise self._error("division by a variable is not linear; divide by a number", meta)
        if b.const == 0:
            raise self._error("division by zero", meta)
        return self._representable(a.scale(1.0 / b.const), "quotient", meta)

    def _var(self, name: str, obj: int | None = None, robot: str | None = None):
        return ast.LinTerm.of({ast.Shifted(ast.StateVar(name, obj, robot or "")): 1.0})

    def var_x(self, robot=None):
        return self._var("x", robot=robot)

    def var_y(self, robot=None):
        return self._var("y", robot=robot)

    def var_theta(self, robot=None):
        return self._var("theta", robot=robot)

    def var_obj(self, obj, axis):
        return self._var(f"obj.{axis}", self._object(obj))

    def shift_next(self, term):
        return term.shifted(+1)

    def shift_prev(self, term):
        return term.shifted(-1)
