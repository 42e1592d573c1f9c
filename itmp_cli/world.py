"""World files: pydantic models, safe YAML loading, and messages that name the field and line."""

from __future__ import annotations

import difflib
import functools
import itertools
import math
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any

import yaml
from pydantic import (
    BaseModel,
    BeforeValidator,
    ConfigDict,
    Discriminator,
    Field,
    Tag,
    ValidationError,
    field_validator,
    model_validator,
)

from .errors import SourceLocation, WorldError
from .io_util import read_text, source_name
from .spec.format import format_point

DEFAULT_APPROACH = (0.0, 90.0, 180.0, 270.0)
HOME = "home"
"""Target name that always means the robot's home."""
KEEP_OUT = "keep-out "
"""Key prefix of a keep-out region among the obstacles (``keep-out z``); no obstacle may be called so."""
WALL = "wall "
"""Key prefix of the workspace's walls among the obstacles (``wall left``)."""


class FieldProblem(ValueError):
    """A cross-field inconsistency, tied to the field at ``loc`` so the message can point at its line."""

    def __init__(self, loc: tuple[str | int, ...], message: str, at_key: bool = False):
        super().__init__(message)
        self.loc, self.at_key = loc, at_key
        """``at_key``: the caret goes to the key at ``loc`` (the field should not be there at all)."""


def normalise_heading(degrees: float) -> float:
    """Heading in [0, 360), to the 3 decimals a plan prints, so a printed pose is the pose itself."""
    value = math.fmod(round(float(degrees), 3), 360.0)
    value = value + 360.0 if value < 0 else value
    return 0.0 if value >= 360.0 else value


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


def _ordered(value: Any) -> Any:
    """A point is a list ``[x, y]``: a YAML set has no order, so it cannot say which number is x."""
    if isinstance(value, (set, frozenset)):
        raise ValueError("a point is a list [x, y]; a set has no order")
    return value


Coordinate = Annotated[float, Field(strict=True, allow_inf_nan=False)]
"""A number: strict, so that ``true`` or ``'600'`` is refused instead of read as 1 or 600."""
Point2 = Annotated[tuple[Coordinate, Coordinate], BeforeValidator(_ordered)]


class Interval(_Strict):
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
    def _ordered(self) -> Interval:
        if self.lo >= self.hi:
            raise ValueError(f"inverted or empty interval [{self.lo:g}, {self.hi:g}]: lo must be below hi")
        return self

    def contains(self, v: float, margin: float = 0.0) -> bool:
        return self.lo - margin <= v <= self.hi + margin


class Rect(_Strict):
    """An axis-aligned rectangle."""

    x: Interval
    y: Interval

    def contains(self, p: tuple[float, float], margin: float = 0.0) -> bool:
        return self.x.contains(p[0], margin) and self.y.contains(p[1], margin)

    def strictly_contains(self, p: tuple[float, float]) -> bool:
        return self.x.lo < p[0] < self.x.hi and self.y.lo < p[1] < self.y.hi

    def inflated(self, by: float) -> Rect:
        return Rect(x=Interval(lo=self.x.lo - by, hi=self.x.hi + by), y=Interval(lo=self.y.lo - by, hi=self.y.hi + by))


class Workspace(Rect):
    walls: Annotated[bool, Field(strict=True)] = False
    """The workspace's sides are walls: the whole footprint stays inside, not just the reference point."""


class Region(Rect):
    keep_out: Annotated[bool, Field(strict=True)] = False
    """An obstacle for the path (inflated like one) that the mission may still name as a region."""


ROBOT_ID = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")
"""A robot id is a name of the mission language, so that ``PickUp[1]@r1`` can name it."""


class Robot(_Strict):
    name: str = "robot"
    """The robot's id, which missions qualify atoms with (``GoHome@r1``); ``id`` in a ``robots`` entry."""
    start: Point2
    heading: Coordinate = 0.0
    home: Point2 | None = None
    size: Annotated[float, Field(strict=True, gt=0, allow_inf_nan=False)]
    margin: Annotated[float, Field(strict=True, ge=0, allow_inf_nan=False)] = 0.0
    """Room kept beyond the footprint from every obstacle and wall (not from the objects it handles)."""
    speed: Speed | None = None
    """The real speed's distribution, for deadlines (world units per second)."""

    @property
    def clearance(self) -> float:
        """How far the reference point stays from obstacles and walls: half the footprint's side, plus the margin."""
        return self.size / 2 + self.margin

    @property
    def home_point(self) -> tuple[float, float]:
        return self.home if self.home is not None else self.start

    @field_validator("name")
    @classmethod
    def _spellable(cls, value: str) -> str:
        if not ROBOT_ID.fullmatch(value):
            raise ValueError(f"a robot id is a name (letters, digits, _; not starting with a digit), got '{value}'")
        return value


class FleetRobot(Robot):
    """One robot of a ``robots`` list: the same fields, its id given as ``id``."""

    name: str = Field(validation_alias="id")


