"""Generated C (codegen/): single precision, strict host build, software in the loop,
sanitizers and fuzzing, golden files. Cross-compilation and the emulated MCU are in
tests/codegen/test_firmware_targets.py."""

from __future__ import annotations

import ctypes
import json
import re
import subprocess
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from tests_helpers import double_symbols

from aerobat.codegen.abi import SOURCES, STRICT
from aerobat.codegen.casadi_c import (
    constant_divisors,
    count_divisions,
    direct_io,
    float_literal,
    floatify,
    in_place_safe,
)
from aerobat.codegen.esp_idf import onboard_law
from aerobat.codegen.sil import CController
from aerobat.design.law import NX, STATUS_THRUST_FALLBACK
from aerobat.symbolic import coordinates as co

pytestmark = pytest.mark.solver


def test_float_pass_maps_math_literals_and_constant_divisions() -> None:
    src = "a=sin(b)/2.0000000000000000e+00; c=fmax(a,1.); d=casadi_sq(x)/e; f=atan2(a, 3.4999999999999998e-01);"
    out = floatify(src)
    assert out == "a=sinf(b)*0.5F; c=fmaxf(a,1.0F); d=casadi_sq(x)/e; f=atan2f(a, 0.35F);"
    assert count_divisions("x = y / z; /* a/b */ // c/d\n") == 1
    assert float(float_literal(0.1)[:-1]) == pytest.approx(0.1, rel=1e-7)
    assert np.float32(float(float_literal(1 / 3)[:-1])) == np.float32(1 / 3)  # shortest round-trip


def test_a_division_by_a_variable_holding_a_literal_becomes_a_multiplication() -> None:
    """CasADi's ``a17=2.0F; a16=(a16/a17);`` (h^2 / 2 of the observer): the division goes,
    until the variable is assigned something else, and per function."""
    src = (
        "static int casadi_f0(x) {\n  a17=2.0F;\n  a16=(a16/a17);\n  a17=(a1+a2);\n  a3=(a3/a17);\n}\n"
        "static int casadi_f1(x) {\n  a4=(a4/a17);\n}"
    )
    out = constant_divisors(src)
    assert "a16=(a16*0.5F);" in out and "a3=(a3/a17);" in out and "a4=(a4/a17);" in out
    assert count_divisions(out) == count_divisions(src) - 1


def test_null_checks_on_arguments_and_results_are_dropped() -> None:
    src = "  a01=arg[3]? arg[3][12] : 0;\n  if (res[1]!=0) res[1][0]=a01;"
    assert direct_io(src) == "  a01=arg[3][12];\n  res[1][0]=a01;"


def test_in_place_check_finds_a_read_after_the_same_entry_was_written(paper_component) -> None:
    """aerobat_step passes the state's xhat as the observer's argument and result: safe
    when no entry is read after that entry of the result was written. A read of entry 2
    after res[0][2] was written is found; reads of other entries, or of the same one
    before, are not; the generated observer passes."""
    head = "/* f:(x[3])->(y[3]) */\nstatic int casadi_f0(const casadi_real** arg) {\n"
    ok = head + "  a0=arg[0][2];\n  res[0][2]=a0;\n  a1=arg[0][1];\n  res[0][0]=a1;\n}\n"
    bad = head + "  a0=arg[0][1];\n  res[0][2]=a0;\n  a1=arg[0][2];\n  res[0][0]=a1;\n}\n"
    assert in_place_safe(ok, "f", 0, 0)
    assert not in_place_safe(bad, "f", 0, 0)
    assert in_place_safe(bad, "f", 1, 0)  # another argument: no conflict
    comp, _ = paper_component
    assert in_place_safe(comp.files["src/aerobat_gen.c"], "aerobat_gen_observe", 0, 0)
    assert "res[0] = s->xhat;" in comp.files["src/aerobat_guard.c"]


