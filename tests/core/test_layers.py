"""The layering of the installed package, read off the source with ``ast``.

Layers, lowest first: core (``aerobat/`` without the command line), symbolic, design,
codegen, verify, and the command line (``aerobat/cli/``, ``aerobat/__main__.py``) on
top. A module imports only from its own layer and those below it; no installed module
imports ``tools`` or ``tests`` (they are not installed). Every import counts: at module
level, inside functions and inside ``if TYPE_CHECKING:`` blocks.

No two modules import each other, directly or around a loop: the graph of the imports
between the package's modules has no cycle (but those of :data:`KNOWN_CYCLES`).
"""

from __future__ import annotations

import ast
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path

import pytest

from conftest import REPO

#: source folder -> import name (setup.py's STAGES)
FOLDERS = {
    "aerobat": "aerobat",
    "symbolic": "aerobat.symbolic",
    "design": "aerobat.design",
    "codegen": "aerobat.codegen",
    "verify": "aerobat.verify",
}
LAYERS = ("core", "symbolic", "design", "codegen", "verify", "cli")
#: top-level names that are in the source tree but not in the installed package
NOT_INSTALLED = ("tools", "tests", "conftest", "tests_helpers", "benchmarks", "setup")
#: import cycles that are known and not broken yet, each the set of its modules: whoever
#: breaks one removes its entry (the cycle test fails on an entry that is no longer a cycle)
KNOWN_CYCLES: tuple[frozenset[str], ...] = ()


@dataclass(frozen=True)
class Import:
    importer: str  # module name
    imported: str  # module (or module.attribute) name as written, made absolute
    line: int


def layer_of(module: str) -> str | None:
    """The layer of an ``aerobat`` module name; None outside the package."""
    parts = module.split(".")
    if parts[0] != "aerobat":
        return None
    if len(parts) == 1:
        return "core"
    if parts[1] in ("cli", "__main__"):
        return "cli"
    if parts[1] in LAYERS:
        return parts[1]
    return "core"


def module_name(path: Path) -> str:
    """The import name of a source file of one of FOLDERS."""
    rel = path.relative_to(REPO)
    parts = [FOLDERS[rel.parts[0]], *rel.parts[1:-1]]
    if rel.stem != "__init__":
        parts.append(rel.stem)
    return ".".join(parts)


