"""The allocation's active-set step as C (codegen/allocation_c.py) against the law's
(design/law/allocation.py, BoundedAllocation.step, in double): the same decisions step by
step, the same optimum within the bound of n steps, the one division. Compiled with the
host gcc and the strict flags of the component's build, for both rows of the paper's
layout (the cascaded law's five with the soft x-force row, and the four of the lift and
the moments)."""

from __future__ import annotations

import ctypes
import subprocess
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from aerobat.codegen import allocation_c
from aerobat.codegen.abi import STRICT
from aerobat.codegen.casadi_c import float_literal
from aerobat.design.law import BoundedAllocation, allocate_bounded
from aerobat.design.law.allocation import flat
from aerobat.symbolic.thrusters import wrench_matrix

#: (rows of W, row weights): the cascaded law's (x force soft), and lift and moments only
STRUCTURES = {"cascaded": ([0, 2, 3, 4, 5], np.array([0.1, 1, 1, 1, 1])), "lift_moments": ([2, 3, 4, 5], None)}


def _alloc(cfg, structure: str) -> BoundedAllocation:
    """The allocation of ``structure`` with its limits rounded to float (0.1 N is not a
    float: a thruster fixed at 0.1F in C would be beyond the double limit 0.1)."""
    rows, weights = STRUCTURES[structure]
    lo = np.array([t.f_min for t in cfg.thrusters], np.float32).astype(float)
    hi = np.array([t.f_max for t in cfg.thrusters], np.float32).astype(float)
    return BoundedAllocation(wrench_matrix(cfg)[rows], lo, hi, weights)


