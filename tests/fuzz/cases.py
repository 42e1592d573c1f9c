"""The inputs of the fuzzer, each drawn from a seeded ``random.Random``: mutations of the example files
(characters and pieces of syntax spliced in), valid worlds drawn whole (extreme numbers, a robot or a fleet,
odd ids), missions drawn from the mission language's atoms, mutated plans and manifests.

Each ``Case`` names the command it is for and holds its files' text; ``run.py`` writes and runs it.
"""

from __future__ import annotations

import copy
import json
import random
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

ROOT = Path(__file__).resolve().parents[2]
SEED_SPEC = (ROOT / "specs" / "seed" / "mission.ltl").read_text()
SEED_WORLD = (ROOT / "specs" / "seed" / "world.yaml").read_text()
SEED_PLAN = (ROOT / "tests" / "golden" / "seed.json").read_text()

PIECES = [
    "[", "]", "{", "}", "(", ")", ",", ":", "-", "&", "|", "U", "F", "G", "!", "#", "\n", " ", "'", '"',
    "1e308", "-0", "nan", "9" * 30, "true", "null", "? ", "!!set ", "&a ", "*a", "\t", "\x00", "é", "∧", "□",
    "0x10000000000000000", "50000000000000", "-500000000000000", "0.0000001", "1e-300", "\x0c", "\ufeff", "[" * 80,
]  # fmt: skip
"""What a mutation splices in: syntax, huge, tiny and odd numbers, YAML tags and anchors, control characters."""


@dataclass
class Case:
    """One run of the command line: ``command`` (``check``, ``plan``, ``verify``, ``batch``) on ``files``
    (name -> text) with ``options``; ``kind`` is the class of input it covers."""

    kind: str
    command: str
    files: dict[str, str]
    options: list[str] = field(default_factory=list)

    def args(self) -> list[str]:
        """The command's arguments, its files by name, as they are written to a folder."""
        if self.command == "batch":
            return ["batch", next(n for n in self.files if n.startswith("manifest")), "-o", "out", "-j", "1", "-q"]
        inputs = ["m.ltl", "w.yaml", "p.json"] if self.command == "verify" else ["m.ltl", "w.yaml"]
        return [self.command, *inputs, *self.options]


def mutate(text: str, rng: random.Random) -> str:
    """``text`` with one to four characters or stretches inserted, deleted, replaced or repeated."""
    chars = list(text)
    for _ in range(rng.randint(1, 4)):
        where = rng.randrange(len(chars) + 1)
        kind = rng.random()
        if kind < 0.3 and chars:
            del chars[min(where, len(chars) - 1)]
        elif kind < 0.6:
            chars[where:where] = list(rng.choice(PIECES))
        elif kind < 0.8 and chars:
            chars[min(where, len(chars) - 1)] = rng.choice(PIECES)[0]
        else:
            start = rng.randrange(len(chars) or 1)
            chars[where:where] = chars[start : start + rng.randint(1, 12)]  # repeat a stretch
    return "".join(chars)


# --------------------------------------------------------------------------- valid worlds, drawn whole


def _number(rng: random.Random, scale: float) -> float:
    """A number of the world's scale, with as many decimals as chance gives (0 to 7)."""
    return round(rng.uniform(-scale, scale), rng.choice([0, 0, 1, 3, 7]))


def _written(value: float) -> str:
    """A number as the mission language writes it: digits and a point, never an exponent."""
    return f"{value:.3f}".rstrip("0").rstrip(".") if value != int(value) else str(int(value))


LIMIT = 1e6
"""MAX_COORDINATE of world/shapes.py, which the drawn worlds keep to (most of them) or cross (a few)."""
SCALES = [10.0, 1e3, 1e4, 1e5, 4e5]
"""Half-sides of drawn workspaces, from small to near the limit of docs/semantics.md."""


def _point(rng: random.Random, lo: tuple[float, float], hi: tuple[float, float]) -> list[float]:
    return [round(rng.uniform(lo[0], hi[0]), rng.choice([0, 2, 6])), round(rng.uniform(lo[1], hi[1]), rng.choice([0, 2, 6]))]


def _interval(rng: random.Random, lo: float, hi: float, narrow: bool) -> list[float]:
    width = rng.choice([0.02, 0.021, 0.019, 1e-9]) if narrow else rng.uniform(0.02, (hi - lo) / 4)
    a = rng.uniform(lo, hi - width)
    return [round(a, 6), round(a + width, 6)]


