"""The component's resource report: what one control period costs on the flight
controller, measured where it can be and never guessed (docs/codegen.md, "Cost").

Rows (each with its unit and how it was obtained; ``value`` None with "not measured:
<tool> missing" when a tool is absent):

- instructions per entry point (``aerobat_swing``, ``aerobat_thrust``, ``aerobat_step``,
  the period = the three) on the emulated Cortex-M4F (qemu ``-M mps2-an386 -icount``, codegen/targets.py): typical
  = the median over the test vectors, worst = the largest over the test vectors and
  :data:`FUZZ_STEPS` fuzz steps (random, NaN/Inf and saturating inputs: the harness's fuzz
  mode);
- divisions and square roots per period, counted from the generated code;
- the ESP32 estimate, :func:`esp32_cycles`: M4 instructions + :data:`DIV_CYCLES` per
  division + :data:`SQRT_CYCLES` per square root, at :data:`CLOCK_HZ`;
- .text/.data/.bss of the component's objects, Cortex-M4F and Xtensa lx106 at -Os, and
  of the swing damper's object alone; the allocation's table, counted (the const data
  that the .text + .rodata rows hold besides the code);
- RAM: the state structs (``aerobat_state_t``, ``aerobat_swing_t``) and the work arrays
  (on the stack), and their sum with the larger work array (the entry points run one after
  the other); the largest stack frame and ``aerobat_swing``'s (-fstack-usage).

:data:`TARGETS` are the budget's limits (benchmarks/codegen.py prints them with PASS/FAIL).
"""

from __future__ import annotations

import ctypes
import json
import statistics
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

from aerobat.codegen import targets as T
from aerobat.codegen.abi import c_state, c_swing_state

#: cycles of one float division on the ESP32's LX6 (software; one instruction counted on the M4)
DIV_CYCLES = 169
#: cycles of one float square root on the LX6 (software; the M4 has VSQRT)
SQRT_CYCLES = 150
#: the ESP32's clock [Hz]
CLOCK_HZ = 240e6
#: fuzz steps measured on qemu for the worst case (about 0.7 s of emulation)
FUZZ_STEPS = 5000
#: the swing damper's source (its object's size has a row of its own)
SWING_SOURCE = "src/aerobat_swing.c"
#: the README's table sits between these markers (re-written by :func:`update_component`)
BEGIN, END = "<!-- resources -->", "<!-- /resources -->"
ENTRIES = ("aerobat_swing", "aerobat_thrust", "aerobat_step", "period")
#: the law's RAM before the report: its state struct and the larger work array (the
#: observer's; the entry points run one after the other, so their work arrays are never
#: live together) [B]
RAM_BEFORE = 124 + 456
#: key -> the largest value that meets the budget (docs/design.md, "Performance budget";
#: RAM and stack: the values of the law before the report, which must not grow: RAM as a
#: whole, the state structs and the larger work array, :data:`RAM_BEFORE`)
TARGETS: dict[str, float] = {
    "instructions.period.typical": 3000,
    "instructions.period.worst": 4000,
    "esp32.typical": 20.0,
    "text.arm": 12 * 1024,
    "text.xtensa": 24 * 1024,
    "ram.total": RAM_BEFORE,
    "stack.arm": 648,
}


@dataclass(frozen=True)
class Row:
    """One measure: ``key`` (stable, for programs), ``measure`` (for people), ``value``
    (None: not measured), ``unit`` and ``source`` (how it was obtained, or why not)."""

    key: str
    measure: str
    value: float | None
    unit: str
    source: str


@dataclass(frozen=True)
class Counted:
    """What the generated code alone gives: per period divisions and square roots; bytes
    of the state structs (the law's, the swing damper's) and of the work arrays of each
    entry point."""

    divisions: int
    square_roots: int
    state_bytes: int
    work_thrust_bytes: int
    work_step_bytes: int
    swing_state_bytes: int
    #: the allocation's table ALLOC_K (const: in .rodata, counted in the .text rows)
    table_bytes: int


def counted(manifest: dict[str, Any]) -> Counted:
    """:class:`Counted` from the component's manifest (its operation counts, work sizes,
    nx, nu and the swing damper's notches); floats and the status words are 4 bytes on
    every target. The swing damper divides nowhere (its coefficients are constants)."""
    work = manifest["work"]
    thrust = max(v["sz_w"] for k, v in work.items() if k.startswith("aerobat_gen_thrust"))
    state = ctypes.sizeof(c_state(manifest["nx"], manifest["nu"]))
    return Counted(
        manifest["divisions_per_step"],
        manifest["square_roots_per_step"],
        state,
        4 * thrust,
        4 * work["aerobat_gen_observe"]["sz_w"],
        ctypes.sizeof(c_swing_state(len(manifest["swing"]["notches"]))),
        manifest["allocation_table_bytes"],
    )


@dataclass(frozen=True)
class Measured:
    """The tool runs: instruction counts (or why not) and each target's objects (or why not)."""

    counts: T.Counts | str
    objects: dict[str, T.ObjectReport | str]
    fuzz_steps: int


