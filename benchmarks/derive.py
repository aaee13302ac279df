"""Benchmark the derivation of D(q) and H(q, dq) of the 14-DoF tree (preset "paper").

Routes, all measured in one run on the same tree (see benchmarks/README.md):

1. aerobat: CRBA + RNEA traced into CasADi SX (what the toolbox ships), plus the full ``derive()``;
2. the CasADi Lagrangian definition (D = Hessian of T, H by jtimes);
3. SymPy ``KanesMethod`` built from the same tree data;
4. Pinocchio's numeric ``crba`` / ``rnea`` (the ``pin`` wheel), per Python call.

Per route: derivation time, instruction count of D and H, ``gcc -O2`` time of their generated C, and
compiled time per call (C loop through a function pointer, median of ``--repeats``). Every compiled
library is checked numerically against the shipped model before its numbers are printed.
"""

from __future__ import annotations

import argparse
import ctypes
import json
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import casadi as ca
import numpy as np
from aerobat.symbolic.bands import band_potential
from aerobat.symbolic.kinematics import KinematicTree, build_tree
from aerobat.symbolic.lagrange import euler_lagrange
from aerobat.symbolic.model import derive
from aerobat.symbolic.recursive import crba, rnea

from aerobat.config import Config, load_config

PRESET, NQ = "paper", 14
GCC = ["gcc", "-O2", "-fPIC", "-shared"]
COMPILE_TIMEOUT_S = 300.0
CHECK_RTOL = 1e-9
PIN_TRACED = (1592, 1883)  # Pinocchio's CasADi-traced CRBA/RNEA, earlier prototype (DESIGN), not measured here
C_SIGNATURE = "int {name}(const double** arg, double** res, long long* iw, double* w, int mem)"
LOOP_C = """typedef int (*fn_t)(const double**, double**, long long*, double*, int);
void bench_loop(void* f, const double** arg, double** res, long long* iw, double* w, long n) {
  fn_t fn = (fn_t)f;
  for (long i = 0; i < n; ++i) fn(arg, res, iw, w, 0);
}
"""


def log(msg: str) -> None:
    print(msg, flush=True)


@dataclass
class Route:
    name: str
    derive_s: float | None = None
    d_instr: int | None = None
    h_instr: int | None = None
    gcc_s: float | str | None = None  # seconds, or "timeout" / "failed"
    d_us: float | None = None
    h_us: float | None = None
    notes: list[str] = field(default_factory=list)


# --- compiled functions -------------------------------------------------------------------------------


class CFunc:
    """One function of a shared library with the CasADi calling convention, with its own buffers."""

    def __init__(self, lib: ctypes.CDLL, name: str, sizes_in: Sequence[int], rows: Any, cols: Any, shape: Any,
                 sz_arg: int, sz_res: int, sz_iw: int, sz_w: int) -> None:  # fmt: skip
        self.ptr = ctypes.cast(getattr(lib, name), ctypes.c_void_p)
        self.rows, self.cols, self.shape = np.asarray(rows), np.asarray(cols), tuple(shape)
        self.ins = [(ctypes.c_double * n)() for n in sizes_in]
        self.out = (ctypes.c_double * len(self.rows))()
        self.arg = (ctypes.POINTER(ctypes.c_double) * max(sz_arg, len(sizes_in)))()
        self.res = (ctypes.POINTER(ctypes.c_double) * max(sz_res, 1))()
        for k, buf in enumerate(self.ins):
            self.arg[k] = ctypes.cast(buf, ctypes.POINTER(ctypes.c_double))
        self.res[0] = ctypes.cast(self.out, ctypes.POINTER(ctypes.c_double))
        self.iw = (ctypes.c_longlong * max(sz_iw, 1))()
        self.w = (ctypes.c_double * max(sz_w, 1))()
        self.fn = ctypes.CFUNCTYPE(ctypes.c_int, *[ctypes.c_void_p] * 4, ctypes.c_int)(self.ptr.value)

    @classmethod
    def casadi(cls, lib: ctypes.CDLL, f: ca.Function) -> CFunc:
        rows, cols = f.sparsity_out(0).get_triplet()
        sizes = [f.nnz_in(i) for i in range(f.n_in())]
        return cls(lib, f.name(), sizes, rows, cols, f.size_out(0), f.sz_arg(), f.sz_res(), f.sz_iw(), f.sz_w())

    def set_inputs(self, *values: np.ndarray) -> None:
        for buf, v in zip(self.ins, values, strict=True):
            buf[:] = [float(x) for x in np.ravel(v, order="F")]

    def __call__(self, *values: np.ndarray) -> np.ndarray:
        self.set_inputs(*values)
        self.fn(self.arg, self.res, self.iw, self.w, 0)
        dense = np.zeros(self.shape)
        dense[self.rows, self.cols] = np.frombuffer(self.out, dtype=float)
        return dense.squeeze()

    def us_per_call(self, loop: Callable[..., None], values: Sequence[np.ndarray], repeats: int) -> float:
        """Median over ``repeats`` of the time per call [µs] of a C loop of n calls (n: ~0.2 s per repeat)."""
        self.set_inputs(*values)

        def run(n: int) -> float:
            t0 = time.perf_counter()
            loop(self.ptr, self.arg, self.res, self.iw, self.w, ctypes.c_long(n))
            return time.perf_counter() - t0

        n = 1000
        while (t := run(n)) < 0.05:
            n *= 4
        n = max(1000, int(n * 0.2 / t))
        return 1e6 * statistics.median(run(n) / n for _ in range(repeats))


