"""Polygons in the outputs: GeoJSON writes them as closed counter-clockwise rings, the picture draws them."""

from __future__ import annotations

import json

import pytest
from conftest import ROOT, run_itmp

SPEC, WORLD = ROOT / "specs" / "polygons" / "mission.ltl", ROOT / "specs" / "polygons" / "world.yaml"


def test_geojson_writes_a_polygon_obstacle_as_its_ring(tmp_path) -> None:
    out = tmp_path / "plan.geojson"
    assert run_itmp("plan", SPEC, WORLD, "--format", "geojson", "-o", out).returncode == 0
    features = {f["properties"].get("name"): f for f in json.loads(out.read_text())["features"]}
    ring = features["diamond"]["geometry"]["coordinates"][0]
    assert ring == [[4000.0, 800.0], [5200.0, 2000.0], [4000.0, 3200.0], [2800.0, 2000.0], [4000.0, 800.0]]
    assert features["box"]["geometry"]["coordinates"][0][0] == [1500.0, 3000.0]  # the rectangle as before


def test_the_plot_draws_each_polygon_and_its_inflated_outline() -> None:
    pytest.importorskip("matplotlib")
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Polygon

    from itmp_cli.render.plot import _draw_world
    from itmp_cli.world import load_world

    world = load_world(WORLD)
    fig, ax = plt.subplots()
    try:
        _draw_world(ax, world)
        drawn = [tuple(map(tuple, p.get_xy()[:-1])) for p in ax.patches if isinstance(p, Polygon)]
    finally:
        plt.close(fig)
    for _, shape in [*world.polygons(), *world.inflated_polygons()]:
        assert shape.vertices in drawn


def test_the_legend_names_grown_obstacles_once_whatever_their_shapes() -> None:
    """Found by a new-user trial: two polygons and no rectangle gave the entry twice."""
    pytest.importorskip("matplotlib")
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from itmp_cli.render.plot import _draw_world
    from itmp_cli.world import World

    world = World.model_validate(
        {
            "workspace": {"x": [0, 100], "y": [0, 100]},
            "robot": {"start": [10, 10], "size": 2},
            "obstacles": [{"polygon": [[30, 30], [40, 30], [35, 40]]}, {"polygon": [[60, 60], [70, 60], [65, 70]]}],
        }
    )
    fig, ax = plt.subplots()
    try:
        _draw_world(ax, world)
        labels = [label for p in ax.patches if not (label := p.get_label() or "_").startswith("_")]
    finally:
        plt.close(fig)
    assert labels.count("obstacle + clearance 1") == 1 and labels.count("obstacle") == 1
