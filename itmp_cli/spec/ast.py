"""Typed, immutable syntax tree of CLTLB(D) missions.

The tree is what the parser produces and what the formatter prints; the
encoder and the checker both read it. Meanings are in docs/semantics.md.
"""

from __future__ import annotations

import functools
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field

# --------------------------------------------------------------------------- terms


@functools.total_ordering
@dataclass(frozen=True)
class StateVar:
    """A scalar of the state at one instant: ``x``, ``y``, ``theta`` or ``obj[j].x``/``.y``."""

    name: str  # "x", "y", "theta", "obj.x", "obj.y"
    obj: int | str | None = None
    """The object's id, or its name until the world resolves it."""
    robot: str = ""
    """The robot whose pose it reads (``x@r1``); "" unqualified (a string, so that variables sort)."""

    def _key(self) -> tuple:
        """Ids before names, so that a term of both kinds still has one canonical order."""
        obj = (0, 0, "") if self.obj is None else (1, self.obj, "") if isinstance(self.obj, int) else (2, 0, self.obj)
        return (self.name, obj, self.robot)

    def __lt__(self, other: StateVar) -> bool:
        return self._key() < other._key()

    def __str__(self) -> str:
        if self.obj is None:
            return self.name + (f"@{self.robot}" if self.robot else "")
        return f"obj[{self.obj}].{self.name[-1]}"


def shift_runs(steps: Iterable[int]) -> tuple[int, ...]:
    """Shifts, outermost first, with neighbours of one sign merged: ``next(next(t))`` reads ``k+2``
    (clamped once at the end), but ``prev(next(t))`` is not ``t``: at instant 0, ``prev`` stutters at
    0 and ``next`` then reads 1. Runs of opposite signs are therefore kept apart, in order."""
    runs: list[int] = []
    for step in steps:
        if step == 0:
            continue
        if runs and (runs[-1] > 0) == (step > 0):
            runs[-1] += step
        else:
            runs.append(step)
    return tuple(runs)


@dataclass(frozen=True, order=True)
class Shifted:
    """A state variable read through ``next`` (+1) and ``prev`` (-1): ``shifts`` are the runs of one
    sign from the outermost inwards, each applied to the instant with the trace's stutter at the ends
    (docs/semantics.md, "Terms")."""

    var: StateVar
    shifts: tuple[int, ...] = ()

    def __str__(self) -> str:
        text = str(self.var)
        for run in reversed(self.shifts):
            for _ in range(abs(run)):
                text = f"{'next' if run > 0 else 'prev'}({text})"
        return text


@dataclass(frozen=True)
class LinTerm:
    """A linear term ``sum(coef * var) + const``, kept in a canonical sorted form."""

    coefs: tuple[tuple[Shifted, float], ...] = ()
    const: float = 0.0

    @staticmethod
    def of(coefs: dict[Shifted, float], const: float = 0.0) -> LinTerm:
        items = tuple(sorted((v, float(c)) for v, c in coefs.items() if c != 0))
        return LinTerm(items, float(const))

    @staticmethod
    def constant(value: float) -> LinTerm:
        return LinTerm((), float(value))

    @property
    def is_constant(self) -> bool:
        return not self.coefs

    def _as_dict(self) -> dict[Shifted, float]:
        return dict(self.coefs)

    def __add__(self, other: LinTerm) -> LinTerm:
        coefs = self._as_dict()
        for v, c in other.coefs:
            coefs[v] = coefs.get(v, 0.0) + c
        return LinTerm.of(coefs, self.const + other.const)

    def scale(self, factor: float) -> LinTerm:
        return LinTerm.of({v: c * factor for v, c in self.coefs}, self.const * factor)

    def __sub__(self, other: LinTerm) -> LinTerm:
        return self + other.scale(-1.0)

    def shifted(self, by: int) -> LinTerm:
        return LinTerm.of({Shifted(v.var, shift_runs((by, *v.shifts))): c for v, c in self.coefs}, self.const)


# --------------------------------------------------------------------------- formulas


@dataclass(frozen=True)
class Point:
    x: float
    y: float


Target = Point | str
"""A place: literal coordinates, or the name of a location of the world."""


def place(target: Target) -> tuple[float, float] | str:
    """A target as the world resolves places: a coordinate pair or a name."""
    return target if isinstance(target, str) else (target.x, target.y)


@dataclass(frozen=True)
class Bound:
    """A closed window ``[lo, hi]`` of steps, relative to the instant of evaluation."""

    lo: int
    hi: int


@dataclass(frozen=True)
class Formula:
    """Base class of all formula nodes."""

    def children(self) -> tuple[Formula, ...]:
        return ()

    def walk(self) -> Iterator[Formula]:
        """Every node of the tree, parents before children."""
        yield self
        for child in self.children():
            yield from child.walk()


@dataclass(frozen=True)
class Const(Formula):
    value: bool


# Tasks: events, true at the instant at which a primitive completes.


@dataclass(frozen=True)
class Task(Formula):
    """Base class of task atoms."""


@dataclass(frozen=True)
class PickUp(Task):
    obj: int | str
    robot: str | None = None


@dataclass(frozen=True)
class DropOff(Task):
    obj: int | str
    target: Target | None = None
    robot: str | None = None


@dataclass(frozen=True)
class GoTo(Task):
    target: Target
    robot: str | None = None


@dataclass(frozen=True)
class GoHome(Task):
    robot: str | None = None


# State atoms.


