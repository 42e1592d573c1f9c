"""World files with mistakes: every problem listed at its line and column, in the words of the file;
obstacles without names."""

from __future__ import annotations

import json

import pytest
from conftest import run_itmp

from itmp_cli.check.verify import verify_plan
from itmp_cli.errors import WorldError
from itmp_cli.spec import parse_formula
from itmp_cli.world import MAX_PROBLEMS, WorldProblems, parse_world

HEAD = "workspace: {x: [0, 10000], y: [0, 10000]}\n"


def _problems(text: str) -> list[tuple[int, int, str]]:
    with pytest.raises(WorldProblems) as info:
        parse_world(text, "w.yaml")
    return [(p.location.line, p.location.column, p.message) for p in info.value.problems]


def test_every_problem_is_listed_at_its_place() -> None:
    # issue 13: only one problem was shown, "and 1 more problem(s)" hid the other
    text = HEAD + "robot:\n  start: [1000]\n  heading: north\n"
    assert _problems(text) == [
        (2, 1, "robot: missing key 'size'"),
        (3, 10, "robot.start: expected a point [x, y], got 1 number"),
        (4, 12, "robot.heading: expected a number, got 'north'"),
    ]
    with pytest.raises(WorldError) as info:
        parse_world(text, "w.yaml")
    message = str(info.value)
    assert message.startswith("w.yaml: 3 problems\n  w.yaml:2:1: robot: missing key 'size'\n")
    assert "  w.yaml:3:10: robot.start: expected a point [x, y], got 1 number\n      start: [1000]\n" in message


@pytest.mark.parametrize(
    "text, expected",
    [
        (HEAD + "robot: {start: 5, size: 600}", (2, 16, "robot.start: expected a point [x, y], got 5")),
        (HEAD + "robot: {start: [1, 2, 3], size: 600}", (2, 16, "robot.start: expected a point [x, y], got 3 numbers")),
        (HEAD + "robot: {start: [1000, 1000]}", (2, 1, "robot: missing key 'size'")),
        ("robot: {start: [1000, 1000], size: 1}", (1, 1, "(top level): missing key 'workspace'")),
        (HEAD + "robot: {start: [1, 1], size: 0}", (2, 30, "robot.size: must be above 0, got 0")),
        (HEAD + "robot: [1, 1]", (2, 8, "robot: expected the robot: {start: [x, y], size: ...}, got a list of 2")),
        (
            "workspace: {x: 5, y: [0, 1]}\nrobot: {start: [0, 0], size: 1}",
            (1, 16, "workspace.x: expected an interval [lo, hi], got 5"),
        ),
        ("workspace: {x: [0], y: [0, 1]}\nrobot: {start: [0, 0], size: 1}", (1, 16, "an interval is [lo, hi], got 1 number")),
        (HEAD + "robot: {start: [1, 1], size: 1}\nobjects: {id: 1}", (3, 10, "objects: expected a list of objects")),
        (
            HEAD + "robot: {start: [1, 1], size: 1}\nobjects: [{id: -1, position: [5, 5]}]",
            (3, 16, "objects[0].id: must be at least 0, got -1"),
        ),
        (
            HEAD + "robot: {start: [1, 1], size: 1}\nobjects: [{id: 1.5, position: [5, 5]}]",
            (3, 16, "objects[0].id: expected a whole number, got 1.5"),
        ),
        (
            HEAD + "robot: {start: [1, 1], size: 1}\nobjects: [{id: 1, position: [5, 5], approach: 90}]",
            (3, 47, "expected a list of headings in degrees"),
        ),
        (
            HEAD + "robot: {start: [1, 1], size: 1}\nlocations: [dock]",
            (3, 12, "locations: expected a mapping of names to points"),
        ),
        (
            HEAD + "robot: {start: [1, 1], size: 1}\nregions: {zone: [0, 1]}",
            (3, 17, "regions.zone: expected a rectangle {x: [lo, hi], y: [lo, hi]}, got a list of 2"),
        ),
        (HEAD + "robot: {start: [1, 1], size: 1, name: 7}", (2, 39, "robot.name: expected a name, got 7")),
    ],
)
def test_problems_are_said_in_the_words_of_the_file(text: str, expected: tuple[int, int, str]) -> None:
    (line, column, message), *_ = _problems(text)
    assert (line, column) == expected[:2]
    assert expected[2] in message
    assert "Input should" not in message and "Field required" not in message