def _absent(*tools: str) -> str | None:
    gone = T.missing(*tools)
    return f"not measured: {', '.join(gone)} missing" if gone else None


def measure(folder: Path, build: Path, fuzz: int = FUZZ_STEPS) -> Measured:
    """Compile the component in ``folder`` for both targets and run its harness (test
    vectors + ``fuzz`` fuzz steps) on qemu with instruction counting; build files go to
    ``build``. Missing tools are reported in the result, not raised."""
    build.mkdir(parents=True, exist_ok=True)
    counts: T.Counts | str
    why = _absent(T.ARM_CC, T.PICOLIBC_SPECS, T.QEMU)
    if why:
        counts = why
    else:
        elf = T.build_arm_harness(folder, build / "icount.elf", fuzz=fuzz, icount=True)
        rc, out = T.run_qemu(elf, icount=True)
        if rc != 0:
            raise T.FirmwareBuildError(f"the harness failed on qemu (exit {rc}):\n{out[-800:]}")
        counts = T.icounts(out)
    objects: dict[str, T.ObjectReport | str] = {}
    for target, tools in (("arm", (T.ARM_CC, T.PICOLIBC_SPECS)), ("xtensa", (T.XTENSA_CC,))):
        why = _absent(*tools)
        objects[target] = why or T.compile_objects(folder, build / f"obj-{target}", target)
    return Measured(counts, objects, fuzz)


def esp32_cycles(instructions: float, c: Counted) -> float:
    """The ESP32 estimate: Cortex-M4F instructions (both cores run about one simple
    instruction per cycle on this straight-line code) + :data:`DIV_CYCLES` per division
    + :data:`SQRT_CYCLES` per square root."""
    return instructions + DIV_CYCLES * c.divisions + SQRT_CYCLES * c.square_roots


def _instruction_rows(m: T.Counts | str, fuzz_steps: int) -> list[Row]:
    rows = []
    n_counted = len(T.COUNTED)
    for i, entry in enumerate(ENTRIES):

        def of(triples: list[tuple[int, int, int]], i: int = i) -> list[int]:
            return [p[i] if i < n_counted else sum(p) for p in triples]

        if isinstance(m, str):
            typ = worst = None
            src_t = src_w = m
        else:
            vec, fz = of(m.vectors), of(m.fuzz)
            typ, worst = float(statistics.median(vec)), float(max(vec + fz))
            qemu = "qemu mps2-an386 -icount, Cortex-M4F -Os"
            fz_med, fz_max = (f"{statistics.median(fz):g}", f"{max(fz)}") if fz else ("-", "-")
            src_t = f"median of {len(vec)} test vectors ({qemu}; fuzz median {fz_med})"
            src_w = f"max over {len(vec)} test vectors ({max(vec)}) and {len(fz)} fuzz steps ({fz_max}) ({qemu})"
        label = f"{entry} ({'swing + thrust + step' if entry == 'period' else 'per call'})"
        rows.append(
            Row(
                f"instructions.{entry.removeprefix('aerobat_')}.typical",
                f"{label}, typical",
                typ,
                "instructions",
                src_t,
            )
        )
        rows.append(
            Row(
                f"instructions.{entry.removeprefix('aerobat_')}.worst",
                f"{label}, worst case",
                worst,
                "instructions",
                src_w,
            )
        )
    return rows


def _esp32_rows(instr: list[Row], c: Counted) -> list[Row]:
    rows = []
    for kind in ("typical", "worst"):
        n = next(r for r in instr if r.key == f"instructions.period.{kind}")
        if n.value is None:
            rows.append(Row(f"esp32.{kind}", f"ESP32 estimate per period, {kind}", None, "µs", n.source))
            continue
        cyc = esp32_cycles(n.value, c)
        formula = (
            f"({n.value:g} M4 instructions + {DIV_CYCLES} × {c.divisions} divisions + {SQRT_CYCLES} × "
            f"{c.square_roots} square roots) = {cyc:.0f} cycles / {CLOCK_HZ / 1e6:.0f} MHz"
        )
        rows.append(
            Row(f"esp32.{kind}", f"ESP32 estimate per period, {kind}", round(cyc / CLOCK_HZ * 1e6, 1), "µs", formula)
        )
    return rows