@dataclass(frozen=True)
class Carrying(Formula):
    obj: int | str
    robot: str | None = None


@dataclass(frozen=True)
class At(Formula):
    target: Target
    robot: str | None = None


@dataclass(frozen=True)
class Home(Formula):
    robot: str | None = None


@dataclass(frozen=True)
class In(Formula):
    region: str
    robot: str | None = None


@dataclass(frozen=True)
class Through(Formula):
    """The step that ends at the instant meets the region's interior (false at 0): a keep-out atom,
    allowed only negated (``G !through(r)``), where the side rule encodes it soundly."""

    region: str
    robot: str | None = None


ROBOT_ATOMS = (PickUp, DropOff, GoTo, GoHome, Carrying, At, Home, In, Through)
"""Atoms about one robot: qualified with ``@id``, or unqualified (docs/semantics.md, "Several robots")."""
STATE_ATOMS = (Carrying, At, Home, In, Through)
"""Robot atoms that are about a robot's state, not a task any robot may do."""

COMPARATORS = ("<", "<=", "=", "!=", ">=", ">")


@dataclass(frozen=True)
class Relation(Formula):
    lhs: LinTerm
    op: str
    rhs: LinTerm


# Connectives.


@dataclass(frozen=True)
class Unary(Formula):
    arg: Formula

    def children(self) -> tuple[Formula, ...]:
        return (self.arg,)


@dataclass(frozen=True)
class Binary(Formula):
    left: Formula
    right: Formula

    def children(self) -> tuple[Formula, ...]:
        return (self.left, self.right)


@dataclass(frozen=True)
class Not(Unary):
    pass


@dataclass(frozen=True)
class Next(Unary):
    """Strong next: false at the last instant."""


@dataclass(frozen=True)
class Prev(Unary):
    """Strong previous: false at instant 0."""


@dataclass(frozen=True)
class Always(Unary):
    bound: Bound | None = None


@dataclass(frozen=True)
class Eventually(Unary):
    bound: Bound | None = None


@dataclass(frozen=True)
class Last(Unary):
    """The argument holds at the final instant K."""


@dataclass(frozen=True)
class And(Binary):
    pass


@dataclass(frozen=True)
class Or(Binary):
    pass


@dataclass(frozen=True)
class Implies(Binary):
    pass


@dataclass(frozen=True)
class Iff(Binary):
    pass


@dataclass(frozen=True)
class Until(Binary):
    bound: Bound | None = None


@dataclass(frozen=True)
class Since(Binary):
    bound: Bound | None = None


def qualified(f: Formula, robot: str) -> Formula:
    """``f`` with every unqualified robot atom and pose variable read as robot ``robot``'s (the ``r1: ...``
    lines of a spec); atoms already qualified keep their robot."""
    match f:
        case Relation(lhs, op, rhs):
            return Relation(_qualified_term(lhs, robot), op, _qualified_term(rhs, robot))
        case _ if isinstance(f, ROBOT_ATOMS):
            return f if f.robot is not None else type(f)(**{**f.__dict__, "robot": robot})
        case Unary():
            return type(f)(**{**f.__dict__, "arg": qualified(f.arg, robot)})
        case Binary():
            return type(f)(**{**f.__dict__, "left": qualified(f.left, robot), "right": qualified(f.right, robot)})
    return f


def _qualified_term(term: LinTerm, robot: str) -> LinTerm:
    def var(v: StateVar) -> StateVar:
        return v if v.obj is not None or v.robot else StateVar(v.name, None, robot)

    return LinTerm.of({Shifted(var(s.var), s.shifts): c for s, c in term.coefs}, term.const)


def conjuncts(f: Formula) -> list[Formula]:
    """The parts of a conjunction, left to right (the formula itself when it is none); without recursion,
    as a generated mission may conjoin hundreds of parts."""
    found: list[Formula] = []
    stack = [f]
    while stack:
        node = stack.pop()
        if isinstance(node, And):
            stack += [node.right, node.left]
        else:
            found.append(node)
    return found


@dataclass(frozen=True)
class Mission:
    """A parsed mission: the formula plus where it came from, for messages."""

    formula: Formula
    source: str = field(default="<spec>", compare=False)
    text: str = field(default="", compare=False, repr=False)
    """The spec's text, for messages that point into it."""

    def objects(self) -> set[int]:
        """Object ids the mission mentions."""
        ids: set[int] = set()
        for node in self.formula.walk():
            if isinstance(node, (PickUp, DropOff, Carrying)):
                ids.add(node.obj)
            elif isinstance(node, Relation):
                for v, _ in node.lhs.coefs + node.rhs.coefs:
                    if v.var.obj is not None:
                        ids.add(v.var.obj)
        return ids

    def robots(self) -> set[str]:
        """Robot ids the mission qualifies atoms or terms with."""
        ids: set[str] = set()
        for node in self.formula.walk():
            if isinstance(node, ROBOT_ATOMS) and node.robot is not None:
                ids.add(node.robot)
            elif isinstance(node, Relation):
                ids.update(v.var.robot for v, _ in node.lhs.coefs + node.rhs.coefs if v.var.robot)
        return ids

    def names(self) -> tuple[set[str], set[str]]:
        """Location names and region names the mission mentions."""
        locations: set[str] = set()
        regions: set[str] = set()
        for node in self.formula.walk():
            target = getattr(node, "target", None)
            if isinstance(target, str):
                locations.add(target)
            if isinstance(node, (In, Through)):
                regions.add(node.region)
        return locations, regions
