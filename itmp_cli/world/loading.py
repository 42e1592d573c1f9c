"""World files from YAML: a safe loader that rejects duplicate keys, each problem located at its line,
and messages in the words of the file."""

from __future__ import annotations

import difflib
import re
from pathlib import Path
from typing import Any

import yaml
from pydantic import BaseModel, ValidationError

from ..errors import SourceLocation, WorldError
from ..io_util import MAX_COLLECTION_DEPTH, MAX_INT_DIGITS, read_text, source_name
from .schema import (
    POLYGON_TAG,
    RECT_TAG,
    Door,
    FleetRobot,
    Obstacle,
    PolygonObstacle,
    Region,
    Robot,
    Speed,
    Workspace,
    World,
    WorldObject,
)
from .shapes import FILE, FieldProblem

_SAFE_LOADER = getattr(yaml, "CSafeLoader", yaml.SafeLoader)
"""libyaml's parser where PyYAML was built with it (about 10 times faster on large worlds), the
pure-Python one otherwise; both construct with PyYAML's safe constructor, so the rules below hold."""


class StrictYamlLoader(_SAFE_LOADER):
    """Safe loader that rejects duplicate mapping keys instead of keeping the last one, keys that are
    collections, integers too long to be numbers of an input, and values their type cannot hold; for
    world files and manifests alike."""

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


StrictYamlLoader.add_constructor("tag:yaml.org,2002:int", StrictYamlLoader.construct_yaml_int)


def check_depth(text: str) -> None:
    """Refuse nesting deeper than MAX_COLLECTION_DEPTH before composing, which recurses once per level.

    PyYAML's event parser keeps its own stack, so counting events is safe at any depth."""
    depth = 0
    for event in yaml.parse(text, Loader=_SAFE_LOADER):
        if isinstance(event, yaml.CollectionStartEvent):
            depth += 1
            if depth > MAX_COLLECTION_DEPTH:
                raise yaml.constructor.ConstructorError(
                    None, None, f"collections are nested more than {MAX_COLLECTION_DEPTH} levels deep", event.start_mark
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
    if isinstance(value, str) and re.fullmatch(r"[-+]?[0-9]+[eE][-+]?[0-9]+", value):
        return f"'{value}', which YAML reads as text (write {value.replace('e', '.0e', 1).replace('E', '.0E', 1)})"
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
    if kind == "string_type" and loc[-1:] == ("[key]",):  # a key of locations or regions that is no text
        return loc[:-1], f"a key of {loc[0]} is a name, got {_shown(value)}"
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
            p for p in err["loc"] if not (isinstance(p, str) and (p.startswith("function-") or p in (RECT_TAG, POLYGON_TAG)))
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
        if key in ("x", "y") and POLYGON_TAG in err["loc"]:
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
            named_key = loc[-1:] == ("[key]",)
            at_key = misplaced or named_key or (err["type"] == "missing" and bool(field) and not isinstance(loc[-1], int))
            found.append((field, at_key, field[:-1] if named_key else field, message))
    return found


def parse_world(text: str, path: str = "<world>") -> World:
    """Validate a world given as YAML text; raises WorldError naming the field and line."""
    lines = text.splitlines()

    def where(mark) -> SourceLocation:
        line = mark.line + 1
        return SourceLocation(path, line, mark.column + 1, lines[mark.line] if mark.line < len(lines) else "")

    try:
        check_depth(text)
        loader = StrictYamlLoader(text)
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
        return World.model_validate(data, context={FILE: True})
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
