"""Signals to a real long solve: the first SIGINT (Ctrl-C) or SIGTERM ends the search with the best checked
plan so far, as the time limit does; a second one aborts. Either way no solver process and no temporary
file is left behind. Every test waits for an event (a child process, a progress line), never for a time."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from conftest import SEED_SPEC, SEED_WORLD, run_itmp

WAIT_S = 300
"""How long a test waits for an event before it fails: generous, as the machine may be loaded."""


def _children(pid: int) -> list[int]:
    """The child processes of every thread of ``pid`` (a solve runs on a thread of its own)."""
    found = []
    for task in Path(f"/proc/{pid}/task").glob("*"):
        try:
            found += [int(c) for c in (task / "children").read_text().split()]
        except OSError:
            continue
    return found


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


def _scenario(tmp_path: Path, family: str, size: str) -> list[str]:
    written = run_itmp("bench", "--family", family, "--sizes", size, "--write-scenarios", str(tmp_path / "in"))
    assert written.returncode == 0, written.stderr
    return written.stdout.split()


def _start(args: list[str], env: dict[str, str] | None = None) -> subprocess.Popen[str]:
    return subprocess.Popen(
        [sys.executable, "-c", "from itmp_cli.cli import main; main()", "plan", *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
    )


def _wait_for_line(itmp: subprocess.Popen[str], needle: str) -> list[str]:
    """stderr's lines up to the first one holding ``needle`` (the process runs on meanwhile)."""
    assert itmp.stderr is not None
    lines = []
    for line in itmp.stderr:
        lines.append(line)
        if needle in line:
            return lines
    pytest.fail(f"itmp ended without saying {needle!r}: {''.join(lines)}")


@pytest.mark.skipif(not Path("/proc/self/task").exists(), reason="needs /proc to find the solver process")
@pytest.mark.parametrize(
    "signum, times, code",
    [(signal.SIGTERM, 1, 0), (signal.SIGINT, 2, 130), (signal.SIGTERM, 2, 143)],
)
def test_a_signal_during_a_cbc_solve_ends_the_solver_and_removes_its_files(tmp_path: Path, signum, times, code) -> None:
    # pickdrop-2 with a second PickUp[2] atom (object 2 may be picked up twice, so the chain bound skips its
    # pick-up): CBC keeps searching for minutes, so it is surely running when the signal comes.
    chain, world = _scenario(tmp_path, "pickdrop", "2")
    spec = tmp_path / "in" / "twice.ltl"
    spec.write_text(f"({Path(chain).read_text().splitlines()[-1]}) & G (PickUp[2] -> x >= 0)\n")
    temp = tmp_path / "temp"
    temp.mkdir()
    itmp = _start([spec, world, "--solver", "cbc", "--format", "json"], {**os.environ, "TMPDIR": str(temp), "TMP": str(temp)})
    try:
        deadline = time.monotonic() + WAIT_S
        while not _children(itmp.pid) and time.monotonic() < deadline:
            time.sleep(0.1)
        solvers = _children(itmp.pid)
        assert solvers, "CBC never started"
        while not any(temp.rglob("*.mps")) and time.monotonic() < deadline:
            time.sleep(0.1)
        assert any(temp.rglob("*")), "PuLP wrote no temporary file where expected"
        itmp.send_signal(signum)  # to itmp alone, as `kill PID` or a service manager does
        if times == 2:
            _wait_for_line(itmp, "ending the search")  # the first one is taken: the second aborts
            itmp.send_signal(signum)
        stdout, stderr = itmp.communicate(timeout=WAIT_S)
    finally:
        if itmp.poll() is None:
            itmp.kill()
    assert not [pid for pid in solvers if _alive(pid)]
    assert list(temp.iterdir()) == []
    if times == 2 and itmp.returncode == 0:  # the first signal had ended the search before the second came
        code = 0
    assert itmp.returncode == code, stderr
    if code == 0:  # stopped, not aborted: the best checked plan so far
        plan = json.loads(stdout)
        assert plan["status"] in ("feasible", "optimal") and plan["verified"]
    else:
        assert stdout == ""