def compile_c(src: Path) -> tuple[float | str, ctypes.CDLL | None]:
    """gcc -O2 -fPIC -shared; returns (seconds | "timeout" | "failed", loaded library or None)."""
    so = src.with_suffix(".so")
    t0 = time.perf_counter()
    try:
        proc = subprocess.run([*GCC, "-o", str(so), str(src), "-lm"], capture_output=True, timeout=COMPILE_TIMEOUT_S)
    except subprocess.TimeoutExpired:
        return "timeout", None
    if proc.returncode != 0:
        log(proc.stderr.decode(errors="replace")[-2000:])
        return "failed", None
    return time.perf_counter() - t0, ctypes.CDLL(str(so))


def casadi_route(route: Route, fD: ca.Function, fH: ca.Function, work: Path, stem: str, loop: Callable[..., None],
                 states: list[tuple[np.ndarray, np.ndarray]], ref: Reference, repeats: int) -> None:  # fmt: skip
    """Instruction counts, C generation, compile, numeric check and timing of a CasADi (D, H) pair."""
    route.d_instr, route.h_instr = fD.n_instructions(), fH.n_instructions()
    cg = ca.CodeGenerator(f"{stem}.c", {"with_header": False, "casadi_int": "long long int"})
    cg.add(fD)
    cg.add(fH)
    cg.generate(str(work) + "/")
    log(f"  {route.name}: D {route.d_instr} / H {route.h_instr} instructions; gcc -O2 {stem}.c ...")
    route.gcc_s, lib = compile_c(work / f"{stem}.c")
    if lib is None:
        route.notes.append(f"gcc {route.gcc_s} (limit {COMPILE_TIMEOUT_S:.0f} s): no compiled timing")
        ref.check(route, fD, fH, states)
        return
    cD, cH = CFunc.casadi(lib, fD), CFunc.casadi(lib, fH)
    ref.check(route, lambda q: cD(q), lambda q, dq: cH(q, dq), states)
    q, dq = states[0]
    route.d_us, route.h_us = cD.us_per_call(loop, [q], repeats), cH.us_per_call(loop, [q, dq], repeats)


# --- the reference (the shipped model) and the numeric check ------------------------------------------------


@dataclass
class Reference:
    fD: ca.Function
    fH: ca.Function
    failures: list[str] = field(default_factory=list)

    def check(self, route: Route, D: Callable[..., Any], H: Callable[..., Any], states: list[Any]) -> None:
        errs = []
        for q, dq in states:
            D0, H0 = np.array(self.fD(q)), np.array(self.fH(q, dq)).ravel()
            D1, H1 = np.asarray(D(q), float).reshape(D0.shape), np.asarray(H(q, dq), float).ravel()
            errs.append((np.abs(D1 - D0).max() / np.abs(D0).max(), np.abs(H1 - H0).max() / np.abs(H0).max()))
        eD, eH = max(e[0] for e in errs), max(e[1] for e in errs)
        ok = eD <= CHECK_RTOL and eH <= CHECK_RTOL
        msg = f"check {route.name} vs shipped model at {len(states)} random states: max rel err D {eD:.1e}, H {eH:.1e}"
        log(f"  {msg} -> {'OK' if ok else 'MISMATCH'} (tol {CHECK_RTOL:g})")
        route.notes.append(f"D rel err {eD:.1e}, H rel err {eH:.1e}")
        if not ok:
            self.failures.append(msg)