def test_the_allocation_bound_and_table_are_what_the_firmware_runs(paper_component, paper_model, paper_design) -> None:
    """The C loop runs at most ALLOC_STEPS = the number of thrusters (the bound of
    BoundedAllocation, which the Python law runs in full) with the solve gains of
    ALLOC_K: the law's table, row k the free set of the bits of k, in float."""
    comp, _ = paper_component
    src = comp.files["src/aerobat_guard.c"]
    law = onboard_law(paper_model, paper_design)
    n = len(paper_model.config.thrusters)
    assert int(re.search(r"#define ALLOC_STEPS (\d+)", src).group(1)) == n == law.allocation.iterations  # type: ignore[union-attr]
    assert re.search(r"for \(k = 0; k < ALLOC_STEPS && !\(done > 0\.5F\); \+\+k\)", src)
    body = src[src.index("ALLOC_K[1 << AEROBAT_NU]") :]
    body = body[body.index("{") + 1 : body.index("};")]
    rows = re.findall(r"\{([^{}]*)\}", body)
    table = np.array([[float(v.strip().rstrip("F")) for v in r.split(",")] for r in rows])
    np.testing.assert_array_equal(table.astype(np.float32), law.allocation.table().astype(np.float32))
    assert table.shape == (2**n, n * law.thrust_pre.size_out(2)[0])
    # the row the step reads is the set index of pre and step, sum 2^j free_j, as bits
    assert "free_set = (unsigned)set;" in src and "const float *K = ALLOC_K[fr];" in src
    rng = np.random.default_rng(0)
    for case in comp.vectors["cases"][:16]:
        _, free, ws, _, _, idx = (np.array(v).ravel() for v in law.thrust_pre(case["xhat"], case["ref"]))
        assert idx[0] == sum(2**j for j in range(n) if free[j] > 0.5)
        f = rng.uniform(law.params.f_min, law.params.f_max)
        _, free_next, _, idx_next = (np.array(v).ravel() for v in law.thrust_step(f, free, ws, table[int(idx[0])]))
        assert idx_next[0] == sum(2**j for j in range(n) if free_next[j] > 0.5)


def test_the_apis_offsets_and_sizes_are_the_laws(paper_component) -> None:
    """The blocks of x̂ the hand-written API addresses (the disturbance estimate, its
    low-passed copy, the integral) and the sizes of its pose and reference are filled in
    from the law's state layout (design/law/state.py), not written in the template."""
    from aerobat.design.law.state import NG, block

    comp, _ = paper_component
    guard, header = comp.files["src/aerobat_guard.c"], comp.files["include/aerobat_guard.h"]
    for name, key in (("X3", "x3"), ("XBAR3", "xbar3"), ("XINT", "xint")):
        assert re.search(rf"^#define {name} {block(key).start}\b", guard, re.M), name
    assert re.search(rf"^#define AEROBAT_NY {NG}\b", header, re.M)
    assert re.search(rf"^#define AEROBAT_NREF {3 * NG}\b", header, re.M)
    assert "return &s->xhat[X3];" in guard and "s->xhat[XBAR3 + k] = TRIM_X3[k];" in guard


def test_init_keeps_out_of_range_pose_entries_out_of_the_estimate(c_controller, paper_design) -> None:
    """aerobat_init: a NaN, infinite or out-of-range entry (|position| > position_range,
    |angle| > pi) takes the trim's pose; the others are taken as given."""
    c = c_controller
    c.lib.aerobat_init.argtypes = [ctypes.POINTER(c.State), ctypes.POINTER(ctypes.c_float)]
    trim = np.array(paper_design.trim.q_f)[co.GUARD_IN_FREE]
    pose = np.array([0.01, 1e30, np.nan, 0.02, 4.0, -np.inf], np.float32)
    c._y[:] = pose
    c.lib.aerobat_init(c._state_p, c._y_p)
    expect = np.where([True, False, False, True, False, False], pose, trim)
    np.testing.assert_allclose(c.xhat[:6], expect.astype(np.float32), rtol=0, atol=0)


def test_every_generated_file_has_the_banner(paper_component, paper_model) -> None:
    comp, _ = paper_component
    for rel, text in comp.files.items():
        if rel.endswith((".c", ".h")):
            assert text.startswith("/* Generated by aerobat"), rel
            assert paper_model.config.digest() in text.splitlines()[0], rel
        elif rel.endswith((".txt", ".yml")):
            assert "Generated by aerobat" in text.splitlines()[0], rel


def test_host_build_is_warning_free_and_references_no_double_routine(paper_component, paper_design, tmp_path) -> None:
    _, folder = paper_component
    names: list[str] = []
    for src in SOURCES:
        obj = tmp_path / (Path(src).stem + ".o")
        subprocess.run(
            ["gcc", *STRICT, "-O2", "-c", f"-I{folder}/include", f"-I{folder}/src", str(folder / src), "-o", str(obj)],
            check=True,
            capture_output=True,
            text=True,
        )
        nm = subprocess.run(["nm", "-u", str(obj)], check=True, capture_output=True, text=True).stdout
        names += [line.split()[-1] for line in nm.splitlines() if line.strip()]
    assert double_symbols(names) == [], names
    # the check can see math calls at all: the float calls the law makes (the norm's sqrt,
    # the angle wrap's floor); the attitude's sines and cosines are the half-angle
    # polynomials (design.law.ops.sin_cos), the tilt's asin and atan odd polynomials on
    # the default tilt limit (design.law.thrust.tilt), no library call. The rows of g the
    # design keeps exact (the default design: roll and yaw, tests/design/test_simplify.py)
    # are the model's own expressions, with the library's single-precision sines and cosines
    assert {"sqrtf", "floorf"} <= set(names), names
    assert not {"asinf", "atanf"} & set(names), names
    trig = {"sinf", "cosf", "sincosf"} & set(names)
    assert bool(trig) == ("exact" in paper_design.g_uses), (trig, paper_design.g_uses)