def apart(a: tuple[float, float], b: tuple[float, float], gap: float) -> bool:
    """Whether two reference points are separated along one axis by ``gap`` (two robots' footprints do
    not overlap): the rule between robots, docs/semantics.md."""
    return abs(a[0] - b[0]) >= gap or abs(a[1] - b[1]) >= gap


class WorldObject(_Strict):
    id: Annotated[int, Field(strict=True, ge=0)]
    name: str | None = None
    """Optional: what a mission may call the object instead of its id (``PickUp[box]``)."""
    position: Point2
    approach: tuple[Coordinate, ...] = DEFAULT_APPROACH
    size: Annotated[float, Field(strict=True, gt=0, allow_inf_nan=False)] | None = None
    """Side of the object's square footprint; the robot then holds it with its front touching the object's side."""
    blocks: Annotated[bool, Field(strict=True)] = False
    """Not carried, the object is an obstacle of its footprint where it lies (needs a size)."""
    keep_clear: Annotated[bool, Field(strict=True)] = False
    """Carried, the robot keeps the carrying envelope out of what blocks (docs/semantics.md, "Carried
    loads"; needs a size). Off by default: the envelope is conservative, and a box in a corner or
    against a shelf may then not be picked up at all."""
    movable: Annotated[bool, Field(strict=True)] = False
    """A plan may pick the object up as often as it likes, named by the mission or not (to clear it out of
    the way); without it the object moves only by the pick-ups the mission asks for (spec/handling.py)."""

    @model_validator(mode="after")
    def _sized_if_blocking(self) -> WorldObject:
        for flag in ("blocks", "keep_clear"):
            if getattr(self, flag) and self.size is None:
                what = "blocks" if flag == "blocks" else "keeps clear when carried"
                raise FieldProblem((flag,), f"an object that {what} needs a size: the side of its square footprint")
        return self

    @field_validator("approach")
    @classmethod
    def _headings(cls, value: tuple[float, ...]) -> tuple[float, ...]:
        if not value:
            raise ValueError("give at least one approach heading")
        normalised = tuple(sorted({normalise_heading(h) for h in value}))
        return normalised


class Obstacle(Rect):
    name: str | None = None
    """Optional: an obstacle without one is called by its place in the file, ``obstacle 3`` (from 1)."""


Pt = tuple[float, float]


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


class PolygonObstacle(_Strict):
    """A convex polygon obstacle, ``{name, polygon: [[x, y], ...]}``; its vertices kept counter-clockwise."""

    name: str | None = None
    polygon: tuple[Point2, ...]

    @field_validator("polygon")
    @classmethod
    def _convex(cls, value: tuple[Pt, ...]) -> tuple[Pt, ...]:
        return convex_vertices(tuple((float(x), float(y)) for x, y in value))

    @property
    def shape(self) -> ConvexPolygon:
        return ConvexPolygon(self.polygon)


def _obstacle_kind(value: Any) -> str:
    """Which kind of obstacle an entry is: a polygon when it has ``polygon``, a rectangle otherwise."""
    polygon = isinstance(value, PolygonObstacle) or (isinstance(value, dict) and "polygon" in value)
    return _POLYGON_TAG if polygon else _RECT_TAG


_RECT_TAG, _POLYGON_TAG = "<rectangle>", "<polygon>"
"""The tags of the two kinds of obstacle, which pydantic puts into error locations (dropped for messages)."""
AnyObstacle = Annotated[
    Annotated[Obstacle, Tag(_RECT_TAG)] | Annotated[PolygonObstacle, Tag(_POLYGON_TAG)], Discriminator(_obstacle_kind)
]


class Door(Rect):
    """A rectangle that blocks like an obstacle when closed; open, independently of the others, with
    probability ``p_open`` (docs/semantics.md, "Doors and the chance of success")."""

    name: str
    p_open: Annotated[float, Field(strict=True, gt=0, le=1, allow_inf_nan=False)]


SPEED_DISTRIBUTIONS = ("uniform",)
"""The speed distributions a world may give (the deadline's chance is exact for each)."""


class Speed(_Strict):
    """The robot's real speed, in world units per second: drawn once per mission from ``distribution``
    over [min, max]; ``nominal`` is what the robot is told (reported, not used by the chance), by default
    the midpoint of min and max."""

    min: Annotated[float, Field(strict=True, gt=0, allow_inf_nan=False)]
    nominal: Annotated[float, Field(strict=True, gt=0, allow_inf_nan=False)]
    max: Annotated[float, Field(strict=True, gt=0, allow_inf_nan=False)]
    distribution: str = "uniform"

    @model_validator(mode="before")
    @classmethod
    def _midpoint(cls, data: Any) -> Any:
        """No nominal given: the midpoint of min and max (when those are numbers; else their own errors say so)."""
        bounds = [data.get(k) for k in ("min", "max")] if isinstance(data, dict) and "nominal" not in data else []
        if bounds and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in bounds):
            return {**data, "nominal": (bounds[0] + bounds[1]) / 2}
        return data

    @model_validator(mode="after")
    def _ordered(self) -> Speed:
        if self.distribution not in SPEED_DISTRIBUTIONS:
            raise FieldProblem(
                ("distribution",),
                f"speed distribution '{self.distribution}' is not supported; only {', '.join(SPEED_DISTRIBUTIONS)}",
            )
        if not self.min < self.max:
            raise FieldProblem(("max",), f"speed max {self.max:g} must be above min {self.min:g}")
        if not self.min <= self.nominal <= self.max:
            raise FieldProblem(
                ("nominal",), f"nominal speed {self.nominal:g} must lie in [min, max] = [{self.min:g}, {self.max:g}]"
            )
        return self

    def p_at_least(self, v: float) -> float:
        """P(speed >= v), exact for the uniform distribution."""
        return min(1.0, max(0.0, (self.max - v) / (self.max - self.min)))


