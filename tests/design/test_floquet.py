"""Floquet multipliers of Aerobat's hang in its bands (aerobat.design.floquet), checked
against a second derivation: the growth of a perturbation in the nonlinear simulation."""

from __future__ import annotations

import dataclasses
import json
import re

import numpy as np
import pytest

from aerobat.config import load_config
from aerobat.design.artefacts import Bounds
from aerobat.design.bounds import held_guard_dynamics
from aerobat.design.extended_state import extended_state_model
from aerobat.design.floquet import held_guard_floquet
from aerobat.design.trim import hover_trim, refine_free_body
from aerobat.errors import ArtefactError
from aerobat.symbolic import coordinates as co
from aerobat.symbolic.integrate import rk4_accumulate
from aerobat.symbolic.model import Model, derive

pytestmark = pytest.mark.slow


def free_body_trim(model: Model):
    es = extended_state_model(model)
    return refine_free_body(model, es, hover_trim(model, es))


@pytest.fixture(scope="module")
def separated(paper_model: Model):
    trim = free_body_trim(paper_model)
    return trim, held_guard_floquet(paper_model, trim)


def test_rubber_damping_alone_leaves_a_slow_yaw_swing(separated) -> None:
    """docs/model.md ("Band damping"): with the wings' counter-torque the roll swing is damped
    (0.976 per cycle); what is left above 1 is a yaw swing at 142 deg per cycle (the
    2.17 / 3.33 Hz combination resonance with the 5.5 Hz gait), 1.0026 per cycle with the
    guard held: it doubles in about 49 s."""
    _, fl = separated
    assert fl.orbit_residual < 1e-8
    assert not fl.stable and fl.modes[0] == "body_yaw"
    assert 1.0 < fl.spectral_radius < 1.01
    assert "UNSTABLE" in fl.summary() and fl.doubling_cycles is not None
    roll = [abs(m) for m, mode in zip(fl.multipliers, fl.modes, strict=True) if mode == "body_roll"]
    assert roll and max(roll) < 0.99


def test_the_planar_span_coupling_left_the_roll_swing_unstable(paper_config) -> None:
    """The model before the fade: the wings' roll damping cancelled (tests/symbolic/
    test_body_damping.py), the roll swing grew by 3.3 % per cycle with the guard held."""
    model = derive(paper_config.with_aero(span_coupling="planar"))
    fl = held_guard_floquet(model, free_body_trim(model))
    assert fl.modes[0] == "body_roll" and 1.01 < fl.spectral_radius < 1.06


def test_multiplier_is_the_growth_of_a_perturbation(paper_model: Model, separated) -> None:
    """Second derivation: perturb the orbit and integrate; the deviation grows by the
    largest |mu| per cycle once the faster-decaying modes have died out."""
    trim, fl = separated
    f, _ = held_guard_dynamics(paper_model, trim, fl.frequency)
    n_steps, cycles = 400, 60
    run = rk4_accumulate(f, 1.0 / (fl.frequency * n_steps), cycles * n_steps, "run", "step")
    yaw = co.BODY.index(co.INDEX["body_yaw"])
    s0 = fl.orbit.copy()
    s0[yaw] += 1e-5  # rad: linear regime (the swing stays below 1e-3 rad over 60 cycles)
    S = np.array(run(s0, 0.0)[0])
    phase0 = S[:, n_steps - 1 :: n_steps]  # the state after each whole cycle
    dev = np.linalg.norm(phase0[: 2 * len(co.BODY)] - fl.orbit[: 2 * len(co.BODY), None], axis=0)
    # peak deviation per block of 10 cycles: the complex pair rotates, the envelope grows
    env = dev[20:].reshape(4, 10).max(axis=1)
    rate = np.exp(np.mean(np.diff(np.log(env))) / 10)
    assert rate == pytest.approx(fl.spectral_radius, abs=0.004)


