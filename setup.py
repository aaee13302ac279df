"""Packaging beyond pyproject.toml: the stage folders at the repository root are installed
as sub-packages of the one import name ``aerobat`` (``symbolic/`` as ``aerobat.symbolic``,
...), and every package below them is found, none listed by hand, so a new sub-package
cannot be left out of the wheel (tests/cli/test_wheel.py builds and runs it)."""

from setuptools import find_namespace_packages, setup

#: import name -> folder, in the order of the pipeline (each imports only those before it)
STAGES = {
    "aerobat": "aerobat",
    "aerobat.symbolic": "symbolic",
    "aerobat.design": "design",
    "aerobat.codegen": "codegen",
    "aerobat.verify": "verify",
}


def packages() -> list[str]:
    """Every stage and every folder below it (namespace packages too: the C templates)."""
    found = []
    for name, folder in STAGES.items():
        found.append(name)
        found += [f"{name}.{p}" for p in find_namespace_packages(folder, exclude=["__pycache__", "*.__pycache__"])]
    return found


setup(
    packages=packages(),
    package_dir=STAGES,
    # the presets, scenarios, sweep specs, gait data, the example logs with their design
    # and the C templates (*.in, and the header copied as it is: arm_icount.h)
    package_data={"": ["*.toml", "*.csv", "*.json", "*.md", "*.in", "*.h"]},
)
