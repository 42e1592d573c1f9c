"""Objects a mission calls by name (issue 13): ``PickUp[box]``, ``carrying[box]``, ``obj[box].x``,
resolved against the world's ``name`` fields before anything else sees the mission."""

from __future__ import annotations

import pytest
from conftest import run_itmp

from itmp_cli.binding import name_objects
from itmp_cli.errors import SpecError, WorldError
from itmp_cli.planning.planner import Planner, Request
from itmp_cli.spec import format_formula, parse_formula
from itmp_cli.spec.ast import Mission
from itmp_cli.world import World, parse_world

WORLD = World.model_validate(
    {
        "workspace": {"x": [-5000, 5000], "y": [-2000, 4000]},
        "robot": {"start": [-4000, -2000], "size": 600},
        "objects": [{"id": 1, "name": "box", "position": [4000, -1000], "approach": [0]}, {"id": 7, "position": [0, 0]}],
        "locations": {"dock": [-4000, 4000]},
    }
)


def test_names_and_ids_mean_the_same_object() -> None:
    by_name = name_objects(Mission(parse_formula("PickUp[box] U DropOff[box, dock] & G obj[box].x + obj[7].x >= -9000")), WORLD)
    by_id = Mission(parse_formula("PickUp[1] U DropOff[1, dock] & G obj[1].x + obj[7].x >= -9000"))
    assert by_name.formula == by_id.formula
    plans = [Planner(m, WORLD, Request()).plan() for m in (by_name, by_id)]
    assert plans[0].to_json(timing=False) == plans[1].to_json(timing=False)
    # The tasks list speaks as the world does: the named object by its name.
    assert [task for _, task in plans[0].tasks] == ["PickUp[box]", "DropOff[box, dock]"]


def test_a_name_parses_and_prints_back_without_a_world() -> None:
    text = "F (carrying[box] & obj[box].y >= 0)"
    assert format_formula(parse_formula(text)) == text


def test_an_unknown_name_gets_a_did_you_mean(tmp_path) -> None:
    (tmp_path / "m.ltl").write_text("F carrying[bx]\n")
    (tmp_path / "w.yaml").write_text(
        "workspace: {x: [0, 10], y: [0, 10]}\nrobot: {start: [1, 1], size: 1}\nobjects: [{id: 1, name: box, position: [5, 5]}]\n"
    )
    done = run_itmp("check", tmp_path / "m.ltl", tmp_path / "w.yaml")
    assert done.returncode == 2
    assert "m.ltl:1:12: unknown object 'bx'; did you mean 'box'?" in done.stderr


@pytest.mark.parametrize(("name", "message"), [("box", "duplicate object name 'box'"), ("2x", "an object's name is a word")])
def test_object_names_are_words_and_unique(name: str, message: str) -> None:
    text = f"workspace: {{x: [0, 10], y: [0, 10]}}\nrobot: {{start: [1, 1], size: 1}}\nobjects:\n  - {{id: 1, name: box, position: [5, 5]}}\n  - {{id: 2, name: '{name}', position: [6, 6]}}\n"
    with pytest.raises(WorldError, match=message):
        parse_world(text)


def test_a_name_the_world_does_not_give_is_an_error() -> None:
    bare = World.model_validate({"workspace": {"x": [0, 10], "y": [0, 10]}, "robot": {"start": [1, 1], "size": 1}})
    with pytest.raises(SpecError, match="unknown object 'box'"):
        name_objects(Mission(parse_formula("F PickUp[box]"), text="F PickUp[box]"), bare)
