"""--format nav2: the seed plan as a FollowWaypoints goal, byte for byte, and poses ROS's readers accept.

To regenerate the golden file after an intended change (and read the diff before committing):
    itmp plan specs/seed/mission.ltl specs/seed/world.yaml --format nav2 --units mm --no-timing > tests/golden/seed.nav2.yaml
"""

from __future__ import annotations

import math
from pathlib import Path
from types import SimpleNamespace

import pytest
import yaml
from conftest import ROOT, SEED_SPEC, SEED_WORLD, run_itmp, run_itmp_process

from itmp_cli.render import render
from itmp_cli.render.nav2 import pose_steps

GOLDEN = ROOT / "tests" / "golden" / "seed.nav2.yaml"
POSE_STAMPED = {"header": {"frame_id"}, "pose": {"position", "orientation"}}


@pytest.fixture(scope="module")
def seed_nav2() -> str:
    done = run_itmp("plan", SEED_SPEC, SEED_WORLD, "--format", "nav2", "--units", "mm", "--no-timing")
    assert done.returncode == 0, done.stderr
    return done.stdout


def test_golden_and_deterministic(seed_nav2: str) -> None:
    again = run_itmp_process("plan", SEED_SPEC, SEED_WORLD, "--format", "nav2", "--units", "mm", "--no-timing")
    assert seed_nav2 == again.stdout == GOLDEN.read_text()


def test_only_pose_stamped_fields_in_metres(seed_nav2: str) -> None:
    goal = yaml.safe_load(seed_nav2)
    assert list(goal) == ["poses"]  # the FollowWaypoints goal; any other field would be refused by ROS's readers
    poses = goal["poses"]
    assert len(poses) == 8  # k = 1..8: six GoTo ends, the pick-up and the drop-off
    for pose in poses:
        assert {k: set(v) for k, v in pose.items()} == POSE_STAMPED
        assert pose["header"] == {"frame_id": "map"}
        assert set(pose["pose"]["position"]) == {"x", "y", "z"} and set(pose["pose"]["orientation"]) == {"x", "y", "z", "w"}
    assert poses[0]["pose"]["position"] == {"x": 3.7, "y": -1.0, "z": 0.0}  # the seed's (3700, -1000) mm
    assert poses[-1]["pose"]["position"] == {"x": -4.0, "y": -2.0, "z": 0.0}  # home
    assert "# k=2 PickUp object 1; task PickUp[1]" in seed_nav2 and "# k=8 GoTo; task GoHome" in seed_nav2


@pytest.mark.parametrize("theta", [0.0, 45.0, 90.0, 180.0, 270.0, 359.5])
def test_orientation_is_the_yaw_quaternion(theta: float) -> None:
    # a pick-up keeps the plan's heading: the approach heading its object needs
    plan = {
        "tasks": [],
        "waypoints": [
            {"k": 0, "primitive": "Start", "object": None, "x": 0.0, "y": 0.0, "theta": 0.0},
            {"k": 1, "primitive": "PickUp", "object": 1, "x": 1500.0, "y": -250.0, "theta": theta},
        ],
    }
    (pose,) = yaml.safe_load(render("nav2", plan, units="mm", frame="odom"))["poses"]
    q = pose["pose"]["orientation"]
    assert q["x"] == q["y"] == 0.0 and math.isclose(q["z"] ** 2 + q["w"] ** 2, 1.0, abs_tol=1e-6)
    assert math.isclose(math.degrees(2 * math.atan2(q["z"], q["w"])) % 360, theta, abs_tol=1e-3)
    assert pose["pose"]["position"] == {"x": 1.5, "y": -0.25, "z": 0.0} and pose["header"]["frame_id"] == "odom"


def _yaw(pose: dict) -> float:
    q = pose["pose"]["orientation"]
    return round(math.degrees(2 * math.atan2(q["z"], q["w"])) % 360, 3)


def test_poses_face_along_the_path_where_the_plan_does_not_fix_the_heading() -> None:
    def w(k: int, primitive: str, x: float, y: float, theta: float = 0.0, carrying: int | None = None) -> dict:
        return {"k": k, "primitive": primitive, "object": None, "x": x, "y": y, "theta": theta, "carrying": carrying}

    plan = {
        "tasks": [{"k": 4, "task": "at(a)"}],
        "waypoints": [
            w(0, "Start", 0, 0, theta=90),
            w(1, "GoTo", 0, 0),  # a wait: the heading before it (the start's)
            w(2, "GoTo", 0, -3000),  # south: 270, whatever the plan's theta
            {**w(3, "PickUp", 0, -3000, theta=180, carrying=1), "object": 1},  # the approach heading
            w(4, "Stay", 0, -3000, carrying=1),  # no motion: as before
            w(5, "GoTo", -3000, -3000, theta=45, carrying=1),  # west, carrying a load that does not keep clear
            w(6, "GoTo", -3000, 0, theta=45, carrying=2),  # a keep_clear load: the plan's heading
            w(7, "GoTo", 1000, 4000, theta=0),  # north-east
        ],
    }
    world = SimpleNamespace(objects=[SimpleNamespace(id=1, keep_clear=False), SimpleNamespace(id=2, keep_clear=True)])
    poses = yaml.safe_load(render("nav2", plan, world, units="mm"))["poses"]
    assert [_yaw(p) for p in poses] == [90.0, 270.0, 180.0, 180.0, 180.0, 45.0, 45.0]