class World(_Strict):
    workspace: Workspace
    robot: Robot | None = None
    """The one-robot shorthand; ``robots`` lists several. Code reads ``robots`` for both."""
    fleet: tuple[FleetRobot, ...] = Field((), validation_alias="robots")
    objects: tuple[WorldObject, ...] = ()
    obstacles: tuple[AnyObstacle, ...] = ()
    """Rectangles and convex polygons, in file order (which names unnamed ones)."""
    locations: dict[str, Point2] = {}
    regions: dict[str, Region] = {}
    doors: tuple[Door, ...] = ()
    deadline: Annotated[float, Field(strict=True, gt=0, allow_inf_nan=False)] | None = None
    """Seconds for the whole mission; needs ``robot.speed``."""

    @property
    def uncertain(self) -> bool:
        """Whether the world has doors or a deadline: plans then have a chance of success below one."""
        return bool(self.doors) or self.deadline is not None

    @property
    def robots(self) -> tuple[Robot, ...]:
        """Every robot of the world, in file order: a one-robot world is a world of one."""
        return (self.robot,) if self.robot is not None else self.fleet

    def robot_named(self, name: str) -> Robot:
        for r in self.robots:
            if r.name == name:
                return r
        raise KeyError(name)

    @model_validator(mode="after")
    def _consistent(self) -> World:
        if (self.robot is None) == (not self.fleet):
            raise FieldProblem(
                ("robot",) if self.robot is not None else (),
                "give either robot: {...} (one robot) or robots: [{id: ..., ...}, ...], not both"
                if self.robot is not None
                else "missing key 'robot' (or 'robots', a list of robots each with an id)",
            )
        ids: dict[str, int] = {}
        for i, r in enumerate(self.fleet):
            if r.name in ids:
                raise FieldProblem(("robots", i, "id"), f"duplicate robot id '{r.name}'")
            ids[r.name] = i
        seen_ids: set[int] = set()
        seen_names: set[str] = set()
        for i, o in enumerate(self.objects):
            if o.id in seen_ids:
                raise FieldProblem(("objects", i, "id"), f"duplicate object id {o.id}")
            seen_ids.add(o.id)
            if o.name is not None:
                if not re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*", o.name):
                    raise FieldProblem(("objects", i, "name"), f"an object's name is a word (letters, digits, _), got '{o.name}'")
                if o.name in seen_names:
                    raise FieldProblem(("objects", i, "name"), f"duplicate object name '{o.name}'")
                seen_names.add(o.name)
        first_with: dict[str, int] = {}
        for i, key in enumerate(self.obstacle_keys()):
            if key.startswith((KEEP_OUT, WALL)):
                raise FieldProblem(("obstacles", i, "name"), f"an obstacle's name cannot begin with '{key.split()[0]} '")
            if key in first_with:
                pair = (first_with[key], i)
                unnamed = next((n for n in pair if self.obstacles[n].name is None), None)
                note = "" if unnamed is None else f" (what unnamed obstacle {unnamed + 1} is called)"
                named = i if unnamed is None else next(n for n in pair if n != unnamed)
                raise FieldProblem(("obstacles", named, "name"), f"duplicate obstacle name '{key}'{note}")
            first_with[key] = i
        door_names: set[str] = set()
        for i, d in enumerate(self.doors):
            if d.name in door_names or d.name in first_with:
                raise FieldProblem(("doors", i, "name"), f"duplicate name '{d.name}' (doors and obstacles share names)")
            door_names.add(d.name)
            ws = self.workspace
            if d.x.hi <= ws.x.lo or d.x.lo >= ws.x.hi or d.y.hi <= ws.y.lo or d.y.lo >= ws.y.hi:
                # no path can cross it, so its p_open would be silently ignored: a typo in its coordinates, likely
                raise FieldProblem(
                    ("doors", i),
                    f"door '{d.name}' lies outside the workspace x [{ws.x.lo:g}, {ws.x.hi:g}], "
                    f"y [{ws.y.lo:g}, {ws.y.hi:g}]: no path could cross it",
                )
        if self.robot is None:
            speeds = [("robots", i, "speed") for i, r in enumerate(self.fleet) if r.speed is not None]
            uncertain = [("doors",)] * bool(self.doors) + [("deadline",)] * (self.deadline is not None) + speeds
            if uncertain:
                raise FieldProblem(
                    uncertain[0], "doors, speeds and deadlines are for one robot only (not yet for robots: [...])", at_key=True
                )
        if self.deadline is not None and (self.robot is None or self.robot.speed is None):
            raise FieldProblem(("deadline",), "a deadline needs the robot's speed: robot.speed: {min, max}")
        if HOME in self.locations:
            raise FieldProblem(("locations", HOME), f"'{HOME}' is reserved for the robot's home; set robot.home instead")
        for where, robot in self._robot_fields():
            self._check_robot(where, robot)
        for field in ("start", "home_point"):
            for (_, a), (wb, b) in itertools.combinations(self._robot_fields(), 2):
                pa, pb = getattr(a, field), getattr(b, field)
                if not apart(pa, pb, (a.size + b.size) / 2):
                    key = "start" if field == "start" else ("home" if b.home is not None else "start")
                    raise FieldProblem(
                        wb + (key,),
                        f"robot '{b.name}' {'starts' if field == 'start' else 'has its home'} at {format_point(pb)}, "
                        f"overlapping robot '{a.name}' at {format_point(pa)}: keep them {(a.size + b.size) / 2:g} apart "
                        "along x or y",
                    )
        return self

    def _robot_fields(self) -> list[tuple[tuple[str | int, ...], Robot]]:
        """Each robot with where it is written (``robot`` or ``robots[i]``), for messages."""
        if self.robot is not None:
            return [(("robot",), self.robot)]
        return [(("robots", i), r) for i, r in enumerate(self.fleet)]

    def _check_robot(self, where: tuple[str | int, ...], robot: Robot) -> None:
        """A robot's start and home inside the workspace and out of every obstacle inflated by its clearance."""
        points = [(where + ("start",), robot.start)]
        if robot.home is not None:
            points.append((where + ("home",), robot.home))
        for i, o in enumerate(self.objects):
            if o.blocks and self.body_box(o.id, o.position, robot).strictly_contains(robot.start):
                raise FieldProblem(("objects", i, "position"), f"object {o.id} blocks and lies under the robot's start")
        for loc, p in points:
            if not self.workspace.contains(p):
                raise FieldProblem(loc, f"{format_point(p)} lies outside the workspace")
            for key, rect in [*self.inflated_obstacles(robot), *self.inflated_polygons(robot)]:
                if rect.strictly_contains(p):
                    raise FieldProblem(
                        loc,
                        f"{format_point(p)} lies inside {self.describe_obstacle(key)} inflated by the robot's clearance "
                        f"{robot.clearance:g}",
                    )

    # ---- derived facts the encoder and the checker both need
    def object(self, obj_id: int) -> WorldObject:
        for o in self.objects:
            if o.id == obj_id:
                return o
        raise KeyError(obj_id)

    def headings(self) -> tuple[float, ...]:
        """The finite set of headings a pose can take: the four axes, the start and all approaches."""
        hs = {*(normalise_heading(r.heading) for r in self.robots), *DEFAULT_APPROACH}
        for o in self.objects:
            hs.update(o.approach)
        return tuple(sorted(hs))

    def point(self, target: tuple[float, float] | str, robot: Robot | None = None) -> tuple[float, float]:
        """Coordinates of a literal point or a named location (``home`` is the robot's home: the given
        robot's, else the first's)."""
        if isinstance(target, str):
            return (robot or self.robots[0]).home_point if target == HOME else self.locations[target]
        return target

    def front_offset(self, obj_id: int, heading: float, robot: Robot | None = None) -> tuple[float, float]:
        """Where the robot holds object ``obj_id``, from its reference point: half its side ahead, plus half
        the object's side when the object has a size (the robot's front touches the object)."""
        return pose_offset((robot or self.robots[0]).size + (self.object(obj_id).size or 0.0), heading)

    def poses_in_front(
        self, obj_id: int, target: tuple[float, float], robot: Robot | None = None
    ) -> list[tuple[float, tuple[float, float]]]:
        """(heading, reference point) of each pose facing ``target`` from one of the object's approach headings."""
        poses = []
        for heading in self.object(obj_id).approach:
            dx, dy = self.front_offset(obj_id, heading, robot)
            poses.append((heading, (target[0] - dx, target[1] - dy)))
        return poses

    def obstacle_keys(self) -> list[str]:
        """What each obstacle is called, in file order: its name, or ``obstacle i`` (from 1) without one."""
        return [o.name if o.name is not None else f"obstacle {i}" for i, o in enumerate(self.obstacles, start=1)]

    def describe_obstacle(self, key: str) -> str:
        """An obstacle as messages name it: ``obstacle 'wall'`` by its name, ``obstacle 3`` without one,
        ``keep-out region 'z'``, ``the workspace's left wall``."""
        if any(o.name == key for o in self.obstacles):
            return f"obstacle '{key}'"
        if key.startswith(KEEP_OUT) and key[len(KEEP_OUT) :] in self.regions:
            return f"keep-out region '{key[len(KEEP_OUT) :]}'"
        if key.startswith(WALL):
            return f"the workspace's {key[len(WALL) :]} wall"
        return key

    def blocking(self, robot: Robot | None = None) -> list[tuple[str, Rect]]:
        """What the robot's path keeps out of, uninflated: rectangular obstacles, keep-out regions, and the walls
        (thin rectangles just outside the workspace, which its footprint then cannot cross; thicker than
        the clearance of ``robot``, by default the largest)."""
        found: list[tuple[str, Rect]] = [(k, o) for k, o in zip(self.obstacle_keys(), self.obstacles) if isinstance(o, Rect)]
        found += [(KEEP_OUT + name, r) for name, r in sorted(self.regions.items()) if r.keep_out]
        if self.workspace.walls:
            ws = self.workspace
            t = 1.0 + (robot.clearance if robot is not None else max(r.clearance for r in self.robots))
            span_x, span_y = Interval(lo=ws.x.lo - t, hi=ws.x.hi + t), Interval(lo=ws.y.lo - t, hi=ws.y.hi + t)
            found += [
                (WALL + "left", Rect(x=Interval(lo=ws.x.lo - t, hi=ws.x.lo), y=span_y)),
                (WALL + "right", Rect(x=Interval(lo=ws.x.hi, hi=ws.x.hi + t), y=span_y)),
                (WALL + "bottom", Rect(x=span_x, y=Interval(lo=ws.y.lo - t, hi=ws.y.lo))),
                (WALL + "top", Rect(x=span_x, y=Interval(lo=ws.y.hi, hi=ws.y.hi + t))),
            ]
        return found

    def polygons(self) -> list[tuple[str, ConvexPolygon]]:
        """(key, polygon) per polygon obstacle, in file order: the rest of what the path keeps out of."""
        return [(k, o.shape) for k, o in zip(self.obstacle_keys(), self.obstacles) if isinstance(o, PolygonObstacle)]

    def inflated_polygons(self, robot: Robot | None = None) -> list[tuple[str, ConvexPolygon]]:
        """(key, polygon grown by the clearance of ``robot``, by default the first, as a Minkowski sum with
        the footprint's square) per polygon obstacle: where the reference point may not be."""
        robot = robot or self.robots[0]
        return [(key, p.inflated(robot.clearance)) for key, p in self.polygons()]

    def body_box(self, obj_id: int, at: tuple[float, float], robot: Robot | None = None) -> Rect:
        """The square the reference point keeps out of for a blocking object lying at ``at``: its footprint
        grown by half the robot's side (the margin is for obstacles and walls: objects are handled)."""
        half = (self.object(obj_id).size or 0.0) / 2 + (robot or self.robots[0]).size / 2
        return Rect(x=Interval(lo=at[0] - half, hi=at[0] + half), y=Interval(lo=at[1] - half, hi=at[1] + half))

    def inflated_doors(self, robot: Robot | None = None) -> list[tuple[Door, Rect]]:
        """Each door with its rectangle inflated by the robot's clearance, as an obstacle would be."""
        robot = robot or self.robots[0]
        return [(d, d.inflated(robot.clearance)) for d in self.doors]

    def with_doors_closed(self, closed: set[str], opened: set[str] = frozenset()) -> World:
        """The same world with the doors of ``closed`` made obstacles and those of ``opened`` known open
        (no longer uncertain, so dropped); validated again, as a closed door may cover the start."""
        data = self.model_dump(exclude={"fleet"})
        data["obstacles"] = list(data["obstacles"]) + [
            {"name": d.name, "x": [d.x.lo, d.x.hi], "y": [d.y.lo, d.y.hi]} for d in self.doors if d.name in closed
        ]
        data["doors"] = [d for d in data["doors"] if d["name"] not in closed | opened]
        return World.model_validate(data)

    def with_margin(self, margin: float) -> World:
        """The same world with the robot's margin set (``--margin``), validated again: a start that the
        larger clearance puts inside an obstacle is an error here too."""
        data = self.model_dump(exclude={"fleet"})
        if self.robot is not None:
            data["robot"]["margin"] = margin
        else:
            data["robots"] = [{**r.model_dump(exclude={"name"}), "id": r.name, "margin": margin} for r in self.fleet]
        try:
            return World.model_validate(data)
        except ValidationError as e:
            detail = "; ".join(str((err.get("ctx") or {}).get("error") or err["msg"]) for err in e.errors())
            raise WorldError(f"with --margin {margin:g}: {detail}") from None

    def inflated_obstacles(self, robot: Robot | None = None) -> list[tuple[str, Rect]]:
        """(key, rectangle inflated by the clearance of ``robot``, by default the first) per thing the path
        keeps out of (``blocking``); the keys are unique (checked on loading)."""
        robot = robot or self.robots[0]
        return [(key, r.inflated(robot.clearance)) for key, r in self.blocking(robot)]