def test_no_heap_no_static_mutable_state(paper_component) -> None:
    comp, _ = paper_component
    for rel in SOURCES:
        code = re.sub(r"/\*.*?\*/", "", comp.files[rel], flags=re.S)
        assert not re.search(r"\b(malloc|calloc|realloc|free)\s*\(", code), rel
        for m in re.finditer(r"^\s*static\s+(?!const\b|int casadi_f|int is_finite|uint32_t rnd)[^(]*[;=]", code, re.M):
            pytest.fail(f"{rel}: static mutable variable: {m.group(0).strip()}")


@pytest.fixture(scope="module")
def c_controller(paper_component):
    """The component compiled once for the module's ctypes tests (each sets its state)."""
    return CController(paper_component[1])


def _reference_with(law, case, u):
    y = np.array([np.nan if v is None else v for v in case["y"]])
    valid = [(case["valid_mask"] >> k) & 1 for k in range(6)]
    return law.next_estimate(case["xhat"], case["ref"], u, y, valid, case["dt"])


def test_software_in_the_loop_matches_the_reference_on_the_vectors(
    paper_component, c_controller, paper_model, paper_design
) -> None:
    """Single precision against the double reference. Thrust: within 1e-4 N (measured
    1.7e-7 N: float rounding, eps 6e-8, through about 2,000 operations; the allocation's
    active-set decisions are the same in both on these vectors). Estimate: the
    observer run in double with the C's own thrust, relative 1e-4 (its discrete gains, up
    to 545 N per metre of innovation on x_3, amplify the rounding of the innovation)."""
    comp, _ = paper_component
    law = onboard_law(paper_model, paper_design)
    c = c_controller
    du, dx = [], []
    for case in comp.vectors["cases"]:
        c.set_xhat(case["xhat"])
        u, _ = c.thrust(np.array(case["ref"]))
        du.append(np.abs(u - case["u"]).max())
        y = np.array([np.nan if v is None else v for v in case["y"]])
        st = c.step(y, case["valid_mask"], case["dt"])
        ref_x, ref_st = _reference_with(law, case, u.astype(np.float32).astype(float))
        dx.append((np.abs(c.xhat - ref_x) / (np.abs(ref_x) + 1e-2)).max())
        assert st == ref_st, case
    assert max(du) <= 1e-4, max(du)
    assert max(dx) <= 1e-4, max(dx)


@pytest.mark.closed_loop
def test_the_c_controller_in_the_closed_loop_gives_the_same_hover(c_controller, paper_model, paper_design) -> None:
    """Hover, 6 s: the C controller instead of the Python one changes each axis' RMS error
    by less than 15 % (or 0.5 mm / 0.05 deg): the loop amplifies float rounding through
    saturation and noise into different but statistically equal trajectories."""
    import dataclasses

    from aerobat.verify.results import metrics
    from aerobat.verify.scenario import load_scenario
    from aerobat.verify.simulate import Simulator

    sim = Simulator.build(paper_model, paper_design)
    sc = dataclasses.replace(load_scenario("hover"), duration=6.0)
    mp = metrics(sim.run(sc), paper_design)
    mc = metrics(sim.run(sc, c_controller), paper_design)
    for ax, v in mp["tracking"].items():
        floor = 5e-4 if v["unit"] == "m" else np.radians(0.05)
        assert abs(mc["tracking"][ax]["rms"] - v["rms"]) <= max(0.15 * v["rms"], floor), ax
    assert mc["thrust"]["largest_excursion_outside_limits"] <= 1e-7  # float32 rounding of the limits


