"""Generated C on the targets, one run (the code-generation benchmark; its targets:
docs/design.md, "Performance budget").

- instructions per observer + controller step on the emulated Cortex-M4F (qemu
  -icount shift=8 + SysTick, exact on calibration loops), for (a) the toolbox's output
  and (b) CasADi's default float output without the float post-pass (double math calls
  and literals: the baseline any CasADi user gets);
- the component's resource report (codegen/report.py, the table ``aerobat codegen``
  writes into manifest.json and README.md) next to the targets, PASS/FAIL per row:
  instructions per entry point (aerobat_swing, aerobat_thrust, aerobat_step; the period
  is the three), typical (median over the test vectors) and worst case (over the vectors
  and 5,000 fuzz steps); divisions and square roots; the ESP32 estimate; .text/.data/.bss
  on ARM (-Os) and Xtensa lx106 (-Os), the swing damper's object alone too; RAM; the
  largest static stack frame and aerobat_swing's (-fstack-usage);
- the swing damper's rows again for the same design with the damper on (K = 15, 1, 1
  1/s, the gains of a rig with markers on Aerobat; the default spec has it off, and then
  its aerobat_swing only checks its input);
- fuzzing: 10^6 random steps (NaN/Inf/huge inputs, validity, dt, Aerobat's relative
  angles) of the ASan + UBSan host build of the component with the damper on: no report,
  thrusts finite and within limits, the damper's state and what it adds finite.

ESP32 estimate: the Xtensa LX6 executes about one simple instruction per cycle, like the
Cortex-M4 for this straight-line code, so cycles ~ the Cortex-M4F instruction count, plus
169 cycles for every float division (software on the LX6, 1 instruction counted on the
M4) and 150 for every square root (the same reasoning; the M4 has VSQRT). Trigonometric
calls are library code, already counted in the M4's instructions.

Run: .venv/bin/python benchmarks/codegen.py
"""

from __future__ import annotations

import dataclasses
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from _common import model_and_design

from aerobat.codegen import report
from aerobat.codegen import targets as T
from aerobat.codegen.abi import SOURCES, STRICT
from aerobat.codegen.esp_idf import build_component, write_component


def main() -> None:
    model, design = model_and_design()
    tmp = Path(tempfile.mkdtemp(prefix="aerobat-bench-"))
    ours, base = tmp / "ours", tmp / "baseline"
    comp = build_component(model, design)
    write_component(comp, ours)
    write_component(build_component(model, design, float_pass=False), base)
    if not (T.have(T.ARM_CC) and T.have(T.QEMU) and T.have(T.XTENSA_CC)):
        sys.exit("needs gcc-arm-none-eabi, picolibc-arm-none-eabi, gcc-xtensa-lx106, qemu-system-arm")
    counts = {}
    for name, folder, strict in (("aerobat", ours, True), ("casadi default float", base, False)):
        elf = T.build_arm_harness(folder, tmp / f"{name.split()[0]}.elf", icount=True, strict=strict)
        _, out = T.run_qemu(elf, icount=True)
        counts[name] = T.icount(out)
        nm = subprocess.run(["arm-none-eabi-nm", str(elf)], capture_output=True, text=True).stdout
        dbl = sorted({ln.split()[-1] for ln in nm.splitlines() if "__aeabi_d" in ln or "__aeabi_f2d" in ln})
        c = counts[name]
        print(
            f"Cortex-M4F, {name}: swing {c['swing']}, thrust {c['thrust']}, step {c['step']}, total {c['total']} "
            "instructions "
            f"per control period; double helpers linked: {dbl or 'none'}"
        )
    a, b = counts["aerobat"]["total"], counts["casadi default float"]["total"]
    print(f"  ratio baseline / aerobat = {b / a:.1f}x (first test vector; the report below has typical and worst case)")
    table = report.rows(report.counted(json.loads(comp.files["manifest.json"])), report.measure(ours, tmp / "report"))
    print("resource report (codegen/report.py, as in the component's manifest.json and README), against the targets:")
    print(report.markdown(table, targets=True))
    spec = dataclasses.replace(design.spec, swing_damping_roll=15.0, swing_damping_pitch=1.0, swing_damping_yaw=1.0)
    damped = tmp / "damped"
    comp_d = build_component(model, dataclasses.replace(design, spec=spec))
    write_component(comp_d, damped)
    table_d = report.rows(report.counted(json.loads(comp_d.files["manifest.json"])), report.measure(damped, tmp / "rd"))
    print("the same design with the swing damper on (K = 15, 1, 1 1/s): its rows and the period")
    keep = ("instructions.swing.", "instructions.period.", "text.", "stack.swing.", "ram.swing_state", "esp32.")
    print(report.markdown([r for r in table_d if r.key.startswith(keep)], targets=True))
    exe = tmp / "fuzz"  # the damped component: the same law, and the damper's filters run too
    subprocess.run(
        ["gcc", *STRICT, "-O1", "-fsanitize=address,undefined", "-fno-sanitize-recover=all", "-DAEROBAT_FUZZ=1000000",
         f"-I{damped}/include", f"-I{damped}/src", f"-I{damped}/test", *(str(damped / s) for s in SOURCES),
         str(damped / "test/test_main.c"), "-lm", "-o", str(exe)],
        check=True,
    )  # fmt: skip
    t0 = time.perf_counter()
    r = subprocess.run([str(exe)], capture_output=True, text=True)
    tail = r.stdout.strip().splitlines()[-2:]
    clean = "runtime error" not in r.stderr and "Sanitizer" not in r.stderr
    print(
        f"fuzz (ASan + UBSan): {tail} exit {r.returncode} in {time.perf_counter() - t0:.1f} s; "
        f"sanitizer reports: {'none' if clean else r.stderr[:300]}"
    )


if __name__ == "__main__":
    main()
