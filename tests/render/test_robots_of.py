"""The plan's JSON form read back robot by robot: one accessor for every renderer."""

from __future__ import annotations

from itmp_cli.plan import Plan, Primitive, Waypoint, robots_of


def _waypoints(x: float) -> list[Waypoint]:
    start = Waypoint(0, Primitive.START, x, 0.0, 0.0, None, {})
    return [start, Waypoint(1, Primitive.GOTO, x, 5.0, 90.0, None, {})]


def _plan(robots: dict[str, list[Waypoint]] | None, waypoints: list[Waypoint]) -> Plan:
    return Plan(waypoints, "optimal", "manhattan", 5.0, "highs", robots=robots)


def test_one_robot_is_one_pair_without_an_id() -> None:
    waypoints = _waypoints(0.0)
    data = _plan(None, waypoints).to_json()
    assert robots_of(data) == [(None, [w.to_json() for w in waypoints])]


def test_two_robots_are_a_pair_each_by_id_in_the_worlds_order() -> None:
    r2, r1 = _waypoints(2.0), _waypoints(1.0)
    data = _plan({"r2": r2, "r1": r1}, r2).to_json()
    assert robots_of(data) == [("r2", [w.to_json() for w in r2]), ("r1", [w.to_json() for w in r1])]