def test_lateral_damping_above_the_threshold_stabilises(paper_model: Model) -> None:
    """docs/model.md: 10 mN s/m of lateral band damping makes the hang stable with the guard held."""
    cfg = paper_model.config
    damped = dataclasses.replace(cfg, bands=tuple(dataclasses.replace(b, lateral_damping=0.01) for b in cfg.bands))
    model = derive(damped)
    fl = held_guard_floquet(model, free_body_trim(model))
    assert fl.stable and fl.spectral_radius < 0.99


def test_attached_flow_preset_hang_is_stable() -> None:
    """paper-attached's equivalent band dampings keep its hang stable (what its closed loop,
    without the swing damper, relies on)."""
    model = derive(load_config("paper-attached"))
    fl = held_guard_floquet(model, free_body_trim(model))
    assert fl.stable and fl.summary().startswith("Aerobat's hang in its bands (guard held): stable")


def test_the_hang_record_round_trips_through_bounds_json(separated, paper_bounds) -> None:
    """bounds.json's hang_stability: what the analysis found, read back equal."""
    _, fl = separated
    b = dataclasses.replace(paper_bounds, hang=fl.record())
    data = json.loads(json.dumps(b.to_json()))
    h = data["hang_stability"]
    assert h["stable"] is False and h["mode"] == "body_yaw" and len(h["multipliers"]) == 4
    back = Bounds.from_json(data)
    assert back.hang == b.hang and back == b
    assert back.hang.spectral_radius == pytest.approx(fl.spectral_radius, rel=1e-12)
    assert "UNSTABLE" in back.hang.summary()


@pytest.mark.parametrize(
    ("key", "value", "message"),
    [
        ("stable", True, "stable = True: must be false"),
        ("mode", "guard_x", "mode = 'guard_x': must be one of Aerobat's coordinates"),
        ("multipliers", [[0.5, 0.0], [0.9, 0.0]], "must be sorted by modulus"),
        ("multipliers", [[1.0, float("nan")]], "finite [re, im] pairs"),
        ("spectral_radius", 0.5, "must be |multipliers[0]|"),
    ],
)
def test_a_tampered_hang_record_is_refused(separated, paper_bounds, key: str, value, message: str) -> None:
    _, fl = separated
    data = json.loads(json.dumps(dataclasses.replace(paper_bounds, hang=fl.record()).to_json()))
    data["hang_stability"][key] = value
    with pytest.raises(ArtefactError, match=re.escape(message)):
        Bounds.from_json(data)


def test_the_bounds_stage_records_the_hang(separated, paper_model: Model) -> None:
    """run_bounds analyses the hang itself (what ``aerobat bounds`` writes, tests/cli/test_cli.py)
    with :func:`hang_stability`; a held body has no hang to analyse, and stability=False
    leaves it out."""
    from aerobat.design.floquet import hang_stability
    from aerobat.design.pipeline import DesignSpec, run_bounds
    from aerobat.design.trim import HELD_BODY

    trim, fl = separated
    rec = hang_stability(paper_model, trim)
    assert rec == fl.record() and rec is not None
    assert "doubles every" in rec.report() and rec.report() == fl.summary()
    held = run_bounds(paper_model, DesignSpec(G_method="held_body"))
    assert held.hang is None and held.trim.method == HELD_BODY
    assert hang_stability(paper_model, held.trim) is None


@pytest.mark.slow
def test_the_body_damping_record_round_trips_and_a_tampered_one_is_refused(paper_model, paper_bounds) -> None:
    """bounds.json's body_damping (beside hang_stability): read back equal; its derived
    ratio must be the quotient it records."""
    from aerobat.symbolic.aero.body_damping import body_damping

    b = dataclasses.replace(paper_bounds, body_damping=body_damping(paper_model))
    data = json.loads(json.dumps(b.to_json()))
    d = data["body_damping"]
    assert d["axes"][3] == "body_roll" and d["ratio"][0] is None  # no reference along body x
    back = Bounds.from_json(data)
    assert back.body_damping is not None and b.body_damping is not None
    assert np.array_equal(back.body_damping.strip_model, b.body_damping.strip_model)
    d["ratio"][3] = 2.0 * d["ratio"][3]
    with pytest.raises(ArtefactError, match=re.escape("must be strip_model / blade_element")):
        Bounds.from_json(data)