def imports_of(source: str, module: str, is_package: bool) -> list[Import]:
    """Every import in ``source`` (module ``module``), wherever it stands in the file."""
    found = []
    package = module if is_package else module.rpartition(".")[0]
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            found += [Import(module, a.name, node.lineno) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[: len(base) - node.level + 1]
                target = ".".join([*base, node.module] if node.module else base)
            else:
                target = node.module or ""
            # `from aerobat import symbolic` imports the sub-package: count the names too
            found += [Import(module, f"{target}.{a.name}", node.lineno) for a in node.names]
    return found


def installed_sources() -> list[Path]:
    files = sorted(p for folder in FOLDERS for p in (REPO / folder).rglob("*.py") if "__pycache__" not in p.parts)
    assert len(files) > 50, f"only {len(files)} modules found under {list(FOLDERS)}"
    return files


def all_imports() -> list[Import]:
    found = []
    for path in installed_sources():
        found += imports_of(path.read_text(), module_name(path), path.name == "__init__.py")
    return found


def import_graph(imports: Iterable[Import], modules: set[str]) -> dict[str, set[str]]:
    """Module -> the modules it imports, each import resolved to the longest module name
    it starts with (``from aerobat.design.law import onboard_law``: ``aerobat.design.law``);
    imports of modules outside ``modules`` and of itself are left out."""
    graph: dict[str, set[str]] = {m: set() for m in modules}
    for imp in imports:
        target = imp.imported
        while target and target not in modules:
            target = target.rpartition(".")[0]
        if target and target != imp.importer:
            graph[imp.importer].add(target)
    return graph


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The import cycles of ``graph``: per strongly connected component of more than one
    module, one loop through it, as ``[a, b, ..., a]`` (Tarjan's algorithm, then a
    breadth-first search from the component's first module back to itself)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    components: list[set[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        for w in sorted(graph[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = set()
            while (w := stack.pop()) != v:
                component.add(w)
            components.append(component | {v})

    for v in sorted(graph):
        if v not in index:
            visit(v)
    loops = []
    for component in components:
        if len(component) < 2:
            continue
        start = min(component)
        came_from: dict[str, str] = {}
        frontier = [start]
        while start not in came_from:
            reached = []
            for v in frontier:
                for w in sorted(graph[v] & component):
                    if w not in came_from:
                        came_from[w] = v
                        reached.append(w)
            frontier = reached
        back, v = [], came_from[start]
        while v != start:
            back.append(v)
            v = came_from[v]
        loops.append([start, *reversed(back), start])
    return sorted(loops)


def upward(imports: list[Import]) -> list[str]:
    """The imports that reach a higher layer than their importer's, as readable lines."""
    bad = []
    for imp in imports:
        mine, theirs = layer_of(imp.importer), layer_of(imp.imported)
        assert mine is not None, imp
        if theirs is not None and LAYERS.index(theirs) > LAYERS.index(mine):
            bad.append(f"{imp.importer}:{imp.line} ({mine}) imports {imp.imported} ({theirs})")
    return bad


def test_the_walker_sees_imports_in_functions_and_type_checking_blocks() -> None:
    src = (
        "from typing import TYPE_CHECKING\n"
        "if TYPE_CHECKING:\n    from aerobat.verify.simulate import Simulator\n"
        "def f():\n    import aerobat.cli\n    from .. import codegen\n    from ..design import law\n"
    )
    got = imports_of(src, "aerobat.symbolic.model", is_package=False)
    assert upward(got) == [
        "aerobat.symbolic.model:3 (symbolic) imports aerobat.verify.simulate.Simulator (verify)",
        "aerobat.symbolic.model:5 (symbolic) imports aerobat.cli (cli)",
        "aerobat.symbolic.model:6 (symbolic) imports aerobat.codegen (codegen)",
        "aerobat.symbolic.model:7 (symbolic) imports aerobat.design.law (design)",
    ]


@pytest.mark.parametrize(
    ("module", "layer"),
    [
        ("aerobat", "core"),
        ("aerobat.config", "core"),
        ("aerobat.cli", "cli"),
        ("aerobat.__main__", "cli"),
        ("aerobat.symbolic.aero.wagner", "symbolic"),
        ("aerobat.design.law.state", "design"),
        ("aerobat.codegen", "codegen"),
        ("aerobat.verify.sweep.runner", "verify"),
        ("numpy", None),
    ],
)
def test_layer_of(module: str, layer: str | None) -> None:
    assert layer_of(module) == layer


def test_every_source_file_maps_to_its_import_name() -> None:
    names = {module_name(p) for p in installed_sources()}
    assert {"aerobat.cli", "aerobat.symbolic.model", "aerobat.design.law", "aerobat.verify.sweep.runner"} <= names
    assert {layer_of(n) for n in names} == set(LAYERS)


def test_no_module_imports_a_higher_layer() -> None:
    """core imports no stage, symbolic only core, design only core and symbolic, codegen
    not verify, verify not the command line."""
    bad = upward(all_imports())
    assert not bad, "upward imports:\n" + "\n".join(bad)


def test_no_installed_module_imports_what_is_not_installed() -> None:
    bad = [
        f"{imp.importer}:{imp.line} imports {imp.imported}"
        for imp in all_imports()
        if imp.imported.split(".")[0] in NOT_INSTALLED
    ]
    assert not bad, "imports of modules outside the package:\n" + "\n".join(bad)


def test_the_cycle_finder_names_one_loop_per_cycle() -> None:
    graph = {"a": {"b"}, "b": {"c"}, "c": {"a", "d"}, "d": set(), "e": {"f"}, "f": {"e"}, "g": {"a"}}
    assert cycles(graph) == [["a", "b", "c", "a"], ["e", "f", "e"]]
    assert cycles({"a": {"b"}, "b": set()}) == []


def test_the_import_graph_resolves_names_to_modules() -> None:
    imports = [
        Import("aerobat.x", "aerobat.design.law.onboard_law", 1),
        Import("aerobat.x", "aerobat.design.law.state.block", 2),
        Import("aerobat.x", "numpy.linalg", 3),
        Import("aerobat.x", "aerobat.x.y", 4),
    ]
    modules = {"aerobat.x", "aerobat.design.law", "aerobat.design.law.state"}
    assert import_graph(imports, modules)["aerobat.x"] == {"aerobat.design.law", "aerobat.design.law.state"}


def test_no_import_cycles_between_modules() -> None:
    """No module imports one that imports it back, directly or through others (imports
    in functions and TYPE_CHECKING blocks count): but the cycles of KNOWN_CYCLES, each of
    which must still be one."""
    modules = {module_name(p) for p in installed_sources()}
    found = cycles(import_graph(all_imports(), modules))
    new = [" -> ".join(c) for c in found if frozenset(c) not in KNOWN_CYCLES]
    assert not new, "import cycles:\n" + "\n".join(new)
    gone = [sorted(k) for k in KNOWN_CYCLES if k not in {frozenset(c) for c in found}]
    assert not gone, f"no longer cycles, remove them from KNOWN_CYCLES: {gone}"
