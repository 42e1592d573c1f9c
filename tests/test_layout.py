"""The folders are the pipeline's stages, and these rules keep them so (docs/architecture.md).

Every import of the package is read from the source, function-level ones included, so a rule
cannot be dodged by importing late.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "itmp_cli"


def _module_name(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _imports(path: Path) -> set[str]:
    """Absolute names of the package's modules that ``path`` imports."""
    here = _module_name(path)
    package = here if path.name == "__init__.py" else here.rsplit(".", 1)[0]
    found: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                name = ".".join(base + ([node.module] if node.module else []))
            else:
                name = node.module or ""
            found.add(name)
            found.update(f"{name}.{alias.name}" for alias in node.names)  # ``from . import report``
    return {name for name in found if name == "itmp_cli" or name.startswith("itmp_cli.")}


MODULES = {_module_name(p): _imports(p) for p in sorted(PACKAGE.rglob("*.py"))}

RULES = [
    # (modules the rule is about, prefixes they must not import, why)
    (
        "itmp_cli.check",
        ("itmp_cli.model", "itmp_cli.planning", "itmp_cli.backends"),
        "the checker shares no code with the encoder",
    ),
    ("itmp_cli.check.verify", ("itmp_cli.oracle",), "the encoder's side rule lives in oracle/; the checker has its own test"),
    ("itmp_cli.oracle", ("itmp_cli.backends", "itmp_cli.model", "itmp_cli.planning"), "exact geometry needs no solver"),
    ("itmp_cli.model", ("itmp_cli.planning", "itmp_cli.backends", "itmp_cli.check"), "the model knows no solver and no search"),
    (
        "itmp_cli.backends",
        ("itmp_cli.planning", "itmp_cli.check", "itmp_cli.oracle", "itmp_cli.model.encoder"),
        "a back end sees only model.core",
    ),
    (
        "itmp_cli.spec",
        ("itmp_cli.model", "itmp_cli.planning", "itmp_cli.backends", "itmp_cli.oracle", "itmp_cli.check"),
        "the language stands alone",
    ),
    ("itmp_cli.render", ("itmp_cli.model", "itmp_cli.planning", "itmp_cli.backends"), "renderers read a plan's JSON form"),
    (
        "itmp_cli.maps",
        ("itmp_cli.model", "itmp_cli.planning", "itmp_cli.backends", "itmp_cli.oracle", "itmp_cli.check"),
        "a map becomes a world file, and knows nothing of planning",
    ),
    ("itmp_cli", ("itmp_cli.cli",), "nothing imports the command line"),
    (
        "itmp_cli.batch",
        ("itmp_cli.model", "itmp_cli.backends", "itmp_cli.check", "itmp_cli.oracle", "itmp_cli.render", "itmp_cli.bench"),
        "a batch plans through planning/ (run.py) like any caller of the library",
    ),
]


def _under(module: str, prefix: str) -> bool:
    return module == prefix or module.startswith(prefix + ".")


@pytest.mark.parametrize(("scope", "forbidden", "why"), RULES, ids=[r[0] for r in RULES])
def test_import_rule(scope: str, forbidden: tuple[str, ...], why: str) -> None:
    broken = sorted(
        f"{module} imports {name}"
        for module, names in MODULES.items()
        if _under(module, scope) and not _under(module, "itmp_cli.cli")
        for name in names
        if any(_under(name, f) for f in forbidden)
    )
    assert not broken, f"{why}: " + "; ".join(broken)


def test_only_the_command_line_and_the_bench_import_batch() -> None:
    users = sorted(
        m for m, names in MODULES.items() if not _under(m, "itmp_cli.batch") and any(_under(n, "itmp_cli.batch") for n in names)
    )
    assert users == ["itmp_cli.cli.runs"]  # the bench runs its jobs on jobs/, not on the batch


def test_the_rules_see_the_imports_they_are_about() -> None:
    # A rule over an empty set proves nothing: the reader must find known imports.
    assert "itmp_cli.model.siderule" in MODULES["itmp_cli.model.obstacles"]
    assert "itmp_cli.check.verify" in MODULES["itmp_cli.planning.planner"]
    assert "itmp_cli.bench.runs" in MODULES["itmp_cli.cli.runs"]  # a function-level import
