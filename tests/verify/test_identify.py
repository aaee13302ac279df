"""Identification from flight logs (verify/logs/identify.py, smoother.py, thrust_scale.py,
model_response.py) on logs the simulator writes (FlightLog.from_simulation), where the
truth is known: SimResult.x3 is the true generalized disturbance."""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest

from aerobat.design.artefacts import Bounds
from aerobat.design.compat import IncompatibleDesign
from aerobat.design.pipeline import DesignSpec, run_design
from aerobat.errors import ArtefactError
from aerobat.verify.logs.flightlog import FlightLog
from aerobat.verify.logs.identify import IdentificationError, identify
from aerobat.verify.logs.smoother import Chain, smooth_channels
from aerobat.verify.scenario import Dropout, Forcing, load_scenario
from aerobat.verify.simulate import Perturbation, Simulator

pytestmark = [pytest.mark.solver, pytest.mark.closed_loop]

DURATION = 4.0  # s: 22 gait cycles, enough for the smoother's likelihood and the fit


@pytest.fixture(scope="module")
def sim(paper_model, paper_design) -> Simulator:
    return Simulator.build(paper_model, paper_design)


def _run(sim: Simulator, perturbation: Perturbation | None = None, **changes):
    sc = dataclasses.replace(load_scenario("hover"), duration=DURATION, **changes)
    r = sim.run(sc, perturbation=perturbation)
    return r, FlightLog.from_simulation(r, sim.Ts)


def _true_G(r, window) -> np.ndarray:
    """|dx3/dt| of the true x3 by central differences, in the identification's window."""
    return np.abs(np.gradient(r.x3, r.t, axis=0))[window]


@pytest.fixture(scope="module")
def hover(sim, paper_model, paper_design):
    r, log = _run(sim)
    return r, identify(log, paper_model, design=paper_design, progress=False)


# -- the smoother on its own ----------------------------------------------------------------


def test_discretisation_matches_the_closed_form_of_the_integrated_wiener_process() -> None:
    """Without harmonics the chain is x1'''' = w: F_ik = h^(k-i)/(k-i)! and
    Q_ik = h^(7-i-k) / ((3-i)! (3-k)! (7-i-k)) (Särkkä 2013, eq. 12.41, n = 4), against
    Van Loan's matrix exponential; the input gain of x2' = a is (h^2/2, h, 0, 0)."""
    h = 0.002
    F, Gam, Qe, Qh = Chain(0, 1.0).discretise(h)
    fac = math.factorial
    F_ref = np.array([[h ** (k - i) / fac(k - i) if k >= i else 0.0 for k in range(4)] for i in range(4)])
    Q_ref = np.array([[h ** (7 - i - k) / (fac(3 - i) * fac(3 - k) * (7 - i - k)) for k in range(4)] for i in range(4)])
    assert np.allclose(F, F_ref, rtol=1e-12, atol=0)
    assert np.allclose(Qe, Q_ref, rtol=1e-9, atol=0)
    assert np.allclose(Gam, [h**2 / 2, h, 0, 0], rtol=1e-12, atol=1e-18)
    assert Qh.shape == (4, 4) and not Qh.any()
    # a harmonic is a rotation by m omega h: (c, s) at t = h from (1, 0)
    F2 = Chain(1, 30.0).discretise(h)[0]
    assert F2[4:, 4:] @ [1.0, 0.0] == pytest.approx([math.cos(30 * h), math.sin(30 * h)], rel=1e-12)


