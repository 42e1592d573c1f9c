"""The isolation rule of a bench: every run in a fresh interpreter (``python -m itmp_cli.bench --one
...``, measure.py) of a session of its own, so a solver that hangs or crashes costs one row, not the
bench. The parent enforces a wall-clock timeout a little above the planner's own time limit, and
kills the child with everything it started; the child ends itself when its parent is gone.
"""

from __future__ import annotations

import contextlib
import json
import os
import signal
import subprocess
import sys
import threading
import time
from typing import Any

TIMEOUT_FACTOR = 1.25
TIMEOUT_SLACK_S = 20.0
"""The parent's wall-clock timeout is ``limit · factor + slack``: room for start-up, model building and the check."""
KILL_GRACE_S = 2.0
"""From SIGTERM to SIGKILL, when a run is ended from outside."""


def timeout_for(time_limit: float) -> float:
    """The wall-clock seconds after which the parent kills a run of this time limit."""
    return time_limit * TIMEOUT_FACTOR + TIMEOUT_SLACK_S


def run_isolated(
    family: str, size: int, solver: str, formulation: str, time_limit: float, always_solve: bool = False
) -> dict[str, Any]:
    """One run in a fresh interpreter, killed with everything it started if it overruns its wall-clock
    timeout, or when this process ends before it (``watch_parent``)."""
    command = [sys.executable, "-m", "itmp_cli.bench", "--one", family, str(size), solver, formulation, repr(time_limit)]
    command += ["--always-solve"] if always_solve else []
    watched, held = os.pipe()
    try:
        return _run_child([*command, "--watch", str(watched)], watched, timeout_for(time_limit))
    finally:
        os.close(held)


def _run_child(command: list[str], watched: int, timeout: float) -> dict[str, Any]:
    started = time.perf_counter()
    # A session of its own: CBC runs as a grandchild, and a timeout must not leave it running beside the next run.
    try:
        child = subprocess.Popen(
            command,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            stdin=subprocess.DEVNULL,
            text=True,
            start_new_session=True,
            pass_fds=(watched,),
        )
    finally:
        os.close(watched)
    with child:
        try:
            stdout, stderr = child.communicate(timeout=timeout)
        except subprocess.TimeoutExpired:
            _kill_group(child)
            return {
                "status": "timeout",
                "total_ms": round((time.perf_counter() - started) * 1000, 1),
                "message": f"killed after {timeout:g} s of wall clock",
            }
        except BaseException:  # Ctrl-C reaches only our process group: take the run down with us
            _kill_group(child)
            raise
    lines = stdout.strip().splitlines()
    try:
        row = json.loads(lines[-1])
        if not isinstance(row, dict):
            raise ValueError("not an object")
        return row
    except (IndexError, ValueError):
        tail = (stderr.strip().splitlines() or ["no output"])[-1]
        return {"status": "crash", "message": f"exit {child.returncode}: {tail}"}


def _kill_group(child: subprocess.Popen[str]) -> None:
    """SIGTERM first, so a CBC run removes its temporary files (backends/milp.py), then SIGKILL."""
    with contextlib.suppress(ProcessLookupError):
        os.killpg(child.pid, signal.SIGTERM)
        with contextlib.suppress(subprocess.TimeoutExpired):
            child.wait(KILL_GRACE_S)
        os.killpg(child.pid, signal.SIGKILL)
    child.communicate()


def watch_parent(fd: int) -> None:
    """In the child: end this run, and its solver, once the parent has closed its end of ``fd``."""
    threading.Thread(target=_end_with_parent, args=(fd,), daemon=True).start()


def _end_with_parent(fd: int) -> None:
    """Block until the write end the parent holds is closed, then end this run's process group.

    The parent closes it when the run is over, or dies: a Dask worker shut down (Ctrl-C, a lost
    worker) cannot end its child, since signals reach only its main thread, and a run of its own
    session would go on beside the next ones. A thread blocked in ``read`` costs the timing nothing.
    """
    with contextlib.suppress(OSError):
        while os.read(fd, 1):
            pass
    os.killpg(0, signal.SIGTERM)  # as _kill_group does: a CBC run cleans up, the rest ends at once
    time.sleep(KILL_GRACE_S)
    os.killpg(0, signal.SIGKILL)
