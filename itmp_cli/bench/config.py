"""What a bench run is configured with: the presets, the instances (family, size), the solvers,
formulations and time limit, each name checked before any run starts."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

from ..errors import InputError

MAX_HORIZON = 60
"""Enough steps for the largest preset instances (pickdrop 5 needs about 30); the time limit stops the rest."""
REFERENCE = "z3-direct"
"""The pseudo-solver that runs ``reference_z3``: a hand-written Z3 model of a go-to instance at the horizon
the planner starts from, to check that itmp's own Z3 lowering does not handicap Z3."""
GOTO_MISSION = "F GoTo(goal)"
"""The only mission the reference models."""


@dataclass(frozen=True)
class Preset:
    sizes: dict[str, tuple[int, ...]]
    solvers: tuple[str, ...]
    time_limit: float


PRESETS: dict[str, Preset] = {
    "quick": Preset(
        {"seed": (1,), "passages": (1, 2, 4), "maze": (3, 4), "clutter": (10, 40), "pickdrop": (1, 2)},
        ("auto", "cpsat", "cbc", "highs", "z3", REFERENCE),
        20.0,
    ),
    "full": Preset(
        {
            "seed": (1,),
            "passages": tuple(range(1, 13)),
            "maze": (3, 4, 5, 6),
            "clutter": (10, 20, 40, 80, 160),
            "pickdrop": (1, 2, 3, 4, 5, 6, 8),
            "pickdrop-any": (2, 3, 4, 6, 8),
            "fleet": (21, 22, 23, 32, 33),
        },
        ("auto", "cpsat", "cbc", "highs", "z3", REFERENCE),
        120.0,
    ),
}


@dataclass
class Config:
    """What to run: instances as (family, size), and each of them with every solver and formulation."""

    instances: list[tuple[str, int]]
    solvers: list[str]
    formulations: list[str]
    time_limit: float
    baseline: str
    always_solve: bool = False
    """Call the solver in every run, also where the exact-geometry plan meets the bound."""


def configure(
    preset_name: str,
    families: Sequence[str] | None,
    sizes: Sequence[int] | None,
    solvers: Sequence[str] | None,
    formulations: Sequence[str] | None,
    time_limit: float | None,
    baseline: str | None,
    warn: Callable[[str], None],
    always_solve: bool = False,
) -> Config:
    """Merge explicit choices over a preset; names are checked here, before any run starts."""
    from ..backends import get_backend, solver_name
    from ..plan import FORMULATIONS
    from .scenarios import FAMILIES, generate

    preset = PRESETS[preset_name]
    chosen_families = list(families or preset.sizes)
    for family in chosen_families:
        if family not in FAMILIES:
            raise InputError(f"unknown scenario family '{family}'; choose one of: {', '.join(FAMILIES)}")
    instances = []
    for family in chosen_families:
        family_sizes = (1,) if family == "seed" else tuple(sizes or preset.sizes.get(family, ()))
        if not family_sizes:
            raise InputError(f"give --sizes for family '{family}': the {preset_name} preset has none")
        instances += [(family, size) for size in dict.fromkeys(family_sizes)]
    for family, size in instances:
        generate(family, size)  # a size the family cannot make fails now, before any run
    usable = []
    for name in dict.fromkeys(solvers or preset.solvers):
        try:
            usable.append(name if name == REFERENCE and get_backend("z3") else solver_name(name))  # z3-direct needs z3
        except InputError as e:
            if solvers:
                raise
            warn(f"skipping solver {name}: {e}")
    chosen_formulations = list(dict.fromkeys(formulations or ("tight",)))
    for formulation in chosen_formulations:
        if formulation not in FORMULATIONS:
            raise InputError(f"unknown formulation '{formulation}'; choose one of: {', '.join(FORMULATIONS)}")
    if baseline is None:  # CBC, the design's default solver, when it runs; else the first solver given
        baseline = "cbc" if "cbc" in usable or not usable else usable[0]
    baseline_name = REFERENCE if baseline == REFERENCE else solver_name(baseline)
    if baseline_name not in usable:
        raise InputError(f"the baseline solver '{baseline}' must be one of the solvers run: {', '.join(usable)}")
    limit = preset.time_limit if time_limit is None else time_limit
    return Config(instances, usable, chosen_formulations, limit, baseline_name, always_solve)


def write_scenarios(config: Config, directory: Path) -> list[Path]:
    """Spec and world files of every chosen instance, so that each can be rerun with ``itmp plan``."""
    from .scenarios import generate, write

    return [path for family, size in config.instances for path in write(generate(family, size), directory)]
