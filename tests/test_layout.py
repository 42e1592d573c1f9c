"""The folders are the pipeline's stages, and these rules keep them so (docs/architecture.md, "Layers").

Every import of the package is read from the source, function-level ones included, so a rule cannot be
dodged by importing late; imports under ``if TYPE_CHECKING:`` are for type hints only and run never, so
the circle test leaves them out (the stage rules still see them).
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "itmp_cli"
MAX_LINES = 450


def _module_name(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


FILES = {_module_name(p): p for p in sorted(PACKAGE.rglob("*.py"))}


def _type_only(tree: ast.Module) -> set[int]:
    """Ids of the import nodes under ``if TYPE_CHECKING:``."""
    found: set[int] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and isinstance(node.test, ast.Name) and node.test.id == "TYPE_CHECKING":
            found.update(id(n) for child in node.body for n in ast.walk(child))
    return found


def _imports(path: Path, runtime_only: bool) -> set[str]:
    """The package's modules that ``path`` imports: ``from . import ast`` names the submodule ``ast``,
    not the package that holds it."""
    here = _module_name(path)
    package = here if path.name == "__init__.py" else here.rsplit(".", 1)[0]
    tree = ast.parse(path.read_text(encoding="utf-8"))
    skipped = _type_only(tree) if runtime_only else set()
    found: set[str] = set()
    for node in ast.walk(tree):
        if id(node) in skipped:
            continue
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                name = ".".join(base + ([node.module] if node.module else []))
            else:
                name = node.module or ""
            submodules = {f"{name}.{alias.name}" for alias in node.names} & FILES.keys()
            found.update(submodules or {name})
            if len(submodules) < len(node.names):
                found.add(name)
    return {name for name in found if name in FILES and name != here}


MODULES = {name: _imports(path, runtime_only=False) for name, path in FILES.items()}
RUNTIME = {name: _imports(path, runtime_only=True) for name, path in FILES.items()}

GROUND = ("itmp_cli.errors", "itmp_cli.io_util", "itmp_cli.plan")
"""What every stage may use: the exceptions, text in and out, the plan and the names all stages share."""

LAYERS = {
    # a part of the package: what it may import besides itself and the ground
    "itmp_cli.errors": (),
    "itmp_cli.io_util": (),
    "itmp_cli.plan": (),
    "itmp_cli.jobs": (),
    "itmp_cli.spec": (),
    "itmp_cli.world": ("itmp_cli.spec",),
    "itmp_cli.binding": ("itmp_cli.spec", "itmp_cli.world"),
    "itmp_cli.maps": ("itmp_cli.world",),
    "itmp_cli.check": ("itmp_cli.spec", "itmp_cli.world"),
    "itmp_cli.oracle": ("itmp_cli.spec", "itmp_cli.world", "itmp_cli.check"),
    "itmp_cli.model": ("itmp_cli.spec", "itmp_cli.world"),
    "itmp_cli.backends": ("itmp_cli.model.core",),
    "itmp_cli.render": ("itmp_cli.spec", "itmp_cli.world"),
    "itmp_cli.planning": (
        "itmp_cli.spec",
        "itmp_cli.world",
        "itmp_cli.binding",
        "itmp_cli.check",
        "itmp_cli.oracle",
        "itmp_cli.model",
        "itmp_cli.backends",
    ),
    "itmp_cli.batch": ("itmp_cli.jobs", "itmp_cli.planning", "itmp_cli.spec", "itmp_cli.world"),
    "itmp_cli.bench": (
        "itmp_cli.jobs",
        "itmp_cli.planning",
        "itmp_cli.spec",
        "itmp_cli.world",
        "itmp_cli.oracle",
        "itmp_cli.backends",
        "itmp_cli.render",
    ),
    "itmp_cli.cli": ("itmp_cli",),  # the command line may use everything
}
WHY = {
    "itmp_cli.errors": "the ground imports nothing above it",
    "itmp_cli.io_util": "the ground imports nothing above it",
    "itmp_cli.plan": "the ground imports nothing above it",
    "itmp_cli.jobs": "the job runner knows jobs, not missions",
    "itmp_cli.spec": "the language stands alone",
    "itmp_cli.check": "the checker is the judge: it shares no code with the encoder or the geometry",
    "itmp_cli.oracle": "exact geometry needs no model, no solver and no search",
    "itmp_cli.model": "the model knows no solver, no search and no geometry oracle",
    "itmp_cli.backends": "a back end sees only model.core",
    "itmp_cli.render": "renderers read a plan's JSON form",
    "itmp_cli.maps": "a map becomes a world file, and knows nothing of planning",
}


def _under(module: str, prefix: str) -> bool:
    return module == prefix or module.startswith(prefix + ".")


def _part(module: str) -> str:
    """The layer a module belongs to: its folder, or the top-level module itself."""
    return next(p for p in sorted(LAYERS, key=len, reverse=True) if _under(module, p)) if module != "itmp_cli" else module


def test_every_module_belongs_to_a_layer() -> None:
    assert [m for m in FILES if m != "itmp_cli" and not any(_under(m, p) for p in LAYERS)] == []


@pytest.mark.parametrize("part", sorted(LAYERS))
def test_each_layer_imports_only_what_lies_below_it(part: str) -> None:
    allowed = (part, *GROUND, *LAYERS[part])
    broken = sorted(
        f"{module} imports {name}"
        for module, names in MODULES.items()
        if _part(module) == part
        for name in names
        if not any(_under(name, a) for a in allowed)
    )
    assert not broken, f"{WHY.get(part, 'the layers of docs/architecture.md')}: " + "; ".join(broken)


def test_nothing_imports_the_command_line() -> None:
    assert (
        sorted(m for m, names in MODULES.items() if not _under(m, "itmp_cli.cli") and "itmp_cli.cli" in map(_part, names)) == []
    )


def _circles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one node (Tarjan's algorithm, iterative)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[list[str]] = []
    for root in sorted(graph):
        if root in index:
            continue
        work = [(root, iter(sorted(graph[root])))]
        index[root] = low[root] = len(index)
        stack.append(root)
        on_stack.add(root)
        while work:
            node, edges = work[-1]
            nxt = next(edges, None)
            if nxt is not None:
                if nxt not in index:
                    index[nxt] = low[nxt] = len(index)
                    stack.append(nxt)
                    on_stack.add(nxt)
                    work.append((nxt, iter(sorted(graph[nxt]))))
                elif nxt in on_stack:
                    low[node] = min(low[node], index[nxt])
                continue
            work.pop()
            if work:
                low[work[-1][0]] = min(low[work[-1][0]], low[node])
            if low[node] == index[node]:
                component = []
                while True:
                    member = stack.pop()
                    on_stack.discard(member)
                    component.append(member)
                    if member == node:
                        break
                if len(component) > 1:
                    found.append(sorted(component))
    return found


def test_no_module_imports_itself_round_a_circle() -> None:
    assert _circles(RUNTIME) == []


def test_no_layer_imports_itself_round_a_circle() -> None:
    layers: dict[str, set[str]] = {part: set() for part in LAYERS}
    for module, names in MODULES.items():
        if module != "itmp_cli":
            layers[_part(module)].update(_part(n) for n in names if n != "itmp_cli" and _part(n) != _part(module))
    assert _circles(layers) == []


def test_the_circle_finder_finds_a_circle() -> None:
    assert _circles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]


@pytest.mark.parametrize("module", sorted(FILES))
def test_files_hold_one_job(module: str) -> None:
    lines = len(FILES[module].read_text(encoding="utf-8").splitlines())
    assert lines <= MAX_LINES, f"{module} has {lines} lines: split it by what its parts do"


def test_the_rules_see_the_imports_they_are_about() -> None:
    # A rule over an empty set proves nothing: the reader must find known imports.
    assert "itmp_cli.model.siderule" in MODULES["itmp_cli.model.obstacles"]
    assert "itmp_cli.check.verify" in MODULES["itmp_cli.planning.planner"]
    assert "itmp_cli.bench.runs" in MODULES["itmp_cli.cli.runs"]  # a function-level import
    assert "itmp_cli.spec.ast" in MODULES["itmp_cli.spec.format"]  # ``from . import ast``
    assert "itmp_cli.world.schema" in MODULES["itmp_cli.world.consistency"]  # a type hint's import
    assert "itmp_cli.world.schema" not in RUNTIME["itmp_cli.world.consistency"]
