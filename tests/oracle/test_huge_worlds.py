"""The Hanan grid of a huge sparse world (bench.scenarios.sprawl): memory in proportion to what is
used, and a search a timer signal stops at once (issue 14, item 4: the time limit on huge worlds).

The blocked-gap intervals are also checked against the geometry directly, on random worlds: a gap of
a grid line is blocked iff its midpoint lies in an obstacle's open interior.
"""

from __future__ import annotations

import signal
import subprocess
import sys
import time
import tracemalloc

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from itmp_cli.bench import scenarios
from itmp_cli.oracle.geometry import fewest_step_chain, manhattan_shortest_path
from itmp_cli.oracle.hanan import HananGrid, _Blocked
from itmp_cli.world import Interval, Rect, World

MB = 1 << 20


@pytest.fixture(scope="module")
def sprawl() -> tuple[Rect, list[Rect]]:
    world = World.model_validate(scenarios.sprawl(5000).world)
    return world.workspace, [r for _, r in world.inflated_obstacles()]


def _traced_peak(work) -> tuple[object, int]:
    tracemalloc.start()
    try:
        result = work()
        return result, tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()


def test_the_grid_of_a_huge_world_costs_its_obstacles_not_its_area(sprawl) -> None:
    workspace, obstacles = sprawl
    grid, peak = _traced_peak(lambda: HananGrid([scenarios.SPRAWL_START, scenarios.SPRAWL_GOAL], workspace, obstacles))
    assert len(grid.xs) > 6000 and len(grid.ys) > 6000  # about 4·10^7 nodes
    assert peak < 40 * MB  # a mark per node would be hundreds of MB


def test_a_short_leg_in_a_huge_world_uses_little_memory(sprawl) -> None:
    # Before, the distance field was two lists over every node of the grid: 600 MB for this leg.
    workspace, obstacles = sprawl
    start, goal = (500.0, 500.0), (2505.0, 1505.0)
    chain, peak = _traced_peak(lambda: fewest_step_chain(start, [[goal]], workspace, obstacles, [0], lambda *_: 0))
    assert chain is not None and peak < 60 * MB
    path = manhattan_shortest_path(start, goal, workspace, obstacles)
    assert path is not None and chain.cost == path.length


def test_a_timer_stops_the_geometry_of_a_huge_world_at_once(sprawl) -> None:
    workspace, obstacles = sprawl

    class Expired(BaseException):
        pass

    fired: list[float] = []

    def expire(signum, frame):
        fired.append(time.monotonic())
        raise Expired()

    previous = signal.signal(signal.SIGALRM, expire)
    signal.setitimer(signal.ITIMER_REAL, 1.5)
    try:
        with pytest.raises(Expired):
            fewest_step_chain(scenarios.SPRAWL_START, [[scenarios.SPRAWL_GOAL]], workspace, obstacles, [0], lambda *_: 0)
        stopped = time.monotonic()
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)
    assert fired and stopped >= fired[0]  # the handler's exception, raised inside the search, ended it


PEAK_AT_EXIT = """
import atexit, pathlib, sys
out = pathlib.Path(sys.argv.pop(1))
def peak():
    status = pathlib.Path("/proc/self/status")
    if status.exists():  # VmHWM: this image's own peak, not the forked parent's that rusage also counts
        line = next(l for l in status.read_text().splitlines() if l.startswith("VmHWM:"))
        out.write_text(line.split()[1])
atexit.register(peak)
from itmp_cli.cli import main
main()
"""
"""The CLI with its peak resident memory written at exit (Linux). The child's rusage would count the
pytest process it was forked from, hundreds of MB late in a full run."""


def test_the_time_limit_ends_a_plan_in_a_huge_world(tmp_path) -> None:
    spec, world = scenarios.write(scenarios.sprawl(5000), tmp_path)
    peak = tmp_path / "peak_kb"
    with open(tmp_path / "out", "w") as out, open(tmp_path / "err", "w") as err:
        # How soon it ends is a benchmark's question, not a test's (a loaded machine would fail it at random);
        # the timeout only keeps a run that ignored the limit from hanging the suite.
        child = subprocess.run(
            [sys.executable, "-c", PEAK_AT_EXIT, str(peak), "plan", spec, world, "--time-limit", "2"],
            stdout=out,
            stderr=err,
            timeout=300,
        )
    assert child.returncode == 3
    assert "the time limit ran out in the exact geometry" in (tmp_path / "err").read_text()
    if sys.platform == "linux":
        assert int(peak.read_text()) * 1024 < 400 * MB


# --------------------------------------------------------------------------- blocked gaps, against geometry

_spans = st.lists(st.tuples(st.integers(0, 30), st.integers(1, 8)), max_size=8)


@settings(max_examples=300, deadline=None)
@given(_spans, st.integers(0, 40))
def test_blocked_intervals_answer_like_the_set_of_blocked_gaps(spans: list[tuple[int, int]], node: int) -> None:
    blocked = _Blocked()
    for start, length in spans:
        blocked.add(range(3, 4), range(start, start + length))
    gaps = {g for start, length in spans for g in range(start, start + length)}
    assert blocked.is_open(3, node) == (node not in gaps)
    assert blocked.sides(3, node) == (node not in gaps, node - 1 not in gaps)
    assert blocked.sides(4, node) == (True, True)  # a line no obstacle crosses


_boxes = st.lists(
    st.tuples(st.integers(-2, 12), st.integers(1, 6), st.integers(-2, 12), st.integers(1, 6)).map(
        lambda t: Rect(x=Interval(lo=t[0], hi=t[0] + t[1]), y=Interval(lo=t[2], hi=t[2] + t[3]))
    ),
    max_size=8,
)


@settings(max_examples=200, deadline=None)
@given(_boxes)
def test_an_edge_or_a_cell_is_blocked_iff_its_middle_is_inside_an_obstacle(obstacles: list[Rect]) -> None:
    workspace = Rect(x=Interval(lo=0, hi=10), y=Interval(lo=0, hi=10))
    grid = HananGrid([(0.0, 0.0)], workspace, obstacles)
    xs, ys = grid.xs, grid.ys

    def inside(x: float, y: float) -> bool:
        return any(o.strictly_contains((x, y)) for o in obstacles)

    for j, y in enumerate(ys):
        for i in range(len(xs) - 1):
            assert grid.rows.is_open(j, i) == (not inside((xs[i] + xs[i + 1]) / 2, y))
    for i, x in enumerate(xs):
        for j in range(len(ys) - 1):
            assert grid.columns.is_open(i, j) == (not inside(x, (ys[j] + ys[j + 1]) / 2))
    for i in range(len(xs) - 1):
        for j in range(len(ys) - 1):
            assert grid.strips.is_open(i, j) == (not inside((xs[i] + xs[i + 1]) / 2, (ys[j] + ys[j + 1]) / 2))