def _odd(rng: random.Random) -> bool:
    """Whether to draw one thing out of the ordinary (a number beyond the limit, a bad name): one time in fifteen."""
    return rng.random() < 1 / 15


@dataclass
class DrawnWorld:
    """A world drawn whole, and the names a mission over it may use."""

    data: dict[str, Any]
    robots: list[str]
    objects: list[int]
    locations: list[str]
    regions: list[str]
    scale: float


def _centre(rng: random.Random, scale: float) -> float:
    """The middle of the workspace along one axis: the origin, against the limit, or (rarely) beyond it."""
    return rng.choice([0.0, 0.0, LIMIT - scale, scale - LIMIT]) + (rng.choice([LIMIT, 5e13]) if _odd(rng) else 0.0)


def draw_world(rng: random.Random) -> DrawnWorld:
    scale = rng.choice(SCALES)
    cx, cy = _centre(rng, scale), _centre(rng, scale)
    lo, hi = (cx - scale, cy - scale), (cx + scale, cy + scale)
    size = rng.choice([scale / 20, scale / 200, 1.0, 0.02]) if not _odd(rng) else rng.choice([0.015, 1e-9, 3 * LIMIT])
    data: dict[str, Any] = {"workspace": {"x": [lo[0], hi[0]], "y": [lo[1], hi[1]], "walls": rng.random() < 0.3}}
    fleet = rng.choice(["robot", "one", "one", "two"])
    robots = [{"start": _point(rng, lo, hi), "size": size, "heading": rng.choice([0, 90, 45.5, 1e300])} for _ in range(2)]
    if rng.random() < 0.2:
        robots[0]["margin"] = rng.choice([0.0, size, scale * 3])
    if fleet == "robot":
        data["robot"], names = robots[0], []
    else:
        names = ["r1", "r2"][: 1 if fleet == "one" else 2]
        data["robots"] = [{"id": n, **r} for n, r in zip(names, robots)]
    ids = list(
        dict.fromkeys(
            rng.choice([0, 1, 2, 7]) if not _odd(rng) else rng.choice([10**18 - 1, 10**18, 2**64])
            for _ in range(rng.randint(0, 2))
        )
    )
    data["objects"] = [
        {"id": i, "position": _point(rng, lo, hi), **({"size": size, "blocks": rng.random() < 0.5} if rng.random() < 0.4 else {})}
        for i in ids
    ]
    narrow = _odd(rng)
    data["obstacles"] = [
        {"x": _interval(rng, lo[0], hi[0], narrow), "y": _interval(rng, lo[1], hi[1], narrow)} for _ in range(rng.randint(0, 3))
    ]
    if rng.random() < 0.3:
        a, b = _point(rng, lo, hi), _point(rng, lo, hi)
        data["obstacles"].append({"polygon": [a, b, [a[0], b[1] + rng.choice([1.0, scale / 10])]]})
    names_of = lambda words, odd: rng.sample(words, rng.randint(0, 2)) + ([odd] if _odd(rng) else [])
    locations, regions = names_of(["dock", "a", "b_2"], rng.choice(["2x", "my dock"])), names_of(["zone", "lab"], "z z")
    data["locations"] = {name: _point(rng, lo, hi) for name in locations}
    data["regions"] = {
        name: {"x": _interval(rng, lo[0], hi[0], narrow), "y": _interval(rng, lo[1], hi[1], narrow)} for name in regions
    }
    if fleet != "two" and rng.random() < 0.15:
        data["doors"] = [{"name": "d1", "x": _interval(rng, lo[0], hi[0], narrow), "y": [lo[1], hi[1]], "p_open": 0.5}]
    spelt = [n for n in locations if n.isidentifier()], [n for n in regions if n.isidentifier()]
    return DrawnWorld(data, names, [i for i in ids if i < 10**18], *spelt, scale)


def _atom(rng: random.Random, w: DrawnWorld) -> str:
    at = f"@{rng.choice(w.robots)}" if len(w.robots) > 1 or (w.robots and rng.random() < 0.5) else ""
    x, y = _written(_number(rng, w.scale)), _written(_number(rng, w.scale))
    options = ["GoHome" + at, "home" + at, f"x{at} <= {x}", f"y{at} >= {_written(_number(rng, w.scale * 3))}"]
    options += [f"GoTo({x}, {y}){at}", f"theta{at} = {rng.choice([0, 90, 45])}"]
    options += [f"GoTo({name}){at}" for name in w.locations] + [f"in({name}){at}" for name in w.regions]
    for j in w.objects:
        options += [f"PickUp[{j}]{at}", f"DropOff[{j}]{at}", f"carrying[{j}]{at}", f"obj[{j}].x >= {x}"]
        options += [f"DropOff[{j}, {name}]{at}" for name in w.locations]
    return rng.choice(options)


