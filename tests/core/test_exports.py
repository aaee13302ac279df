"""Each stage package names its entry points and artefacts in ``__all__`` (docs/api), each
imported from the module that defines it on first use (:mod:`aerobat.lazy`): importing a
stage package is cheap and takes part in no import cycle."""

from __future__ import annotations

import importlib
import subprocess
import sys

import pytest

STAGES = ("aerobat.symbolic", "aerobat.design", "aerobat.codegen", "aerobat.verify")


@pytest.mark.parametrize("stage", STAGES)
def test_every_exported_name_is_defined(stage: str) -> None:
    pkg = importlib.import_module(stage)
    assert pkg.__all__ == sorted(pkg.__all__)
    for name in pkg.__all__:
        obj = getattr(pkg, name)
        assert obj.__module__.startswith(stage), f"{stage}.{name} is defined in {obj.__module__}"
        assert name in dir(pkg)
    with pytest.raises(AttributeError, match="has no attribute 'not_there'"):
        _ = pkg.not_there


def test_the_entry_points_are_there() -> None:
    from aerobat.codegen import build_component, run_codegen
    from aerobat.design import Bounds, Design, DesignSpec, run_bounds, run_design
    from aerobat.verify import Simulator, run_sweep

    assert {f.__name__ for f in (run_bounds, run_design, run_codegen, build_component, run_sweep)} == {
        "run_bounds",
        "run_design",
        "run_codegen",
        "build_component",
        "run_sweep",
    }
    assert {c.__name__ for c in (Bounds, Design, DesignSpec, Simulator)} == {
        "Bounds",
        "Design",
        "DesignSpec",
        "Simulator",
    }


def test_a_stage_package_imports_no_module_of_its_own_until_asked() -> None:
    """``import aerobat.design.law.state`` (what a sweep worker's imports start with) does
    not pull in the design stage; ``from aerobat.verify import *`` in a fresh
    interpreter imports every stage's entry points without an import cycle."""
    code = (
        "import sys\n"
        "import aerobat.design, aerobat.codegen, aerobat.verify\n"
        "import aerobat.design.law.state\n"
        "heavy = [m for m in ('aerobat.design.pipeline', 'aerobat.codegen.esp_idf', 'aerobat.verify.simulate')"
        " if m in sys.modules]\n"
        "assert not heavy, heavy\n"
        "from aerobat.verify import *\n"
        "from aerobat.codegen import *\n"
        "from aerobat.design import *\n"
        "print('ok')\n"
    )
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert r.returncode == 0 and r.stdout.strip() == "ok", r.stderr
