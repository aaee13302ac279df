"""The swing damper in the generated C (include/aerobat_swing.h, src/aerobat_swing.c):
its coefficients and gains against the design, its outputs against the NumPy damper
(double), the harness's vectors on the host and on the emulated Cortex-M4F, and the
closed loop on the default preset flown by the C (law and damper) against the Python."""

from __future__ import annotations

import dataclasses
import json
import re
import subprocess

import numpy as np
import pytest
from test_firmware_targets import require
from tests_helpers import with_swing_damper

from aerobat.codegen import targets as T
from aerobat.codegen.abi import STRICT
from aerobat.codegen.esp_idf import build_component, json_floats, write_component
from aerobat.codegen.sil import CController
from aerobat.design.law import swing as sw

pytestmark = [pytest.mark.solver, pytest.mark.cross_compiler]

#: the gains of tests/verify/test_swing.py's 60 s hover (roll, pitch, yaw) [1/s]
GAINS = (15.0, 1.0, 1.0)
#: the C against the NumPy damper (double), relative to each channel's peak. The float
#: coefficients move the rate filter's poles, whose distance from z = 1 (1 + a1 + a2 =
#: 0.0038) sets its gain below w_f: by 5.6e-6 relative (the first notch's by 5.4e-6); the
#: float rounding of each period's state (6e-8) is amplified by up to 1 / (1 + a1 + a2) =
#: 265, 1.6e-5. Measured: 8e-6 on roll and yaw, 2.4e-5 on pitch (four sections); the
#: tolerance leaves 4x.
REL_TOL = 1e-4


@pytest.fixture(scope="module")
def damped(paper_model, paper_design, tmp_path_factory):
    """(Component, folder, design) of the default preset with the damper on (GAINS)."""
    design = with_swing_damper(paper_design, *GAINS)
    comp = build_component(paper_model, design)
    folder = tmp_path_factory.mktemp("damped")
    write_component(comp, folder)
    return comp, folder, design


@pytest.fixture(scope="module")
def undamped(paper_model, paper_design, tmp_path_factory):
    """(Component, folder, design) of the default preset with every damper gain 0."""
    design = with_swing_damper(paper_design, 0.0, 0.0, 0.0)
    comp = build_component(paper_model, design)
    folder = tmp_path_factory.mktemp("undamped")
    write_component(comp, folder)
    return comp, folder, design


def _floats_in(text: str, name: str) -> np.ndarray:
    body = re.search(rf"{name}\[[^=]*= \{{(.*?)\}};", text, re.S).group(1)  # type: ignore[union-attr]
    return np.array([float(v.strip("{} F")) for v in body.replace("}", "").replace("{", "").split(",")])


def test_the_generated_coefficients_and_gains_are_the_designs(damped, paper_model) -> None:
    """Each float literal of aerobat_swing.c is float32 of the double coefficient of
    swing.filter_coefficients (the NumPy damper's own), the gains those of the spec."""
    comp, _, design = damped
    src, hdr = comp.files["src/aerobat_swing.c"], comp.files["include/aerobat_swing.h"]
    f = sw.filter_coefficients(design.spec.swing_rate_bandwidth, design.sample_time, paper_model.config.gait.frequency)
    f32 = lambda v: np.asarray(v, float).astype(np.float32)  # noqa: E731
    np.testing.assert_array_equal(f32(_floats_in(src, "RATE_B")), f32(f.rate[0]))
    np.testing.assert_array_equal(f32(_floats_in(src, "RATE_A")), f32(f.rate[1][1:]))
    np.testing.assert_array_equal(f32(_floats_in(src, "NOTCH_B")), f32(np.concatenate([b for b, _ in f.notches])))
    np.testing.assert_array_equal(f32(_floats_in(src, "NOTCH_A")), f32(np.concatenate([a[1:] for _, a in f.notches])))
    for axis, k in zip(("ROLL", "PITCH", "YAW"), GAINS, strict=True):
        assert float(re.search(rf"#define AEROBAT_SWING_GAIN_{axis} (\S+)F ", hdr).group(1)) == k  # type: ignore[union-attr]
    assert f"#define AEROBAT_SWING_NOTCHES {len(sw.NOTCH_HARMONICS)} " in hdr
    assert "#define AEROBAT_SWING_ON 1 " in hdr
    # r'' of the guard's roll, pitch, yaw in ref = (r, r', r''): 2 NG + CHANNELS
    assert (
        [int(v) for v in re.findall(r"#define DDREF_\w+ (\d+)", src)] == [12 + c for c in sw.CHANNELS] == [15, 16, 17]
    )