def test_smoother_recovers_a_disturbance_rate_within_its_posterior_band() -> None:
    """A pure d = A sin(w t) (x1 = -A/w^2 sin(w t)) measured at 250 Hz with uniform noise:
    the smoothed dd must lie within 3 posterior sigma of A w cos(w t) at >= 99 % of the
    samples away from the ends, a dropped row (use = False) must not be updated on, and
    the chosen q must be an interior point of the grid (the likelihood has a maximum)."""
    rng = np.random.default_rng(3)
    n, h, A, w = 2000, 0.002, 3.0, 2 * np.pi * 4.0
    t = np.arange(n) * h
    y = (-A / w**2 * np.sin(w * t) + rng.uniform(-3e-4, 3e-4, n))[:, None]
    use = np.ones((n, 1), bool)
    use[1::2] = False  # 250 Hz
    use[800:900] = False  # a dropout
    grid = np.stack([10.0 ** np.arange(-2, 12.1, 0.5), np.ones(29)], axis=1)[None]
    s = smooth_channels(t, y, use, np.zeros((n, 1)), np.array([3e-8]), Chain(0, 1.0), grid)
    k = slice(100, n - 100)
    err = np.abs(s.dd[:, 0] - A * w * np.cos(w * t))[k]
    assert np.mean(err <= 3 * np.sqrt(s.var_dd[k, 0])) >= 0.99
    assert s.updates[0] == int(use.sum())
    assert grid[0, 0, 0] < s.q_e[0] < grid[0, -1, 0]
    assert 0.7 < s.nis[0] < 1.3  # the uniform noise's variance b^2/3 is the one assumed


# -- identification on simulated logs ---------------------------------------------------------


def test_a_known_sinusoidal_force_is_identified_within_its_interval(sim, paper_model, paper_design) -> None:
    """A shaker's a sin(2 pi f t) on the guard's y (a = 0.1 N, f = 8 Hz, between the
    wingbeat's first two harmonics): its G = a 2 pi f cos(...) has the peak a w = 5.03 N/s,
    where the hover's own y-disturbance stays near 0.1 N/s. The identified peak's 95 %
    interval must contain a w and the true peak (which Aerobat's answer in its bands makes
    a few per cent larger), and its lower end must exceed the model's G_bar on y: the log
    shows a disturbance the model's bound does not cover."""
    A, f = 0.1, 8.0
    r, log = _run(sim, forcing=Forcing("y", A, f))
    ident = identify(log, paper_model, design=paper_design, progress=False)
    y = ident.stats[1]
    assert y.channel == "y" and y.resolved
    aw = A * 2 * np.pi * f
    true_peak = _true_G(r, ident.window)[:, 1].max()
    assert y.peak.lower <= aw <= y.peak.upper, (y.peak, aw)
    assert y.peak.lower <= true_peak <= y.peak.upper, (y.peak, true_peak)
    assert y.peak.lower > ident.model_G_bar[1]


def test_hover_bounds_lie_within_the_model_and_cover_the_truth(hover, paper_design) -> None:
    """The default preset's hover: per channel the measured design G_bar (G_margin x the
    upper confidence bound, or the model's where the log cannot resolve the channel) must
    cover the true peak |G| of the run, as the model's G_bar (the design's) does.
    The interval of the peak contains the true peak on x and z; on pitch its upper end
    falls short (measured: 0.76 against 0.85 N m/s, 89 %): the pitching moment's peak
    comes from wingbeat harmonics above what the IMU's attitude resolves, and the margin
    1.2 is what covers it (docs/identification.md, "What the tests show")."""
    r, ident = hover
    true_peak = _true_G(r, ident.window).max(axis=0)
    measured = np.array(ident.bounds.design_G_bar)
    model = np.array([ch.spec.G_bar for ch in paper_design.observer])
    assert np.all(measured >= true_peak), (measured, true_peak)
    # the model's bound covers the truth as well; on the channels the log resolves (x, z,
    # pitch) the measured one is the more conservative on this preset (measured 1.78, 5.32,
    # 0.30 against the model's 1.51, 3.25, 0.29 and the truth's 1.03, 2.65, 0.14), on the
    # others the log keeps the model's
    assert np.all(model >= true_peak), (model, true_peak)
    unresolved = np.array([not s.resolved for s in ident.stats])
    np.testing.assert_array_equal(measured[unresolved], model[unresolved])
    for j in (0, 2):
        s = ident.stats[j]
        assert s.peak.lower <= true_peak[j] <= s.peak.upper, (s.channel, s.peak, true_peak[j])
    assert ident.stats[4].peak.upper >= 0.85 * true_peak[4]
    # the wingbeat makes x, z and pitch resolvable; the symmetric gait leaves y, roll, yaw
    # with about a hundredth of the model's bound, below what the motion capture resolves
    assert [s.resolved for s in ident.stats] == [True, False, True, False, True, False]
    assert ident.bounds.provenance.kind == "measured"