def pose_offset(size: float, heading_deg: float) -> tuple[float, float]:
    """Vector from the robot's reference point to what it faces: (size/2)(cos θ, sin θ), snapped on the axes."""
    rad = math.radians(heading_deg)
    c, s = math.cos(rad), math.sin(rad)
    c = round(c) if abs(c - round(c)) < 1e-12 else c
    s = round(s) if abs(s - round(s)) < 1e-12 else s
    return (size / 2 * c, size / 2 * s)


# --------------------------------------------------------------------------- loading


MAX_DEPTH = 64
"""Deepest nesting of YAML collections a world file may have (a real one needs four or five)."""
MAX_INT_DIGITS = 18
"""Longest integer literal a world file may hold."""


_SAFE_LOADER = getattr(yaml, "CSafeLoader", yaml.SafeLoader)
"""libyaml's parser where PyYAML was built with it (about 10 times faster on large worlds), the
pure-Python one otherwise; both construct with PyYAML's safe constructor, so the rules below hold."""


class _UniqueKeyLoader(_SAFE_LOADER):
    """Safe loader that rejects duplicate mapping keys instead of keeping the last one, keys that are
    collections, and integers too long to be numbers of a world."""

    def construct_mapping(self, node, deep=False):
        if not isinstance(node, yaml.MappingNode):  # e.g. ``!!set 4000``: PyYAML's own message, with the line
            return super().construct_mapping(node, deep=deep)
        seen: set[Any] = set()
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=deep)
            try:
                hash(key)  # not ``key in seen``: a set passes that test (as a frozenset) and fails ``add``
            except TypeError:  # a list, a set or a mapping as a key
                raise yaml.constructor.ConstructorError(
                    None, None, "a key must be a name or a number, not a list, a set or a mapping", key_node.start_mark
                ) from None
            if key in seen:
                raise yaml.constructor.ConstructorError(None, None, f"duplicate key {key!r}", key_node.start_mark)
            seen.add(key)
        return super().construct_mapping(node, deep=deep)

    def construct_object(self, node, deep=False):
        try:
            return super().construct_object(node, deep=deep)
        except (ValueError, OverflowError) as e:  # e.g. a timestamp with month 13: the value's fault, at its line
            raise yaml.constructor.ConstructorError(None, None, f"cannot read this value: {e}", node.start_mark) from None

    def construct_yaml_int(self, node):
        digits = sum(c.isdigit() for c in str(node.value))
        if digits > MAX_INT_DIGITS:
            raise yaml.constructor.ConstructorError(
                None, None, f"the integer has {digits} digits; at most {MAX_INT_DIGITS} are allowed", node.start_mark
            )
        return super().construct_yaml_int(node)