def test_no_pydantic_wording_reaches_the_user() -> None:
    text = HEAD + (
        "robot: {start: [a, 1], size: '600', heading: [], home: 3, name: 4}\n"
        "objects: [{id: x, position: 1, approach: [a]}, 5]\n"
        "obstacles: [{x: 1, y: [0]}, [1, 2]]\nlocations: {p: null, q: [1]}\nregions: {r: {x: [0, 1]}, s: 2}\n"
    )
    problems = _problems(text)
    assert len(problems) >= 14
    for _, _, message in problems:
        assert "Input should" not in message and "Field required" not in message and "Value error" not in message
    assert problems == sorted(problems)  # in file order


def test_a_long_list_is_cut_at_the_limit_and_counted() -> None:
    count = MAX_PROBLEMS + 7
    text = HEAD + "robot: {start: [1, 1], size: 1}\nlocations:\n" + "".join(f"  p{i}: [a, 1]\n" for i in range(count))
    with pytest.raises(WorldProblems) as info:
        parse_world(text, "w.yaml")
    error = info.value
    assert len(error.problems) == MAX_PROBLEMS and error.more == 7
    assert [p.location.line for p in error.problems] == list(range(4, 4 + MAX_PROBLEMS))  # the first ones, in order
    assert str(error).startswith(f"w.yaml: {count} problems\n") and str(error).endswith("\n  and 7 more")


def test_a_polygon_region_gets_a_hint_instead_of_missing_x_and_y() -> None:
    """Obstacles may be polygons (tests/world/test_polygon_world.py); a region may not, and is told so in one message."""
    text = HEAD + "robot: {start: [1, 1], size: 1}\nregions:\n  L: {polygon: [[0, 0], [4, 0], [0, 4]]}\n"
    assert _problems(text) == [(4, 7, "regions.L: only obstacles may be polygons; give x: [lo, hi], y: [lo, hi] here")]


def test_a_misspelt_key_is_one_problem_not_two() -> None:
    text = HEAD + "robot: {strat: [1, 1], size: 1, heding: 90}\n"
    assert _problems(text) == [
        (2, 9, "robot: unknown key 'strat' (did you mean 'start'?)"),
        (2, 33, "robot: unknown key 'heding' (did you mean 'heading'?)"),
    ]


