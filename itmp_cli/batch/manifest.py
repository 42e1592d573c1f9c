"""A manifest, read and checked whole before anything runs: every bad row is named by its line.

Three forms (docs/batch.md): a CSV file whose header names the columns, a YAML list of missions
(or a mapping with ``missions`` and ``defaults``), and a folder of spec/world pairs. Paths are
relative to the manifest. Each spec and world is read and parsed here once, however many rows
name it, so a syntax error is the manifest's input error and not a failed mission an hour later;
tasks carry the files' text, so a worker on another machine needs no shared file system.
"""

from __future__ import annotations

import csv
import math
import os
import re
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from ..errors import InputError, LocatedInputError, SourceLocation, SpecError, WorldError
from ..io_util import MAX_INT_DIGITS, read_text
from ..planning.request import Request
from .worker import Task

OPTIONS: dict[str, type] = {
    "objective": str,
    "horizon": int,
    "max_horizon": int,
    "solver": str,
    "time_limit": float,
    "formulation": str,
    "gap": float,
    "always_solve": bool,
}
"""The options of ``itmp plan`` that a mission may set for itself, with their types."""
COLUMNS: dict[str, type] = {"name": str, "spec": str, "world": str, **OPTIONS}
NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9._-]{0,199}")
"""A mission name is a file name in the results folder: no separators, no leading dot."""
MAX_REPORTED = 20
"""Bad rows listed in one error; the count says how many more there are."""
TRUE, FALSE = ("true", "yes", "1"), ("false", "no", "0")


@dataclass
class _Row:
    where: str
    fields: dict[str, Any]
    lines: dict[str, int]
    """Line of each field, where the form knows one (YAML); else the row's line is meant."""
    problem: str | None = None
    """What is wrong with a row the form already knows to be bad (a folder's ambiguous pair)."""


def read_manifest(path: Path, defaults: dict[str, Any]) -> list[Task]:
    """Every mission of a manifest file or folder, checked; InputError lists the bad rows by line.

    ``defaults`` holds options given on the command line, for rows that leave them out.
    """
    if path.is_dir():
        rows, base = _folder_rows(path), path
    elif not path.exists():
        raise InputError(f"{path}: no such manifest file or folder")
    else:
        text = read_text(path, "the manifest", LocatedInputError)
        if path.suffix.lower() == ".csv":
            rows = list(_csv_rows(path, text))
        elif path.suffix.lower() in (".yaml", ".yml"):
            rows = _yaml_rows(path, text)
        else:
            raise InputError(f"{path}: a manifest is a .csv or .yaml file, or a folder of spec/world pairs")
        base = path.parent
    if not rows:
        raise InputError(f"{path}: the manifest lists no mission")
    tasks, problems = _Checker(base, defaults).tasks(rows)
    if problems:
        more = f"\n(and {len(problems) - MAX_REPORTED} more)" if len(problems) > MAX_REPORTED else ""
        count = f"{len(problems)} bad row{'s' if len(problems) > 1 else ''}"
        raise InputError(f"{path}: {count}, nothing was run:\n" + "\n".join(problems[:MAX_REPORTED]) + more)
    return tasks


def _csv_rows(path: Path, text: str) -> Iterator[_Row]:
    """Rows after the header; blank lines and lines starting with ``#`` are skipped."""
    reader = csv.reader(text.splitlines(keepends=True))
    header: list[str] | None = None
    try:
        for cells in reader:
            where = f"{path}:{reader.line_num}"
            if not any(c.strip() for c in cells) or cells[0].lstrip().startswith("#"):
                continue
            if header is None:
                header = [_key(c) for c in cells]
                _check_header(header, where)
                continue
            fields = {k: v for k, v in zip(header, cells) if v.strip()}
            extra = f"{len(cells)} cells, but the header names {len(header)} columns" if len(cells) > len(header) else None
            yield _Row(where, fields, {}, extra)
    except csv.Error as e:
        raise InputError(f"{path}:{reader.line_num}: not CSV: {e}") from None


def _check_header(header: list[str], where: str) -> None:
    for column in header:
        if column not in COLUMNS:
            raise InputError(f"{where}: unknown column '{column}'; the columns are {', '.join(COLUMNS)}")
    for column in set(header):
        if header.count(column) > 1:
            raise InputError(f"{where}: the column '{column}' is named twice")
    for needed in ("spec", "world"):
        if needed not in header:
            raise InputError(f"{where}: the header has no '{needed}' column (the first row names the columns)")


def _key(text: Any) -> str:
    return str(text).strip().lower().replace("-", "_")


