"""The swing damper (aerobat.design.law.swing): its filters; the default preset's hang held by
the closed loop without it (the wings damp Aerobat's roll, tests/symbolic/test_body_damping.py);
and the closed loop of the model whose roll swing grows, the planar span coupling (Floquet
multiplier 1.033 per gait cycle with the guard held, tests/design/test_floquet.py), with and
without it."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest
from tests_helpers import with_swing_damper

from aerobat.design.law.swing import SwingDamper
from aerobat.design.pipeline import DesignSpec
from aerobat.errors import ConfigError
from aerobat.verify.results import metrics
from aerobat.verify.scenario import load_scenario
from aerobat.verify.simulate import Simulator

TS = 0.002
FG = 5.5  # Hz, the gait frequency of the presets


def damper(gains=(1.0, 1.0, 1.0)) -> SwingDamper:
    return SwingDamper(np.array(gains, float), 31.4, TS, FG)


def test_off_by_default_and_gains_are_checked() -> None:
    off = DesignSpec()  # the default spec: every gain 0, the law without it
    assert SwingDamper.from_spec(off, FG) is None
    on = SwingDamper.from_spec(DesignSpec(swing_damping_roll=15.0, swing_damping_pitch=1.0, swing_damping_yaw=1.0), FG)
    assert on is not None and on.gains.tolist() == [15.0, 1.0, 1.0]
    assert SwingDamper.from_spec(dataclasses.replace(off, swing_damping_yaw=1.0), FG) is not None
    with pytest.raises(ConfigError, match="swing_damping_roll"):
        DesignSpec(swing_damping_roll=-1.0)
    with pytest.raises(ValueError, match="gait_frequency = 100"):
        SwingDamper(np.ones(3), 31.4, TS, 100.0)  # its third harmonic beyond Nyquist (250 Hz)


def test_rate_filter_is_a_derivative_below_its_bandwidth() -> None:
    """A ramp of 0.1 rad/s on roll and -0.2 rad/s on yaw gives those rates once the filter's
    transient (poles at 0.7 w_f = 22 rad/s: e^-22t) is gone; a constant gives 0 from the
    first call (the filter starts at rest on its input); at w the gain is that of the
    bilinear transform of w_f^2 s / (s^2 + 1.4 w_f s + w_f^2) at the prewarped frequency."""
    d = damper()
    assert np.allclose(d.rates(np.array([0.3, 0.1, -0.2])), 0.0, atol=1e-15)
    assert np.allclose(d.rates(np.array([0.3, 0.1, -0.2])), 0.0, atol=1e-15)
    d = damper()
    t = np.arange(500) * TS
    out = np.array([d.rates(np.array([0.1 * tk, 0.0, -0.2 * tk])) for tk in t])
    assert np.allclose(out[-1], [0.1, 0.0, -0.2], rtol=1e-6)
    # a sinusoid at 2.5 Hz, the swing's band: the steady gain and phase of the discrete filter
    w, wf = 2 * np.pi * 2.5, 31.4
    d = damper()
    t = np.arange(5000) * TS
    out = np.array([d.rates(np.array([np.sin(w * tk), 0.0, 0.0]))[0] for tk in t])
    wa = 2 / TS * np.tan(w * TS / 2)  # the bilinear transform's frequency warping
    s = 1j * wa
    H = wf**2 * s / (s**2 + 1.4 * wf * s + wf**2)
    tail = t > 5.0
    fit = np.linalg.lstsq(np.column_stack([np.sin(w * t[tail]), np.cos(w * t[tail])]), out[tail], rcond=None)[0]
    assert complex(fit[0], fit[1]) == pytest.approx(H, rel=1e-6)


def test_pitch_is_notched_at_the_gait_and_its_harmonics() -> None:
    """Aerobat's wingbeat pitching (f_g, 2 f_g, 3 f_g) does not reach the pitch rate; at half
    the gait frequency, the pitch swing's, the notches pass 0.96 of it (|N| of the three
    notches with pole damping 0.2 at f_g / 2: 0.966 x 0.994 x 0.998; measured 0.959)."""
    t = np.arange(4000) * TS
    for f in (FG, 2 * FG, 3 * FG):
        d = damper()
        out = np.array([d.rates(np.array([0.0, 0.1 * np.sin(2 * np.pi * f * tk), 0.0]))[1] for tk in t])
        assert np.abs(out[t > 6.0]).max() < 1e-9
    d, w = damper(), 2 * np.pi * FG / 2
    both = np.array([d.rates(np.array([np.sin(w * tk), np.sin(w * tk), 0.0])) for tk in t])[t > 6.0]
    ratio = np.abs(both[:, 1]).max() / np.abs(both[:, 0]).max()
    assert ratio == pytest.approx(0.9585, abs=0.002)


def test_add_to_drives_the_attitude_acceleration_references_and_lets_go_without_frames() -> None:
    d = damper((15.0, 2.0, 1.0))
    ref = np.zeros(18)
    d.add_to(ref, np.zeros(3))
    acc = d.add_to(ref, np.array([1e-3, 1e-3, 2e-3]))
    assert np.count_nonzero(ref) == 3 and list(ref[[15, 16, 17]]) == list(acc)
    assert np.all(acc > 0) and acc[0] / acc[2] == pytest.approx(15.0 / 2.0)
    # no fresh frame: nothing added; the next frame, 0.1 rad away, is not a rate
    assert not np.any(d.add_to(ref, np.zeros(3), valid=False))
    assert np.allclose(d.add_to(np.zeros(18), np.array([0.1, 0.1, 0.1])), 0.0, atol=1e-15)


def swing_peaks(r, axis: int = 3, window: float = 1.0) -> np.ndarray:
    """Aerobat's peak relative angle [deg] on body ``axis`` (3 roll, 5 yaw) in each ``window``
    [s] of the run (about its mean after 1 s)."""
    t, angle = r.t, r.body[:, axis]
    mean = angle[t > 1].mean()
    starts = np.arange(0.0, t[-1] - 1e-9, window)
    return np.degrees([np.abs(angle[(t >= a) & (t < a + window)] - mean).max() for a in starts])


@pytest.mark.slow
@pytest.mark.solver
@pytest.mark.closed_loop
def test_the_default_hang_holds_without_the_swing_damper(paper_model, paper_design) -> None:
    """The paper's premise: the guard senses only its own pose and IMU. hover, 60 s, the
    default design (no swing damper). With the guard held the hang has a slow yaw swing,
    1.0026 per cycle, which would grow 2.2x in 60 s; the flying guard yields to it: Aerobat's
    peak roll and yaw per 10 s stay below 1 deg with no growth (measured on a 90 s run: yaw
    0.25-0.50 deg, roll 0.32-0.42 deg; docs/model.md, "The rubber alone"), and the position
    error after the settling meets the 5 mm target (measured 1.67 mm on the 20 s hover)."""
    assert paper_design.spec.swing_damping_roll == paper_design.spec.swing_damping_yaw == 0.0
    scenario = dataclasses.replace(load_scenario("hover"), duration=60.0)
    r = Simulator.build(paper_model, paper_design).run(scenario)
    roll, yaw = swing_peaks(r, 3, 10.0), swing_peaks(r, 5, 10.0)
    assert roll.max() < 1.0 and yaw.max() < 1.0
    assert roll[-1] < 1.5 * roll[1] and yaw[-1] < 2.0 * max(yaw[1], 0.2)  # no growth beyond the noise's level
    assert metrics(r, paper_design)["rms_position_m"] < 5e-3


@pytest.fixture(scope="module")
def planar(paper_config):
    """(model, design) of the default preset with the planar span coupling, whose roll swing
    grows with the guard held (1.033 per cycle): the case the swing damper was made for."""
    from aerobat.design.pipeline import run_bounds, run_design
    from aerobat.symbolic.model import derive

    model = derive(paper_config.with_aero(span_coupling="planar"))
    return model, run_design(run_bounds(model, DesignSpec(), stability=False), DesignSpec())


@pytest.mark.slow
@pytest.mark.solver
@pytest.mark.closed_loop
def test_the_damper_holds_the_swing_that_grows_without_it(planar) -> None:
    """hover, 20 s, planar span coupling. Without the damper the swing grows at the
    held-guard rate, 0.18 1/s (ln 1.033 x 5.5 Hz): measured 0.22 deg in the second second,
    5.1 deg in the last, so the test asks for 10x. With K_roll = 15 1/s, K_yaw = 1 1/s and
    K_pitch = 1 1/s (docs/design.md, "Swing damper") it stays near the sensors' noise:
    measured at most 0.28 deg in any second after the first, 0.15 deg in the last; the hover
    meets the 5 mm target with less of the lift at its limit (27 % of the periods against
    35 %, with the earlier position loops at 4 rad/s)."""
    model, design = planar
    scenario = load_scenario("hover")
    free = Simulator.build(model, design).run(scenario)
    damped_design = with_swing_damper(design, 15.0, 1.0, 1.0)
    damped = Simulator.build(model, damped_design).run(scenario)
    p_free, p_damped = swing_peaks(free), swing_peaks(damped)
    assert p_free[-1] > 10 * p_free[1]
    assert p_damped[1:].max() < 0.6 and p_damped[-1] < 0.4
    m = metrics(damped, damped_design)
    assert m["rms_position_m"] < 5e-3
    settled = damped.t >= scenario.settle_time
    lift = slice(0, 4)
    at_max = lambda r: (r.u[settled, lift] >= r.f_max[lift] - 1e-9).any(axis=1).mean()  # noqa: E731
    assert at_max(damped) < at_max(free)


@pytest.mark.slow
@pytest.mark.solver
@pytest.mark.closed_loop
def test_damping_pitch_too_holds_the_half_gait_pitch_swing(planar) -> None:
    """hover, 60 s, planar span coupling, K_roll = 15 1/s and K_yaw = 1 1/s, with and
    without the pitch channel. Aerobat's peak relative pitch about its mean (wingbeat
    included) in the last 10 s: 9.3 deg with K_pitch = 1 1/s against 11.0 deg without, both
    below the first 10 s (12.7 and 14.0 deg), and the hover after 20 s 1.13 mm against
    1.24 mm RMS (measured). With the position loops at 4 rad/s (the earlier default) the
    half-gait pitch swing grew without the pitch channel, 15.3 deg in the first 10 s to
    29.6 deg in the last (docs/design.md, "Swing damper"); at 3 rad/s it no longer grows,
    and the channel still takes a sixth off it."""
    model, design = planar
    scenario = dataclasses.replace(load_scenario("hover"), duration=60.0)
    runs = {}
    for k_pitch in (0.0, 1.0):
        d = with_swing_damper(design, 15.0, k_pitch, 1.0)
        runs[k_pitch] = Simulator.build(model, d).run(scenario)

    def pitch_peak(r, first: bool) -> float:
        t, p = r.t, r.body[:, 4]
        w = t < 10 if first else t >= 50
        return float(np.degrees(np.abs(p[w] - p[t > 1].mean()).max()))

    def rms_after_20s(r) -> float:
        late = r.t >= 20.0
        e = r.x1[late, :3] - r.ref[late, :3]
        return float(np.sqrt(np.mean(np.sum(e**2, axis=1))))

    for r in runs.values():
        assert pitch_peak(r, first=False) < pitch_peak(r, first=True)
        assert rms_after_20s(r) < 2e-3
    assert pitch_peak(runs[1.0], first=False) < 0.95 * pitch_peak(runs[0.0], first=False)
    assert rms_after_20s(runs[1.0]) < rms_after_20s(runs[0.0])


@pytest.mark.solver
def test_codegen_exports_a_design_with_the_swing_damper_on(paper_model, paper_design) -> None:
    """The component of a design with the damper on carries its gains (float literals of the
    spec's, in include/aerobat_swing.h) and switches it on; one with every gain 0 is
    generated too, off (AEROBAT_SWING_ON 0, gains 0)."""
    from aerobat.codegen.casadi_c import float_literal
    from aerobat.codegen.esp_idf import build_component

    for gains, on in (((15.0, 1.0, 1.0), "1"), ((0.0, 0.0, 0.0), "0")):
        comp = build_component(paper_model, with_swing_damper(paper_design, *gains))
        header = comp.files["include/aerobat_swing.h"]
        assert f"#define AEROBAT_SWING_ON {on} " in header
        for axis, k in zip(("ROLL", "PITCH", "YAW"), gains, strict=True):
            assert f"#define AEROBAT_SWING_GAIN_{axis} {float_literal(k)} " in header
        swing = json.loads(comp.files["manifest.json"])["swing"]
        assert list(swing["gains_per_s"].values()) == list(gains) and swing["on"] == (on == "1")


def test_a_bad_angle_is_a_missing_frame() -> None:
    """A NaN, infinite or beyond-pi angle (float pi, what the C compares with) is taken as
    no fresh frame: nothing added, restart at rest, with the status bits of aerobat_swing."""
    from aerobat.design.law import swing as sw

    d = damper((15.0, 2.0, 1.0))
    ref = np.zeros(18)
    d.add_to(ref, np.array([0.01, 0.0, 0.0]))
    assert d.status == sw.STATUS_STARTED
    d.add_to(ref, np.array([0.012, 0.0, 0.0]))
    assert d.status == 0 and ref[15] > 0 and np.count_nonzero(ref) == 1  # a roll rate only
    for bad in (np.nan, np.inf, 4.0, -np.float32(np.pi) * (1 + 1e-6)):
        before = ref.copy()
        assert not np.any(d.add_to(ref, np.array([0.0, bad, 0.0])))
        assert d.status == sw.STATUS_REJECTED and np.array_equal(ref, before) and not d.started
    assert not np.any(d.add_to(ref, np.array([np.nan, 0.0, 0.0]), valid=False))
    assert d.status == sw.STATUS_NOT_VALID | sw.STATUS_REJECTED
    assert np.allclose(d.add_to(ref, np.array([0.0, float(np.float32(np.pi)), 0.0])), 0.0, atol=1e-12)
    assert d.status == sw.STATUS_STARTED  # float pi itself is a measurement