@pytest.mark.parametrize(
    ("lines", "key", "message"),
    [
        # was: did you mean 'robot'? (the top level's keys)
        (
            "doors:\n  - {name: d, x: [1, 2], y: [1, 2], p_open: 0.5, prob: 3}",
            "prob",
            "doors[0]: unknown key 'prob' (known here: name, p_open, x, y)",
        ),
        (
            "doors:\n  - {name: d, x: [1, 2], y: [1, 2], p_opn: 0.5}",
            "p_opn",
            "doors[0]: unknown key 'p_opn' (did you mean 'p_open'?)",
        ),
        ("obstacles:\n  - {x: [1, 2], y: [1, 2], nme: o}", "nme", "obstacles[0]: unknown key 'nme' (did you mean 'name'?)"),
        (
            "obstacles:\n  - {x: [1, 2], y: [1, 2], size: 3}",
            "size",
            "obstacles[0]: unknown key 'size' (known here: name, polygon, x, y)",
        ),
        (
            "objects:\n  - {id: 1, position: [5, 5], blcks: true}",
            "blcks",
            "objects[0]: unknown key 'blcks' (did you mean 'blocks'?)",
        ),
        (
            "objects:\n  - {id: 1, position: [5, 5], door: 1}",
            "door",
            "objects[0]: unknown key 'door' (known here: approach, blocks, id, keep_clear, movable, name, position, size)",
        ),
        (
            "regions: {z: {x: [0, 1], y: [0, 1], keepout: true}}",
            "keepout",
            "regions.z: unknown key 'keepout' (did you mean 'keep_out'?)",
        ),
        ("speed: {min: 1, max: 3, nomnal: 2}", "nomnal", "robot.speed: unknown key 'nomnal' (did you mean 'nominal'?)"),
        (
            "speed: {min: 1, nominal: 2, max: 3, rate: 2}",
            "rate",
            "robot.speed: unknown key 'rate' (known here: distribution, max, min, nominal)",
        ),
        ("spede: 2", "spede", "robot: unknown key 'spede' (did you mean 'speed'?)"),
        ("colour: red", "colour", "robot: unknown key 'colour' (known here: heading, home, margin, name, size, speed, start)"),
    ],
)
def test_a_did_you_mean_looks_among_the_keys_of_its_own_mapping(lines: str, key: str, message: str) -> None:
    """Found by a new-user trial: a wrong key in a door was offered the top level's 'robot'."""
    robot = "robot:\n  start: [1, 1]\n  size: 1\n"
    text = HEAD + robot + ("  " if lines.startswith(("speed", "spede", "colour")) else "") + lines + "\n"
    line = max(n for n, t in enumerate(text.splitlines(), 1) if f"{key}:" in t)
    assert _problems(text) == [(line, text.splitlines()[line - 1].index(key) + 1, message)]


# ---------------------------------------------------------------- obstacles without names

UNNAMED = """workspace: {x: [0, 10000], y: [0, 10000]}
robot: {start: [1000, 1000], size: 200}
obstacles:
  - {name: pillar, x: [7000, 8000], y: [7000, 8000]}
  - {x: [4000, 6000], y: [0, 7000]}
locations: {goal: [9000, 1000]}
"""


def test_obstacle_names_are_optional_and_unnamed_ones_go_by_their_place() -> None:
    world = parse_world(UNNAMED, "w.yaml")
    assert world.obstacles[1].name is None
    assert world.obstacle_keys() == ["pillar", "obstacle 2"]
    assert [world.describe_obstacle(k) for k in world.obstacle_keys()] == ["obstacle 'pillar'", "obstacle 2"]


def test_a_start_inside_an_unnamed_obstacle_names_it_by_number() -> None:
    with pytest.raises(WorldError, match=r"robot.start: \(5000, 1000\) lies inside obstacle 2 inflated"):
        parse_world(UNNAMED.replace("start: [1000, 1000]", "start: [5000, 1000]"), "w.yaml")


def test_a_name_may_not_be_what_an_unnamed_obstacle_is_called() -> None:
    text = UNNAMED.replace("name: pillar", "name: obstacle 2")
    assert _problems(text) == [
        (4, 12, "obstacles[0].name: duplicate obstacle name 'obstacle 2' (what unnamed obstacle 2 is called)")
    ]


def test_the_checker_names_an_unnamed_obstacle_by_number() -> None:
    world = parse_world(UNNAMED, "w.yaml")
    states = [(0, "Start", 1000, 1000), (1, "GoTo", 9000, 1000)]  # straight through obstacle 2
    waypoints = [
        {
            "k": k,
            "primitive": p,
            "x": x,
            "y": y,
            "theta": 0.0,
            "carrying": None,
            "object": None,
            "objects": {},
            "target": None if k == 0 else [x, y],
        }
        for k, p, x, y in states
    ]
    plan = {"horizon": 1, "objective": {"kind": "manhattan", "value": 8000.0}, "waypoints": waypoints}
    messages = [v.message for v in verify_plan(parse_formula("F GoTo(goal)"), world, plan)]
    assert any("crosses obstacle 2 inflated by the clearance 100" in m for m in messages), messages


