"""One mission planned in a worker: the task's texts parsed, planned through the library, and the
plan (or the error) returned as an ``Outcome`` the parent writes. Nothing here touches the results
folder, so a worker on another machine needs only the package."""

from __future__ import annotations

import os
import socket
import sys
import time
from dataclasses import dataclass, field

from ..errors import ItmpError
from .manifest import Task

STATUS_OF_EXIT = {1: "no-plan", 2: "invalid-input", 3: "solver-failure", 4: "check-failed"}
"""The summary's status for a mission without a plan, by the exit code ``itmp plan`` would give."""


@dataclass(frozen=True)
class Outcome:
    """What a worker sends back. ``plan_text`` is the plan as ``itmp plan --format json --no-timing``
    prints it; the times live here and go to the summary only, so plan files do not depend on them."""

    name: str
    exit_code: int
    """0 for a plan; else the exit code ``itmp plan`` gives for the error."""
    plan_text: str | None = None
    message: str | None = None
    status: str = ""
    objective: float | None = None
    solver: str | None = None
    horizon: int | None = None
    build_ms: float | None = None
    solve_ms: float | None = None
    seconds: float = 0.0
    """Wall-clock seconds the worker spent on the mission, parsing included."""
    worker: str = ""
    """host:pid of the process that planned it."""
    warnings: tuple[str, ...] = field(default=())


def worker_id() -> str:
    return f"{socket.gethostname()}:{os.getpid()}"


def warm_up() -> None:
    """Import the planner now, once per worker process, instead of in the first mission's time."""
    from ..planning import planner  # noqa: F401


def plan_task(task: Task) -> Outcome:
    """Plan one mission. Errors a user can cause become outcomes with their exit code; a bug of ours
    becomes exit 3 with its type, as ``itmp plan`` reports it; an interrupt goes through."""
    from ..plan import dumps
    from ..planning.run import plan_texts
    from ..spec.parser import RECURSION_ROOM

    started = time.monotonic()  # the time limit counts from here, as itmp plan's does from before loading
    limit = sys.getrecursionlimit()
    sys.setrecursionlimit(max(limit, RECURSION_ROOM))
    try:
        plan, warnings = plan_texts(task.spec_text, task.spec_path, task.world_text, task.world_path, task.request, started)
    except ItmpError as e:
        return failure(task, e.exit_code, str(e), time.monotonic() - started)
    except Exception as e:  # a bug of ours: one mission's record, not the whole batch
        return failure(task, 3, f"internal error: {type(e).__name__}: {e}", time.monotonic() - started)
    finally:
        sys.setrecursionlimit(limit)
    data = plan.to_json(timing=False)
    return Outcome(
        task.name,
        0,
        plan_text=dumps(data),
        status=plan.status,
        objective=data["objective"]["value"],
        solver=plan.solver,
        horizon=plan.horizon,
        build_ms=round(plan.build_ms, 1),
        solve_ms=round(plan.solve_ms, 1),
        seconds=time.monotonic() - started,
        worker=worker_id(),
        warnings=tuple(warnings),
    )


def failure(task: Task, exit_code: int, message: str, seconds: float = 0.0) -> Outcome:
    """A mission without a plan; also made by an engine whose worker died on it (``worker`` then
    names the process that recorded it)."""
    return Outcome(
        task.name,
        exit_code,
        message=message,
        status=STATUS_OF_EXIT.get(exit_code, "error"),
        seconds=seconds,
        worker=worker_id(),
    )
