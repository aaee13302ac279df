"""Shared fixtures: the derived models are built once per test session."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from aerobat.config import Config, load_config
from aerobat.design.artefacts import Bounds, Design
from aerobat.symbolic import coordinates as co
from aerobat.symbolic.model import Model, derive

#: the repository root (the tests read its docs/ and notebooks/)
REPO = Path(__file__).resolve().parents[1]
#: session fixtures that make a test heavy -> the marks, one of which such a test carries
#: (asking for the fixture directly or through another): ``make test-fast`` leaves it out
HEAVY_FIXTURES = {
    "paper_design": ("solver",),  # the observer's SDPs
    "paper_component": ("solver",),  # generated from paper_design
    "paper_bounds": ("slow", "solver"),  # the bounds stage with the hang's Floquet analysis
}


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """Refuse a test that asks for a heavy fixture without one of its marks: the quick
    lane would run it unawares."""
    unmarked = [
        f"{item.nodeid} ({fixture}: mark it {' or '.join(marks)})"
        for item in items
        for fixture, marks in HEAVY_FIXTURES.items()
        if fixture in getattr(item, "fixturenames", ()) and not any(item.get_closest_marker(m) for m in marks)
    ]
    if unmarked:
        raise pytest.UsageError("tests that ask for a heavy fixture without its mark:\n" + "\n".join(unmarked))


@pytest.fixture(scope="session")
def paper_config() -> Config:
    return load_config("paper")


@pytest.fixture(scope="session")
def paper_model(paper_config: Config) -> Model:
    return derive(paper_config)


@pytest.fixture(scope="session")
def lumped_model() -> Model:
    return derive(load_config("paper-lumped"))


def rigid(cfg: Config) -> Config:
    """``cfg`` without the strips' added mass: the rigid tree alone, which the second
    derivations (Pinocchio, Newton–Euler) model. The added mass has its own checks
    (tests/symbolic/test_added_mass.py, against the Lagrangian's definition)."""
    return cfg.with_aero(added_mass=False)


@pytest.fixture(scope="session")
def rigid_paper_model(paper_config: Config) -> Model:
    return derive(rigid(paper_config))


@pytest.fixture(scope="session")
def rigid_lumped_model() -> Model:
    return derive(rigid(load_config("paper-lumped")))


@pytest.fixture(params=["paper", "paper-lumped"], scope="session")
def any_model(request: pytest.FixtureRequest, paper_model: Model, lumped_model: Model) -> Model:
    return paper_model if request.param == "paper" else lumped_model


def undamped(cfg: Config) -> Config:
    """``cfg`` with every band's damping (axial and lateral) set to zero (the energy-conserving system)."""
    import dataclasses

    return dataclasses.replace(
        cfg, bands=tuple(dataclasses.replace(b, damping=0.0, lateral_damping=0.0) for b in cfg.bands)
    )


@pytest.fixture(params=["paper", "paper-lumped"], scope="session")
def undamped_model(request: pytest.FixtureRequest) -> Model:
    """The presets without band damping (for the energy tests)."""
    return derive(undamped(load_config(request.param)))


def random_state(rng: np.random.Generator, scale: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """A random (q, dq) away from the Euler singularities (|pitch| <= 1.2 rad)."""
    q = rng.uniform(-1.0, 1.0, co.NQ) * scale
    q[co.indices("guard_pitch", "body_pitch")] = rng.uniform(-1.2, 1.2, 2)
    q[co.indices("body_x", "body_y", "body_z")] *= 0.05  # Aerobat within a few cm of its mount point
    dq = rng.normal(0.0, 1.0, co.NQ) * scale
    return q, dq


@pytest.fixture(scope="session")
def paper_bounds(paper_model: Model) -> Bounds:
    """The bounds of the default preset with the default spec (what bounds.json holds but
    the hang's stability, which tests/design/test_floquet.py analyses)."""
    from aerobat.design.pipeline import DesignSpec, run_bounds

    return run_bounds(paper_model, DesignSpec(), stability=False)


@pytest.fixture(scope="session")
def paper_design(paper_bounds: Bounds) -> Design:
    """The design of the default preset with the default spec (what design.json holds)."""
    from aerobat.design.pipeline import DesignSpec, run_design

    return run_design(paper_bounds, DesignSpec())


@pytest.fixture(scope="session")
def paper_component(paper_model: Model, paper_design: Design, tmp_path_factory: pytest.TempPathFactory):
    """(Component, folder): the generated C component of the default design, written once."""
    from aerobat.codegen.esp_idf import build_component, write_component

    comp = build_component(paper_model, paper_design)
    folder = tmp_path_factory.mktemp("firmware")
    write_component(comp, folder)
    return comp, folder
