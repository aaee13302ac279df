"""Closed-loop simulation speed: simulated seconds per wall second for the `hover`
scenario (full model + aerodynamics + sensors + discrete onboard law), one process, and
where the time goes, for each strip-model variant asked for (default: unsteady, flown on
the paper-attached preset, and separated + added mass, the paper preset's default; the
others on the paper preset: ``FLOWN_ON``). Baseline in the same run: the same loop
with the plant and the law evaluated by CasADi's virtual machine instead of compiled C.
Budget: >= 20x real time, compiled (PASS/FAIL per variant).

Run: .venv/bin/python benchmarks/simulate.py [duration_s] [--variants unsteady separated_added_mass ...]
"""

from __future__ import annotations

import argparse
import dataclasses
import time

import numpy as np
from _common import BUDGET_VARIANTS, PRESET, VARIANTS, model_and_design

from aerobat.errors import AerobatError
from aerobat.verify.scenario import load_scenario
from aerobat.verify.simulate import Simulator

RT_TARGET = 20.0  # closed loop: >= 20 simulated s per wall s (compiled)
#: the preset a variant flies on here, where not the default's: the attached-flow
#: aerodynamics on the paper preset's level mount and rubber-damped bands loses control in
#: 0.34 s with its default design (pitch 81 deg, the swing damper on or off; 2026-12-25),
#: and paper-attached (nose-up mount, its band dampings) is how that model is flown
FLOWN_ON = {"unsteady": "paper-attached"}
DEFAULT_VARIANTS = ("unsteady", "separated_added_mass")


@dataclasses.dataclass
class Result:
    """One variant's closed-loop run: setup times, compiled and VM real-time factors."""

    variant: str
    derive_design_s: float
    build_s: float
    duration_s: float
    wall_s: float
    cpu_s: float  # this process's CPU time (all threads) during the compiled run
    timing: dict[str, float]
    vm_duration_s: float
    vm_wall_s: float
    finite: bool

    @property
    def rt(self) -> float:
        return self.duration_s / self.wall_s

    @property
    def rt_cpu(self) -> float:
        """Simulated s per CPU s of this process (all its threads): a load indicator, well above the
        real-time factor when other processes took the core."""
        return self.duration_s / self.cpu_s

    @property
    def rt_vm(self) -> float:
        return self.vm_duration_s / self.vm_wall_s


def measure(variant: str, duration: float, vm_duration: float) -> Result:
    """Derive, design, build (compiled and VM) and run ``hover`` for ``variant``."""
    t0 = time.perf_counter()
    model, design = model_and_design(FLOWN_ON.get(variant, PRESET), variant=variant)
    derive_design = time.perf_counter() - t0
    sc = dataclasses.replace(load_scenario("hover"), duration=duration)
    t0 = time.perf_counter()
    sim = Simulator.build(model, design)
    build = time.perf_counter() - t0
    sim.run(dataclasses.replace(sc, duration=0.1))  # warm
    c0 = time.process_time()
    r = sim.run(sc)
    cpu = time.process_time() - c0
    vm = Simulator.build(model, design, compile=False)
    sc_vm = dataclasses.replace(sc, duration=min(duration, vm_duration))
    r_vm = vm.run(sc_vm)
    finite = bool(np.isfinite(r.x1).all() and np.isfinite(r.u).all())
    return Result(variant, derive_design, build, duration, r.wall_seconds, cpu, dict(r.timing), sc_vm.duration,
                  r_vm.wall_seconds, finite)  # fmt: skip


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    ap.add_argument("duration", nargs="?", type=float, default=20.0, help="simulated seconds (default 20)")
    ap.add_argument("--variants", nargs="+", choices=BUDGET_VARIANTS, default=list(DEFAULT_VARIANTS),
                    help=f"strip-model variants (default: {' '.join(DEFAULT_VARIANTS)})")  # fmt: skip
    ap.add_argument("--vm-duration", type=float, default=1.0, help="simulated seconds of the VM baseline (default 1)")
    args = ap.parse_args(argv)
    results, broken = [], {}
    for key in args.variants:
        preset = FLOWN_ON.get(key, PRESET)
        print(f"[{key}] {VARIANTS[key].label}, preset {preset}: derive, bounds, design, build, run ...", flush=True)
        try:
            r = measure(key, args.duration, args.vm_duration)
        except AerobatError as exc:  # the chain itself failed for this variant: nothing to time
            broken[key] = f"{type(exc).__name__}: {exc}"
            print(f"  not measured: {broken[key]}")
            continue
        results.append(r)
        print(f"  derive + bounds + design {r.derive_design_s:.1f} s; build (plant_w, codegen, gcc -O2 "
              f"-march=native; cached after the first run) {r.build_s:.1f} s")  # fmt: skip
        print(f"  compiled: {r.duration_s:g} s simulated in {r.wall_s:.2f} s = {r.rt:.1f}x real time"
              + f"; per CPU s of this process {r.rt_cpu:.1f}x"
              + ("" if r.finite else "  (NON-FINITE state or thrust in the run)"))  # fmt: skip
        for k, v in r.timing.items():
            print(f"    {k:<10} {v:6.2f} s  ({v / r.wall_s:.0%})")
        print(f"  CasADi VM baseline ({r.vm_duration_s:g} s): {r.rt_vm:.2f}x real time; compiled / VM = "
              f"{r.rt / r.rt_vm:.1f}x")  # fmt: skip
    print()
    print(f"| model | compiled x real time | VM x real time | compiled / VM | plant share | >= {RT_TARGET:g}x "
          "| sim s / CPU s |")  # fmt: skip
    print("|---|---|---|---|---|---|---|")
    for r in results:
        share = r.timing.get("plant", 0.0) / r.wall_s
        verdict = "PASS" if r.rt >= RT_TARGET and r.finite else "FAIL"
        print(f"| {r.variant} | {r.rt:.1f} | {r.rt_vm:.2f} | {r.rt / r.rt_vm:.1f}x | {share:.0%} | {verdict} "
              f"| {r.rt_cpu:.1f} |")  # fmt: skip
    for r in results[1:]:
        base = results[0]  # the first variant measured
        print(f"{r.variant} / {base.variant}: wall time per simulated s {base.rt / r.rt:.2f}x")
    print("sim s / CPU s: per CPU second of this process (all threads), a load indicator (not the budget).")
    print()
    for r in results:
        ok = r.rt >= RT_TARGET and r.finite
        print(f"{'PASS' if ok else 'FAIL'}  closed loop ({r.variant}) >= {RT_TARGET:g}x real time: {r.rt:.1f}x")
    for key, why in broken.items():
        print(f"FAIL  closed loop ({key}) >= {RT_TARGET:g}x real time: not measured ({why})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
