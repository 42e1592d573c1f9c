"""The models of a world file (pydantic): what each key may hold, and the facts both the encoder and
the checker derive from a world. The rules across fields are consistency.py's."""

from __future__ import annotations

import re
from typing import Annotated, Any

from pydantic import AfterValidator, Discriminator, Field, Tag, ValidationError, field_validator, model_validator

from ..errors import WorldError
from ..io_util import MAX_INT_DIGITS
from .consistency import HOME, KEEP_OUT, WALL, check_world
from .shapes import (
    FILE,
    ConvexPolygon,
    FieldProblem,
    Heading,
    Interval,
    Margin,
    Point2,
    Pt,
    Rect,
    Size,
    StrictModel,
    convex_vertices,
    normalise_heading,
    pose_offset,
)

DEFAULT_APPROACH = (0.0, 90.0, 180.0, 270.0)


class Workspace(Rect):
    walls: Annotated[bool, Field(strict=True)] = False
    """The workspace's sides are walls: the whole footprint stays inside, not just the reference point."""


class Region(Rect):
    keep_out: Annotated[bool, Field(strict=True)] = False
    """An obstacle for the path (inflated like one) that the mission may still name as a region."""


NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")
"""The one rule for the names a mission uses (robot ids, objects' names, locations, regions): a word of
the mission language (spec/itmp.lark's NAME), so that ``GoTo(dock)@r1`` can name it and a plan writes it as
it is."""
MAX_OBJECT_ID = 10**MAX_INT_DIGITS - 1
"""An object id is a whole number from 0 to this, however the file writes it (``0x10``, ``1_000``): a plan
writes it in at most MAX_INT_DIGITS decimal digits, which the plan reader and the mission read back."""


def named(value: str, what: str) -> str:
    """``value`` if it keeps NAME's rule, else a ValueError saying so of ``what`` ("a robot id")."""
    if not NAME.fullmatch(value):
        raise ValueError(_unnamed(what, value))
    return value


def _unnamed(what: str, value: str) -> str:
    return f"{what} is a word (letters, digits and _, not starting with a digit), got '{value}'"


def _object_id(value: int) -> int:
    if value > MAX_OBJECT_ID:
        raise ValueError(f"an object id is a whole number from 0 to {MAX_OBJECT_ID} ({MAX_INT_DIGITS} digits), got {value}")
    return value


def _keys_named(what: str) -> AfterValidator:
    """The keys of a mapping of names (``locations``, ``regions``) keep NAME's rule (a problem shown at the key)."""

    def check(value: dict[str, Any]) -> dict[str, Any]:
        for key in value:
            if not NAME.fullmatch(key):
                raise FieldProblem((key,), _unnamed(what, key), at_key=True)
        return value

    return AfterValidator(check)


class Robot(StrictModel):
    name: str = "robot"
    """The robot's id, which missions qualify atoms with (``GoHome@r1``); ``id`` in a ``robots`` entry."""
    start: Point2
    heading: Heading = 0.0
    home: Point2 | None = None
    size: Size
    margin: Margin = 0.0
    """Room kept beyond the footprint from every obstacle and wall (not from the objects it handles)."""
    speed: Speed | None = None
    """The real speed's distribution, for deadlines (world units per second)."""

    @property
    def clearance(self) -> float:
        """How far the reference point stays from obstacles and walls: half the footprint's side, plus the margin."""
        return self.size / 2 + self.margin

    @property
    def home_point(self) -> Pt:
        return self.home if self.home is not None else self.start

    @field_validator("name")
    @classmethod
    def _spellable(cls, value: str) -> str:
        return named(value, "a robot id")


class FleetRobot(Robot):
    """One robot of a ``robots`` list: the same fields, its id given as ``id``."""

    name: str = Field(validation_alias="id")


class WorldObject(StrictModel):
    id: Annotated[int, Field(strict=True, ge=0), AfterValidator(_object_id)]
    name: str | None = None
    """Optional: what a mission may call the object instead of its id (``PickUp[box]``)."""
    position: Point2
    approach: tuple[Heading, ...] = DEFAULT_APPROACH
    size: Size | None = None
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

    @field_validator("name")
    @classmethod
    def _spellable(cls, value: str | None) -> str | None:
        return None if value is None else named(value, "an object's name")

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


class PolygonObstacle(StrictModel):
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
    return POLYGON_TAG if polygon else RECT_TAG


RECT_TAG, POLYGON_TAG = "<rectangle>", "<polygon>"
"""The tags of the two kinds of obstacle, which pydantic puts into error locations (dropped for messages)."""
AnyObstacle = Annotated[
    Annotated[Obstacle, Tag(RECT_TAG)] | Annotated[PolygonObstacle, Tag(POLYGON_TAG)], Discriminator(_obstacle_kind)
]