def test_the_model_x3_along_the_measured_motion_follows_the_truth(hover) -> None:
    """The model's x3 along the smoothed motion (model_response.py) is the plant's own x3
    on a simulated log: within 10 % of the true x3's swing on the channels the wingbeat
    drives (x, z, pitch), from the smoothed pose, rates and accelerations."""
    r, ident = hover
    w = ident.window
    for j in (0, 2, 4):
        swing = np.ptp(r.x3[w, j])
        assert np.abs(ident.model_x3[w, j] - r.x3[w, j]).max() <= 0.1 * swing, j


def test_a_degraded_thruster_is_found_within_its_standard_error(sim, paper_model, paper_design) -> None:
    """Thruster 1 delivers 85 % of its command (Perturbation.thrust_scale): its fitted
    scale must lie within 2 standard errors of 0.85 and be told apart from 1, and every
    nominal thruster that is identifiable within 2 standard errors of 1 (the standard error
    includes the fit's systematic part, thrust_scale.py)."""
    _, log = _run(sim, Perturbation(thrust_scale=(0.85, 1.0, 1.0, 1.0, 1.0, 1.0)))
    ident = identify(log, paper_model, design=paper_design, progress=False)
    s0 = ident.thrust_scales[0]
    assert s0.identifiable and s0.scale is not None and s0.standard_error is not None
    assert abs(s0.scale - 0.85) <= 2 * s0.standard_error < 0.15, s0
    for s in ident.thrust_scales[1:]:
        if s.identifiable:
            assert s.scale is not None and s.standard_error is not None
            assert abs(s.scale - 1.0) <= 2 * s.standard_error, s


def test_dropped_frames_noise_and_latency_keep_the_bounds_covering(sim, paper_model, paper_design) -> None:
    """10 % of the frames lost at random, a 100 ms outage and 8 ms latency (told to the
    identification through the sensor spec): the rows not valid are not used (one update
    per frame received), and the measured bounds still cover the true peak |G| on every
    channel."""
    base = load_scenario("hover").sensors
    sensors = dataclasses.replace(base, mocap_loss_probability=0.1, mocap_latency=0.008, seed=4)
    r, log = _run(sim, sensors=sensors, dropouts=(Dropout(2.0, 0.1),))
    assert np.isnan(log.y[log.valid[:, 0] == 0, 0]).all()
    ident = identify(log, paper_model, design=paper_design, progress=False, sensors=sensors)
    frames = len(np.unique(log.y[log.valid[:, 0] > 0, 0]))
    assert ident.stats[0].updates <= frames < int(log.valid[:, 0].sum())
    true_peak = _true_G(r, ident.window).max(axis=0)
    measured = np.array(ident.bounds.design_G_bar)
    assert np.all(measured >= true_peak), (measured, true_peak)
    # y: with frames lost its reaction (true peak 0.035 N/s, Aerobat's swing, which the
    # wings damp) is not resolved from the noise, so its bound is the model's (0.163 N/s,
    # measured), which covers it
    assert not ident.stats[1].resolved
    for j in (0, 2):  # as on the clean hover (pitch: its upper end short of the truth)
        s = ident.stats[j]
        assert s.resolved and s.peak.lower <= true_peak[j] <= s.peak.upper, s


def test_the_onboard_observer_is_replayed_for_comparison(hover) -> None:
    """With the design, the onboard observer runs on the log: the simulation logged its
    estimate, so the replay (same law, same inputs) must reproduce it once the different
    start is forgotten (the log has no position before the first frame; the simulator
    started from the true one): after 1.5 s within 1e-6 of the x3 swing per channel (y's
    observer, the slowest, still carries 1e-6 N of the start at 0.5 s; 2e-15 N at 1.5 s)."""
    r, ident = hover
    from aerobat.design.law.state import block

    logged = r.xhat[:, block("x3")]
    assert ident.observer_x3 is not None
    late = r.t >= 1.5
    swing = np.ptp(r.x3[late], axis=0)
    assert np.all(np.abs(ident.observer_x3[late] - logged[late]).max(axis=0) <= 1e-6 * np.maximum(swing, 1e-6))


