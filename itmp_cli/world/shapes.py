"""The geometry of world files: points, headings, intervals, rectangles and convex polygons, and their
inflation by a robot's clearance."""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import Annotated, Any

from pydantic import AfterValidator, BaseModel, BeforeValidator, ConfigDict, Field, ValidationInfo, model_validator

from ..spec.format import format_point

Pt = tuple[float, float]
"""A point (x, y) of the plane: the one alias for points of the package."""


class FieldProblem(ValueError):
    """A cross-field inconsistency, tied to the field at ``loc`` so the message can point at its line
    (raised by the shapes here and the schema's validators; loading.py locates it)."""

    def __init__(self, loc: tuple[str | int, ...], message: str, at_key: bool = False):
        super().__init__(message)
        self.loc, self.at_key = loc, at_key
        """``at_key``: the caret goes to the key at ``loc`` (the field should not be there at all)."""


def normalise_heading(degrees: float) -> float:
    """Heading in [0, 360), to the 3 decimals a plan prints, so a printed pose is the pose itself."""
    value = math.fmod(round(float(degrees), 3), 360.0)
    value = value + 360.0 if value < 0 else value
    return 0.0 if value >= 360.0 else value


def pose_offset(size: float, heading_deg: float) -> Pt:
    """Vector from the robot's reference point to what it faces: (size/2)(cos θ, sin θ), snapped on the axes."""
    rad = math.radians(heading_deg)
    c, s = math.cos(rad), math.sin(rad)
    c = round(c) if abs(c - round(c)) < 1e-12 else c
    s = round(s) if abs(s - round(s)) < 1e-12 else s
    return (size / 2 * c, size / 2 * s)


def apart(a: Pt, b: Pt, gap: float) -> bool:
    """Whether two reference points are separated along one axis by ``gap`` (two robots' footprints do
    not overlap): the rule between robots, docs/semantics.md."""
    return abs(a[0] - b[0]) >= gap or abs(a[1] - b[1]) >= gap


class StrictModel(BaseModel):
    """The base of every model of a world file: no unknown keys, frozen, finite numbers."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


def _ordered(value: Any) -> Any:
    """A point is a list ``[x, y]``: a YAML set has no order, so it cannot say which number is x."""
    if isinstance(value, (set, frozenset)):
        raise ValueError("a point is a list [x, y]; a set has no order")
    return value


MAX_COORDINATE = 1e6
"""Largest magnitude of a coordinate or a length of a world, in its unit: what every back end holds to within
the checker's tolerance τ (docs/semantics.md, "Tolerance", which derives it)."""
MIN_FEATURE = 0.02
"""Narrowest interval and smallest size of a world: 2τ, below which the checker, which lets a step reach τ
into what it must avoid from either side, cannot tell a feature from none (docs/semantics.md, "Tolerance")."""
UNITS_HINT = "give the world and the mission in larger units (metres instead of millimetres)"
SMALL_UNITS_HINT = "give the world and the mission in smaller units (millimetres instead of metres)"


FILE = "file"
"""The validation context of a world as its file gives it (``{FILE: True}``): the limits below are checked
there, not on the shapes derived from a world (an obstacle inflated, a wall outside the workspace)."""


def _from_file(info: ValidationInfo) -> bool:
    return bool(info.context and info.context.get(FILE))


def _held(value: float, info: ValidationInfo) -> float:
    """A coordinate or a length of a world file within ±MAX_COORDINATE, else the limit and what to do."""
    if _from_file(info) and abs(value) > MAX_COORDINATE:
        raise ValueError(
            f"{value:g} lies beyond ±{MAX_COORDINATE:g}, the largest number the planner holds to its tolerance "
            f'(docs/semantics.md, "Tolerance"); {UNITS_HINT}'
        )
    return value


def _resolved(value: float, info: ValidationInfo) -> float:
    """A size of a world file of at least MIN_FEATURE, else the limit and what to do."""
    if _from_file(info) and value < MIN_FEATURE:
        raise ValueError(
            f"{value:g} is below {MIN_FEATURE:g}, the smallest size the checker's tolerance tells apart "
            f'(docs/semantics.md, "Tolerance"); {SMALL_UNITS_HINT}'
        )
    return value


