"""--format nav2: the seed plan as a FollowWaypoints goal, byte for byte, and poses ROS's readers accept.

To regenerate the golden file after an intended change (and read the diff before committing):
    itmp plan specs/seed/mission.ltl specs/seed/world.yaml --format nav2 --units mm --no-timing > tests/golden/seed.nav2.yaml
"""

from __future__ import annotations

import math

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
    plan = {
        "tasks": [],
        "waypoints": [
            {"k": 0, "primitive": "Start", "object": None, "x": 0.0, "y": 0.0, "theta": 0.0},
            {"k": 1, "primitive": "GoTo", "object": None, "x": 1500.0, "y": -250.0, "theta": theta},
        ],
    }
    (pose,) = yaml.safe_load(render("nav2", plan, units="mm", frame="odom"))["poses"]
    q = pose["pose"]["orientation"]
    assert q["x"] == q["y"] == 0.0 and math.isclose(q["z"] ** 2 + q["w"] ** 2, 1.0, abs_tol=1e-6)
    assert math.isclose(math.degrees(2 * math.atan2(q["z"], q["w"])) % 360, theta, abs_tol=1e-3)
    assert pose["pose"]["position"] == {"x": 1.5, "y": -0.25, "z": 0.0} and pose["header"]["frame_id"] == "odom"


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
        (["--format", "table", "--frame", "odom"], "--frame and --units are options of --format nav2"),
        (["--format", "nav2", "--units", "km"], "--units is m or mm"),
        (["--format", "nav2", "--frame", " "], "--frame needs a frame name"),
    ],
)
def test_bad_options(args: list[str], message: str) -> None:
    done = run_itmp("plan", SEED_SPEC, SEED_WORLD, *args)
    assert done.returncode == 2 and message in done.stderr and done.stdout == ""