def draw_mission(rng: random.Random, w: DrawnWorld, depth: int = 0) -> str:
    """A mission over the drawn world's names: atoms under up to three levels of operators."""
    if depth >= 3 or rng.random() < 0.35:
        return _atom(rng, w)
    bound = rng.choice(["", "", "[0,3]", "[1,2]"])
    kind = rng.randrange(6)
    if kind == 0:
        return f"!({draw_mission(rng, w, depth + 1)})"
    if kind == 1:
        return f"F{bound} ({draw_mission(rng, w, depth + 1)})"
    if kind == 2:
        return f"G{bound} ({draw_mission(rng, w, depth + 1)})"
    if kind == 3 and w.regions:
        return f"G !through({rng.choice(w.regions)}) & {draw_mission(rng, w, depth + 1)}"
    operator = rng.choice(["&", "|", "->", "U"])
    return f"({draw_mission(rng, w, depth + 1)}) {operator} ({draw_mission(rng, w, depth + 1)})"


def _yaml(data: dict[str, Any]) -> str:
    """A world as YAML text; object ids of 2^64 are written in hex, as a script may write them."""
    return yaml.safe_dump(data, sort_keys=False).replace(str(2**64), "0x10000000000000000")


PLAN_OPTIONS = ["--time-limit", "2", "--max-horizon", "4", "-q", "--no-timing"]
SOLVERS = ["auto", "auto", "auto", "highs", "cpsat", "z3", "cbc"]


def valid_world_case(rng: random.Random) -> Case:
    """A world drawn whole and a mission over it, planned by a solver of chance's choosing."""
    w = draw_world(rng)
    mission = draw_mission(rng, w)
    options = [*PLAN_OPTIONS, "--solver", rng.choice(SOLVERS)] + (["--always-solve"] if rng.random() < 0.3 else [])
    return Case("valid-world", "plan", {"m.ltl": mission + "\n", "w.yaml": _yaml(w.data)}, options)


# --------------------------------------------------------------------------- missions on a fixed world

PLAN_WORLD = """\
workspace: {x: [0, 6000], y: [0, 4000], walls: true}
robot: {start: [500, 500], size: 400, margin: 20}
objects:
  - {id: 1, position: [3000, 3000], approach: [0, 180]}
  - {id: 2, position: [4500, 1000], size: 300, blocks: true}
obstacles:
  - {x: [1500, 2000], y: [0, 2500]}
regions:
  z: {x: [3500, 4000], y: [2000, 3500]}
  k: {x: [2500, 3000], y: [500, 1500], keep_out: true}
  lab: {x: [5000, 6000], y: [3000, 4000]}
locations: {dock: [1000, 3500]}
"""
PLAN_ATOMS = [
    "in(z)", "in(lab)", "GoTo(dock)", "GoHome", "home", "PickUp[1]", "DropOff[1]", "DropOff[1, dock]",
    "carrying[1]", "PickUp[2]", "DropOff[2, (5500, 500)]", "theta = 90", "x <= 3000", "y >= 2000",
    "next(x) - x <= 2500", "obj[1].x >= 2000",
]  # fmt: skip


def fixed_world_mission(rng: random.Random, depth: int = 0) -> str:
    if depth >= 3 or rng.random() < 0.3:
        return rng.choice(PLAN_ATOMS)
    bound = rng.choice(["", "", "[0,3]", "[1,4]"])
    kind = rng.randrange(7)
    if kind == 0:
        return f"!({fixed_world_mission(rng, depth + 1)})"
    if kind == 1:
        return f"F{bound} ({fixed_world_mission(rng, depth + 1)})"
    if kind == 2:
        return f"G{bound} ({fixed_world_mission(rng, depth + 1)})"
    if kind == 3:
        return f"G !through({rng.choice(['z', 'lab'])}) & {fixed_world_mission(rng, depth + 1)}"
    if kind == 4:
        return f"{rng.choice(['PickUp[1]', 'GoTo(dock)'])} U{rng.choice(['', '[1,3]'])} ({fixed_world_mission(rng, depth + 1)})"
    operator = rng.choice(["&", "|", "->", "U"])
    return f"({fixed_world_mission(rng, depth + 1)}) {operator} ({fixed_world_mission(rng, depth + 1)})"