_UniqueKeyLoader.add_constructor("tag:yaml.org,2002:int", _UniqueKeyLoader.construct_yaml_int)


def _check_depth(text: str) -> None:
    """Refuse nesting deeper than MAX_DEPTH before composing, which recurses once per level.

    PyYAML's event parser keeps its own stack, so counting events is safe at any depth."""
    depth = 0
    for event in yaml.parse(text, Loader=_SAFE_LOADER):
        if isinstance(event, yaml.CollectionStartEvent):
            depth += 1
            if depth > MAX_DEPTH:
                raise yaml.constructor.ConstructorError(
                    None, None, f"collections are nested more than {MAX_DEPTH} levels deep", event.start_mark
                )
        elif isinstance(event, yaml.CollectionEndEvent):
            depth -= 1


def _keys(*models: type[BaseModel]) -> tuple[str, ...]:
    """The keys a mapping of these models may have, as a world file spells them (``robots``, ``id``)."""
    names = {
        str(f.validation_alias) if isinstance(f.validation_alias, str) else name
        for model in models
        for name, f in model.model_fields.items()
    }
    return tuple(sorted(names))


_KEYS_BY_FIELD = {
    "": _keys(World),
    "workspace": _keys(Workspace),
    "robot": _keys(Robot),
    "robots": _keys(FleetRobot),
    "speed": _keys(Speed),
    "objects": _keys(WorldObject),
    "obstacles": _keys(Obstacle, PolygonObstacle),
    "doors": _keys(Door),
    "regions": _keys(Region),
}
"""The keys of each kind of mapping of a world file, by the field that holds it (the top level is "")."""


