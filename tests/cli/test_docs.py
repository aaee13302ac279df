"""The API reference (docs/api/, Sphinx autodoc + napoleon, numpy style): it builds without
a warning, covers every public module, and the docstrings it is made of are there.

The stage entry points (:data:`ENTRY_POINTS`) document every parameter in a numpy-style
"Parameters" section and their result in "Returns"; a parameter that is a physical number
(annotated ``float`` or an array) names its unit in square brackets, e.g. ``[s]``.
"""

from __future__ import annotations

import importlib
import importlib.util
import inspect
import itertools
import pkgutil
import re
import subprocess
import sys
from pathlib import Path
from types import ModuleType
from typing import Any

import pytest

import aerobat
from conftest import REPO

API = REPO / "docs" / "api"
STAGES = ("aerobat.symbolic", "aerobat.design", "aerobat.codegen", "aerobat.verify")
#: modules of the package that the reference leaves out: ``python -m aerobat`` (importing it
#: runs the command line) and the folders of data files (presets, scenarios, sweeps, data)
NOT_DOCUMENTED = {"aerobat.__main__", "aerobat.presets", "aerobat.scenarios", "aerobat.sweeps", "aerobat.data"}
#: the functions a user calls to run each stage, by module and qualified name
ENTRY_POINTS = [
    ("aerobat.symbolic.model", "derive"),
    ("aerobat.symbolic.model", "save_model"),
    ("aerobat.symbolic.model", "load_model"),
    ("aerobat.design.pipeline", "run_bounds"),
    ("aerobat.design.pipeline", "run_design"),
    ("aerobat.codegen.esp_idf", "build_component"),
    ("aerobat.codegen.esp_idf", "write_component"),
    ("aerobat.codegen.pipeline", "run_codegen"),
    ("aerobat.verify.simulate", "Simulator.build"),
    ("aerobat.verify.simulate", "Simulator.run"),
    ("aerobat.verify.sweep", "run_sweep"),
    ("aerobat.verify.logs.identify", "identify"),
]
#: a unit in square brackets: [s], [N m], [rad/s], [-] (dimensionless), [SI]
UNIT = re.compile(r"\[(?:-|SI|[A-Za-z0-9/^ .*()-]+)\]")
PHYSICAL_ANNOTATION = re.compile(r"\b(float|np\.ndarray|ndarray)\b")


def public_modules() -> list[str]:
    """Every importable module of the package but those in NOT_DOCUMENTED and private ones."""
    stages = [importlib.import_module(s) for s in STAGES]
    found = ["aerobat", *STAGES]
    walks = [pkgutil.walk_packages(aerobat.__path__, "aerobat.")]
    walks += [pkgutil.walk_packages(s.__path__, s.__name__ + ".") for s in stages]
    for info in itertools.chain(*walks):
        if info.name in NOT_DOCUMENTED or any(p.startswith("_") for p in info.name.split(".")):
            continue
        found.append(info.name)
    return sorted(set(found))


def documented_modules() -> list[str]:
    """The modules named by an ``automodule`` directive in docs/api/*.rst."""
    found = []
    for page in sorted(API.glob("*.rst")):
        found += re.findall(r"^\.\. automodule:: (\S+)\s*$", page.read_text(), flags=re.M)
    return found


def has_docstring(obj: Any) -> bool:
    """A docstring written for ``obj``: not inherited, not the one dataclasses, named tuples
    or enums make up."""
    doc = obj.__dict__.get("__doc__") if inspect.isclass(obj) else obj.__doc__
    if not doc or not doc.strip():
        return False
    return not (inspect.isclass(obj) and (doc.startswith(f"{obj.__name__}(") or doc == "An enumeration."))


def public_definitions(module: ModuleType) -> list[tuple[str, Any]]:
    """The public functions and classes defined in ``module`` (not imported into it)."""
    return [
        (name, obj)
        for name, obj in vars(module).items()
        if not name.startswith("_")
        and (inspect.isfunction(obj) or inspect.isclass(obj))
        and getattr(obj, "__module__", None) == module.__name__
    ]


def sections(doc: str) -> dict[str, list[str]]:
    """The numpy-style sections of a cleaned docstring: title -> the lines below its rule."""
    lines = doc.splitlines()
    found: dict[str, list[str]] = {}
    current = None
    for i, line in enumerate(lines):
        if i + 1 < len(lines) and line.strip() and re.fullmatch(r"-{3,}", lines[i + 1].strip()):
            current = line.strip()
            found[current] = []
        elif current is not None and not re.fullmatch(r"-{3,}", line.strip()):
            found[current].append(line)
    return found


def parameter_entries(lines: list[str]) -> dict[str, str]:
    """``name -> "type: description"`` of a Parameters section (``name : type`` lines at
    the section's indentation, the description indented below)."""
    entries: dict[str, str] = {}
    name = None
    for line in lines:
        if line and not line[0].isspace():
            head, _, kind = line.partition(":")
            for n in head.split(","):  # "x, y : float" documents both
                entries[n.strip().lstrip("*")] = kind.strip() + ":"
            name = head
        elif name is not None and line.strip():
            for n in name.split(","):
                entries[n.strip().lstrip("*")] += " " + line.strip()
    return entries


