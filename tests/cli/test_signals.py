"""A signal to itmp during a CBC solve leaves no solver process and no temporary file behind."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from conftest import run_itmp


def _children(pid: int) -> list[int]:
    try:
        text = Path(f"/proc/{pid}/task/{pid}/children").read_text()
    except OSError:
        return []
    return [int(c) for c in text.split()]


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


@pytest.mark.skipif(not Path("/proc/self/task").exists(), reason="needs /proc to find the solver process")
@pytest.mark.parametrize("signum, code", [(signal.SIGTERM, 143), (signal.SIGINT, 130)])
def test_a_signal_during_a_cbc_solve_ends_the_solver_and_removes_its_files(tmp_path: Path, signum, code) -> None:
    # pickdrop-2 with a second PickUp[2] atom (object 2 may be picked up twice, so the chain bound skips its
    # pick-up): CBC keeps searching for minutes, so it is surely running when the signal comes.
    written = run_itmp("bench", "--family", "pickdrop", "--sizes", "2", "--write-scenarios", str(tmp_path / "in"))
    chain, world = written.stdout.split()
    spec = tmp_path / "in" / "twice.ltl"
    spec.write_text(f"({Path(chain).read_text().splitlines()[-1]}) & G (PickUp[2] -> x >= 0)\n")
    temp = tmp_path / "temp"
    temp.mkdir()
    env = {**os.environ, "TMPDIR": str(temp), "TMP": str(temp)}
    itmp = subprocess.Popen(
        [sys.executable, "-c", "from itmp_cli.cli import main; main()", "plan", spec, world, "--solver", "cbc", "-q"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
    )
    try:
        deadline = time.monotonic() + 60
        while not _children(itmp.pid) and time.monotonic() < deadline:
            time.sleep(0.1)
        solvers = _children(itmp.pid)
        assert solvers, "CBC never started"
        time.sleep(0.5)  # let it write its files
        assert any(temp.rglob("*")), "PuLP wrote no temporary file where expected"
        itmp.send_signal(signum)  # to itmp alone, as `kill PID` or a service manager does
        _, stderr = itmp.communicate(timeout=30)
    finally:
        if itmp.poll() is None:
            itmp.kill()
    assert itmp.returncode == code, stderr
    assert not [pid for pid in solvers if _alive(pid)]
    assert list(temp.iterdir()) == []