@pytest.mark.parametrize("solver", ["cpsat", "highs", "z3", "cbc"])
def test_every_back_end_plans_round_an_unnamed_obstacle(tmp_path, solver: str) -> None:
    world = tmp_path / "w.yaml"
    world.write_text(UNNAMED)
    spec = tmp_path / "m.ltl"
    spec.write_text("F GoTo(goal)")
    done = run_itmp("plan", spec, world, "--solver", solver, "--always-solve", "--format", "json", "--no-timing")
    assert done.returncode == 0, done.stderr
    plan = json.loads(done.stdout)
    assert plan["objective"]["value"] == 20200.0  # over obstacle 2 inflated to y 7100: 8000 + 2 * 6100
    assert plan["verified"] is True


def test_an_unnamed_obstacle_survives_model_export(tmp_path) -> None:
    world = tmp_path / "w.yaml"
    world.write_text(UNNAMED)
    spec = tmp_path / "m.ltl"
    spec.write_text("F GoTo(goal)")
    # LP names cannot hold a space, so PuLP writes '_'; SMT-LIB quotes the symbol as it is
    for suffix, solver, variable in ((".lp", "cbc", "side_obstacle_2_left_1"), (".smt2", "z3", "|side_obstacle 2_left_1|")):
        model = tmp_path / f"model{suffix}"
        done = run_itmp("plan", spec, world, "--solver", solver, "--always-solve", "--export-model", model)
        assert done.returncode == 0, done.stderr
        assert variable in model.read_text()


FLEET = """workspace: {x: [0, 6000], y: [0, 1400]}
robots:
  - {id: r1, start: [500, 500], size: 400}
  - {id: r2, start: [5500, 500], size: 400}
locations: {west: [500, 500], east: [5500, 500]}
"""


@pytest.mark.parametrize(
    ("edit", "line", "column", "field"),
    [
        (lambda t: t + "deadline: 10\n", 6, 1, "deadline"),
        (lambda t: t + "doors:\n  - {name: d, x: [2900, 3100], y: [250, 750], p_open: 0.5}\n", 6, 1, "doors"),
        (
            lambda t: t.replace("size: 400}\n  - {id: r2", "size: 400, speed: {min: 1, nominal: 2, max: 3}}\n  - {id: r2"),
            3,
            44,
            "robots[0].speed",
        ),
    ],
)
def test_uncertainty_in_a_fleet_is_refused_at_its_key(edit, line: int, column: int, field: str) -> None:
    """Found by a new-user trial: the error pointed at line 2, "(top level)", whatever the offending key."""
    assert _problems(edit(FLEET)) == [
        (line, column, f"{field}: doors, speeds and deadlines are for one robot only (not yet for robots: [...])")
    ]


@pytest.mark.parametrize(
    ("door", "refused"),
    [
        ("x: [14900, 15100], y: [1500, 2500]", True),  # a digit too many: beyond the east wall
        ("x: [4900, 5100], y: [-900, -100]", True),
        ("x: [10000, 10500], y: [1500, 2500]", True),  # touches the east wall only
        ("x: [9900, 10500], y: [1500, 2500]", False),  # partly inside: a path may cross it
    ],
)
def test_a_door_outside_the_workspace_is_refused_at_its_line(door: str, refused: bool) -> None:
    """Found by a new-user trial: a door no path can cross was accepted, its p_open silently ignored."""
    text = HEAD.replace("10000]}", "4000]}") + "robot: {start: [1000, 2000], size: 400}\ndoors:\n"
    text += f"  - {{name: d, {door}, p_open: 0.5}}\n"
    if not refused:
        assert parse_world(text, "w.yaml").doors[0].name == "d"
        return
    assert _problems(text) == [
        (4, 5, "doors[0]: door 'd' lies outside the workspace x [0, 10000], y [0, 4000]: no path could cross it")
    ]