def _keys_at(loc: tuple[Any, ...]) -> tuple[str, ...]:
    """The keys the mapping at ``loc`` may have: a did-you-mean looks among these, not the whole file's."""
    names = [p for p in loc if isinstance(p, str)]
    if len(names) >= 2 and names[-2] == "regions" and not isinstance(loc[-1], int):
        return _KEYS_BY_FIELD["regions"]  # regions.zone: a region, named by the user
    return _KEYS_BY_FIELD.get(names[-1] if names else "", ())


def _node_at(root: yaml.Node | None, loc: tuple[Any, ...], key: bool = False) -> yaml.Node | None:
    """The YAML node that a pydantic error location points at (the key itself, with ``key``)."""
    node = root
    for n, part in enumerate(loc):
        if isinstance(node, yaml.MappingNode):
            if key and n == len(loc) - 1:
                return next((k for k, _ in node.value if k.value == str(part)), node)
            nxt = next((v for k, v in node.value if k.value == str(part)), None)
            if nxt is None:
                nxt = next((k for k, _ in node.value if k.value == str(part)), None)
                return nxt or node
            node = nxt
        elif isinstance(node, yaml.SequenceNode) and isinstance(part, int) and part < len(node.value):
            node = node.value[part]
        else:
            break
    return node


def _format_loc(loc: tuple[Any, ...]) -> str:
    text = ""
    for part in loc:
        if isinstance(part, int):
            text += f"[{part}]"
        elif part in ("lo", "hi") and text:
            text += f"[{0 if part == 'lo' else 1}]"
        else:
            text += ("." if text else "") + str(part)
    return text or "(top level)"


