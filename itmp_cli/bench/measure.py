"""One bench run measured, in its child process: ``python -m itmp_cli.bench --one FAMILY SIZE SOLVER
FORMULATION TIME_LIMIT [--always-solve]`` plans the instance as ``itmp plan`` would (or solves the
hand-written Z3 model) and prints one JSON line, the report's row; isolate.py starts it.
"""

from __future__ import annotations

import argparse
import contextlib
import gc
import json
import sys
import time
from collections.abc import Sequence
from typing import Any

from ..errors import InputError, NoPlanError, SolverError, VerificationError
from .config import GOTO_MISSION, MAX_HORIZON, REFERENCE
from .isolate import watch_parent


def run_reference(family: str, size: int, time_limit: float) -> dict[str, Any]:
    """The straightforward Z3 model of a go-to instance, at the horizon of the first plan (which the
    planner's search starts from); only its model building and solving are timed."""
    from ..oracle.firstplan import geometric_plan
    from ..spec import ast, parse_formula
    from ..world import World
    from .reference_z3 import solve_goto
    from .scenarios import generate

    scenario = generate(family, size)
    if scenario.mission.strip() != GOTO_MISSION:
        return {"status": "error", "message": f"{REFERENCE} models only '{GOTO_MISSION}' missions"}
    world = World.model_validate(scenario.world)
    found = geometric_plan(ast.Mission(parse_formula(scenario.mission)), world)
    if found is None:
        return {"status": "error", "message": "no first plan to take the horizon from"}
    horizon = len(found[0]) - 1
    result = solve_goto(world, world.locations["goal"], horizon, time_limit)
    return {
        "status": result.status,
        "message": "",
        "objective": result.objective,
        "horizon": horizon,
        "build_ms": round(result.build_ms, 1),
        "solve_ms": round(result.solve_ms, 1),
        "total_ms": round(result.build_ms + result.solve_ms, 1),
        "import_ms": 0.0,
    }


def run_one(
    family: str, size: int, solver: str, formulation: str, time_limit: float, always_solve: bool = False
) -> dict[str, Any]:
    """Plan one instance as ``itmp plan`` would and measure it; errors become statuses."""
    if solver == REFERENCE:
        return run_reference(family, size, time_limit)
    from ..backends import AUTO, AUTO_CHOICES, Status, get_backend
    from ..planning.planner import Planner, Request
    from ..spec import ast, parse_formula
    from ..world import World
    from .scenarios import generate

    scenario = generate(family, size)
    mission = ast.Mission(parse_formula(scenario.mission, f"{scenario.name}.ltl"), f"{scenario.name}.ltl")
    world = World.model_validate(scenario.world)
    request = Request(
        objective="manhattan",
        max_horizon=MAX_HORIZON,
        solver=solver,
        time_limit=time_limit,
        formulation=formulation,
        always_solve=always_solve,
    )
    row: dict[str, Any] = {"status": None, "message": ""}
    planner: Planner | None = None
    loading = time.perf_counter()
    with contextlib.suppress(InputError):  # an unknown solver is reported by the run below
        # Load the solver's library (for auto, each it may choose): paid once per process, not per plan.
        for name in AUTO_CHOICES if solver == AUTO else (solver,):
            get_backend(name)
    gc.freeze()  # what the imports left is permanent: the collector need not scan it during the run
    started = time.perf_counter()
    row["import_ms"] = round((started - loading) * 1000, 1)
    try:
        planner = Planner(mission, world, request)
        plan = planner.plan()
        row.update(
            status=plan.status,
            objective=plan.objective_value,
            bound=plan.bound,
            optimality=plan.optimality,
            matches_bound=None if plan.bound is None else plan.optimality == "global",
            horizon=plan.horizon,
            solver_used=plan.solver_used,
            solver_ran=plan.solver if plan.solver_used else "none",
        )
    except NoPlanError as e:
        row.update(status="no-plan", message=str(e).splitlines()[0])
    except SolverError as e:
        hit_limit = planner is not None and planner.last is not None and planner.last.result.status is Status.UNKNOWN
        row.update(status="limit" if hit_limit else "solver-error", message=str(e))
    except VerificationError as e:
        row.update(status="invalid-plan", message=str(e).splitlines()[0])
    except InputError as e:
        row.update(status="error", message=str(e))
    row["total_ms"] = round((time.perf_counter() - started) * 1000, 1)
    if planner is not None:
        row.update(build_ms=round(planner.build_ms, 1), solve_ms=round(planner.solve_ms, 1))
        if planner.last is not None:
            size_of_model = planner.last.encoding.model.size()
            row.update(binaries=size_of_model["binaries"], constraints=size_of_model["constraints"])
    return row


def child_main(argv: Sequence[str]) -> int:
    parser = argparse.ArgumentParser(prog="python -m itmp_cli.bench", description="Run one benchmark instance.")
    parser.add_argument("--one", nargs=5, required=True, metavar=("FAMILY", "SIZE", "SOLVER", "FORMULATION", "TIME_LIMIT"))
    parser.add_argument("--always-solve", action="store_true")
    parser.add_argument("--watch", type=int, metavar="FD", help="End this run (and its solver) when FD reaches its end.")
    arguments = parser.parse_args(argv)
    if arguments.watch is not None:
        watch_parent(arguments.watch)
    family, size, solver, formulation, limit = arguments.one
    row = run_one(family, int(size), solver, formulation, float(limit), arguments.always_solve)
    sys.stdout.write(json.dumps(row) + "\n")
    return 0
