"""--format geojson: the seed plan and its world as a FeatureCollection, byte for byte.

To regenerate the golden file after an intended change (and read the diff before committing):
    itmp plan specs/seed/mission.ltl specs/seed/world.yaml --format geojson --no-timing > tests/golden/seed.geojson
"""

from __future__ import annotations

import json

import pytest
from conftest import ROOT, SEED_SPEC, SEED_WORLD, run_itmp, run_itmp_process

from itmp_cli.render import render

GOLDEN = ROOT / "tests" / "golden" / "seed.geojson"


@pytest.fixture(scope="module")
def seed_geojson() -> str:
    done = run_itmp("plan", SEED_SPEC, SEED_WORLD, "--format", "geojson", "--no-timing")
    assert done.returncode == 0, done.stderr
    return done.stdout


def _signed_area(ring: list[list[float]]) -> float:
    return sum(x0 * y1 - x1 * y0 for (x0, y0), (x1, y1) in zip(ring, ring[1:])) / 2


def test_golden_and_deterministic(seed_geojson: str) -> None:
    again = run_itmp_process("plan", SEED_SPEC, SEED_WORLD, "--format", "geojson", "--no-timing")
    assert seed_geojson == again.stdout == GOLDEN.read_text()


def test_features_of_the_plan_and_the_world(seed_geojson: str, seed_world) -> None:
    data = json.loads(seed_geojson)
    assert data["type"] == "FeatureCollection"
    by_kind: dict[str, list[dict]] = {}
    for f in data["features"]:
        assert f["type"] == "Feature"
        by_kind.setdefault(f["properties"]["kind"], []).append(f)
    assert {k: len(v) for k, v in by_kind.items()} == {
        "workspace": 1,
        "obstacle": 1,
        "region": 1,
        "location": 1,
        "path": 1,
        "waypoint": 9,
    }
    for f in by_kind["workspace"] + by_kind["obstacle"] + by_kind["region"]:
        (ring,) = f["geometry"]["coordinates"]
        assert f["geometry"]["type"] == "Polygon" and ring[0] == ring[-1] and len(ring) == 5
        assert _signed_area(ring) > 0  # counter-clockwise, as RFC 7946 asks
    wall = seed_world.obstacles[0]
    assert by_kind["obstacle"][0]["properties"]["name"] == "wall"
    assert _signed_area(by_kind["obstacle"][0]["geometry"]["coordinates"][0]) == (wall.x.hi - wall.x.lo) * (wall.y.hi - wall.y.lo)
    (path,) = by_kind["path"]
    assert path["geometry"]["type"] == "LineString" and path["geometry"]["coordinates"][0] == [-4000.0, -2000.0]
    assert path["properties"] == {"kind": "path", "objective": "manhattan", "value": 42500.0, "horizon": 8}
    points = by_kind["waypoint"]
    assert [p["geometry"]["coordinates"] for p in points] == path["geometry"]["coordinates"]
    assert points[2]["properties"] == {
        "kind": "waypoint",
        "k": 2,
        "primitive": "PickUp",
        "object": 1,
        "theta": 0.0,
        "carrying": 1,
        "tasks": ["PickUp[1]"],
    }
    assert by_kind["location"][0]["geometry"] == {"type": "Point", "coordinates": [-4000.0, 4000.0]}


def test_geojson_needs_the_world() -> None:
    with pytest.raises(ValueError, match="draws the world"):
        render("geojson", {"tasks": [], "waypoints": []})
