"""Closed-loop simulation (verify/simulate.py, verify/results.py) on the full model."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from aerobat.config import load_config
from aerobat.design.pipeline import DesignSpec, run_bounds, run_design
from aerobat.errors import ConfigError
from aerobat.symbolic import coordinates as co
from aerobat.symbolic.model import derive
from aerobat.verify.results import metrics, write_results
from aerobat.verify.scenario import ReferenceStep, load_scenario, shipped_scenarios
from aerobat.verify.simulate import SimulationError, Simulator
from aerobat.verify.target import HOVER_TARGET

pytestmark = [pytest.mark.solver, pytest.mark.closed_loop]


@pytest.fixture(scope="module")
def hover_run(paper_model, paper_design):
    sim = Simulator.build(paper_model, paper_design)
    return sim, sim.run(load_scenario("hover"))


def test_scenarios_ship_and_bad_ones_are_rejected(tmp_path) -> None:
    assert {"hover", "recover", "step", "dropout", "gust"} <= set(shipped_scenarios())
    with pytest.raises(ConfigError, match="no such scenario"):
        load_scenario("hoover")
    f = tmp_path / "bad.toml"
    f.write_text(
        'duration = -1.0\ninitial_offset = [0.0]\nreference_steps = [{ time = 1.0, axis = "w", value = 1.0 }]\n'
    )
    with pytest.raises(ConfigError) as e:
        load_scenario(str(f))
    msg = str(e.value)
    assert "duration = -1.0" in msg and "initial_offset" in msg and "axis = 'w'" in msg
    # wrong types: every one reported, none coerced (a string is not 10 s, "no" is not false)
    f.write_text('duration = "10"\n[sensors]\nnoise = "no"\n[gust]\ntime = 1.0\nwind = [1, 0]\n')
    with pytest.raises(ConfigError) as e:
        load_scenario(str(f))
    msg = str(e.value)
    assert "duration = '10': must be a number" in msg and "sensors.noise = 'no': must be true or false" in msg
    assert "gust.wind = [1, 0]: must have 3 entries" in msg


def test_without_aerodynamics_and_noise_the_loop_converges_from_the_recover_offsets() -> None:
    """aero.model = none, sensors without noise or latency, 10 cm and 10 deg off in every axis.
    The wings still flap, so their inertial forces shake the guard at the gait frequency:
    the mean error over the last 4 s (22 whole cycles) must vanish and the shaking stay
    small. Tolerances: 1 mm / 1 mrad on the mean (about 1 % of the offset), 3 mm / 0.75 deg peak
    (measured: 1.9 mm, 0.59 deg, the flapping-frequency shaking). 24 s: the position
    error's integral and the observer's own integrating x_3 make a slow, decaying swing
    of the horizontal position (period about 8 s, halving in about 4 s; 4.3 mm at 12 s,
    1.2 mm at 20 s), docs/observer.md, "Integral action". Without aerodynamics nothing but
    the rubber damps Aerobat's swing in its bands (the wings' counter-torque is gone), so
    this loop flies with the swing damper on (K = 15, 1, 1 1/s; docs/design.md, "Swing
    damper"): the default preset's wings make it unnecessary there."""
    cfg = load_config("paper")
    cfg = cfg.with_aero(model="none")
    model = derive(cfg)
    spec = DesignSpec(swing_damping_roll=15.0, swing_damping_pitch=1.0, swing_damping_yaw=1.0)
    design = run_design(run_bounds(model, spec), spec)
    sc = load_scenario("recover")
    sc = dataclasses.replace(
        sc, duration=24.0, sensors=dataclasses.replace(sc.sensors, noise=False, mocap_latency=0.0)
    )  # 24 s: the integral's slow swing (docstring) has decayed by 20 s
    r = Simulator.build(model, design).run(sc)
    e = r.x1 - r.ref
    assert np.abs(e[0]).min() >= 0.1 - 1e-12  # it did start off
    w = r.t >= sc.duration - 4.0
    mean = np.abs(e[w].mean(axis=0))
    assert np.all(mean[:3] <= 1e-3) and np.all(mean[3:] <= 1e-3), mean
    assert np.abs(e[w, :3]).max() <= 3e-3 and np.abs(e[w, 3:]).max() <= np.radians(0.75)


def test_hover_keeps_the_thrusts_within_limits_and_x3_within_the_certificate(hover_run, paper_design) -> None:
    _, r = hover_run
    m = metrics(r, paper_design)
    assert m["thrust"]["largest_excursion_outside_limits"] == 0.0
    assert np.all(np.isfinite(r.u))
    assert m["estimation_within_bound"], m["estimation"]


def test_closed_loop_disturbance_rate_stays_inside_the_identified_bound(hover_run, paper_design) -> None:
    """|dx3/dt| of the flying guard (finite differences of the true x3, settled window)
    against the design's G_bar (free-body identification x 1.2, bounds.py), per channel
    the identification found nonzero: the bound the certificate assumes covers the loop."""
    _, r = hover_run
    w = r.t >= r.scenario.settle_time
    G = np.abs(np.gradient(r.x3, r.t, axis=0))[w].max(axis=0)
    for ch, g in zip(paper_design.observer, G, strict=True):
        G_bar = ch.spec.G_bar
        assert g <= G_bar, (ch.channel, g, G_bar)


def test_hover_stays_inside_the_envelope_of_the_simplified_g(hover_run, paper_design) -> None:
    """The check of the simplified g (design/simplify.py) assumes the hover's attitude
    rates and accelerations within the spec's envelope: the flying guard (settled window;
    accelerations by finite differences of the true rates) stays inside it."""
    _, r = hover_run
    w = r.t >= r.scenario.settle_time
    att = co.GUARD_ATTITUDE
    rate = np.abs(r.x2[w][:, att]).max(axis=0)
    acc = np.abs(np.gradient(r.x2[:, att], r.t, axis=0))[w].max(axis=0)
    spec = paper_design.spec
    assert np.all(rate <= np.array(spec.rate_envelope)), (rate, spec.rate_envelope)
    assert np.all(acc <= np.array(spec.acceleration_envelope)), (acc, spec.acceleration_envelope)


def test_the_simplified_g_hovers_as_the_exact_g(hover_run, paper_model, paper_bounds, paper_design) -> None:
    """The default law (simplified g on every channel, roll's and yaw's G bounds widened to
    cover it: tests/design/test_simplify.py) against the same design, the same gains, with
    the exact g on every channel: the hover's RMS position and attitude errors within 10 %
    of each other. And the design made with spec law_g = "exact" (the bounds' G, the
    narrower roll and yaw observers) hovers within the target too."""
    _, r = hover_run
    assert paper_design.g_uses == ("simplified",) * 6
    assert paper_design.law_g is not None
    exact = dataclasses.replace(paper_design, law_g=dataclasses.replace(paper_design.law_g, uses=["exact"] * 6))
    assert exact.g_uses == ("exact",) * 6
    own = run_design(paper_bounds, dataclasses.replace(paper_design.spec, law_g="exact"))
    assert own.g_uses == ("exact",) * 6
    m_own = metrics(Simulator.build(paper_model, own).run(load_scenario("hover")), own)
    assert HOVER_TARGET.met_by(m_own["rms_position_m"], m_own["rms_attitude_rad"])
    r_exact = Simulator.build(paper_model, exact).run(load_scenario("hover"))
    m, m_exact = metrics(r, paper_design), metrics(r_exact, exact)
    for k in ("rms_position_m", "rms_attitude_rad"):
        assert abs(m[k] - m_exact[k]) <= 0.1 * m_exact[k], (k, m[k], m_exact[k])


def test_hover_meets_the_requirement(hover_run, paper_design) -> None:
    """The hover target (verify/target.py): RMS position error <= 5 mm and RMS attitude
    error <= 1 deg after settling, no thrust outside the limits (checked above). The
    measured errors on the default preset and design: README's status."""
    _, r = hover_run
    m = metrics(r, paper_design)
    assert HOVER_TARGET.met_by(m["rms_position_m"], m["rms_attitude_rad"])


def test_outputs_match_a_recomputation_and_figures_exist(hover_run, paper_design, tmp_path) -> None:
    sim, r = hover_run
    m = write_results(r, paper_design, sim.es, tmp_path)
    data = np.load(tmp_path / "timeseries.npz")
    t = data["t"]
    w = t >= r.scenario.settle_time
    ex = data["x"] - data["x_ref"]
    assert m["tracking"]["x"]["rms"] == pytest.approx(np.sqrt(np.mean(ex[w] ** 2)), rel=1e-12)
    e3 = np.abs(data["x3_pitch_hat"] - data["x3_pitch"])[w].max()
    assert m["estimation"]["pitch"]["peak_settled"] == pytest.approx(e3, rel=1e-12)
    assert json.loads((tmp_path / "metrics.json").read_text())["scenario"] == "hover"
    for f in ("tracking.png", "contributions.png", "estimation.png"):
        assert (tmp_path / f).stat().st_size > 20_000
    header = (tmp_path / "timeseries.csv").read_text().splitlines()[0]
    assert header.startswith("t [s],x [m],x_ref [m]")


def test_dropout_coasts_and_the_estimate_recovers(hover_run) -> None:
    sim, _ = hover_run
    sc = dataclasses.replace(load_scenario("dropout"), duration=8.5)
    r = sim.run(sc)
    lost = (r.t > 6.05) & (r.t < 6.2)
    assert np.all(r.valid[lost, :3] == 0) and np.all(r.valid[lost, 3:] == 1)
    assert np.all(r.status[lost] & 1)
    assert np.all(r.valid[(r.t > 0.01) & (r.t < 5.9), :3] == 1)  # the first frame arrives after the latency
    assert np.all(np.isfinite(r.xhat))
    # coasting: the position estimate drifts while blind (it predicts with the disturbance's
    # mean, not its 5.5 Hz oscillation; measured 3.1 mm). On the first frame back an
    # innovation beyond the law's limit (2 mm per channel, design/law/parameters.py) is a
    # jump that re-anchors the pose (status bit 16; measured 2.8 mm), one within it a
    # measurement like any other. 50 ms later the estimate is within 2 mm of the truth.
    drift = np.abs(r.xhat[lost, :3] - r.x1[lost, :3]).max()
    assert 5e-4 < drift
    back = np.nonzero((r.t > 6.2) & (r.valid[:, 0] == 1))[0][0]
    jump = np.abs(r.y[back, :3] - r.xhat[back, :3]).max()
    limit = 2e-3
    assert abs(jump - limit) > 0.05 * limit  # clearly one side of the limit
    assert bool(r.status[back] & 16) == (jump > limit), (jump, r.status[back])
    w = (r.t > r.t[back] + 0.05) & (r.t < r.t[back] + 0.5)
    assert np.abs(r.xhat[w, :3] - r.x1[w, :3]).max() <= 2e-3
    # the position error is back under the hover target's 5 mm RMS (verify/target.py) within 1 s
    w = (r.t >= r.t[back] + 1.0) & (r.t < r.t[back] + 2.0)
    e = np.linalg.norm(r.x1[w, :3] - r.ref[w, :3], axis=1)
    assert np.sqrt(np.mean(e**2)) <= HOVER_TARGET.rms_position, np.sqrt(np.mean(e**2))


def test_recover_from_10_cm_and_10_deg_off_with_everything_on(hover_run) -> None:
    """The recover scenario on the full model (aerodynamics, noise, latency): it starts
    10 cm and 10 deg off in every axis (aerobat/scenarios/recover.toml) and must settle to
    the hover target (verify/target.py: 5 mm, 1 deg RMS) after its settle time. Without the
    bands' lateral damping it fails (docs/model.md, "Band damping", has the measurements;
    README's status, the errors it settles to)."""
    sim, _ = hover_run
    sc = load_scenario("recover")
    r = sim.run(sc)
    assert np.abs(r.x1[0] - r.ref[0]).min() >= 0.1 - 1e-12
    m = metrics(r, sim.design)
    assert HOVER_TARGET.met_by(m["rms_position_m"], m["rms_attitude_rad"]), m
    assert np.all(r.u >= r.f_min - 1e-9) and np.all(r.u <= r.f_max + 1e-9)


def test_gust_is_rejected_and_a_lost_run_says_why(hover_run) -> None:
    """The shipped gust (1 m/s along x at 5 s) is rejected: in the second 2-3 s after the
    step the position error is back under the hover bound (measured 1.5 mm). A gust the
    closed loop cannot take (3 m/s, measured: lost at 7.4 s; 2 m/s at 9.4 s; 1.5 m/s runs to
    the end) stops the run with a message that says when, not with a NaN."""
    sim, _ = hover_run
    sc = dataclasses.replace(load_scenario("gust"), duration=8.0)
    r = sim.run(sc)
    assert r.scenario.gust is not None and r.scenario.gust.wind[0] >= 1.0
    w = (r.t >= 7.0) & (r.t < 8.0)
    e = np.linalg.norm(r.x1[w, :3] - r.ref[w, :3], axis=1)
    assert np.sqrt(np.mean(e**2)) <= HOVER_TARGET.rms_position, np.sqrt(np.mean(e**2))
    strong = dataclasses.replace(sc, duration=12.0, gust=dataclasses.replace(sc.gust, wind=(3.0, 0.0, 0.0)))
    with pytest.raises(SimulationError, match=r"scenario 'gust': .* at t = \d"):
        sim.run(strong)


def test_a_roll_step_under_the_cascaded_law_is_refused(hover_run) -> None:
    """The cascaded law picks roll and pitch itself; a scenario stepping them would be
    silently ignored, so it is refused with the axes it may step."""
    sim, _ = hover_run
    sc = dataclasses.replace(load_scenario("step"), reference_steps=(ReferenceStep(time=1.0, axis="roll", value=0.1),))
    with pytest.raises(SimulationError, match="reference steps in roll"):
        sim.run(sc)


def test_integration_step_is_converged(paper_model, paper_design) -> None:
    """Halving the RK4 step (4 -> 8 substeps per 2 ms period) moves the guard by < 0.1 mm
    and 0.01 deg over 1 s of hover: the default step resolves the dynamics."""
    sc = dataclasses.replace(load_scenario("hover"), duration=1.0)
    a = Simulator.build(paper_model, paper_design, substeps=4).run(sc)
    b = Simulator.build(paper_model, paper_design, substeps=8).run(sc)
    d = np.abs(a.x1 - b.x1).max(axis=0)
    assert np.all(d[:3] <= 1e-4) and np.all(d[3:] <= np.radians(0.01)), d


def test_gyro_model_matches_the_symbolic_euler_rate_map() -> None:
    import casadi as ca

    from aerobat.symbolic.spatial import euler_rate_to_body_omega
    from aerobat.verify.sensors import _body_rates

    rng = np.random.default_rng(7)
    for _ in range(5):
        eta, deta = rng.uniform(-1, 1, 3), rng.normal(size=3)
        ref = np.array(ca.DM(euler_rate_to_body_omega(ca.DM(eta))) @ ca.DM(deta)).ravel()
        assert np.allclose(_body_rates(eta, deta), ref, rtol=1e-14, atol=1e-14)


def test_a_forcing_adds_its_sinusoid_to_the_disturbance(hover_run) -> None:
    """A scenario's forcing (verify/scenario.py, Forcing) pushes the guard with
    a sin(2 pi f t + phase) on one coordinate: it enters the plant as a generalized force
    and so the true x3 (the guard rows of the plant, extended_state.py). With the same
    sensor draws, x3 on y minus that of the unforced run is the push plus Aerobat's answer
    to the guard's extra motion in its bands: within 25 % of a (measured: 23 % at 8 Hz and
    0.05 N) and correlated > 0.97 with the push. A bad axis is refused by name."""
    from aerobat.schema import parse_toml
    from aerobat.verify.scenario import Forcing, scenario_from_dict

    sim, _ = hover_run
    sc = dataclasses.replace(load_scenario("hover"), duration=1.0)
    a, f = 0.05, 8.0
    r0 = sim.run(sc)
    r1 = sim.run(dataclasses.replace(sc, forcing=Forcing("y", a, f, phase=0.3)))
    push = a * np.sin(2 * np.pi * f * r1.t + 0.3)
    d = r1.x3[:, 1] - r0.x3[:, 1]
    assert np.abs(d - push).max() <= 0.25 * a
    assert np.corrcoef(d, push)[0, 1] > 0.97
    text = "duration = 1.0\nforcing = { axis = 'w', amplitude = 1.0, frequency = 1.0 }\n"
    with pytest.raises(ConfigError, match=r"forcing\.axis = 'w'"):
        scenario_from_dict(parse_toml(text, "t"), "t")
