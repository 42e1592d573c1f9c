"""Shared fixtures: paths of the example files and a runner for the real command line."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SEED_SPEC = ROOT / "specs" / "seed" / "mission.ltl"
SEED_WORLD = ROOT / "specs" / "seed" / "world.yaml"


def run_itmp(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess[str]:
    """Run ``itmp`` in a subprocess, as a shell script would, capturing stdout and stderr apart."""
    return subprocess.run(
        [sys.executable, "-c", "from itmp_cli.cli import main; main()", *map(str, args)],
        capture_output=True,
        text=True,
        cwd=cwd,
        timeout=600,
    )


@pytest.fixture(scope="session")
def seed_world():
    from itmp_cli.world import load_world

    return load_world(SEED_WORLD)