def _object_rows(objects: dict[str, T.ObjectReport | str]) -> list[Row]:
    rows = []
    names = {"arm": "Cortex-M4F (arm-none-eabi-gcc -Os)", "xtensa": "Xtensa lx106 (xtensa-lx106-elf-gcc -Os)"}
    for target, rep in objects.items():
        for sec in ("text", "data", "bss"):
            v = None if isinstance(rep, str) else float(getattr(rep, sec))
            src = rep if isinstance(rep, str) else f"{names[target]}, size -A of the component's objects"
            what = ".text + .rodata" if sec == "text" else f".{sec}"
            rows.append(Row(f"{sec}.{target}", f"{what}, {target}", v, "B", src))
    for target, rep in objects.items():
        v = None if isinstance(rep, str) else float(rep.text_by_source[SWING_SOURCE])
        src = rep if isinstance(rep, str) else f"{names[target]}, size -A of {SWING_SOURCE}'s object"
        rows.append(Row(f"text.swing.{target}", f".text + .rodata of the swing damper, {target}", v, "B", src))
    for target, rep in objects.items():
        if isinstance(rep, str):
            rows.append(Row(f"stack.{target}", f"largest stack frame, {target}", None, "B", rep))
            rows.append(Row(f"stack.swing.{target}", f"stack frame of aerobat_swing, {target}", None, "B", rep))
        else:
            fn, n = max(rep.stack.items(), key=lambda kv: kv[1])
            rows.append(
                Row(
                    f"stack.{target}",
                    f"largest stack frame, {target}",
                    float(n),
                    "B",
                    f"{fn} (-fstack-usage, {names[target]})",
                )
            )
            # aerobat_swing calls only its static helpers, which gcc inlines at -Os (their own frames counted if not)
            own = [v for k, v in rep.stack.items() if k in ("aerobat_swing", "section", "section_start")]
            rows.append(
                Row(
                    f"stack.swing.{target}",
                    f"stack frame of aerobat_swing, {target}",
                    float(sum(own)),
                    "B",
                    f"aerobat_swing and any helper gcc did not inline (-fstack-usage, {names[target]})",
                )
            )
    return rows


def rows(c: Counted, m: Measured | None, reason: str = "not measured: not requested") -> list[Row]:
    """The full table: every row present, measured ones None with ``reason`` when ``m`` is None."""
    if m is None:
        m = Measured(reason, {"arm": reason, "xtensa": reason}, 0)
    instr = _instruction_rows(m.counts, m.fuzz_steps)
    gen = "counted in the generated C, worst case (the allocation step's body × its bound)"
    return [
        *instr,
        Row("divisions", "divisions per period", float(c.divisions), "count", gen),
        Row("square_roots", "square roots per period", float(c.square_roots), "count", gen),
        *_esp32_rows(instr, c),
        *_object_rows(m.objects),
        Row(
            "rodata.allocation_table",
            "of the .text + .rodata: the allocation's table ALLOC_K (const data, in flash)",
            float(c.table_bytes),
            "B",
            "counted: a solve gain of n x m floats for each of the 2^n free sets, 4 B each, on both targets",
        ),
        Row("ram.state", "RAM: state struct aerobat_state_t", float(c.state_bytes), "B", "the caller's, sizeof"),
        Row(
            "ram.swing_state",
            "RAM: state struct aerobat_swing_t",
            float(c.swing_state_bytes),
            "B",
            "the caller's, sizeof",
        ),
        Row(
            "ram.work_thrust",
            "RAM: work array of aerobat_thrust",
            float(c.work_thrust_bytes),
            "B",
            "on the stack, 4 × sz_w",
        ),
        Row(
            "ram.work_step", "RAM: work array of aerobat_step", float(c.work_step_bytes), "B", "on the stack, 4 × sz_w"
        ),
        Row(
            "ram.total",
            "RAM: state structs + the larger work array",
            float(c.state_bytes + c.swing_state_bytes + max(c.work_thrust_bytes, c.work_step_bytes)),
            "B",
            "aerobat_state_t + aerobat_swing_t + the larger of the two work arrays (the entry points run one "
            "after the other); the largest stack frame is its own row",
        ),
    ]


def _fmt(v: float | None) -> str:
    if v is None:
        return "not measured"
    return f"{v:,.1f}" if v != int(v) else f"{int(v):,}"


def verdict(row: Row) -> str:
    """'PASS' or 'FAIL' against :data:`TARGETS`, '' for a row without a target, '?' not measured."""
    if row.key not in TARGETS:
        return ""
    if row.value is None:
        return "?"
    return "PASS" if row.value <= TARGETS[row.key] else "FAIL"


def markdown(table: list[Row], targets: bool = False) -> str:
    """The table in Markdown; with ``targets`` a target and a PASS/FAIL column."""
    head = "| measure | value | unit | how |"
    rule = "|---|---|---|---|"
    if targets:
        head, rule = head + " target | |", rule + "---|---|"
    lines = [head, rule]
    for r in table:
        line = f"| {r.measure} | {_fmt(r.value)} | {r.unit} | {r.source} |"
        if targets:
            line += f" {'≤ ' + _fmt(TARGETS[r.key]) if r.key in TARGETS else ''} | {verdict(r)} |"
        lines.append(line)
    return "\n".join(lines) + "\n"


def as_json(table: list[Row]) -> list[dict[str, Any]]:
    """The rows as the manifest's ``resources`` list."""
    return [asdict(r) for r in table]


def update_component(folder: Path, table: list[Row]) -> None:
    """Write ``table`` into the component in ``folder``: manifest.json's ``resources`` and
    the README's section between :data:`BEGIN` and :data:`END`."""
    mpath, rpath = folder / "manifest.json", folder / "README.md"
    manifest = json.loads(mpath.read_text())
    manifest["resources"] = as_json(table)
    mpath.write_text(json.dumps(manifest, indent=2) + "\n")
    readme = rpath.read_text()
    head, rest = readme.split(BEGIN, 1)
    rpath.write_text(f"{head}{BEGIN}\n{markdown(table)}{END}{rest.split(END, 1)[1]}")