def test_the_c_damper_matches_the_numpy_one(damped) -> None:
    """20,000 periods (40 s) of hover-like relative angles (a 2 Hz roll swing, the wingbeat's
    0.15 rad of pitching, the markers' noise) with 1 % of the frames not valid and five NaN
    frames: the same status bits every period, the accelerations within REL_TOL of each
    channel's peak, always finite."""
    comp, folder, design = damped
    c = CController(folder)
    assert c.damper is c.swing_damper and np.array_equal(c.damper.gains, GAINS)
    py = sw.SwingDamper.from_spec(design.spec, json.loads(comp.files["manifest.json"])["swing"]["gait_frequency_hz"])
    assert py is not None
    rng = np.random.default_rng(3)
    n, Ts = 20000, design.sample_time
    t = np.arange(n) * Ts
    wg = 2 * np.pi * py.gait_frequency
    ang = np.column_stack(
        [
            0.01 * np.sin(2 * np.pi * 2.03 * t),
            -0.036 + 0.15 * np.sin(wg * t) + 0.02 * np.sin(wg / 2 * t),
            0.005 * np.sin(2 * np.pi * 3.47 * t),
        ]
    ) + rng.uniform(-0.0035, 0.0035, (n, 3))
    ang = ang.astype(np.float32).astype(float)  # what the firmware gets
    ang[rng.integers(n, size=5), 0] = np.nan
    valid = rng.random(n) > 0.01
    out_c, out_py = np.empty((n, 3)), np.empty((n, 3))
    for k in range(n):
        out_c[k] = c.damper.add_to(np.zeros(18), ang[k], bool(valid[k]))
        out_py[k] = py.add_to(np.zeros(18), ang[k], bool(valid[k]))
        assert c.damper.status == py.status, k
    assert np.all(np.isfinite(out_c))
    peak = np.abs(out_py).max(axis=0)
    assert np.all(peak > 0.1)  # every channel moved (rad/s^2)
    err = np.abs(out_c - out_py).max(axis=0)
    assert np.all(err <= REL_TOL * peak), (err / peak).tolist()


def test_with_its_gains_0_the_module_leaves_ref_unchanged(undamped) -> None:
    """A design with the damper off: aerobat_swing is generated all the same and returns
    its input checks with AEROBAT_SWING_OFF, ref bit for bit as given; the controller has
    no damper then (the simulator adds nothing)."""
    comp, folder, _ = undamped
    assert "#define AEROBAT_SWING_ON 0 " in comp.files["include/aerobat_swing.h"]
    c = CController(folder)
    assert c.damper is None
    rng = np.random.default_rng(0)
    for k in range(200):
        ref = rng.normal(0, 1, 18).astype(np.float32).astype(float)
        angles = rng.normal(0, 0.05, 3) if k % 7 else np.array([np.nan, 5.0, 0.0])
        out, status = c.swing(angles, k % 5 != 0, ref)
        assert np.array_equal(out, ref)
        assert status == sw.STATUS_OFF | sw.input_status(angles, k % 5 != 0)


def _harness_output(folder, tmp_path) -> str:
    exe = tmp_path / "harness"
    subprocess.run(
        ["gcc", *STRICT, "-O2", f"-I{folder}/include", f"-I{folder}/src", f"-I{folder}/test",
         *(str(folder / s) for s in T.SOURCES), str(folder / "test/test_main.c"), "-lm", "-o", str(exe)],
        check=True, capture_output=True, text=True,
    )  # fmt: skip
    r = subprocess.run([str(exe)], capture_output=True, text=True, timeout=60)
    assert r.returncode == 0 and r.stdout.strip().endswith("bad 0"), r.stdout[-800:]
    return r.stdout


def _check_vectors(comp, out: str) -> None:
    """The harness's swing lines against the vectors' double reference (the status bits
    exactly: the harness counts a mismatch as bad), its thrusts within the SIL's 1e-4 N."""
    cases = comp.vectors["cases"]
    got = T.parse_swing(out)
    assert len(got) == len(cases)
    ref_dd = np.array([c["ref"][15:18] for c in cases])
    peak = np.abs(ref_dd - np.array([c["ref_in"][15:18] for c in cases])).max(axis=0)
    assert np.all(peak > 0.05)  # the damper moved every channel
    err = np.abs(np.array([g[0] for g in got]) - ref_dd).max(axis=0)
    # REL_TOL of the damper's peak plus the float rounding of ref_in itself (|ref| < 1)
    assert np.all(err <= REL_TOL * peak + 1e-7), err.tolist()
    assert [g[1] for g in got] == [c["swing_status"] for c in cases]
    statuses = {c["swing_status"] for c in cases}
    assert {sw.STATUS_NOT_VALID, sw.STATUS_REJECTED, sw.STATUS_STARTED, 0} <= statuses
    du = max(np.abs(np.array(u) - c["u"]).max() for (u, _), c in zip(T.parse_harness(out), cases, strict=True))
    assert du <= 1e-4, du


