"""A plan's fallbacks read from its JSON form (check/chance.py, continuations): what the chance with the
fallbacks and the simulation follow."""

from __future__ import annotations

from itmp_cli.check.chance import continuations


def test_each_door_gets_its_fallback_path_or_none() -> None:
    plan = {
        "waypoints": [],
        "success": {
            "contingencies": [
                {"door": "A", "from_k": 1, "plan": [{"k": 1, "x": 0, "y": 2.5}, {"k": 2, "x": 3, "y": 2.5}], "probability": 0.5},
                {"door": "B", "from_k": 2, "plan": "none", "probability": 0.0},
            ]
        },
    }
    assert continuations(plan) == {"A": [(0.0, 2.5), (3.0, 2.5)], "B": None}


def test_a_plan_without_contingencies_has_no_fallbacks() -> None:
    assert continuations({"waypoints": []}) == {}
    assert continuations({"success": None}) == {}
    assert continuations({"success": {"probability": 1.0, "contingencies": None}}) == {}
