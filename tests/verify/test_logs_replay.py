"""Logs the simulator writes in both formats, read back and replayed: noise, latency,
dropped frames, a degraded thruster; the generated C's own log replayed through the SIL;
a tampered thrust found at its row."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from aerobat.codegen.sil import CController
from aerobat.verify.logs.align import read_session
from aerobat.verify.logs.replay import CReplay, PythonReplay, replay
from aerobat.verify.logs.telemetry import first_data_line
from aerobat.verify.logs.writer import simulate_session, write_session
from aerobat.verify.scenario import Dropout, load_scenario
from aerobat.verify.simulate import Perturbation, Simulator

pytestmark = [pytest.mark.solver, pytest.mark.closed_loop]

F32 = 2.0**-24 + 5e-9  # float32 rounding, then the 9 significant digits it is written with
TOL = 1e-4  # N, replay's default tolerance


@pytest.fixture(scope="module")
def sim(paper_model, paper_design) -> Simulator:
    return Simulator.build(paper_model, paper_design)


def scenario(duration: float = 1.0, **sensors):
    base = load_scenario("hover")
    return dataclasses.replace(
        base, duration=duration, settle_time=0.5, sensors=dataclasses.replace(base.sensors, **sensors)
    )


CASES = {
    # name: (scenario, perturbation, Motive unit and rotation type)
    "noise": (scenario(), None, ("Meters", "Quaternion")),
    "latency": (scenario(mocap_latency=0.012), None, ("Millimeters", "ZYX")),
    "dropped frames": (
        dataclasses.replace(scenario(mocap_loss_probability=0.1), dropouts=(Dropout(0.3, 0.1),)),
        None,
        ("Centimeters", "XYZ"),
    ),
    "degraded thruster": (scenario(), Perturbation(thrust_scale=(1.0, 1.0, 0.6, 1.0, 1.0, 1.0)), ("Meters", "YXZ")),
}


@pytest.fixture(scope="module")
def runs(sim):
    return {name: sim.run(sc, perturbation=p) for name, (sc, p, _) in CASES.items()}


@pytest.mark.parametrize("name", list(CASES))
def test_simulated_session_round_trips_and_replays(name, sim, runs, tmp_path: Path) -> None:
    sc, _, (unit, rot) = CASES[name]
    r = runs[name]
    m, t = tmp_path / "take.csv", tmp_path / "telemetry.csv"
    log = write_session(r, sim.Ts, m, t, unit=unit, rotation_type=rot)
    back = read_session(m, t)
    # the telemetry holds the log within single precision
    for field in ("t", "u", "ref", "dt", "initial_pose", "gyro"):
        a, b = getattr(back, field), getattr(log, field)
        np.testing.assert_allclose(a, b, rtol=F32, atol=1e-30, err_msg=field)
    np.testing.assert_allclose(back.y, log.y, rtol=F32, atol=1e-30)  # NaN where not valid, on both
    assert np.array_equal(back.valid, log.valid) and np.array_equal(back.status, log.status)
    # the take: the frames the run's controller was given, found on its timeline
    s = sc.sensors
    mc = back.mocap
    assert mc is not None and mc.matched == 1.0
    # the freshest frame arrives after its latency, and at the latest one control period later
    assert s.mocap_latency - 1e-6 <= mc.offset <= s.mocap_latency + sim.Ts + 1e-6
    # Motive writes 6 decimals of its unit: the match is that close
    assert mc.residual <= 0.5e-6 * {"Meters": 1.0, "Centimeters": 1e-2, "Millimeters": 1e-3}[unit] * np.sqrt(3)
    # attitude at the frame times is the true one (6 decimals of a quaternion or of degrees)
    ok = mc.valid
    take_t = mc.t[ok] - mc.offset
    truth = np.column_stack([np.interp(take_t, r.t, r.x1[:, 3 + i]) for i in range(3)])
    assert np.abs(mc.attitude[ok] - truth).max() < 1e-5
    # the replayed Python law reproduces the logged thrusts
    res = replay(back, PythonReplay(sim.law, sim.design))
    assert not res.diverged and res.max_error.max() < 1e-5, res.summary()
    if name == "dropped frames":
        lost = [g for g in back.gaps if g.kind.startswith("dropped frames")]
        # the scheduled outage [0.3, 0.4) s: frames 72 .. 95 at 240 Hz (and maybe random ones next to it)
        assert any(g.start <= 0.3 + mc.offset + 1e-6 and g.end >= 0.4 + mc.offset - 1e-6 for g in lost), lost
        assert any(g.kind == "position not valid" and 0.3 < g.start < 0.4 for g in back.gaps)
        assert (~mc.valid).sum() >= 24  # the 24 frames of the outage at least
    if name == "degraded thruster":
        # the log is of the degraded plant: the commands differ from the nominal run's
        assert np.abs(r.u - runs["noise"].u).max() > 1e-3


def test_double_precision_replays_exactly(sim, runs, tmp_path: Path) -> None:
    r = runs["noise"]
    write_session(r, sim.Ts, tmp_path / "m.csv", tmp_path / "t.csv", precision="double", time_unit="s")
    back = read_session(tmp_path / "m.csv", tmp_path / "t.csv")
    np.testing.assert_array_equal(back.u, r.u)  # repr() round-trips a float64
    res = replay(back, PythonReplay(sim.law, sim.design))
    # CasADi's VM against the compiled tick of the run: the same doubles but for the order of
    # operations, which the allocation's free-set solve (ridge 1e-10 on a rank-deficient set,
    # design/law/allocation.py) amplifies by up to eps / ridge ~ 2e-6 relative
    assert res.max_error.max() < 1e-6


@pytest.fixture(scope="module")
def c_session(sim, paper_component, tmp_path_factory):
    """A log flown by the generated C (the component of the default design)."""
    folder = paper_component[1]
    r = sim.run(scenario(mocap_loss_probability=0.05), CController(folder))
    out = tmp_path_factory.mktemp("c_session")
    write_session(r, sim.Ts, out / "m.csv", out / "t.csv")
    return folder, out, r


def test_replay_of_the_generated_c_through_the_sil(sim, c_session) -> None:
    folder, out, _ = c_session
    log = read_session(out / "m.csv", out / "t.csv")
    res = replay(log, CReplay(folder))
    # the C's float32 thrusts written with 9 digits: back within one decimal rounding
    assert res.controller == "c" and not res.diverged
    assert res.max_error.max() <= TOL and res.max_error.max() < 1e-8, res.summary()
    assert len(res.status_mismatch) == 0
    # the double-precision law on the C's log: within the tolerance, not equal
    res_py = replay(log, PythonReplay(sim.law, sim.design))
    assert not res_py.diverged and 0 < res_py.max_error.max() < TOL


@pytest.mark.parametrize("delta", [1e-3, 5e-5])
def test_a_tampered_thrust_is_found_at_its_row(sim, c_session, tmp_path: Path, delta: float) -> None:
    folder, out, _ = c_session
    lines = (out / "t.csv").read_text().splitlines()
    first = first_data_line(out / "t.csv")
    header = lines[first - 2].split(",")
    j = header.index("f3 [N]")
    row = 400
    cells = lines[first - 1 + row].split(",")
    logged = float(cells[j]) + delta
    cells[j] = f"{logged:.9g}"
    lines[first - 1 + row] = ",".join(cells)
    tampered = tmp_path / "t.csv"
    tampered.write_text("\n".join(lines) + "\n")
    log = read_session(out / "m.csv", tampered)
    res = replay(log, CReplay(folder), first_line=first_data_line(tampered))
    if delta < TOL:
        assert not res.diverged
        return
    d = res.first_divergence
    assert d is not None and (d.row, d.thruster, d.line) == (row, 3, first + row)
    assert d.logged == pytest.approx(logged) and d.error == pytest.approx(delta, rel=1e-3)
    assert d.time == pytest.approx(row * sim.Ts)


def test_simulate_session_sets_the_lab_options(sim, tmp_path: Path) -> None:
    m, t = tmp_path / "m.csv", tmp_path / "t.csv"
    r, _ = simulate_session(
        sim, scenario(0.6), m, t, noise=False, latency=0.008, loss_probability=0.2,
        dropouts=(Dropout(0.2, 0.05),), thrust_scale=(1.0, 0.5, 1.0, 1.0, 1.0, 1.0), unit="Millimeters",
    )  # fmt: skip
    s = r.scenario.sensors
    assert (s.noise, s.mocap_latency, s.mocap_loss_probability) == (False, 0.008, 0.2)
    back = read_session(m, t)
    mc = back.mocap
    assert 0.008 - 1e-6 <= mc.offset <= 0.008 + sim.Ts + 1e-6
    # noise off: frame j is the true position at j / rate (to Motive's 6 decimals of a millimetre;
    # the frame times, not the file's 6-decimal time column)
    ok = mc.valid
    tf = np.arange(len(mc.t))[ok] / s.mocap_rate
    truth = np.column_stack([np.interp(tf, r.t, r.x1[:, i]) for i in range(3)])
    assert np.abs(mc.position[ok] - truth).max() < 1e-8
    # a fifth of the frames lost at random, plus the 12 of the outage (240 Hz x 0.05 s)
    lost = 1.0 - mc.valid.mean()
    assert 0.15 < lost < 0.35, lost
    assert not replay(back, PythonReplay(sim.law, sim.design)).diverged


def test_alignment_without_exact_matches_finds_the_latency(sim, runs, tmp_path: Path) -> None:
    """A take exported coarser than the positions the controller got (2 decimals of a
    millimetre, 5 um: beyond the 2 um match): the offset comes from the least-squares lag."""
    r = runs["latency"]  # 12 ms
    m, t = tmp_path / "m.csv", tmp_path / "t.csv"
    write_session(r, sim.Ts, m, t, unit="Millimeters", digits=2)
    mc = read_session(m, t).mocap
    assert mc is not None and mc.matched < 0.5
    print(f"matched {mc.matched:.2f}, offset {mc.offset * 1e3:.4f} ms, residual {mc.residual:.2e} m")
    # the held take fits at the latency, to within the tick/frame phase (1/6000 s, the
    # coarsest common step of 2 ms and 1/240 s) and the grid's 1/64 frame
    assert abs(mc.offset - 0.012) <= 1 / 6000 + 1 / (64 * 240) + 1e-9, mc.offset
    assert mc.residual < 1e-5  # the 5 um rounding, not a frame off (the frames' noise is 0.3 mm)


def test_a_log_flown_with_the_swing_damper_replays(paper_model, paper_design, tmp_path: Path) -> None:
    """The damper on (K = 15, 1, 1), flown by the generated C (law and aerobat_swing): the
    telemetry's r'' columns hold the reference as passed to aerobat_thrust, after the damper
    (docs/flight_logs.md), so the replay of the C reproduces the log to its 9 digits and the
    double law stays within the tolerance. The same log with the damper's accelerations
    taken out of r'' (the reference before aerobat_swing) diverges: the replay needs them."""
    from tests_helpers import with_swing_damper

    from aerobat.codegen.esp_idf import build_component, write_component

    design = with_swing_damper(paper_design, 15.0, 1.0, 1.0)
    sim = Simulator.build(paper_model, design)
    folder = tmp_path / "fw"
    write_component(build_component(paper_model, design, "host", law=sim.law), folder)
    r = sim.run(scenario(mocap_loss_probability=0.05), CController(folder))
    write_session(r, sim.Ts, tmp_path / "m.csv", tmp_path / "t.csv")
    log = read_session(tmp_path / "m.csv", tmp_path / "t.csv")
    added = log.ref[:, 15:18]
    assert np.all(np.abs(added).max(axis=0) > 0.02)  # the damper's r'' [rad/s^2] is in the log (yaw: K = 1 1/s)
    res = replay(log, CReplay(folder))
    assert not res.diverged and res.max_error.max() < 1e-8, res.summary()
    assert len(res.status_mismatch) == 0
    res_py = replay(log, PythonReplay(sim.law, sim.design))
    assert not res_py.diverged, res_py.summary()
    before = dataclasses.replace(log, ref=np.hstack([log.ref[:, :15], np.zeros_like(added)]))
    assert replay(before, CReplay(folder)).diverged