def test_the_harness_runs_the_damper_on_the_vectors(damped, tmp_path) -> None:
    comp, folder, _ = damped
    vec = json.loads((folder / "test_vectors.json").read_text())
    angles = np.array([json_floats(c["angles"]) for c in vec["cases"]])
    assert np.isnan(angles).any() and np.isinf(angles).any() and (np.abs(angles[np.isfinite(angles)]) > np.pi).any()
    _check_vectors(comp, _harness_output(folder, tmp_path))


def test_the_emulated_cortex_m4f_runs_the_damper_on_the_vectors(damped, tmp_path) -> None:
    require(T.ARM_CC, T.QEMU)
    comp, folder, _ = damped
    rc, out = T.run_qemu(T.build_arm_harness(folder, tmp_path / "h.elf"))
    assert rc == 0 and out.strip().endswith("bad 0"), out[-500:]
    _check_vectors(comp, out)


def test_the_sanitized_fuzz_feeds_the_damper_bad_angles(damped, tmp_path) -> None:
    """ASan + UBSan, 20,000 fuzz periods of the damped component: random, NaN/Inf and
    beyond-pi angles, random validity; what the damper adds and its state stay finite."""
    _, folder, _ = damped
    exe = tmp_path / "fuzz"
    subprocess.run(
        ["gcc", *STRICT, "-O1", "-g", "-fsanitize=address,undefined", "-fno-sanitize-recover=all",
         "-DAEROBAT_FUZZ=20000", f"-I{folder}/include", f"-I{folder}/src", f"-I{folder}/test",
         *(str(folder / s) for s in T.SOURCES), str(folder / "test/test_main.c"), "-lm", "-o", str(exe)],
        check=True, capture_output=True, text=True,
    )  # fmt: skip
    r = subprocess.run([str(exe)], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0 and "fuzz 20000 steps" in r.stdout and r.stdout.strip().endswith("bad 0"), r.stdout[-800:]
    assert "runtime error" not in r.stderr and "AddressSanitizer" not in r.stderr


@pytest.mark.slow
@pytest.mark.closed_loop
def test_the_c_flies_the_default_preset_with_the_damper_as_the_python_law(paper_model, paper_design) -> None:
    """hover, 3 s, default preset, K = 15, 1, 1: the generated C (law and aerobat_swing)
    against the Python law with the NumPy damper. The thrusts within the SIL limit of the
    test vectors, 1e-4 N (tests/codegen/test_codegen.py; measured 6.0e-7 N over the 3 s:
    the loop does not amplify the float rounding that far), and the reference each law was
    given within float rounding of the damper's peak."""
    from aerobat.verify.scenario import load_scenario
    from aerobat.verify.simulate import Simulator

    model, design = paper_model, paper_design
    design = with_swing_damper(design, *GAINS)
    sim = Simulator.build(model, design)
    c = CController.from_law(model, design, sim.law)
    sc = dataclasses.replace(load_scenario("hover"), duration=3.0)
    r_py, r_c = sim.run(sc), sim.run(sc, c)
    assert np.abs(r_py.u - r_c.u).max() <= 1e-4
    added = r_py.ref_law[:, 15:18]
    peak = np.abs(added).max(axis=0)
    assert np.all(peak > 0.02)  # the damper acted on every channel [rad/s^2] (yaw: K = 1 1/s)
    assert np.all(np.abs(r_c.ref_law[:, 15:18] - added).max(axis=0) <= REL_TOL * peak)


def test_a_controller_without_the_designs_damper_is_refused(damped, paper_model, undamped) -> None:
    """The simulator flies the damper of its controller: a component generated with the
    damper off flying a design with it on would silently drop it, so the run refuses."""
    from aerobat.verify.scenario import load_scenario
    from aerobat.verify.simulate import SimulationError, Simulator

    _, _, design = damped
    sim = Simulator.build(paper_model, design)
    with pytest.raises(SimulationError, match=r"swing damper has gains \[0.0, 0.0, 0.0\] 1/s, the design's spec \[15"):
        sim.run(dataclasses.replace(load_scenario("hover"), duration=0.1), CController(undamped[1]))
    r = sim.run(dataclasses.replace(load_scenario("hover"), duration=0.1))  # its own (Python) controller: the damper
    assert np.any(r.ref_law[:, 15:18] != 0)
