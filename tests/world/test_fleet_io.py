"""Worlds of several robots (validation, messages) and what the tool prints for their plans."""

from __future__ import annotations

import copy
import json

import pytest
from conftest import ROOT, run_itmp

from itmp_cli.errors import WorldError
from itmp_cli.world import parse_world

FLEET_SPEC = ROOT / "specs" / "fleet" / "mission.ltl"
FLEET_WORLD = ROOT / "specs" / "fleet" / "world.yaml"
HEAD = "workspace: {x: [0, 10], y: [0, 10]}\n"


@pytest.mark.parametrize(
    "text, line, message",
    [
        (
            HEAD + "robots: [{id: a, start: [1, 1], size: 1}, {id: a, start: [5, 5], size: 1}]",
            2,
            "robots[1].id: duplicate robot id 'a'",
        ),
        (
            HEAD + "robots: [{id: a, start: [1, 1], size: 1}, {id: b, start: [1.5, 1.5], size: 1}]",
            2,
            "robots[1].start: robot 'b' starts at (1.5, 1.5), overlapping robot 'a' at (1, 1)",
        ),
        (HEAD + "robots: [{id: 2a, start: [1, 1], size: 1}]", 2, "robots[0].id: a robot id is a word"),
        (HEAD + "robots: [{start: [1, 1], size: 1}]", 2, "robots[0]: missing key 'id'"),
        (HEAD + "robots: [{id: a, start: [11, 1], size: 1}]", 2, "robots[0].start: (11, 1) lies outside the workspace"),
        (HEAD, 1, "missing key 'robot' (or 'robots'"),
        (
            HEAD + "robot: {start: [1, 1], size: 1}\nrobots: [{id: a, start: [5, 5], size: 1}]",
            2,
            "robot: give either robot",
        ),
        (
            HEAD + "robots: [{id: a, start: [1, 1], size: 1, home: [5, 5]}, {id: b, start: [8, 8], size: 1, home: [5.5, 5]}]",
            2,
            "robots[1].home: robot 'b' has its home at (5.5, 5), overlapping robot 'a' at (5, 5)",
        ),
    ],
)
def test_bad_fleets_are_located_and_explained(text: str, line: int, message: str) -> None:
    with pytest.raises(WorldError) as info:
        parse_world(text, "w.yaml")
    assert info.value.location.line == line
    assert message in str(info.value)


def test_each_robot_keeps_its_own_clearance_from_obstacles() -> None:
    text = (
        HEAD + "robots: [{id: a, start: [1, 1], size: 1}, {id: b, start: [8, 1], size: 2}]\nobstacles: [{x: [4, 5], y: [0, 10]}]"
    )
    world = parse_world(text)
    (_, small), (_, large) = (world.inflated_obstacles(r)[0] for r in world.robots)
    assert (small.x.lo, large.x.lo) == (3.5, 3.0)
    with pytest.raises(WorldError, match=r"robots\[1\].start: .* inflated by the robot's clearance 1"):
        parse_world(text.replace("[8, 1], size: 2", "[5.8, 1], size: 2"))


@pytest.fixture(scope="module")
def swap_json(tmp_path_factory: pytest.TempPathFactory):
    path = tmp_path_factory.mktemp("fleet") / "plan.json"
    done = run_itmp("plan", FLEET_SPEC, FLEET_WORLD, "--format", "json", "--no-timing", "-o", path)
    assert done.returncode == 0, done.stderr
    return path


def test_the_table_has_one_table_per_robot_and_marks_the_wait() -> None:
    done = run_itmp("plan", FLEET_SPEC, FLEET_WORLD, "--no-timing")
    assert done.returncode == 0, done.stderr
    out = done.stdout
    assert out.index("Waypoints of robot r1") < out.index("Waypoints of robot r2") < out.index("objective  manhattan = 10800")
    assert "(waits)" in out


def test_csv_has_a_robot_column(swap_json) -> None:
    plan = json.loads(swap_json.read_text())
    done = run_itmp("plan", FLEET_SPEC, FLEET_WORLD, "--format", "csv")
    lines = done.stdout.splitlines()
    assert lines[0].startswith("robot,k,primitive,")
    horizon = plan["horizon"]
    assert [line.split(",")[0] for line in lines[1:]] == ["r1"] * (horizon + 1) + ["r2"] * (horizon + 1)


def test_verify_reads_a_fleet_plan_back_and_refuses_a_collision(swap_json, tmp_path) -> None:
    done = run_itmp("verify", FLEET_SPEC, FLEET_WORLD, swap_json)
    assert done.returncode == 0, done.stderr
    assert "makespan" in done.stdout
    plan = json.loads(swap_json.read_text())
    bad = copy.deepcopy(plan)
    r2 = bad["robots"][1]["waypoints"]
    for w in r2[1:]:  # r2 never leaves the corridor: the robots cannot pass
        w["y"] = 500.0
        if w["target"] is not None:
            w["target"][1] = 500.0
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(bad))
    done = run_itmp("verify", FLEET_SPEC, FLEET_WORLD, path)
    assert done.returncode == 4
    assert "robots r1 and r2 come closer than 400" in done.stdout + done.stderr


def test_nav2_of_several_robots_asks_which_robot_or_a_folder() -> None:
    # nav2 poses are one robot's goal: a fleet's plan needs --robot ID, or -o DIR for a file per robot
    done = run_itmp("plan", FLEET_SPEC, FLEET_WORLD, "--format", "nav2")
    assert done.returncode == 2
    assert "give --robot ID, or -o DIR for a file per robot (robots: r1, r2)" in done.stderr


def test_the_plot_draws_every_robot(tmp_path) -> None:
    pytest.importorskip("matplotlib")
    path = tmp_path / "swap.png"
    done = run_itmp("plan", FLEET_SPEC, FLEET_WORLD, "--plot", path, "--no-timing")
    assert done.returncode == 0, done.stderr
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_a_fleet_plain_trace_with_objects_must_say_where_they_are() -> None:
    """With several robots, one robot's waypoints cannot tell where another left an object: a plain
    trace without `objects` is a format problem, said plainly, not a made-up custody violation."""
    from itmp_cli.check.verify import verify_plan
    from itmp_cli.spec import parse_formula
    from itmp_cli.world import parse_world

    world = parse_world(
        "workspace: {x: [0, 100], y: [0, 100]}\nrobots:\n  - {id: r1, start: [10, 10], size: 2}\n"
        "  - {id: r2, start: [90, 10], size: 2}\nobjects: [{id: 1, position: [50, 50]}]\n"
    )
    trace = {
        "robots": [
            {"id": r, "waypoints": [{"k": 0, "primitive": "Start", "x": x, "y": 10.0, "theta": 0.0}]}
            for r, x in (("r1", 10.0), ("r2", 90.0))
        ]
    }
    messages = [v.message for v in verify_plan(parse_formula("true"), world, trace)]
    assert any("each waypoint gives 'objects'" in m for m in messages), messages
