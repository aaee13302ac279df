"""Bounds for the observer design (docs/design.md, "Extended-state model and bounds")."""

from __future__ import annotations

import dataclasses
import warnings

import numpy as np
import pytest

from aerobat.config import load_config
from aerobat.design.artefacts import CHANNELS, Bounds
from aerobat.design.bounds import (
    BoundsError,
    DisturbanceMethod,
    disturbance_bound,
    g3_range,
    held_body_disturbance,
)
from aerobat.design.extended_state import extended_state_model
from aerobat.design.spec import DesignSpec
from aerobat.design.trim import hover_trim
from aerobat.symbolic.model import derive
from conftest import undamped


@pytest.fixture(scope="module")
def setup(paper_model):
    es = extended_state_model(paper_model)
    return es, hover_trim(paper_model, es)


def test_g3_range_over_the_envelope(paper_config, setup) -> None:
    es, trim = setup
    g = g3_range(es, trim, tilt=0.3, inertia_uncertainty=0.1)
    # translation: g3 = 1/m_G whatever the attitude; the range is the stated +-10 % alone
    assert np.allclose(g.nominal[:3], 1 / paper_config.guard.mass)
    assert np.allclose(g.r_min[:3], 1 / 1.1) and np.allclose(g.r_max[:3], 1.1)
    assert np.allclose(g.coupling[:3], 0.0)
    # rotation: the Euler-rate map couples the axes once tilted
    assert all(c > 0 for c in g.coupling[3:])
    assert all(lo <= 1 <= hi for lo, hi in zip(g.r_min, g.r_max, strict=True))


def test_held_body_disturbance_is_periodic_and_matches_the_trim(paper_model, setup) -> None:
    _, trim = setup
    _, x3 = held_body_disturbance(paper_model, trim, paper_model.gait.frequency)
    # its cycle mean is the trim's mean disturbance (same periodic orbit, same holding force)
    assert np.allclose(x3.mean(axis=0), trim.x3, atol=2e-3)
    G = disturbance_bound(paper_model, trim, frequencies=[paper_model.gait.frequency])
    assert all(p99 <= pk for p99, pk in zip(G.p99, G.peak, strict=True))
    # left-right symmetric gait: no lateral force, no roll or yaw moment on the guard
    assert G.peak[1] < 1e-6 * G.peak[0] and G.peak[3] < 1e-6 * G.peak[0]
    data = Bounds(CHANNELS, G, 1.2, g3_range(*setup), trim, 5, "test", "test", DesignSpec()).to_json()
    assert data["G"]["design_G_bar"][0] == pytest.approx(1.2 * G.peak[0])


@pytest.mark.slow
def test_free_body_divergence_is_reported_not_returned(paper_config, setup) -> None:
    """Undamped bands (the paper's Eq. 7) with the attached-flow lifting line: Aerobat's free
    motion in its bands is unstable (docs/model.md, "Band damping"); the identification
    says so instead of returning NaN bounds. (The trim is static: damping does not move it.)"""
    m = derive(undamped(load_config("paper-attached")))
    trim = hover_trim(m, extended_state_model(m))
    with pytest.raises(BoundsError, match="diverged"):
        disturbance_bound(m, trim, frequencies=[m.gait.frequency], method=DisturbanceMethod.FREE_BODY, cycles=8)


def test_free_body_bound_of_the_damped_preset_is_below_the_held_body_one(paper_model, setup) -> None:
    """The bands filter the wings' inertial forces: free-body |G| well under held-body |G|."""
    _, trim = setup
    f = [paper_model.gait.frequency]
    free = disturbance_bound(paper_model, trim, frequencies=f, method=DisturbanceMethod.FREE_BODY)
    held = disturbance_bound(paper_model, trim, frequencies=f, method=DisturbanceMethod.HELD_BODY)
    assert np.all(np.isfinite(free.peak))
    for j in (0, 2, 4):  # x, z, pitch: the channels the symmetric gait excites
        assert free.peak[j] < 0.5 * held.peak[j], (j, free.peak[j], held.peak[j])


def test_free_body_bound_with_quasi_steady_aerodynamics(paper_config, setup) -> None:
    cfg = paper_config.with_aero(model="quasi_steady")
    m = derive(cfg)
    _, trim = setup
    trim = dataclasses.replace(trim, xi0=np.zeros(0))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        G = disturbance_bound(m, trim, frequencies=[cfg.gait.frequency], method=DisturbanceMethod.FREE_BODY)
    assert np.all(np.isfinite(G.peak)) and G.norm_peak > 0


def test_trim_reads_back_from_bounds_json(setup, paper_model) -> None:
    """The trim of bounds.json read back (Bounds.from_json) restores every saved field
    exactly, and HoverTrim.with_guard_bias the guard's gravity term h_G(x_1*, 0)
    recomputed from the model (to 1e-12 relative)."""
    import json

    from aerobat.design.bounds import DisturbanceBound

    es, trim = setup
    G = DisturbanceBound(frequencies=[5.5], peak=[1.0] * 6, p99=[1.0] * 6, norm_peak=1.0, method="test")
    g3 = g3_range(es, trim, tilt=0.3, inertia_uncertainty=0.1)
    b = Bounds(CHANNELS, G, 1.2, g3, trim, 5, "test", paper_model.config.digest(), DesignSpec())
    saved = Bounds.from_json(json.loads(json.dumps(b.to_json()))).trim
    assert saved.h_G is None  # not saved: the model's
    back = saved.with_guard_bias(es)
    for name in ("q_f", "u", "xi0", "x3", "dq_u"):
        assert np.array_equal(getattr(back, name), getattr(trim, name)), name
    assert back.method == trim.method
    assert np.allclose(back.guard_bias, trim.guard_bias, rtol=1e-12, atol=1e-15)
