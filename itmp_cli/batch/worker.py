"""One mission planned in a worker: the ``Task`` (a job of the runner, jobs/runner.py) carries its
files' texts, which are parsed and planned through the library, and the plan (or the error) goes
back as an ``Outcome`` the parent writes. Nothing here touches the results folder, so a worker on
another machine needs only the package."""

from __future__ import annotations

import sys
import time
from dataclasses import asdict, dataclass, field
from typing import Any

from ..errors import ItmpError
from ..jobs.job import input_key, worker_id
from ..planning.request import Request

STATUS_OF_EXIT = {1: "no-plan", 2: "invalid-input", 3: "solver-failure", 4: "check-failed"}
"""The summary's status for a mission without a plan, by the exit code ``itmp plan`` would give."""


@dataclass(frozen=True)
class Task:
    """One mission, ready for any worker: names, the files' text, and the checked request."""

    name: str
    spec_path: str
    """The spec's path as messages show it (relative to where itmp runs when the manifest's is)."""
    spec_text: str
    world_path: str
    world_text: str
    request: Request

    noun = "mission"
    doing = "planning this mission"

    @property
    def key(self) -> str:
        """The resume key: a hash of what decides the plan, the two texts and the options (not the
        paths, so a manifest moved or run from elsewhere resumes)."""
        return input_key({"spec": self.spec_text, "world": self.world_text, "request": asdict(self.request)})

    def run(self) -> Outcome:
        return plan_task(self)

    def lost(self, why: str) -> Outcome:
        return failure(self, 3, why)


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
    optimality: str | None = None
    """The plan's: ``global``, ``horizon`` or None (not proven)."""
    bound: float | None = None
    gap: float | None = None
    """``(value − bound) / value`` (the Euclidean refinement's own gap for that objective); None without a bound."""
    stopped_by: str | None = None
    """What ended the search before it was done: ``time limit``; None if nothing did."""
    solver: str | None = None
    horizon: int | None = None
    build_ms: float | None = None
    solve_ms: float | None = None
    seconds: float = 0.0
    """Wall-clock seconds the worker spent on the mission, parsing included."""
    worker: str = ""
    """host:pid of the process that planned it."""
    warnings: tuple[str, ...] = field(default=())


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
        planned = plan_texts(task.spec_text, task.spec_path, task.world_text, task.world_path, task.request, started)
    except ItmpError as e:
        return failure(task, e.exit_code, str(e), time.monotonic() - started)
    except Exception as e:  # a bug of ours: one mission's record, not the whole batch
        return failure(task, 3, f"internal error: {type(e).__name__}: {e}", time.monotonic() - started)
    finally:
        sys.setrecursionlimit(limit)
    plan = planned.plan
    data = plan.to_json(timing=False)
    return Outcome(
        task.name,
        0,
        plan_text=dumps(data),
        status=plan.status,
        objective=data["objective"]["value"],
        **proof(data),
        stopped_by=planned.planner.stopped_by,
        solver=plan.solver,
        horizon=plan.horizon,
        build_ms=round(plan.build_ms, 1),
        solve_ms=round(plan.solve_ms, 1),
        seconds=time.monotonic() - started,
        worker=worker_id(),
        warnings=tuple(planned.warnings),
    )


def proof(plan_json: dict) -> dict[str, Any]:
    """What a plan says of its proof: ``optimality``, ``bound`` and ``gap`` (Outcome's fields)."""
    objective = plan_json["objective"]
    value, bound = objective["value"], objective.get("bound")
    gap = objective.get("gap")
    if gap is None and bound is not None:
        gap = round(max(value - bound, 0.0) / value, 6) if value > 0 else 0.0
    return {"optimality": plan_json.get("optimality"), "bound": bound, "gap": gap}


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