MAX_PROBLEMS = 20
"""Most problems of one world file a message lists; it counts the rest."""


class WorldProblems(WorldError):
    """Every problem of a world file (up to MAX_PROBLEMS), each at its line; the first is the location."""

    def __init__(self, path: str, problems: list[WorldError], more: int):
        self.path, self.problems, self.more = path, problems, more
        super().__init__(problems[0].message, problems[0].location)

    def __str__(self) -> str:
        if len(self.problems) == 1 and not self.more:
            return str(self.problems[0])
        count = len(self.problems) + self.more
        lines = [f"{self.path}: {count} problems"]
        lines += ["  " + str(p).replace("\n", "\n  ") for p in self.problems]
        if self.more:
            lines.append(f"  and {self.more} more")
        return "\n".join(lines)


_POLYGON_HINT = "only obstacles may be polygons; give x: [lo, hi], y: [lo, hi] here"
_SHAPES = {
    "Rect": "a rectangle {x: [lo, hi], y: [lo, hi]}",
    "Workspace": "a rectangle {x: [lo, hi], y: [lo, hi]}",
    "Region": "a rectangle {x: [lo, hi], y: [lo, hi]}",
    "Interval": "an interval [lo, hi]",
    "Robot": "the robot: {start: [x, y], size: ...}",
    "FleetRobot": "a robot: {id: ..., start: [x, y], size: ...}",
    "WorldObject": "an object {id: ..., position: [x, y]}",
    "Obstacle": "an obstacle {x: [lo, hi], y: [lo, hi]}",
    "PolygonObstacle": "an obstacle {polygon: [[x, y], ...]}",
    "Door": "a door {name: ..., x: [lo, hi], y: [lo, hi], p_open: ...}",
    "Speed": "a speed {min: ..., max: ..., nominal: ..., distribution: uniform}",
    "World": "a mapping with workspace, robot, objects, obstacles, ...",
}
"""What a mapping of each model looks like, for "expected ..." messages."""
_LISTS = {
    "objects": "a list of objects, each {id: ..., position: [x, y]}",
    "robots": "a list of robots, each {id: ..., start: [x, y], size: ...}",
    "obstacles": "a list of obstacles, each {x: [lo, hi], y: [lo, hi]}",
    "doors": "a list of doors, each {name: ..., x: [lo, hi], y: [lo, hi], p_open: ...}",
    "approach": "a list of headings in degrees, such as [0, 90]",
}
"""Fields that are lists of something other than numbers of a point."""
_MAPPINGS = {
    "locations": "a mapping of names to points, such as {dock: [0, 0]}",
    "regions": "a mapping of names to rectangles, such as {zone: {x: [0, 1], y: [0, 1]}}",
}


def _shown(value: Any) -> str:
    """A value as the YAML file spells it."""
    if isinstance(value, str):
        return f"'{value}' (text in quotes)" if _is_number_text(value) else f"'{value}'"
    if isinstance(value, (dict, list, tuple)):
        return "a mapping" if isinstance(value, dict) else f"a list of {len(value)}"
    return yaml.safe_dump(value, default_flow_style=True).removesuffix("\n...\n").strip()


def _is_number_text(value: str) -> bool:
    try:
        float(value)
    except ValueError:
        return False
    return True


def _plain(err: dict[str, Any], loc: tuple[Any, ...]) -> tuple[tuple[Any, ...], str]:
    """A pydantic error in the words of a world file: the field it concerns (a point's, not one of its
    numbers'; a mapping's, for a key it lacks) and what is wrong."""
    kind, ctx, value = err["type"], err.get("ctx") or {}, err.get("input")
    field = next((p for p in reversed(loc) if isinstance(p, str)), "")
    if kind == "missing" and loc and isinstance(loc[-1], int):  # a point with one number
        return loc[:-1], f"expected a point [x, y], got {len(value)} number{'s' if len(value) != 1 else ''}"
    if kind == "missing":
        return loc[:-1], f"missing key '{loc[-1]}'"
    if kind in ("too_long", "too_short") and field not in _LISTS:
        return loc, f"expected a point [x, y], got {ctx.get('actual_length')} numbers"
    if kind == "tuple_type":
        return loc, f"expected {_LISTS.get(field, 'a point [x, y]')}, got {_shown(value)}"
    if kind == "model_type":
        return loc, f"expected {_SHAPES.get(ctx.get('class_name'), 'a mapping')}, got {_shown(value)}"
    if kind == "dict_type":
        return loc, f"expected {_MAPPINGS.get(field, 'a mapping')}, got {_shown(value)}"
    if kind in ("float_type", "float_parsing"):
        return loc, f"expected a number, got {_shown(value)}"
    if kind in ("int_type", "int_parsing", "int_from_float"):
        return loc, f"expected a whole number, got {_shown(value)}"
    if kind == "finite_number":
        return loc, f"expected a finite number, got {_shown(value)}"
    if kind == "string_type":
        return loc, f"expected a name, got {_shown(value)}"
    if kind in ("greater_than", "greater_than_equal", "less_than", "less_than_equal"):
        words = {"greater_than": "above", "greater_than_equal": "at least", "less_than": "below", "less_than_equal": "at most"}
        limit = next(iter(ctx.values()))
        return loc, f"must be {words[kind]} {limit:g}, got {_shown(value)}"
    return loc, err["msg"].removeprefix("Value error, ")