@pytest.fixture(scope="module")
def fleet(tmp_path_factory) -> list[str]:
    """Three robots, four jobs: every solver searches horizon 25 for minutes (the geometry's plan is 33200,
    its bound 24780), so the signal surely comes while one runs."""
    return _scenario(tmp_path_factory.mktemp("fleet"), "fleet", "34")


def _stopped(fleet: list[str], how: list[str], signum: int | None) -> tuple[dict, str, int]:
    """Plan the fleet mission as JSON; once a solve runs (its first progress line), send ``signum``."""
    itmp = _start([*fleet, "--format", "json", "--progress", *how])
    try:
        said = _wait_for_line(itmp, "horizon 25: solving")
        if signum is not None:
            itmp.send_signal(signum)
        stdout, stderr = itmp.communicate(timeout=WAIT_S)
    finally:
        if itmp.poll() is None:
            itmp.kill()
    return json.loads(stdout), "".join(said) + stderr, itmp.returncode


@pytest.mark.parametrize(
    "solver, signum, named",
    [
        ("cpsat", signal.SIGINT, "SIGINT (Ctrl-C) stopped the search"),
        ("highs", signal.SIGTERM, "SIGTERM stopped the search"),
        ("z3", signal.SIGINT, "SIGINT (Ctrl-C) stopped the search"),
    ],
)
def test_a_signal_ends_the_search_with_the_best_checked_plan(fleet: list[str], solver: str, signum: int, named: str) -> None:
    plan, stderr, code = _stopped(fleet, ["--solver", solver], signum)
    assert code == 0, stderr
    assert plan["status"] == "feasible" and plan["optimality"] is None and plan["verified"]
    assert plan["objective"]["value"] <= 33200 and plan["objective"]["bound"] == 24780
    assert f"warning: {named} before this plan was proven optimal: it is the best checked plan found so far" in stderr
    assert "ending the search with the best plan so far" in stderr


def test_the_time_limit_ends_the_search_the_same_way(fleet: list[str]) -> None:
    plan, stderr, code = _stopped(fleet, ["--solver", "cpsat", "--time-limit", "30"], None)
    assert code == 0, stderr
    assert plan["status"] == "feasible" and plan["verified"] and plan["objective"]["bound"] == 24780
    assert "warning: the time limit stopped cpsat before it proved this plan optimal" in stderr


def test_a_second_ctrl_c_aborts_at_once(monkeypatch: pytest.MonkeyPatch) -> None:
    # in process, with the command line's own handlers: both signals come while CP-SAT runs, the second once
    # the first has been taken (the solve's watch is stopped)
    from itmp_cli.backends.cpsat import CpSatBackend

    solve = CpSatBackend.run

    def signalled_twice(self, lowered, time_limit, watch):
        os.kill(os.getpid(), signal.SIGINT)
        while not watch.stopped:
            time.sleep(0.01)
        os.kill(os.getpid(), signal.SIGINT)
        return solve(self, lowered, time_limit, watch)

    monkeypatch.setattr(CpSatBackend, "run", signalled_twice)
    done = run_itmp("plan", SEED_SPEC, SEED_WORLD, "--solver", "cpsat", "--always-solve", "--format", "json")
    assert (done.returncode, done.stdout, done.stderr) == (130, "", "interrupted\n")


def test_a_signal_in_the_exact_geometry_is_a_stop_with_no_plan(monkeypatch: pytest.MonkeyPatch) -> None:
    # in process, with the command line's own handlers: the signal comes while the geometry runs
    from itmp_cli.planning import planner

    geometry = planner.compute_prior

    def signalled(*args, **kwargs):
        os.kill(os.getpid(), signal.SIGINT)
        return geometry(*args, **kwargs)

    monkeypatch.setattr(planner, "compute_prior", signalled)
    done = run_itmp("plan", SEED_SPEC, SEED_WORLD)
    assert done.returncode == 3 and done.stdout == ""
    assert "error: SIGINT (Ctrl-C) stopped the run in the exact geometry, before any horizon was solved" in done.stderr
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler  # the handlers are the run's only