def mission_case(rng: random.Random) -> Case:
    """A random mission on a world with walls, a margin, a keep-out region, a blocking box and a plain object."""
    text = "F GoHome & " + fixed_world_mission(rng) if rng.random() < 0.5 else fixed_world_mission(rng)
    options = ["--time-limit", "2", "--max-horizon", "6", "-q", "--no-timing"]
    return Case("mission", "plan", {"m.ltl": text + "\n", "w.yaml": PLAN_WORLD}, options)


# --------------------------------------------------------------------------- mutated files


def spec_case(rng: random.Random) -> Case:
    return Case("spec", "check", {"m.ltl": mutate(SEED_SPEC, rng), "w.yaml": SEED_WORLD})


def world_case(rng: random.Random) -> Case:
    return Case("world", "check", {"m.ltl": SEED_SPEC, "w.yaml": mutate(SEED_WORLD, rng)})


HOSTILE = [
    lambda rng: 9 ** rng.randint(20, 3000),
    lambda rng: rng.choice([1e308, -1e308, 1e-320, 0.1, -0.0]),
    lambda rng: rng.choice(["", "x", "1", "\u202e", "🤖"]),
    lambda rng: rng.choice([None, True, False]),
    lambda rng: [],
    lambda rng: {},
    lambda rng: [[[[[[1]]]]]],
    lambda rng: {"1": [0, 0], "01": [0, 0]},
]
"""Values a plan mutation puts where another value was."""


def _mutate_plan(plan: Any, rng: random.Random) -> Any:
    """The plan with one value somewhere replaced, one key deleted, or one list cut or repeated."""
    plan = copy.deepcopy(plan)
    node, path = plan, []
    while isinstance(node, (dict, list)) and node and rng.random() < 0.75:
        key = rng.choice(list(node)) if isinstance(node, dict) else rng.randrange(len(node))
        path.append((node, key))
        node = node[key]
    if not path:
        return rng.choice(HOSTILE)(rng)
    parent, key = path[-1]
    kind = rng.random()
    if kind < 0.2 and isinstance(parent, dict):
        del parent[key]
    elif kind < 0.3 and isinstance(parent, list):
        parent[key:] = parent[key:] * rng.choice([0, 2])
    else:
        parent[key] = rng.choice(HOSTILE)(rng)
    return plan


def plan_case(rng: random.Random) -> Case:
    """The seed plan, mutated as a value (a key deleted, a value replaced) or as text, for ``itmp verify``."""
    plan = json.loads(SEED_PLAN)
    for _ in range(rng.randint(1, 3)):
        plan = _mutate_plan(plan, rng)
    text = json.dumps(plan, indent=1) if rng.random() < 0.7 else mutate(SEED_PLAN, rng)
    if rng.random() < 0.05:
        text = "[" * 10000 + "]" * 10000
    return Case("plan", "verify", {"m.ltl": SEED_SPEC, "w.yaml": SEED_WORLD, "p.json": text})


MANIFEST_YAML = """\
defaults: {time_limit: 5}
missions:
  - {spec: m.ltl, world: w.yaml}
  - {name: again, spec: m.ltl, world: w.yaml, objective: waypoints, horizon: 2}
"""
MANIFEST_CSV = "name,spec,world,solver\none,m.ltl,w.yaml,auto\ntwo,m.ltl,w.yaml,highs\n"


def manifest_case(rng: random.Random) -> Case:
    """A batch manifest (YAML or CSV) of two quick missions, mutated, for ``itmp batch``."""
    name, text = ("manifest.yaml", MANIFEST_YAML) if rng.random() < 0.6 else ("manifest.csv", MANIFEST_CSV)
    return Case("manifest", "batch", {"m.ltl": "F GoHome\n", "w.yaml": SEED_WORLD, name: mutate(text, rng)})


CLASSES = {
    "spec": spec_case,
    "world": world_case,
    "valid-world": valid_world_case,
    "mission": mission_case,
    "plan": plan_case,
    "manifest": manifest_case,
}
"""Each class of input the fuzzer covers, and how a case of it is drawn."""