def _yaml_rows(path: Path, text: str) -> list[_Row]:
    """A list of mappings, or ``{missions: [...], defaults: {...}}``; each field keeps its line. Read with the
    world files' loader and limits (docs/reliability.md)."""
    from ..world.loading import StrictYamlLoader, check_depth

    loader = None
    try:
        check_depth(text)
        loader = StrictYamlLoader(text)
        root = loader.get_single_node()
        if root is None:
            return []
        construct = lambda node: loader.construct_object(node, deep=True)
        missions, shared = root, {}
        if isinstance(root, yaml.MappingNode):
            top = _mapping(path, root, construct)
            unknown = set(top) - {"missions", "defaults"}
            if unknown:
                raise InputError(f"{path}:{top[min(unknown)][1]}: unknown key '{min(unknown)}'; use missions and defaults")
            if "missions" not in top:
                raise InputError(f"{path}:{root.start_mark.line + 1}: the manifest has no 'missions' list")
            missions = top["missions"][2]
            if "defaults" in top:
                node = top["defaults"][2]
                if not isinstance(node, yaml.MappingNode):
                    raise InputError(f"{path}:{top['defaults'][1]}: 'defaults' is a mapping of options")
                shared = _mapping(path, node, construct)
                for key, (_, line, _) in shared.items():
                    if key not in OPTIONS:
                        raise InputError(f"{path}:{line}: '{key}' is not an option; the options are {', '.join(OPTIONS)}")
        if not isinstance(missions, yaml.SequenceNode):
            raise InputError(f"{path}:{missions.start_mark.line + 1}: the missions are a list of mappings")
        rows = []
        for item in missions.value:
            where = f"{path}:{item.start_mark.line + 1}"
            if not isinstance(item, yaml.MappingNode):
                raise InputError(f"{where}: a mission is a mapping such as {{spec: a.ltl, world: a.yaml}}")
            fields = {**shared, **_mapping(path, item, construct)}
            unknown = [(line, key) for key, (_, line, _) in fields.items() if key not in COLUMNS]
            problem = f"unknown key '{unknown[0][1]}'; the keys are {', '.join(COLUMNS)}" if unknown else None
            values = {k: v for k, (v, _, _) in fields.items() if v is not None and k in COLUMNS}
            lines = {k: f[1] for k, f in fields.items()}
            rows.append(_Row(f"{path}:{unknown[0][0]}" if unknown else where, values, lines, problem))
        return rows
    except yaml.MarkedYAMLError as e:
        mark = e.problem_mark or e.context_mark
        raise InputError(f"{path}:{mark.line + 1 if mark else 1}: invalid YAML: {e.problem or e}") from None
    except yaml.YAMLError as e:
        raise InputError(f"{path}: invalid YAML: {e}") from None
    finally:
        if loader is not None:
            loader.dispose()


def _mapping(path: Path, node: yaml.MappingNode, construct: Callable[[yaml.Node], Any]) -> dict[str, tuple[Any, int, yaml.Node]]:
    """Key → (value, line, node); a duplicate key or a collection as a value is an error at its line."""
    found: dict[str, tuple[Any, int, yaml.Node]] = {}
    for key_node, value_node in node.value:
        key, line = _key(construct(key_node)), key_node.start_mark.line + 1
        if key in found:
            raise InputError(f"{path}:{line}: duplicate key '{key}'")
        scalar = isinstance(value_node, yaml.ScalarNode)
        found[key] = (construct(value_node) if scalar else None, line, value_node)
        if not scalar and key not in ("missions", "defaults"):
            raise InputError(f"{path}:{line}: '{key}' takes a single value, not a list or a mapping")
    return found


def _folder_rows(folder: Path) -> list[_Row]:
    """The pairing rule: ``NAME.ltl`` with ``NAME.yaml`` (or ``.yml``) beside it is mission NAME, and a
    sub-folder SUB holding ``mission.ltl`` and ``world.yaml`` is mission SUB."""
    pairs: list[tuple[str, Path]] = [(p.stem, p) for p in folder.glob("*.ltl")]
    pairs += [(p.parent.name, p) for p in folder.glob("*/mission.ltl")]
    rows = []
    for name, spec in sorted(pairs):
        stem = "world" if spec.name == "mission.ltl" and spec.parent != folder else spec.stem
        worlds = [w for w in (spec.with_name(f"{stem}.yaml"), spec.with_name(f"{stem}.yml")) if w.is_file()]
        where = str(spec)
        if not worlds:
            rows.append(_Row(where, {"spec": str(spec.relative_to(folder))}, {}))  # the checker names the missing world
            continue
        if len(worlds) > 1:
            rows.append(_Row(where, {}, {}, f"both {worlds[0].name} and {worlds[1].name} lie beside this spec; keep one"))
            continue
        fields = {"name": name, "spec": str(spec.relative_to(folder)), "world": str(worlds[0].relative_to(folder))}
        rows.append(_Row(where, fields, {}))
    return rows