def entry_point_problems(obj: Any) -> list[str]:
    """What the docstring of an entry point lacks (see the module docstring)."""
    doc = inspect.getdoc(obj) or ""
    sec = sections(doc)
    problems = [f"no {s!r} section" for s in ("Parameters", "Returns") if s not in sec]
    params = parameter_entries(sec.get("Parameters", []))
    signature = inspect.signature(obj)
    for name, p in signature.parameters.items():
        if name in ("self", "cls"):
            continue
        if name not in params:
            problems.append(f"parameter {name!r} not documented")
            continue
        annotation = p.annotation if isinstance(p.annotation, str) else getattr(p.annotation, "__name__", "")
        if PHYSICAL_ANNOTATION.search(str(annotation)) and not UNIT.search(params[name]):
            problems.append(f"parameter {name!r} ({annotation}) names no unit")
    problems += [f"{n!r} documented but not a parameter" for n in params if n not in signature.parameters]
    if "Returns" in sec and not "".join(sec["Returns"]).strip():
        problems.append("empty 'Returns' section")
    return problems


@pytest.mark.slow
def test_the_api_reference_builds_without_a_warning(tmp_path: Path) -> None:
    cmd = [sys.executable, "-m", "sphinx", "-W", "--keep-going", "-b", "html", "-d", tmp_path / "doctrees"]
    r = subprocess.run([*map(str, cmd), str(API), str(tmp_path / "html")], capture_output=True, text=True)
    assert r.returncode == 0, f"sphinx-build failed (rc {r.returncode}):\n{r.stderr[-6000:]}"
    index = (tmp_path / "html" / "index.html").read_text()
    assert "aerobat API reference" in index
    # every documented module has its page section (autodoc imported it)
    html = "".join(p.read_text() for p in (tmp_path / "html").glob("*.html"))
    missing = [m for m in documented_modules() if f'id="module-{m}"' not in html]
    assert not missing, f"modules without a rendered section: {missing}"


def test_every_public_module_is_documented_once() -> None:
    documented = documented_modules()
    assert sorted(set(documented)) == sorted(documented), "a module documented twice"
    assert set(documented) == set(public_modules())
    assert {"aerobat.design.law", "aerobat.design.law.thrust", "aerobat.verify.sweep.runner"} <= set(documented)


@pytest.mark.parametrize("module", documented_modules())
def test_public_functions_and_classes_have_docstrings(module: str) -> None:
    mod = importlib.import_module(module)
    assert has_docstring(mod), f"{module}: no module docstring"
    missing = [name for name, obj in public_definitions(mod) if not has_docstring(obj)]
    assert not missing, f"{module}: no docstring for {missing}"


@pytest.mark.parametrize(("module", "qualname"), ENTRY_POINTS, ids=[f"{m}.{q}" for m, q in ENTRY_POINTS])
def test_entry_points_document_parameters_and_returns(module: str, qualname: str) -> None:
    obj: Any = importlib.import_module(module)
    for part in qualname.split("."):
        obj = getattr(obj, part)
    assert entry_point_problems(obj) == []


def test_the_checks_find_what_is_missing() -> None:
    """The helpers above on docstrings that lack what they look for."""

    def step(dt: float, n: int, out: Path) -> float:
        """Advance.

        Parameters
        ----------
        dt : float
            The time step.
        n : int
            Steps.
        extra : int
            Not a parameter.
        """
        return dt * n

    assert entry_point_problems(step) == [
        "no 'Returns' section",
        "parameter 'dt' (float) names no unit",
        "parameter 'out' not documented",
        "'extra' documented but not a parameter",
    ]
    step.__doc__ = (step.__doc__ or "").replace("The time step.", "The time step [s].")
    assert "parameter 'dt' (float) names no unit" not in entry_point_problems(step)

    class Plain:
        x: int

    import dataclasses

    assert not has_docstring(dataclasses.make_dataclass("Made", ["x"]))
    assert not has_docstring(type("Sub", (ValueError,), {}))  # inherits ValueError's docstring
    assert not has_docstring(Plain)
    assert has_docstring(step)


def test_the_bars_of_absolute_values_are_escaped_for_restructuredtext() -> None:
    """docs/api/conf.py escapes |x| (plain-text absolute values and norms) in running text
    and leaves inline literals, roles, literal blocks, line blocks and lone bars alone."""
    spec = importlib.util.spec_from_file_location("api_conf", API / "conf.py")
    assert spec is not None and spec.loader is not None
    conf = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(conf)
    # (line, escaped line): only the bars of absolute values and norms in running text
    cases = [
        ("the peak |G| and ||x||, (|d_j| - l)^2", r"the peak \|G\| and \|\|x\|\|, (\|d_j\| - l)^2"),
        ("kept: ``|d|`` and :math:`|x|`, the type str | Path",) * 2,
        ("the LMI ::",) * 2,
        ("",) * 2,
        ("    [[|A|, 0]] <= 0",) * 2,
        ("",) * 2,
        ("| a line block",) * 2,
    ]
    assert conf.escape_bars([line for line, _ in cases]) == [escaped for _, escaped in cases]
