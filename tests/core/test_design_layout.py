"""docs/design.md's layout names every module of the installed folders, and only modules
that exist.

The layout is the code block under "## Layout": one line per module or package, its name
first (a package's with a trailing ``/``), indented two spaces per level below its
package, then what it is. A package's line stands for its ``__init__``; a folder without
Python in it (``codegen/templates/``) may be named too.
"""

from __future__ import annotations

import re

from conftest import REPO

DESIGN = REPO / "docs" / "design.md"
#: the installed folders (setup.py's STAGES and the core)
INSTALLED = ("aerobat", "symbolic", "design", "codegen", "verify")


def layout_block(text: str) -> list[str]:
    """The lines of the first code block after the "## Layout" heading."""
    section = text.split("\n## Layout\n", 1)[1]
    m = re.search(r"^```\n(.*?)^```$", section, flags=re.S | re.M)
    assert m, f"{DESIGN}: no code block under '## Layout'"
    return m.group(1).splitlines()


def named_paths(lines: list[str]) -> list[str]:
    """The paths the layout names below the installed folders, relative to the repository
    (``symbolic/aero/`` a package or folder, ``symbolic/aero/strips`` a module)."""
    found: list[str] = []
    stack: list[str] = []  # the packages enclosing the current line, outermost first
    for number, line in enumerate(lines, 1):
        if not line.strip():
            continue
        indent = len(line) - len(line.lstrip(" "))
        depth, name = indent // 2, line.split()[0]
        if depth == 0:
            stack = []
            if name.rstrip("/") not in INSTALLED:
                stack = [""]  # a folder that is not installed: its lines are not checked
                continue
        elif stack == [""]:
            continue
        assert indent % 2 == 0 and depth <= len(stack), (
            f"layout line {number}: {line!r} is not one level below a package"
        )
        stack = stack[:depth]
        assert re.fullmatch(r"[a-z_][a-z0-9_]*/?", name), f"layout line {number}: {name!r} is not a module's name"
        path = "".join(stack) + name
        found.append(path)
        if name.endswith("/"):
            stack.append(name)
    return found


def installed_paths() -> set[str]:
    """Every module of the installed folders as the layout names it."""
    paths = set()
    for folder in INSTALLED:
        for p in (REPO / folder).rglob("*.py"):
            if "__pycache__" in p.parts:
                continue
            rel = p.relative_to(REPO)
            paths.add(f"{rel.parent.as_posix()}/" if rel.name == "__init__.py" else rel.with_suffix("").as_posix())
    return paths


def test_the_parser_reads_nesting_and_skips_what_is_not_installed() -> None:
    lines = [
        "symbolic/   the model",
        "  aero/     wings",
        "    wagner  Wagner",
        "  model     the Model",
        "tools/  x",
        "   y",
    ]
    assert named_paths(lines) == ["symbolic/", "symbolic/aero/", "symbolic/aero/wagner", "symbolic/model"]


def test_every_installed_module_is_in_the_layout() -> None:
    named = set(named_paths(layout_block(DESIGN.read_text())))
    missing = sorted(installed_paths() - named)
    assert not missing, f"{DESIGN}, '## Layout': add a line for each of {missing}"


def test_every_module_the_layout_names_exists() -> None:
    named = named_paths(layout_block(DESIGN.read_text()))
    assert len(named) == len(set(named)), f"named twice: {sorted({n for n in named if named.count(n) > 1})}"
    installed = installed_paths()
    gone = [n for n in named if n not in installed and not (n.endswith("/") and (REPO / n).is_dir())]
    assert not gone, f"{DESIGN}, '## Layout' names what does not exist: {gone}"