class _Checker:
    """Turns rows into tasks; reads and parses each file once, however many rows name it."""

    def __init__(self, base: Path, defaults: dict[str, Any]):
        self.base, self.defaults = base, defaults
        self.parsed: dict[tuple[str, str], Any] = {}

    def tasks(self, rows: list[_Row]) -> tuple[list[Task], list[str]]:
        tasks, problems, names = [], [], {}
        for row in rows:
            try:
                task = self.task(row)
            except _RowError as e:
                problems.append(f"{e.where}: {e}")
                continue
            if task.name in names:
                problems.append(
                    f"{row.where}: the mission name '{task.name}' is used on {names[task.name]} already; give this row a name"
                )
                continue
            names[task.name] = row.where
            tasks.append(task)
        return tasks, problems

    def task(self, row: _Row) -> Task:
        def fail(message: str, key: str | None = None) -> _RowError:
            line = row.lines.get(key) if key else None
            return _RowError(message, row.where if line is None else f"{row.where.rsplit(':', 1)[0]}:{line}")

        if row.problem is not None:
            raise fail(row.problem)
        values: dict[str, Any] = {}
        for key, raw in {**self.defaults, **row.fields}.items():
            try:
                values[key] = _convert(key, raw)
            except ValueError as e:
                raise fail(f"{key}: {e}", key) from None
        for needed in ("spec", "world"):
            if not values.get(needed):
                raise fail(
                    f"no {needed} file given" if needed == "spec" else f"no world file for {values.get('spec', 'the spec')}"
                )
        spec_path, world_path = self.path(values["spec"]), self.path(values["world"])
        try:
            spec_text, world_text = self.load(spec_path, world_path)
            request = self.request({k: v for k, v in values.items() if k in OPTIONS})
        except InputError as e:
            raise fail(str(e)) from None
        name = values.get("name") or (
            Path(spec_path).stem
            if Path(spec_path).stem == Path(world_path).stem
            else f"{Path(spec_path).stem}.{Path(world_path).stem}"
        )
        if not NAME.fullmatch(name):
            raise fail(
                f"'{name}' cannot be a mission name: letters, digits, '.', '_' and '-', not starting with '.' or '-'", "name"
            )
        return Task(name, spec_path, spec_text, world_path, world_text, request)

    def path(self, given: str) -> str:
        return os.path.normpath(given if os.path.isabs(given) else str(self.base / given))

    def load(self, spec_path: str, world_path: str) -> tuple[str, str]:
        """Both texts, parsed, and the names the mission uses checked against the world (cached)."""
        from ..planning.run import check_mission
        from ..spec import ast, parse_formula
        from ..world import parse_world

        spec = self.cached(("spec", spec_path), lambda: _parsed(spec_path, "the spec", SpecError, parse_formula))
        world = self.cached(("world", world_path), lambda: _parsed(world_path, "the world file", WorldError, parse_world))
        mission = ast.Mission(spec[1], spec_path, spec[0])
        self.cached(("pair", f"{spec_path}\0{world_path}"), lambda: check_mission(mission, world[1]))
        return spec[0], world[0]

    def cached(self, key: tuple[str, str], compute: Callable[[], Any]) -> Any:
        if key not in self.parsed:
            try:
                self.parsed[key] = compute()
            except InputError as e:
                self.parsed[key] = e
        found = self.parsed[key]
        if isinstance(found, InputError):
            raise found
        return found

    def request(self, options: dict[str, Any]) -> Request:
        """Checked once per set of options: checking a solver's name may ask PuLP what is installed."""
        from ..planning.run import checked_request

        key = tuple(sorted(options.items()))
        return self.cached(("request", repr(key)), lambda: checked_request(options))


def _parsed(path: str, what: str, error: type[LocatedInputError], parse: Callable[[str, str], Any]) -> tuple[str, Any]:
    if not Path(path).is_file():
        raise error(f"{what} {path} does not exist or is not a file", SourceLocation(path, 0, 0))
    text = read_text(path, what, error)
    return text, parse(text, path)


class _RowError(InputError):
    def __init__(self, message: str, where: str):
        super().__init__(message)
        self.where = where


def _convert(key: str, raw: Any) -> Any:
    """A cell (text, from CSV) or a YAML scalar, as the type of its column; ValueError says why not."""
    kind = COLUMNS[key]
    text = raw.strip() if isinstance(raw, str) else None
    if kind is str:
        if isinstance(raw, bool) or not isinstance(raw, str | int | float):
            raise ValueError(f"expected text, got {raw!r}")
        return str(raw).strip()
    if kind is bool:
        if isinstance(raw, bool):
            return raw
        if text is not None and text.lower() in TRUE + FALSE:
            return text.lower() in TRUE
        raise ValueError(f"expected true or false, got {raw!r}")
    if isinstance(raw, bool):
        raise ValueError(f"expected a number, got {raw!r}")
    digits = sum(c.isdigit() for c in str(raw))
    if kind is int and digits > MAX_INT_DIGITS:  # a cell; a YAML integer this long is refused by its loader already
        raise ValueError(f"the integer has {digits} digits; at most {MAX_INT_DIGITS} are allowed")
    try:
        value = kind(text) if text is not None else raw
    except ValueError:
        raise ValueError(f"expected {'a whole number' if kind is int else 'a number'}, got {raw!r}") from None
    if kind is int and (not isinstance(value, int) or value < 1):
        raise ValueError(f"expected a whole number of at least 1, got {raw!r}")
    if kind is float:
        if not isinstance(value, int | float) or not math.isfinite(value):
            raise ValueError(f"expected a finite number, got {raw!r}")
        value = float(value)
        if key == "time_limit" and value < 0.01:
            raise ValueError(f"{value:g} s is too short: give at least 0.01")
    return value
