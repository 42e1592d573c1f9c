"""The plan picture: both formats render, are stable, and fail with a user's message, never a traceback."""

from __future__ import annotations

import json
import struct
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

pytest.importorskip("matplotlib")

from itmp_cli.errors import InputError  # noqa: E402
from itmp_cli.render.plot import check_plot_path, render_plot  # noqa: E402

GOLDEN = Path(__file__).resolve().parents[1] / "golden" / "seed.json"


@pytest.fixture(scope="module")
def seed_plan() -> dict:
    return json.loads(GOLDEN.read_text(encoding="utf-8"))


def _png_size(data: bytes) -> tuple[int, int]:
    """Width and height from the IHDR chunk, which the PNG format puts first."""
    assert data[12:16] == b"IHDR"
    return struct.unpack(">II", data[16:24])


def test_png(tmp_path, seed_plan, seed_world):
    out = tmp_path / "seed.png"
    render_plot(seed_plan, seed_world, out)
    data = out.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    width, height = _png_size(data)
    assert width > 400 and height > 400
    assert [p.name for p in tmp_path.iterdir()] == ["seed.png"]  # no temporary file left behind


def test_svg_has_the_title_and_labels(tmp_path, seed_plan, seed_world):
    out = tmp_path / "seed.svg"
    render_plot(seed_plan, seed_world, out, title_extra="seed mission")
    root = ET.parse(out).getroot()
    assert root.tag.endswith("svg")
    texts = ["".join(e.itertext()) for e in root.iter() if e.tag.endswith("text")]
    title = next(t for t in texts if "42500" in t)
    assert (
        "manhattan" in title and "optimal (global)" in title and "solver none (not needed)" in title and "seed mission" in title
    )
    for label in ("PickUp[1] @ 2", "DropOff[1, (-4000, 4000)] @ 5", "GoHome @ 8", "wall", "zone", "dock", "obj 1"):
        assert any(label in t for t in texts), label
    assert [p.name for p in tmp_path.iterdir()] == ["seed.svg"]


@pytest.mark.parametrize("suffix", [".png", ".svg"])
def test_same_plan_same_file(tmp_path, seed_plan, seed_world, suffix):
    first, second = tmp_path / f"a{suffix}", tmp_path / f"b{suffix}"
    render_plot(seed_plan, seed_world, first)
    render_plot(seed_plan, seed_world, second)
    assert first.read_bytes() == second.read_bytes()


@pytest.mark.parametrize("name", ["seed.pdf", "seed", "seed.png.txt"])
def test_bad_suffix(tmp_path, seed_plan, seed_world, name):
    with pytest.raises(InputError, match=r"\.png or \.svg"):
        render_plot(seed_plan, seed_world, tmp_path / name)
    assert list(tmp_path.iterdir()) == []


def test_missing_matplotlib_names_the_extra(tmp_path, seed_plan, seed_world, monkeypatch):
    monkeypatch.setitem(sys.modules, "matplotlib", None)  # makes `import matplotlib` fail
    with pytest.raises(InputError, match=r"needs matplotlib: pip install matplotlib, or .*plot extra"):
        check_plot_path(tmp_path / "seed.png")
    with pytest.raises(InputError, match=r"needs matplotlib: pip install matplotlib, or .*plot extra"):
        render_plot(seed_plan, seed_world, tmp_path / "seed.png")
    assert list(tmp_path.iterdir()) == []


def test_check_plot_path(tmp_path):
    """What the CLI asks before planning: the format, from the suffix in any case, and a folder that exists."""
    assert check_plot_path(tmp_path / "Seed.PNG") == "png"
    assert check_plot_path("seed.svg") == "svg"
    with pytest.raises(InputError, match=r"\.png or \.svg, got 'seed\.jpg'"):
        check_plot_path("seed.jpg")
    with pytest.raises(InputError, match="does not exist"):
        check_plot_path(tmp_path / "missing" / "seed.png")


def test_unwritable_place_is_an_input_error(tmp_path, seed_plan, seed_world):
    with pytest.raises(InputError, match="cannot write"):
        render_plot(seed_plan, seed_world, tmp_path / "missing" / "seed.png")
    assert list(tmp_path.iterdir()) == []


def test_a_plan_without_tasks_or_objects(tmp_path, seed_world):
    """A bare GoTo plan still draws: no task atoms, no object, a heading that is not on an axis."""
    plan = {
        "horizon": 1,
        "objective": {"bound": None, "kind": "feasible", "value": 0.0},
        "optimality": None,
        "solver": {"name": "highs"},
        "status": "feasible",
        "tasks": [],
        "verified": True,
        "waypoints": [
            {
                "carrying": None,
                "k": 0,
                "object": None,
                "objects": {},
                "primitive": "Start",
                "target": None,
                "theta": 45.0,
                "x": -4000.0,
                "y": -2000.0,
            },
            {
                "carrying": None,
                "k": 1,
                "object": None,
                "objects": {},
                "primitive": "GoTo",
                "target": [0.0, -1000.0],
                "theta": 45.0,
                "x": 0.0,
                "y": -1000.0,
            },
        ],
    }
    out = tmp_path / "bare.svg"
    render_plot(plan, seed_world, out)
    texts = ["".join(e.itertext()) for e in ET.parse(out).getroot().iter() if e.tag.endswith("text")]
    assert any("feasible = 0" in t and "highs" in t for t in texts)


def test_the_picture_labels_a_named_object_once() -> None:
    """Found trying a named crate: the plot showed `PickUp[crate] @ 2` and again `PickUp[1] @ 2`, as its own
    event labels spoke of ids while the tasks list now names objects as the world does."""
    from itmp_cli.render.plot_plan import task_events
    from itmp_cli.world import World

    world = World.model_validate(
        {
            "workspace": {"x": [0, 10], "y": [0, 10]},
            "robot": {"start": [1, 1], "size": 1},
            "objects": [{"id": 1, "name": "crate", "position": [5, 1]}, {"id": 2, "position": [5, 5]}],
        }
    )
    start = {"k": 0, "primitive": "Start", "object": None}
    plan = {
        "tasks": [{"k": 1, "task": "PickUp[crate]"}],
        "waypoints": [start, {"k": 1, "primitive": "PickUp", "object": 1}, {"k": 2, "primitive": "DropOff", "object": 1}],
    }
    assert dict(task_events(plan, world)) == {1: ["PickUp[crate]"], 2: ["DropOff[crate]"]}