Problem = tuple[tuple[Any, ...], bool, tuple[Any, ...], str]
"""(where the caret goes, whether at the key there rather than its value, the field named, the message)."""


def _problems(e: ValidationError) -> list[Problem]:
    """Every problem of a validation, with the consequences of an unknown key left out: a misspelt key
    also makes the one it meant missing, a polygon leaves x and y missing. A missing key is shown at the
    key of the mapping that lacks it."""
    raw = []
    for err in e.errors():
        loc = tuple(
            p for p in err["loc"] if not (isinstance(p, str) and (p.startswith("function-") or p in (_RECT_TAG, _POLYGON_TAG)))
        )
        problem = (err.get("ctx") or {}).get("error")
        if isinstance(problem, FieldProblem):
            loc = loc + problem.loc
        raw.append((loc, err, isinstance(problem, FieldProblem) and problem.at_key))
    explained: set[tuple[Any, ...]] = set()
    found = []
    for loc, err, _ in raw:
        if err["type"] != "extra_forbidden":
            continue
        key, parent = str(loc[-1]), loc[:-1]
        missing = [str(m[-1]) for m, x, _ in raw if x["type"] == "missing" and m[:-1] == parent]
        if key == "polygon":
            explained.update(parent + (m,) for m in ("x", "y"))
            found.append((loc, True, parent, _POLYGON_HINT))
            continue
        if key in ("x", "y") and _POLYGON_TAG in err["loc"]:
            found.append((loc, True, parent, f"an obstacle is a polygon or x and y, not both: '{key}' beside 'polygon'"))
            continue
        known = _keys_at(parent)
        close = difflib.get_close_matches(key, missing, n=1) or difflib.get_close_matches(key, known, n=1)
        if close and close[0] in missing:
            explained.add(parent + (close[0],))
        hint = f" (did you mean '{close[0]}'?)" if close else f" (known here: {', '.join(known)})" if known else ""
        found.append((loc, True, parent, f"unknown key '{key}'{hint}"))
    for loc, err, misplaced in raw:
        if err["type"] != "extra_forbidden" and loc not in explained:
            field, message = _plain(err, loc)
            at_key = misplaced or (err["type"] == "missing" and bool(field) and not isinstance(loc[-1], int))
            found.append((field, at_key, field, message))
    return found


def parse_world(text: str, path: str = "<world>") -> World:
    """Validate a world given as YAML text; raises WorldError naming the field and line."""
    lines = text.splitlines()

    def where(mark) -> SourceLocation:
        line = mark.line + 1
        return SourceLocation(path, line, mark.column + 1, lines[mark.line] if mark.line < len(lines) else "")

    try:
        _check_depth(text)
        loader = _UniqueKeyLoader(text)
        try:
            root = loader.get_single_node()  # composed once: the nodes give lines, the data is built from them
            data = None if root is None else loader.construct_document(root)
        finally:
            loader.dispose()
    except yaml.MarkedYAMLError as e:
        mark = e.problem_mark or e.context_mark
        raise WorldError(f"invalid YAML: {e.problem or e}", where(mark) if mark else None) from None
    except yaml.YAMLError as e:
        raise WorldError(f"invalid YAML: {e}", SourceLocation(path, 1, 1)) from None
    if not isinstance(data, dict):
        raise WorldError("a world file is a mapping with workspace, robot, objects, obstacles, ...", SourceLocation(path, 1, 1))
    try:
        return World.model_validate(data)
    except ValidationError as e:
        problems = _problems(e)
    located = []
    for loc, at_key, label, message in problems:
        node = _node_at(root, loc, key=at_key)
        location = where(node.start_mark) if node is not None else SourceLocation(path, 1, 1)
        located.append(WorldError(f"{_format_loc(label)}: {message}", location))
    located.sort(key=lambda error: (error.location.line, error.location.column))
    raise WorldProblems(path, located[:MAX_PROBLEMS], max(0, len(located) - MAX_PROBLEMS)) from None


def load_world(path: str | Path) -> World:
    return parse_world(read_text(path, "the world file", WorldError), source_name(path))