Number = Annotated[float, Field(strict=True, allow_inf_nan=False)]
"""A number: strict, so that ``true`` or ``'600'`` is refused instead of read as 1 or 600."""
Heading = Number
"""Degrees, any finite number (taken modulo 360)."""
Coordinate = Annotated[Number, AfterValidator(_held)]
"""A coordinate, within ±MAX_COORDINATE."""
Size = Annotated[Number, Field(gt=0), AfterValidator(_resolved), AfterValidator(_held)]
"""The side of a square footprint: from MIN_FEATURE to MAX_COORDINATE."""
Margin = Annotated[Number, Field(ge=0), AfterValidator(_held)]
"""Room kept beyond a footprint: from 0 to MAX_COORDINATE."""
Point2 = Annotated[tuple[Coordinate, Coordinate], BeforeValidator(_ordered)]


class Interval(StrictModel):
    """A closed interval lo <= hi, written ``[lo, hi]``."""

    lo: Coordinate
    hi: Coordinate

    @model_validator(mode="before")
    @classmethod
    def _from_pair(cls, value: Any) -> Any:
        if isinstance(value, (list, tuple)):
            if len(value) != 2:
                raise ValueError(f"an interval is [lo, hi], got {len(value)} number{'' if len(value) == 1 else 's'}")
            return {"lo": value[0], "hi": value[1]}
        return value

    @model_validator(mode="after")
    def _ordered(self, info: ValidationInfo) -> Interval:
        if self.lo >= self.hi:
            raise ValueError(f"inverted or empty interval [{self.lo:g}, {self.hi:g}]: lo must be below hi")
        if _from_file(info) and self.hi - self.lo < MIN_FEATURE:
            raise ValueError(
                f"the interval [{self.lo:g}, {self.hi:g}] is narrower than {MIN_FEATURE:g}, the narrowest feature the "
                f'checker\'s tolerance tells apart (docs/semantics.md, "Tolerance"); {SMALL_UNITS_HINT}'
            )
        return self

    def contains(self, v: float, margin: float = 0.0) -> bool:
        return self.lo - margin <= v <= self.hi + margin


class Rect(StrictModel):
    """An axis-aligned rectangle."""

    x: Interval
    y: Interval

    def contains(self, p: Pt, margin: float = 0.0) -> bool:
        return self.x.contains(p[0], margin) and self.y.contains(p[1], margin)

    def strictly_contains(self, p: Pt) -> bool:
        return self.x.lo < p[0] < self.x.hi and self.y.lo < p[1] < self.y.hi

    def inflated(self, by: float) -> Rect:
        return Rect(x=Interval(lo=self.x.lo - by, hi=self.x.hi + by), y=Interval(lo=self.y.lo - by, hi=self.y.hi + by))


@dataclass(frozen=True)
class ConvexPolygon:
    """A convex polygon: vertices counter-clockwise, none repeated, no three consecutive on one line."""

    vertices: tuple[Pt, ...]

    @functools.cached_property
    def edges(self) -> tuple[tuple[float, float, float], ...]:
        """Each edge as ``(nx, ny, offset)``: the closed outer half-plane is ``nx·x + ny·y >= offset``.

        The normal is (dy, -dx) of the edge, divided by the gcd of its components when both are whole,
        so whole vertices give whole coefficients (docs/encoding.md, "Convex polygons")."""
        found = []
        for (ax, ay), (bx, by) in zip(self.vertices, self.vertices[1:] + self.vertices[:1]):
            nx, ny = by - ay, ax - bx
            if nx.is_integer() and ny.is_integer():
                g = math.gcd(int(nx), int(ny))
                nx, ny = nx / g, ny / g
            found.append((nx, ny, nx * ax + ny * ay))
        return tuple(found)

    def strictly_contains(self, p: Pt) -> bool:
        return all(nx * p[0] + ny * p[1] < off for nx, ny, off in self.edges)

    def inflated(self, by: float) -> ConvexPolygon:
        """The Minkowski sum with the square [-by, by]²: where the reference point of a square footprint of
        half-side ``by`` may not be. The hull of every vertex moved to every corner of the square."""
        corners = [(x + dx, y + dy) for x, y in self.vertices for dx in (-by, by) for dy in (-by, by)]
        return ConvexPolygon(convex_hull(corners))

    @property
    def box(self) -> tuple[float, float, float, float]:
        """The bounding box (x_lo, x_hi, y_lo, y_hi)."""
        xs, ys = [v[0] for v in self.vertices], [v[1] for v in self.vertices]
        return (min(xs), max(xs), min(ys), max(ys))

    @property
    def axis_aligned(self) -> bool:
        """Whether every edge is horizontal or vertical (the polygon is a rectangle)."""
        return all(nx == 0 or ny == 0 for nx, ny, _ in self.edges)