def test_the_seed_robot_is_told_to_drive_forwards() -> None:
    # the plan's heading is 0 throughout: step 3 (5 m north) and step 4 (8 m west) would be driven sideways and
    # backwards; their poses face north (90) and west (180); the pick-up and the drop-off keep the plan's 0
    poses = yaml.safe_load(GOLDEN.read_text())["poses"]
    assert [_yaw(p) for p in poses] == [7.4, 0.0, 90.0, 180.0, 0.0, 0.0, 270.0, 180.0]


def test_stay_steps_without_a_task_are_no_pose() -> None:
    w = lambda k, p: {"k": k, "primitive": p, "object": None, "x": float(k), "y": 0.0, "theta": 0.0}  # noqa: E731
    plan = {"tasks": [{"k": 3, "task": "at(home)"}], "waypoints": [w(0, "Start"), w(1, "GoTo"), w(2, "Stay"), w(3, "Stay")]}
    assert [s[0]["k"] for s in pose_steps(plan)] == [1, 3]


def test_frame_is_quoted_when_it_needs_it() -> None:
    plan = {"tasks": [], "waypoints": [{"k": 1, "primitive": "GoTo", "object": None, "x": 1.0, "y": 2.0, "theta": 0.0}]}
    text = render("nav2", plan, frame='my "map": 2')
    assert yaml.safe_load(text)["poses"][0]["header"]["frame_id"] == 'my "map": 2'


@pytest.mark.parametrize(
    "args, message",
    [
        (["--format", "table", "--frame", "odom"], "--frame, --units and --robot are options of --format nav2"),
        (["--format", "nav2", "--units", "km"], "--units is m or mm"),
        (["--format", "nav2", "--frame", " "], "--frame needs a frame name"),
    ],
)
def test_bad_options(args: list[str], message: str) -> None:
    done = run_itmp("plan", SEED_SPEC, SEED_WORLD, *args)
    assert done.returncode == 2 and message in done.stderr and done.stdout == ""


FLEET_SPEC, FLEET_WORLD = ROOT / "specs" / "fleet" / "mission.ltl", ROOT / "specs" / "fleet" / "world.yaml"


def test_a_fleet_writes_one_file_per_robot(tmp_path: Path) -> None:
    folder = tmp_path / "poses"
    done = run_itmp("plan", FLEET_SPEC, FLEET_WORLD, "--format", "nav2", "--units", "mm", "-o", folder)
    assert done.returncode == 0, done.stderr
    assert sorted(p.name for p in folder.iterdir()) == ["r1.yaml", "r2.yaml"]
    one = run_itmp("plan", FLEET_SPEC, FLEET_WORLD, "--format", "nav2", "--units", "mm", "--robot", "r2")
    assert one.returncode == 0, one.stderr
    assert one.stdout == (folder / "r2.yaml").read_text()
    r2 = yaml.safe_load(one.stdout)["poses"]
    assert r2[-1]["pose"]["position"] == {"x": 0.5, "y": 0.5, "z": 0.0}  # r2 ends at the west end
    assert "of robot r2" in one.stdout and "task GoTo(west)@r2" in one.stdout and "@r1" not in one.stdout


@pytest.mark.parametrize(
    "args, message",
    [
        ([], "writes one robot's plan at a time: give --robot ID, or -o DIR for a file per robot (robots: r1, r2)"),
        (["--robot", "r3"], "--robot r3: the world has no such robot (its robots: r1, r2)"),
    ],
)
def test_a_fleet_needs_a_robot_or_a_folder(args: list[str], message: str) -> None:
    done = run_itmp("plan", FLEET_SPEC, FLEET_WORLD, "--format", "nav2", *args)
    assert done.returncode == 2 and message in done.stderr and done.stdout == ""


def test_a_world_import_map_wrote_carries_its_units(tmp_path: Path) -> None:
    world = tmp_path / "world.yaml"
    world.write_text("# Coordinates in mm. Unknown cells were taken as occupied.\n" + SEED_WORLD.read_text(), encoding="utf-8")
    done = run_itmp("plan", SEED_SPEC, world, "--format", "nav2", "--no-timing")
    assert done.returncode == 0 and "--units was not given" not in done.stderr
    assert done.stdout == GOLDEN.read_text()  # in mm, as --units mm gives