def test_sanitizers_and_fuzzing_of_the_c_api(paper_component, tmp_path) -> None:
    """ASan + UBSan build of the harness: the vectors and 20,000 random steps with NaN,
    Inf, huge values, random validity and dt; no report, thrusts finite and in limits."""
    _, folder = paper_component
    exe = tmp_path / "fuzz"
    subprocess.run(
        [
            "gcc", *STRICT, "-O1", "-g", "-fsanitize=address,undefined", "-fno-sanitize-recover=all",
            "-DAEROBAT_FUZZ=20000", f"-I{folder}/include", f"-I{folder}/src", f"-I{folder}/test",
            *(str(folder / s) for s in SOURCES), str(folder / "test/test_main.c"),
            "-lm", "-o", str(exe),
        ],
        check=True, capture_output=True, text=True,
    )  # fmt: skip
    r = subprocess.run([str(exe)], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-2000:]
    assert "fuzz 20000 steps" in r.stdout and r.stdout.strip().endswith("bad 0")
    assert "runtime error" not in r.stderr and "AddressSanitizer" not in r.stderr


FLOATS = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True, width=32),
    st.floats(-1.0, 1.0, width=32),
    st.sampled_from([0.0, 1e30, -1e30, float("nan"), float("inf")]),
)


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(
    xhat=st.lists(FLOATS, min_size=NX, max_size=NX),
    ref=st.lists(FLOATS, min_size=18, max_size=18),
    y=st.lists(FLOATS, min_size=6, max_size=6),
    mask=st.integers(0, 63),
    dt=FLOATS,
)
def test_fuzz_through_ctypes_never_gives_a_bad_thrust(c_controller, paper_config, xhat, ref, y, mask, dt) -> None:
    lo = np.array([t.f_min for t in paper_config.thrusters], np.float32)
    hi = np.array([t.f_max for t in paper_config.thrusters], np.float32)
    c = c_controller
    c.set_xhat(np.array(xhat))
    u, _ = c.thrust(np.array(ref))
    assert np.all(np.isfinite(u)) and np.all(u >= lo) and np.all(u <= hi)
    c.step(np.array(y), mask, dt)
    assert np.all(np.isfinite(c.xhat))


def test_vectors_file_is_valid_json_with_reference_outputs(paper_component) -> None:
    _, folder = paper_component
    vec = json.loads((folder / "test_vectors.json").read_text())
    assert vec["n"] == len(vec["cases"]) >= 32
    assert {"xhat", "ref", "y", "valid_mask", "dt", "u", "xhat_next"} <= set(vec["cases"][0])
    assert any(c["dt"] <= 0 for c in vec["cases"]) and any(None in c["y"] for c in vec["cases"])


def test_the_api_passes_the_work_the_generated_c_reports(paper_component) -> None:
    """The work arrays of aerobat_thrust and aerobat_step are sized from the generated
    functions' own *_work (CasADi keeps the work of these SX functions in local scalars:
    sz_w 0, no array), not from Function.sz_w(), the count of those scalars."""
    comp, _ = paper_component
    manifest = json.loads(comp.files["manifest.json"])
    src = comp.files["src/aerobat_gen.c"]
    for name, w in manifest["work"].items():
        assert f"if (sz_w) *sz_w = {w['sz_w']};" in src.split(f"int {name}_work(")[1].split("}")[0]
        assert manifest["work_scalars"][name] > 0
    guard = comp.files["src/aerobat_guard.c"]
    thrust_w = max(w["sz_w"] for k, w in manifest["work"].items() if k.startswith("aerobat_gen_thrust"))
    assert f"#define THRUST_SZ_W {thrust_w}\n" in guard
    assert f"#define OBSERVE_SZ_W {manifest['work']['aerobat_gen_observe']['sz_w']}\n" in guard
    assert "#define NR 5 " in guard  # the cascaded law's rows: x force, lift, three moments


def test_the_generated_c_keeps_only_what_the_component_calls(paper_component) -> None:
    """CasADi's standard API (checkout, sparsity, names, ...) is stripped
    (codegen/casadi_c.py, strip_api): the entry points the component's API calls and their
    ``*_work`` (read at generation) stay, in the source and the header."""
    comp, _ = paper_component
    src, hdr = comp.files["src/aerobat_gen.c"], comp.files["src/aerobat_gen.h"]
    parts = ("thrust_pre", "thrust_post", "observe")
    entries = [f"aerobat_gen_{n}" for n in parts]
    exported = re.findall(r"^CASADI_SYMBOL_EXPORT [^\n(]*?\b(\w+)\(", src, re.M)
    assert sorted(exported) == sorted(entries + [f"{e}_work" for e in entries])
    declared = re.findall(r"^\w[^\n(]*?\b(aerobat_gen_\w+)\(", hdr, re.M)
    assert sorted(declared) == sorted(exported)
    for gone in ("_checkout(", "_sparsity_in(", "_name_in(", "_work_bytes(", "casadi_int_size(", "casadi_s0["):
        assert gone not in src and gone not in hdr, gone