def _cross(o: Pt, a: Pt, b: Pt) -> float:
    return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])


def convex_hull(points: list[Pt]) -> tuple[Pt, ...]:
    """The convex hull, counter-clockwise from the lowest-leftmost point, without collinear points
    (Andrew's monotone chain)."""
    pts = sorted(set(points))
    if len(pts) < 3:
        return tuple(pts)
    lower: list[Pt] = []
    upper: list[Pt] = []
    for p in pts:
        while len(lower) >= 2 and _cross(lower[-2], lower[-1], p) <= 0:
            lower.pop()
        lower.append(p)
    for p in reversed(pts):
        while len(upper) >= 2 and _cross(upper[-2], upper[-1], p) <= 0:
            upper.pop()
        upper.append(p)
    return tuple(lower[:-1] + upper[:-1])


CONVEX_HINT = "split it into convex pieces, each an obstacle of its own"


def convex_vertices(points: tuple[Pt, ...]) -> tuple[Pt, ...]:
    """The vertices of a convex polygon written in either orientation, counter-clockwise, with repeats and
    vertices on a straight run dropped; a FieldProblem at the offending vertex if it is not convex."""

    def vertex(i: int) -> str:
        return f"vertex {i + 1} {format_point(points[i])}"

    kept = [i for n, i in enumerate(range(len(points))) if n == 0 or points[i] != points[i - 1]]
    while len(kept) > 1 and points[kept[-1]] == points[kept[0]]:
        kept.pop()
    area = sum(_cross((0.0, 0.0), points[i], points[j]) for i, j in zip(kept, kept[1:] + kept[:1]))
    if len(kept) < 3 or all(_cross(points[kept[0]], points[kept[1]], points[i]) == 0 for i in kept[2:]):
        raise FieldProblem((), "a polygon needs at least 3 vertices that are not all on one line")
    if area == 0:  # a symmetric bow-tie, or a way out and back along the same edges
        raise FieldProblem((), f"the polygon crosses itself or doubles back (its area is zero); {CONVEX_HINT}")
    if area < 0:
        kept.reverse()
    turning = 0.0
    convex: list[int] = []
    for n, i in enumerate(kept):
        before, after = points[kept[n - 1]], points[kept[(n + 1) % len(kept)]]
        cross = _cross(before, points[i], after)
        dot = (points[i][0] - before[0]) * (after[0] - points[i][0]) + (points[i][1] - before[1]) * (after[1] - points[i][1])
        if cross < 0 or (cross == 0 and dot < 0):
            raise FieldProblem((i,), f"the polygon is not convex: it turns the wrong way at {vertex(i)}; {CONVEX_HINT}")
        turning += math.atan2(cross, dot)
        if turning > 2 * math.pi + 1e-9:
            raise FieldProblem((i,), f"the polygon crosses itself (it winds round twice by {vertex(i)}); {CONVEX_HINT}")
        if cross != 0:
            convex.append(i)
    return tuple(points[i] for i in convex)
