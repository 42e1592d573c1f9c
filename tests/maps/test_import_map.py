"""import-map: ROS maps made in the tests become worlds whose obstacles are exactly the occupied cells."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

sys.path.insert(0, str(Path(__file__).parent))

from conftest import run_itmp  # noqa: E402
from floorplan import FREE, OCC, UNSEEN, coverage, floorplan, write_map  # noqa: E402

from itmp_cli.maps import ImportOptions, MapError, import_map, load_map  # noqa: E402
from itmp_cli.maps.rectangles import partition  # noqa: E402
from itmp_cli.maps.source import FREE as FREE_CELL  # noqa: E402
from itmp_cli.maps.source import OCCUPIED, UNKNOWN  # noqa: E402
from itmp_cli.world import load_world  # noqa: E402


def room(rows: int = 40, columns: int = 60, wall: int = 2) -> np.ndarray:
    img = np.full((rows, columns), FREE, dtype=np.uint8)
    img[:wall, :] = img[-wall:, :] = OCC
    img[:, :wall] = img[:, -wall:] = OCC
    return img


def assert_exact_partition(rects: np.ndarray, mask: np.ndarray) -> None:
    counts = coverage(rects, mask.shape)
    assert np.array_equal(counts > 0, mask), "the rectangles' union is not the occupied cells"
    assert counts.max(initial=0) <= 1, "two rectangles overlap"


def obstacles_of(text: str) -> list[tuple[float, float, float, float]]:
    """The obstacles as written (the world needs a robot to load; the robot tests load it)."""
    return [(*o["x"], *o["y"]) for o in yaml.safe_load(text)["obstacles"]]


def test_room_is_four_walls_in_world_coordinates(tmp_path: Path) -> None:
    path = write_map(tmp_path, room(), resolution=0.05, origin=(-1.0, -0.5))
    done = import_map(path, ImportOptions())
    assert "workspace: {x: [-1, 2], y: [-0.5, 1.5]}" in done.text
    assert sorted(obstacles_of(done.text)) == sorted(
        [(-1.0, 2.0, -0.5, -0.4), (-1.0, 2.0, 1.4, 1.5), (-1.0, -0.9, -0.4, 1.4), (1.9, 2.0, -0.4, 1.4)]
    )
    assert done.obstacles == 4 and done.occupied_cells == 2 * 2 * 60 + 2 * 2 * 36 and done.unknown_cells == 0


def test_image_row_zero_is_the_top(tmp_path: Path) -> None:
    img = np.full((10, 10), FREE, dtype=np.uint8)
    img[0, 0] = OCC  # top-left pixel: the cell at the largest y, smallest x
    done = import_map(write_map(tmp_path, img, resolution=1.0, origin=(0.0, 0.0)), ImportOptions())
    assert obstacles_of(done.text) == [(0.0, 1.0, 9.0, 10.0)]


def test_corridor_in_millimetres(tmp_path: Path) -> None:
    img = np.full((20, 100), FREE, dtype=np.uint8)
    img[:3, :] = OCC
    img[-3:, :] = OCC
    done = import_map(write_map(tmp_path, img, resolution=0.1, origin=(2.0, 3.0)), ImportOptions(units="mm"))
    assert "workspace: {x: [2000, 12000], y: [3000, 5000]}" in done.text
    assert obstacles_of(done.text) == [(2000.0, 12000.0, 3000.0, 3300.0), (2000.0, 12000.0, 4700.0, 5000.0)]


@pytest.mark.parametrize("seed", range(6))
def test_cluttered_floor_is_covered_exactly_by_disjoint_rectangles(seed: int) -> None:
    rng = np.random.default_rng(seed)
    mask = np.zeros((70, 90), dtype=bool)
    for _ in range(40):
        r, c = rng.integers(0, 65), rng.integers(0, 85)
        mask[r : r + rng.integers(1, 12), c : c + rng.integers(1, 12)] = True
    mask |= rng.random(mask.shape) < 0.02  # specks
    rects = partition(mask)
    assert_exact_partition(rects, mask)
    assert len(rects) < mask.sum() / 3  # far fewer rectangles than cells


def test_partition_picks_the_better_direction() -> None:
    # a comb with vertical teeth: along columns each tooth is one rectangle, along rows every row splits
    mask = np.zeros((30, 30), dtype=bool)
    mask[:, 0:30:3] = True
    mask[29, :] = True
    assert len(partition(mask)) == 11  # the top bar and ten teeth
    assert len(partition(mask.T)) == 11


def test_map_server_grey_values_and_thresholds(tmp_path: Path) -> None:
    # the map saver's values (0 occupied, 254 free, 205 unknown), and the two thresholds from both sides:
    # p = (255 - v) / 255, occupied above 0.65 (v <= 89), free below 0.196 (v >= 206)
    values = np.array([[0, 254, 205, 89, 90, 206, 205, 255]], dtype=np.uint8)
    grid = load_map(write_map(tmp_path, values, resolution=1.0))
    assert grid.cells[0].tolist() == [OCCUPIED, FREE_CELL, UNKNOWN, OCCUPIED, UNKNOWN, FREE_CELL, UNKNOWN, FREE_CELL]
    negated = load_map(write_map(tmp_path, values, name="neg", resolution=1.0, negate=1))
    # p = v / 255: occupied above 0.65 (v >= 166), free below 0.196 (v <= 49)
    assert negated.cells[0].tolist() == [FREE_CELL, OCCUPIED, OCCUPIED, UNKNOWN, UNKNOWN, OCCUPIED, OCCUPIED, OCCUPIED]


def test_colour_is_averaged_and_trinary_averages_alpha_in(tmp_path: Path) -> None:
    rgba = np.zeros((1, 3, 4), dtype=np.uint8)
    rgba[0, 0] = (0, 0, 30, 255)  # mean 71.25: p = 0.72, occupied
    rgba[0, 1] = (255, 255, 255, 0)  # transparent white: (3 * 255 + 0) / 4 = 191.25, p = 0.25: unknown
    rgba[0, 2] = (255, 255, 255, 255)  # opaque white: free
    trinary = load_map(write_map(tmp_path, rgba, name="t", resolution=1.0))
    assert trinary.cells[0].tolist() == [OCCUPIED, UNKNOWN, FREE_CELL]
    # scale mode: a pixel that is not opaque is unknown; the others by their colour alone
    rgba[0, 1, 3] = 254
    scale = load_map(write_map(tmp_path, rgba, name="s", resolution=1.0, mode="scale"))
    assert scale.cells[0].tolist() == [OCCUPIED, UNKNOWN, FREE_CELL]


def test_unknown_is_occupied_unless_told_free(tmp_path: Path) -> None:
    img = room()
    img[10:20, 10:20] = UNSEEN
    path = write_map(tmp_path, img, resolution=1.0)
    assert import_map(path, ImportOptions()).obstacles == 5
    assert import_map(path, ImportOptions(unknown="free")).obstacles == 4


def test_min_area_drops_specks_and_keeps_walls(tmp_path: Path) -> None:
    img = room()
    img[10, 10] = img[20, 30] = OCC  # two specks of one cell
    img[25:27, 40:42] = OCC  # a box of four cells
    path = write_map(tmp_path, img, resolution=0.5)  # a cell is 0.25 m²
    assert import_map(path, ImportOptions()).obstacles == 7
    kept = obstacles_of(import_map(path, ImportOptions(min_area=0.5)).text)
    assert len(kept) == 5 and (20.0, 21.0, 6.5, 7.5) in kept  # the box (rows 25-26 from the top) stays
    assert len(obstacles_of(import_map(path, ImportOptions(min_area=1.01)).text)) == 4


def test_inflate_grows_obstacles_within_the_workspace(tmp_path: Path) -> None:
    img = np.full((10, 10), FREE, dtype=np.uint8)
    img[4:6, 0:2] = OCC
    done = import_map(write_map(tmp_path, img, resolution=1.0), ImportOptions(inflate=0.5))
    assert obstacles_of(done.text) == [(0.0, 2.5, 3.5, 6.5)]


def test_written_world_loads_and_the_mission_plans_in_it(tmp_path: Path) -> None:
    from itmp_cli.planning.planner import Planner, Request
    from itmp_cli.spec import ast, parse_formula

    img = room()
    img[10:30, 30:32] = OCC  # an inner wall: x 500..600 mm, y 0..1000 mm
    path = write_map(tmp_path, img, resolution=0.05, origin=(-1.0, -0.5))
    out = tmp_path / "world.yaml"
    done = run_itmp("import-map", path, "-o", out, "--units", "mm", "--robot-start", "-500,500", "--robot-size", "200")
    assert done.returncode == 0, done.stderr
    assert done.stdout == "" and "5 obstacles" in done.stderr  # the outer walls along columns, and the inner one
    world = load_world(out)
    assert world.robot.start == (-500.0, 500.0) and len(world.obstacles) == 5
    mission = ast.Mission(parse_formula("F GoTo(1200, 500)"), "test.ltl")
    plan = Planner(mission, world, Request()).plan().to_json(timing=False)
    assert plan["verified"] and plan["status"] == "optimal"
    # round the inner wall (inflated: x 400..700, y -100..1100): 1700 across and 600 down and up again
    assert plan["objective"]["value"] == 2900.0


def test_world_without_a_robot_says_to_fill_it_in(tmp_path: Path) -> None:
    path = write_map(tmp_path, room(), resolution=0.05)
    done = run_itmp("import-map", path, "--quiet")
    assert done.returncode == 0 and done.stderr == ""
    assert "# robot: {start: [X, Y], heading: 0, size: SIZE}" in done.stdout
    assert "loads only once the robot is given" in done.stdout
    filled = done.stdout.replace("# robot: {start: [X, Y], heading: 0, size: SIZE}", "robot: {start: [1, 1], size: 0.3}")
    (tmp_path / "w.yaml").write_text(filled)
    assert len(load_world(tmp_path / "w.yaml").obstacles) == 4


def test_a_robot_inside_an_obstacle_is_refused(tmp_path: Path) -> None:
    path = write_map(tmp_path, room(), resolution=0.05)
    done = run_itmp("import-map", path, "--robot-start", "0.02,1", "--robot-size", "0.3")
    assert done.returncode == 2 and done.stdout == ""
    assert "the robot does not fit the map" in done.stderr and "inside obstacle 'cell_block_2'" in done.stderr


def test_realistic_floor_is_covered_exactly(tmp_path: Path) -> None:
    img = floorplan()  # 560 x 640 = 358,400 cells; docs/maps.md times it and larger ones
    grid = load_map(write_map(tmp_path, img, resolution=0.05, origin=(-16.0, -14.0)))
    mask = grid.cells != FREE_CELL  # unknown taken as occupied, the default
    rects = partition(mask)
    assert_exact_partition(rects, mask)
    done = import_map(tmp_path / "map.yaml", ImportOptions())
    assert done.obstacles == len(rects) and done.unknown_cells > 0


# ---------------------------------------------------------------------- bad input: exit 2, the place named


def _error(tmp_path: Path, yaml_text: str) -> str:
    path = tmp_path / "bad.yaml"
    path.write_text(yaml_text)
    done = run_itmp("import-map", path)
    assert done.returncode == 2 and done.stdout == "", done.stderr
    assert "Traceback" not in done.stderr
    return done.stderr


GOOD = "image: map.pgm\nresolution: 0.05\norigin: [0.0, 0.0, 0.0]\noccupied_thresh: 0.65\nfree_thresh: 0.196\nnegate: 0\n"


@pytest.mark.parametrize(
    "change, message",
    [
        (("negate: 0", "negat: 0"), "bad.yaml:6:1: unknown key 'negat'"),
        (("resolution: 0.05\n", ""), "missing key(s) resolution"),
        (("resolution: 0.05", "resolution: -1"), "bad.yaml:2:13: resolution: metres per cell must be positive"),
        (("resolution: 0.05", "resolution: .nan"), "resolution: expected a finite number"),
        (("origin: [0.0, 0.0, 0.0]", "origin: [0.0, 0.0, 0.3]"), "bad.yaml:3:9: origin: yaw 0.3 rad: only unrotated maps"),
        (("origin: [0.0, 0.0, 0.0]", "origin: [0.0, 0.0]"), "origin: expected [x, y, yaw]"),
        (("free_thresh: 0.196", "free_thresh: 0.8"), "free_thresh 0.8 is above occupied_thresh 0.65"),
        (("occupied_thresh: 0.65", "occupied_thresh: 1.5"), "occupied_thresh: a probability in [0, 1]"),
        (("negate: 0", "negate: 2"), "negate: expected 0 or 1"),
        (("negate: 0", "negate: 0\nmode: raw"), "bad.yaml:7:7: mode: raw maps store occupancy numbers"),
        (("negate: 0", "negate: 0\nmode: grey"), "mode: expected one of trinary, scale"),
        (("negate: 0", "negate: 0\nnegate: 1"), "bad.yaml:7:1: duplicate key 'negate'"),
        (("image: map.pgm", "image: [map.pgm"), "bad.yaml:"),
        (("image: map.pgm", "image: missing.pgm"), "bad.yaml:1:8: cannot read image 'missing.pgm'"),
    ],
)
def test_bad_map_files(tmp_path: Path, change: tuple[str, str], message: str) -> None:
    write_map(tmp_path, room(), name="map")
    assert message in _error(tmp_path, GOOD.replace(*change))


def test_an_image_that_is_not_one(tmp_path: Path) -> None:
    (tmp_path / "map.pgm").write_text("P5 this is not an image\n")
    assert "bad.yaml:1:8: image 'map.pgm' is not an image Pillow can read" in _error(tmp_path, GOOD)


def test_not_a_mapping_and_a_missing_file(tmp_path: Path) -> None:
    assert "a map file is a YAML mapping" in _error(tmp_path, "- 1\n- 2\n")
    done = run_itmp("import-map", tmp_path / "none.yaml")
    assert done.returncode == 2 and "cannot read the map file" in done.stderr


@pytest.mark.parametrize(
    "args, message",
    [
        (["--units", "km"], "--units is one of m, mm"),
        (["--unknown", "maybe"], "--unknown is one of occupied, free"),
        (["--inflate", "-1"], "--inflate needs a finite number >= 0"),
        (["--robot-start", "1,2"], "give --robot-start and --robot-size together"),
        (["--robot-start", "1;2", "--robot-size", "1"], "--robot-start needs X,Y"),
    ],
)
def test_bad_options(tmp_path: Path, args: list[str], message: str) -> None:
    path = write_map(tmp_path, room())
    done = run_itmp("import-map", path, *args)
    assert done.returncode == 2 and message in done.stderr and done.stdout == ""


def test_map_error_is_an_input_error() -> None:
    assert MapError("x").exit_code == 2