# -- outputs ---------------------------------------------------------------------------------


def test_bounds_json_round_trips_and_the_design_stage_takes_it(hover, paper_bounds, tmp_path) -> None:
    """bounds.json is read back equal, marked measured with the logs, and run_design
    accepts it unchanged (the design certifies against the measured G_bar); identify.json
    carries the statistics, the scales, the sources and the bounds' digest."""
    _, ident = hover
    paths = ident.write(tmp_path)
    assert [p.name for p in paths] == ["bounds.json", "identify.json", "identify.png"]
    b = Bounds.load(tmp_path / "bounds.json")
    assert b == ident.bounds and b.provenance.kind == "measured"
    assert [rec.name for rec in b.provenance.logs] == ["simulation:hover"]
    design = run_design(b, DesignSpec())
    assert design.observer[0].spec.G_bar >= b.design_G_bar[0]
    data = json.loads((tmp_path / "identify.json").read_text())
    assert data["bounds_digest"] == b.digest()
    assert data["channels"]["x"]["peak"]["upper"] == ident.stats[0].peak.upper
    assert len(data["thrust_scales"]) == 6 and data["sources"][0]["format"] == "simulation"
    assert (tmp_path / "identify.png").stat().st_size > 50_000
    # model bounds carry no provenance table: their file is unchanged, and reads as model
    assert "provenance" not in paper_bounds.to_json()
    assert Bounds.from_json(paper_bounds.to_json()).provenance.kind == "model"


def test_a_bad_provenance_is_refused(hover) -> None:
    _, ident = hover
    data = ident.bounds.to_json()
    for bad, match in [
        ({"kind": "model", "logs": []}, "provenance.kind"),
        ({"kind": "measured", "logs": []}, "provenance.logs"),
        ({"kind": "measured", "logs": [{"name": "a.csv", "format": "motive-csv", "sha256": "xyz"}]}, "sha256"),
        (
            {"kind": "measured", "logs": [{"name": "a.csv", "format": "motive-csv", "sha256": "0" * 64, "x": 1}]},
            "unknown field",
        ),
    ]:
        with pytest.raises(ArtefactError, match=match):
            Bounds.from_json(data | {"provenance": bad})


def test_a_too_short_log_or_a_foreign_design_is_refused(hover, paper_model, paper_design, lumped_model) -> None:
    _, ident = hover
    log = ident.log
    short = dataclasses.replace(
        log,
        t=log.t[:100],
        y=log.y[:100],
        valid=log.valid[:100],
        u=log.u[:100],
        status=log.status[:100],
        gyro=log.gyro[:100],
        dt=log.dt[:100],
        ref=None if log.ref is None else log.ref[:100],
    )
    with pytest.raises(IdentificationError, match="identification needs more than"):
        identify(short, paper_model, design=paper_design, progress=False)
    with pytest.raises(IncompatibleDesign, match="was made for config"):
        identify(log, lumped_model, design=paper_design, progress=False)


def test_without_a_design_the_model_bounds_stand_in(hover, paper_model, paper_design) -> None:
    """identify(log, model) without a design runs the model's bounds stage for the trim and
    the model's G_bar (the default spec, which made paper_design): the same G_bar per
    channel as the design's, hence the same measured bounds; no observer replay."""
    _, ident = hover
    alone = identify(ident.log, paper_model, progress=False)
    assert alone.observer_x3 is None
    assert np.allclose(alone.model_G_bar, [ch.spec.G_bar for ch in paper_design.observer], rtol=1e-12)
    assert np.allclose(alone.bounds.design_G_bar, ident.bounds.design_G_bar, rtol=1e-9)