def _c_step(alloc: BoundedAllocation, folder: Path):
    """alloc_step of ``alloc`` with its table, compiled into a shared library: (f, set, ws)
    -> (f_next, set_next, done), all float32 but the set."""
    nr, n = alloc.A.shape
    table = ",\n".join("    {" + ", ".join(float_literal(float(v)) for v in row) + "}" for row in alloc.table())
    src = (
        "#include <math.h>\n"
        f"#define AEROBAT_NU {n}\n#define NR {nr}\n"
        f"static const float ALLOC_K[1 << AEROBAT_NU][AEROBAT_NU * NR] = {{\n{table}}};\n"
        + allocation_c.step_c(alloc)
        + "int test_alloc_step(float *f, unsigned *set, const float *ws);\n"
        "int test_alloc_step(float *f, unsigned *set, const float *ws) { return alloc_step(f, set, ws); }\n"
    )
    (folder / "step.c").write_text(src)
    lib_path = folder / "step.so"
    cmd = ["gcc", *STRICT, "-O2", "-fPIC", "-shared", str(folder / "step.c"), "-lm", "-o", str(lib_path)]
    r = subprocess.run(cmd, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    lib = ctypes.CDLL(str(lib_path))
    fp = ctypes.POINTER(ctypes.c_float)
    lib.test_alloc_step.argtypes = [fp, ctypes.POINTER(ctypes.c_uint), fp]
    lib.test_alloc_step.restype = ctypes.c_int

    def step(f: np.ndarray, bits: int, ws: np.ndarray) -> tuple[np.ndarray, int, int]:
        f32 = np.ascontiguousarray(f, np.float32).copy()
        w32 = np.ascontiguousarray(ws, np.float32)
        s = ctypes.c_uint(bits)
        done = lib.test_alloc_step(f32.ctypes.data_as(fp), ctypes.byref(s), w32.ctypes.data_as(fp))
        return f32, int(s.value), int(done)

    return step


def _py_step(alloc: BoundedAllocation) -> ca.Function:
    """(f, free, ws) -> (f_next, free_next, done, d): the law's step, and its d = z - f."""
    nr, n = alloc.A.shape
    f, free, ws = ca.SX.sym("f", n), ca.SX.sym("free", n), ca.SX.sym("ws", nr)
    m = flat(alloc.solve_gain(free))
    d = alloc.solve(f, free, ws, m)[0]
    return ca.Function("step", [f, free, ws], [*alloc.step(f, free, ws, m), d])


def _bits(free: np.ndarray) -> int:
    return sum(1 << j for j, v in enumerate(free) if v > 0.5)


@pytest.mark.parametrize("structure", sorted(STRUCTURES))
def test_the_c_step_takes_the_laws_decisions(paper_config, structure: str, tmp_path) -> None:
    """3,000 random iterates as the method meets them (each fixed thruster exactly at a
    bound, the free ones within the limits, the set drawn from all 2^n, a wrench of
    thrusts drawn 30 % beyond the limits either way): one C step in float and one step
    of the law in double on the same float inputs take the same decision (block or
    release, which thruster, done), and the thrusts agree within 1e-5 N (float rounding
    through the ~100 operations of a step: eps 6e-8 times thrusts below 1 N, times the
    conditioning of the table's gains, 1e2) and stay within the limits. Both kinds of step
    are drawn, and releases and dones too.

    But for ties: where two fixed thrusters' multipliers are equal but for rounding (the
    side thrusters of the lift-and-moments rows, whose columns there are opposite: one at
    each bound gives the same multiplier), both are released where float makes them equal
    (the law releases every thruster at the largest multiplier, in double and in float);
    those are checked to be ties (within 1e-6 of the largest, relative) and counted."""
    alloc = _alloc(paper_config, structure)
    n = alloc.A.shape[1]
    lo, hi = np.asarray(alloc.lo, float), np.asarray(alloc.hi, float)
    c_step, py_step = _c_step(alloc, tmp_path), _py_step(alloc)
    rng = np.random.default_rng(3)
    kinds = {"block": 0, "release": 0, "done": 0, "tie": 0}
    span = hi - lo
    side, slope, tol = alloc.release_test()
    for _ in range(3000):
        free = rng.integers(0, 2, n).astype(float)
        f = np.where(free > 0.5, rng.uniform(lo, hi), np.where(rng.random(n) < 0.5, lo, hi))
        f = f.astype(np.float32).astype(float)
        ws = (alloc.A @ rng.uniform(lo - 0.3 * span, hi + 0.3 * span)).astype(np.float32).astype(float)
        f_py, free_py, done_py, d = (np.array(v).ravel() for v in py_step(f, free, ws))
        f_c, bits_c, done_c = c_step(f, _bits(free), ws)
        bits_py, bits = _bits(free_py), _bits(free)
        np.testing.assert_allclose(f_c, f_py, rtol=0, atol=1e-5)
        assert np.all(f_c >= lo.astype(np.float32)) and np.all(f_c <= hi.astype(np.float32))
        if (bits_c, done_c) != (bits_py, int(done_py[0] > 0.5)):
            # a release tie: the C released the law's thruster and others at its multiplier
            wrong = (1 - free) * ((side - slope * f) * d - tol)
            extra = [j for j in range(n) if (bits_c & ~bits_py) >> j & 1]
            assert bits_c & bits_py == bits_py and bits_py != bits and extra, (f, free, ws)
            assert all(abs(wrong[j] - wrong.max()) <= 1e-6 * wrong.max() for j in extra), wrong
            kinds["tie"] += 1
        else:
            kinds["done" if done_c else "block" if bits_c & ~bits == 0 and bits_c != bits else "release"] += 1
    assert min(kinds["block"], kinds["release"], kinds["done"]) >= 10 and kinds["tie"] <= 50, kinds


@pytest.mark.parametrize("structure", sorted(STRUCTURES))
def test_the_c_steps_reach_the_laws_optimum_within_the_bound(paper_config, structure: str, tmp_path) -> None:
    """2,000 random wrenches (thrusts drawn from 30 % below the lower to 30 % beyond the
    upper limits: some unreachable), from the law's initial clip (the firmware's
    aerobat_gen_thrust_pre): the C steps are done within n = 6 steps, the bound of
    BoundedAllocation, at the law's optimum within 1e-5 N (the step's float rounding, the
    test above), each wrench needing as many steps as the law's; some need 4 or more."""
    alloc = _alloc(paper_config, structure)
    nr, n = alloc.A.shape
    lo, hi = np.asarray(alloc.lo, float), np.asarray(alloc.hi, float)
    c_step = _c_step(alloc, tmp_path)
    w = ca.SX.sym("w", nr)
    initial = ca.Function("initial", [w], list(alloc.initial(w)))
    rows, weights = STRUCTURES[structure]
    W = wrench_matrix(paper_config)[rows]
    optimum = ca.Function("optimum", [w], [allocate_bounded(W, w, lo, hi, weights)])
    rng = np.random.default_rng(4)
    span = hi - lo
    needed = []
    for _ in range(2000):
        wr = W @ rng.uniform(lo - 0.3 * span, hi + 0.3 * span)
        f0, free0, ws, done0, _ = (np.array(v).ravel() for v in initial(wr))
        f, bits, done, k = f0.astype(np.float32), _bits(free0), int(done0[0] > 0.5), 0
        while not done and k < n:
            f, bits, done = c_step(f, bits, ws)
            k += 1
        assert done, wr
        needed.append(k)
        np.testing.assert_allclose(f, np.array(optimum(wr)).ravel(), rtol=0, atol=1e-5)
    assert max(needed) <= alloc.iterations == n and max(needed) >= 4, np.bincount(needed)


def test_the_step_divides_once(paper_config) -> None:
    """One division per step (the ratio test's alpha), no square root: the count the
    manifest takes for each of the n steps of a period, against the C text."""
    code = allocation_c.step_c(_alloc(paper_config, "cascaded"))
    assert allocation_c.operations(code) == {"divisions": 1, "square_roots": 0}
    assert code.count("alpha = num / den;") == 1
