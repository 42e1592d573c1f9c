"""Start-up stays light: commands that need no solver do not load one (a test of modules, not of time)."""

from __future__ import annotations

import json
import subprocess
import sys

from conftest import SEED_SPEC, SEED_WORLD

HEAVY = (
    "pulp",
    "highspy",
    "z3",
    "ortools",
    "networkx",
    "matplotlib",
    "numpy",
    "scipy",
    "dask",
    "itmp_cli.planning",
    "itmp_cli.model",
)


def _loaded_after(*args: str) -> set[str]:
    """The modules loaded once ``itmp ARGS`` has run, in a fresh interpreter."""
    code = (
        "import sys, json\n"
        "from itmp_cli.cli import app\n"
        f"sys.argv = ['itmp', *{list(map(str, args))!r}]\n"
        "try:\n    app()\nexcept SystemExit:\n    pass\n"
        "print(json.dumps(sorted(sys.modules)), file=sys.stderr)\n"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    return set(json.loads(done.stderr.strip().splitlines()[-1]))


def _heavy(modules: set[str]) -> set[str]:
    return {h for h in HEAVY if any(m == h or m.startswith(h + ".") for m in modules)}


def test_version_and_check_load_no_solver_and_no_planner() -> None:
    assert _heavy(_loaded_after("--version")) == set()
    assert _heavy(_loaded_after("check", SEED_SPEC, SEED_WORLD)) == set()


def test_a_plan_the_geometry_settles_loads_no_solver_library() -> None:
    loaded = _loaded_after("plan", SEED_SPEC, SEED_WORLD)
    assert "itmp_cli.planning.planner" in loaded  # it did plan
    assert _heavy(loaded) & {"pulp", "highspy", "z3", "ortools", "numpy", "scipy", "dask"} == set()