class Door(Rect):
    """A rectangle that blocks like an obstacle when closed; open, independently of the others, with
    probability ``p_open`` (docs/semantics.md, "Doors and the chance of success")."""

    name: str
    p_open: Annotated[float, Field(strict=True, gt=0, le=1, allow_inf_nan=False)]


SPEED_DISTRIBUTIONS = ("uniform",)
"""The speed distributions a world may give (the deadline's chance is exact for each)."""


class Speed(StrictModel):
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


class World(StrictModel):
    workspace: Workspace
    robot: Robot | None = None
    """The world's only robot: the file's ``robot:``, or the one entry of a ``robots:`` list (set when the
    world is validated, so that a fleet of one is read as the shorthand is, by every reader); None with
    several robots."""
    fleet: tuple[FleetRobot, ...] = Field((), validation_alias="robots")
    """The file's ``robots:`` list, empty when it gives ``robot:``."""
    objects: tuple[WorldObject, ...] = ()
    obstacles: tuple[AnyObstacle, ...] = ()
    """Rectangles and convex polygons, in file order (which names unnamed ones)."""
    locations: Annotated[dict[str, Point2], _keys_named("a location's name")] = {}
    regions: Annotated[dict[str, Region], _keys_named("a region's name")] = {}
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
        return self.fleet or ((self.robot,) if self.robot is not None else ())

    def robot_named(self, name: str) -> Robot:
        for r in self.robots:
            if r.name == name:
                return r
        raise KeyError(name)

    @model_validator(mode="after")
    def _consistent(self) -> World:
        """The only robot of a fleet of one made ``robot``, then the rules across fields, on every validation
        (a world derived by ``with_margin`` too)."""
        if self.robot is None and len(self.fleet) == 1:
            object.__setattr__(self, "robot", self.fleet[0])  # frozen: set once, while validating
        check_world(self)
        return self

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

    def point(self, target: Pt | str, robot: Robot | None = None) -> Pt:
        """Coordinates of a literal point or a named location (``home`` is the robot's home: the given
        robot's, else the first's)."""
        if isinstance(target, str):
            return (robot or self.robots[0]).home_point if target == HOME else self.locations[target]
        return target

    def front_offset(self, obj_id: int, heading: float, robot: Robot | None = None) -> Pt:
        """Where the robot holds object ``obj_id``, from its reference point: half its side ahead, plus half
        the object's side when the object has a size (the robot's front touches the object)."""
        return pose_offset((robot or self.robots[0]).size + (self.object(obj_id).size or 0.0), heading)

    def poses_in_front(self, obj_id: int, target: Pt, robot: Robot | None = None) -> list[tuple[float, Pt]]:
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

    def body_box(self, obj_id: int, at: Pt, robot: Robot | None = None) -> Rect:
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
        data = self._as_file()
        data["obstacles"] = list(data["obstacles"]) + [
            {"name": d.name, "x": [d.x.lo, d.x.hi], "y": [d.y.lo, d.y.hi]} for d in self.doors if d.name in closed
        ]
        data["doors"] = [d for d in data["doors"] if d["name"] not in closed | opened]
        return World.model_validate(data)

    def with_margin(self, margin: float) -> World:
        """The same world with the robot's margin set (``--margin``), validated again: a start that the
        larger clearance puts inside an obstacle is an error here too."""
        data = self._as_file()
        for robot in [data["robot"]] if "robot" in data else data["robots"]:
            robot["margin"] = margin
        try:
            return World.model_validate(data, context={FILE: True})  # the margin is an input: the limits hold
        except ValidationError as e:
            detail = "; ".join(str((err.get("ctx") or {}).get("error") or err["msg"]) for err in e.errors())
            raise WorldError(f"with --margin {margin:g}: {detail}") from None

    def _as_file(self) -> dict[str, Any]:
        """The world as a world file spells it (``robot`` or ``robots`` with ``id``), to be validated again."""
        data = self.model_dump(exclude={"fleet"} if not self.fleet else {"robot", "fleet"})
        if self.fleet:
            data["robots"] = [{**r.model_dump(exclude={"name"}), "id": r.name} for r in self.fleet]
        return data

    def inflated_obstacles(self, robot: Robot | None = None) -> list[tuple[str, Rect]]:
        """(key, rectangle inflated by the clearance of ``robot``, by default the first) per thing the path
        keeps out of (``blocking``); the keys are unique (checked on loading)."""
        robot = robot or self.robots[0]
        return [(key, r.inflated(robot.clearance)) for key, r in self.blocking(robot)]