def test_the_firmware_estimate_stays_within_its_limits(c_controller, paper_model, paper_design) -> None:
    """The C state from aerobat_init, then 20,000 periods of random input (references
    and measurements up to 30 m or rad, NaN and out-of-range measurements, random validity,
    dt from -1 to 0.1 s beyond dt_max; every other block of 1,000 periods measurements that
    push x_3 and xbar_3 to their limits): every entry of x_1, x_2, x_3 and of the unclamped
    xbar_3 (design/law/observe.py, FILTER_BOUND) stays within estimate limits of the law
    (as float32), the integral within integral_limit."""
    law = onboard_law(paper_model, paper_design)
    P = law.params
    rng_pose = [P.position_range if co.guard_is_position(k) else np.pi for k in range(6)]
    lim = np.concatenate([rng_pose, P.rate_limit, P.x3_limits(), P.x3_limits(), P.integral_limits()])
    lim = lim.astype(np.float32)
    c = c_controller
    c.reset()
    pose = np.asarray(paper_design.trim.q_f, float)[co.GUARD_IN_FREE].astype(np.float32)
    c.lib.aerobat_init(c._state_p, pose.ctypes.data_as(ctypes.POINTER(ctypes.c_float)))
    ilim = np.asarray(P.innovation_limit, float)
    rng = np.random.default_rng(5)
    worst = 0.0
    for k in range(20000):
        if k % 1000 == 0:  # blocks of random input and of measurements that push x_3 one way
            push = rng.choice([-1.0, 0.0, 1.0], 6) * (k // 1000 % 2)
        scale = rng.choice([0.01, 0.3, 3.0, 30.0])
        ref = np.concatenate([pose + rng.normal(0, scale, 6), rng.normal(0, scale, 12)])
        c.thrust(ref)
        if push.any():  # innovations just within their limit: corrections, x_3 winds up
            y, mask, dt = c.xhat[:6] + 0.9 * ilim * push, 63, float(rng.choice([P.Ts, P.dt_max]))
        else:
            y = pose + rng.normal(0, scale, 6)
            y[rng.random(6) < 0.05] = np.nan
            mask, dt = int(rng.integers(64)), float(rng.choice([P.Ts, P.Ts, rng.uniform(-1.0, 0.1)]))
        c.step(y, mask, dt)
        x = np.abs(c.xhat.astype(np.float32))
        assert np.all(x <= lim), (k, np.flatnonzero(x > lim))
        worst = max(worst, float(np.max(x[18:24] / lim[18:24])))
    assert worst > 0.99  # the pushes drove xbar_3 to its limits


def test_a_wrench_far_beyond_the_thrusters_falls_back_in_c_as_in_python(
    c_controller, paper_model, paper_design
) -> None:
    """A position reference so far off that the wrench's scaled entries pass
    allocation.WRENCH_LIMIT (10^6, a million times what the thrusters make): the fallback,
    all at f_min with status bit 8, in the C and the Python law alike (before the limit
    both allocated it; and in single precision, wrenches from about 1e27 on, as the fuzz
    set draws them, overflowed the table's 1/rho rows of the fixed thrusters: all six
    steps ran on NaN and ended at f_min without the bit). A reference 1 km off (a wrench of
    about 1e3) is allocated, not a fallback, to the same thrusts in both (the SIL's 1e-4 N)."""
    law = onboard_law(paper_model, paper_design)
    c = c_controller
    t = paper_design.trim
    xh = np.asarray(law.initial_estimate(np.array(t.q_f)[co.GUARD_IN_FREE], t.x3), float)
    for off, fallback in ((1e3, False), (1e8, True), (1e28, True)):
        ref = np.concatenate([np.array(t.q_f)[co.GUARD_IN_FREE], np.zeros(12)])
        ref[co.GUARD_NAMES.index("guard_z")] += off
        u_py, st_py = law.thrust(xh, ref)
        u_py = np.array(u_py).ravel()
        c.set_xhat(xh)
        u_c, st_c = c.thrust(ref)
        assert bool(int(st_py) & STATUS_THRUST_FALLBACK) == fallback == bool(st_c & STATUS_THRUST_FALLBACK), off
        if fallback:
            np.testing.assert_array_equal(u_py, law.params.f_min)
            np.testing.assert_array_equal(u_c, np.float32(law.params.f_min))
        else:
            assert np.any(u_py >= law.params.f_max - 1e-9)  # saturated: full lift
            np.testing.assert_allclose(u_c, u_py, rtol=0, atol=1e-4)