def random_states(n: int, seed: int = 7) -> list[tuple[np.ndarray, np.ndarray]]:
    """Random (q, dq) away from the Euler singularities (as in the tests)."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        q = rng.uniform(-1.0, 1.0, NQ)
        q[[4, 10]] = rng.uniform(-1.2, 1.2, 2)
        q[[6, 7, 8]] *= 0.05
        out.append((q, rng.normal(0.0, 1.0, NQ)))
    return out


# --- SymPy KanesMethod on the same tree -----------------------------------------------------------------------


def sympy_kane(cfg: Config, tree: KinematicTree) -> tuple[Any, Any, list[Any], list[Any], float]:
    """(D, H = -forcing, q symbols, dq symbols, Kane seconds) from ``KanesMethod`` built from the tree data."""
    import sympy as sp
    from sympy.physics import mechanics as me

    t0 = time.perf_counter()
    qf, uf = me.dynamicsymbols(f"q0:{NQ}"), me.dynamicsymbols(f"u0:{NQ}")
    N, O = me.ReferenceFrame("N"), me.Point("O")
    O.set_vel(N, 0)

    def num(x: float) -> Any:  # snap round-off (e.g. cos(pi/2) = 6e-17 in R_place) to exact zeros and ones
        r = round(float(x))
        return sp.Integer(r) if abs(x - r) < 1e-12 else sp.Float(float(x))

    def vec(F: Any, v: Any) -> Any:
        return sum((num(c) * e for c, e in zip(v, (F.x, F.y, F.z), strict=True) if num(c) != 0), me.Vector(0))

    frames: list[Any] = []
    origins: list[Any] = []
    bodies, loads = [], []
    g = cfg.environment.gravity
    for i, j in enumerate(tree.joints):
        Fp, Op = (N, O) if j.parent < 0 else (frames[j.parent], origins[j.parent])
        Rp = sp.Matrix(3, 3, [num(x) for x in np.ravel(j.R_place)])
        J = Fp
        if Rp != sp.eye(3):
            J = me.ReferenceFrame(f"J{i}")
            J.orient_explicit(Fp, Rp)  # Fp.dcm(J) = R_place: joint-frame coordinates to parent coordinates
        x = num(j.sign) * qf[j.coordinate]
        e = (J.x, J.y, J.z)[j.kind.axis]
        if j.kind.revolute:
            L = me.ReferenceFrame(f"L{i}")
            L.orient_axis(J, e, x)
            Oi = Op.locatenew(f"O{i}", vec(Fp, j.p_place))
            Oi.v2pt_theory(Op, N, Fp)
        else:
            L = J
            Oi = Op.locatenew(f"O{i}", vec(Fp, j.p_place) + x * e)
            Oi.set_vel(Fp, (x * e).dt(Fp))
            Oi.v1pt_theory(Op, N, Fp)
        frames.append(L)
        origins.append(Oi)
        if j.body is not None:
            b = tree.bodies[j.body]
            C = Oi.locatenew(f"C{i}", vec(L, b.com))
            C.v2pt_theory(Oi, N, L)
            I = b.inertia
            dyadic = me.inertia(L, *(num(I[a, c]) for a, c in ((0, 0), (1, 1), (2, 2), (0, 1), (1, 2), (2, 0))))
            bodies.append(me.RigidBody(j.body, C, L, num(b.mass), (dyadic, C)))
            loads.append((C, -num(b.mass) * num(g) * N.z))
    ig, ib = tree.link_of("guard"), tree.link_of("body")
    for k, band in enumerate(cfg.bands):
        Pg = origins[ig].locatenew(f"G{k}", vec(frames[ig], band.guard_anchor))
        Pb = origins[ib].locatenew(f"B{k}", vec(frames[ib], band.body_anchor))
        Pg.v2pt_theory(origins[ig], N, frames[ig])
        Pb.v2pt_theory(origins[ib], N, frames[ib])
        dm = Pb.pos_from(Pg).to_matrix(frames[ig])  # guard anchor -> body anchor, guard frame
        G = frames[ig]
        d = dm[0] * G.x + dm[1] * G.y + dm[2] * G.z
        length = sp.sqrt(dm.dot(dm) + sp.Float(1e-18))  # same regularisation as aerobat.symbolic.bands
        F = -num(band.stiffness) * (length - num(band.rest_length)) / length * d  # on the body anchor
        loads += [(Pb, F), (Pg, -F)]
    kd = [qf[i].diff(me.dynamicsymbols._t) - uf[i] for i in range(NQ)]
    kane = me.KanesMethod(N, q_ind=qf, u_ind=uf, kd_eqs=kd)
    kane.kanes_equations(bodies, loads)
    qs, us = sp.symbols(f"q0:{NQ}"), sp.symbols(f"dq0:{NQ}")
    sub = dict(zip(qf, qs, strict=True)) | dict(zip(uf, us, strict=True))
    D, H = kane.mass_matrix.xreplace(sub), (-kane.forcing).xreplace(sub)
    seconds = time.perf_counter() - t0
    assert me.dynamicsymbols._t not in D.free_symbols | H.free_symbols, "q(t) or u(t) left in D or H"
    return D, H, list(qs), list(us), seconds


def sympy_c(name: str, args: list[list[Any]], exprs: list[Any]) -> tuple[str, int]:
    """C source of ``exprs`` (after ``sympy.cse``) with the CasADi calling convention, and the op count."""
    import sympy as sp

    repl, reduced = sp.cse(exprs)
    ops = int(sp.count_ops([e for _, e in repl] + list(reduced)))
    lines = [C_SIGNATURE.format(name=name) + " {", "  (void)iw; (void)w; (void)mem;"]
    lines += [f"  const double {s} = arg[{k}][{i}];" for k, syms in enumerate(args) for i, s in enumerate(syms)]
    lines += [f"  const double {s} = {sp.ccode(e, standard='c99')};" for s, e in repl]
    lines += [f"  res[0][{i}] = {sp.ccode(e, standard='c99')};" for i, e in enumerate(reduced)]
    return "\n".join([*lines, "  return 0;", "}", ""]), ops
