"""A straightforward Z3 model of a go-to mission, written apart from the encoder and its levers.

The benchmarks compare the MILP path with Z3; that is only fair if itmp's Z3 lowering does not
handicap Z3. This model is what one would write by hand for ``F GoTo(goal)`` at a given horizon:
real positions, native disjunctions for the side rule, the goal reached at some instant, the Manhattan
length as a sum of absolute values, and Z3's Optimize. No bound, no start, no lazy obstacles, no
primitives or headings (a go-to mission needs neither).
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from fractions import Fraction

from ..oracle.geometry import Pt
from ..world import World


@dataclass(frozen=True)
class ReferenceResult:
    status: str
    """``optimal``, ``no-plan`` (unsatisfiable at this horizon) or ``limit``."""
    objective: float | None
    build_ms: float
    solve_ms: float


def solve_goto(world: World, goal: Pt, horizon: int, time_limit: float | None) -> ReferenceResult:
    """Minimise the Manhattan length of ``horizon`` side-rule steps from the start that reach ``goal``."""
    import z3

    started = time.perf_counter()
    ws = world.workspace
    x = [z3.Real(f"x_{k}") for k in range(horizon + 1)]
    y = [z3.Real(f"y_{k}") for k in range(horizon + 1)]
    opt = z3.Optimize()
    if time_limit is not None:
        opt.set("timeout", max(1, int(time_limit * 1000)))
    opt.add(x[0] == world.robot.start[0], y[0] == world.robot.start[1])
    for k in range(1, horizon + 1):
        opt.add(x[k] >= ws.x.lo, x[k] <= ws.x.hi, y[k] >= ws.y.lo, y[k] <= ws.y.hi)
        for _, r in world.inflated_obstacles():
            opt.add(
                z3.Or(
                    z3.And(x[k - 1] <= r.x.lo, x[k] <= r.x.lo),
                    z3.And(x[k - 1] >= r.x.hi, x[k] >= r.x.hi),
                    z3.And(y[k - 1] <= r.y.lo, y[k] <= r.y.lo),
                    z3.And(y[k - 1] >= r.y.hi, y[k] >= r.y.hi),
                )
            )
    opt.add(z3.Or([z3.And(x[k] == goal[0], y[k] == goal[1]) for k in range(1, horizon + 1)]))
    length = z3.Sum([z3.Abs(v[k] - v[k - 1]) for v in (x, y) for k in range(1, horizon + 1)])
    handle = opt.minimize(length)
    built = time.perf_counter()
    answer = opt.check()
    solved = time.perf_counter()
    build_ms, solve_ms = (built - started) * 1000, (solved - built) * 1000
    if answer == z3.unsat:
        return ReferenceResult("no-plan", None, build_ms, solve_ms)
    if answer != z3.sat:
        return ReferenceResult("limit", None, build_ms, solve_ms)
    return ReferenceResult("optimal", float(Fraction(str(handle.value()))), build_ms, solve_ms)
