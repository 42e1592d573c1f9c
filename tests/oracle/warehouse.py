"""A small warehouse made by code: six racks, boxes on the aisle floors, a dock per box along the east wall.

The instances of the pick-and-drop measurements (issue 24): ``python tests/oracle/warehouse.py DIR`` writes
``DIR/order-N.ltl`` (the boxes in a fixed order, then home), ``DIR/any-N.ltl`` (any order, and home at any
time), ``DIR/any-home-N.ltl`` (any order, then home) and ``DIR/warehouse-N.yaml`` for N = 3, 6 and 8; run each with ``itmp plan DIR/order-3.ltl DIR/warehouse-3.yaml``.
"""

from __future__ import annotations

import random
import sys
from pathlib import Path
from typing import Any

import yaml

from itmp_cli.oracle.geometry import free
from itmp_cli.world import World

WIDTH, HEIGHT = 12_000, 10_000
RACKS = [(x, y) for x in ((2000, 3200), (5400, 6600), (8000, 9200)) for y in ((1500, 4500), (5500, 8500))]
"""x and y spans of the six racks: three columns, two rows, with aisles between."""
HOME = (500, 500)
SPREAD = 800
"""Least Manhattan distance between two boxes, docks or home: no two poses coincide."""


def warehouse(boxes: int, seed: int = 24) -> dict[str, Any]:
    """The world: ``boxes`` boxes at seeded places on the floor, each with all four approach poses free,
    and docks ``t1``, ``t2``, ... along the east wall."""
    rng = random.Random(seed * 100 + boxes)
    world: dict[str, Any] = {
        "workspace": {"x": [0, WIDTH], "y": [0, HEIGHT]},
        "robot": {"start": list(HOME), "heading": 0, "size": 400},
        "obstacles": [{"name": f"rack{i + 1}", "x": list(x), "y": list(y)} for i, (x, y) in enumerate(RACKS)],
        "objects": [],
        "locations": {f"t{j}": [11_000, 1000 + j * 8000 // (boxes + 1) // 100 * 100] for j in range(1, boxes + 1)},
    }
    taken = [HOME, *(tuple(p) for p in world["locations"].values())]
    while len(world["objects"]) < boxes:
        p = (rng.randrange(5, 106) * 100, rng.randrange(5, 96) * 100)
        if any(abs(p[0] - q[0]) + abs(p[1] - q[1]) < SPREAD for q in taken):
            continue
        candidate = World.model_validate({**world, "objects": [{"id": 1, "position": list(p)}]})
        obstacles = [r for _, r in candidate.inflated_obstacles()]
        if all(free(pose, candidate.workspace, obstacles) for _, pose in candidate.poses_in_front(1, p)):
            taken.append(p)
            world["objects"].append({"id": len(world["objects"]) + 1, "position": list(p)})
    return world


def in_order(boxes: int) -> str:
    """Every box to its dock, in the order of their ids, then home."""
    return " U ".join([*(f"PickUp[{j}] U DropOff[{j}, t{j}]" for j in range(1, boxes + 1)), "GoHome"])


def any_order(boxes: int, home_last: bool = False) -> str:
    """Every box to its dock, in any order, and home: at any time (``F GoHome``, the robot may pass home on
    its way), or with ``home_last`` after every drop-off (each job ``F (PickUp[j] & F (DropOff[j, tj] & F GoHome))``)."""
    if home_last:
        return " & ".join(f"F (PickUp[{j}] & F (DropOff[{j}, t{j}] & F GoHome))" for j in range(1, boxes + 1))
    return " & ".join([*(f"F (PickUp[{j}] & F DropOff[{j}, t{j}])" for j in range(1, boxes + 1)), "F GoHome"])


if __name__ == "__main__":
    folder = Path(sys.argv[1])
    folder.mkdir(parents=True, exist_ok=True)
    for n in (3, 6, 8):
        (folder / f"warehouse-{n}.yaml").write_text(yaml.safe_dump(warehouse(n), sort_keys=False, default_flow_style=None))
        (folder / f"order-{n}.ltl").write_text(in_order(n) + "\n")
        (folder / f"any-{n}.ltl").write_text(any_order(n) + "\n")
        (folder / f"any-home-{n}.ltl").write_text(any_order(n, home_last=True) + "\n")
