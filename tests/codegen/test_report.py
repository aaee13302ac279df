"""The component's resource report (codegen/report.py) and the example task
(examples/hover_task/main/main.c). Rows measured with the cross tools and qemu are
checked when the tools are installed; AEROBAT_REQUIRE_TARGETS=1 (CI) turns a missing tool
into a failure, as in tests/codegen/test_firmware_targets.py."""

from __future__ import annotations

import json
import re
import shutil
import statistics
import subprocess
from pathlib import Path

import pytest
from test_firmware_targets import require

from aerobat.codegen import report
from aerobat.codegen import targets as T
from aerobat.codegen.abi import STRICT

pytestmark = [pytest.mark.solver, pytest.mark.cross_compiler]

KEYS = [
    *(f"instructions.{e}.{k}" for e in ("swing", "thrust", "step", "period") for k in ("typical", "worst")),
    "divisions",
    "square_roots",
    "esp32.typical",
    "esp32.worst",
    *(f"{s}.{t}" for t in ("arm", "xtensa") for s in ("text", "data", "bss")),
    "text.swing.arm",
    "text.swing.xtensa",
    "stack.arm",
    "stack.swing.arm",
    "stack.xtensa",
    "stack.swing.xtensa",
    "rodata.allocation_table",
    "ram.state",
    "ram.swing_state",
    "ram.work_thrust",
    "ram.work_step",
    "ram.total",
]


@pytest.fixture(scope="module")
def measured(paper_component, tmp_path_factory):
    """(folder, table): a copy of the default component with its measured table written in."""
    require(T.ARM_CC, T.QEMU, T.XTENSA_CC)
    folder = tmp_path_factory.mktemp("measured") / "component"
    shutil.copytree(paper_component[1], folder)
    table = report.rows(
        report.counted(json.loads((folder / "manifest.json").read_text())), report.measure(folder, folder / "build")
    )
    report.update_component(folder, table)
    return folder, table


def test_the_manifest_has_every_row_with_its_unit(paper_component) -> None:
    comp, _ = paper_component
    rows = json.loads(comp.files["manifest.json"])["resources"]
    assert [r["key"] for r in rows] == KEYS
    for r in rows:
        assert r["unit"] in {"instructions", "count", "µs", "B"}, r
        assert r["measure"] and r["source"], r
        # built in memory only: the tool rows say so, the counted ones have numbers
        if r["key"].startswith(("instructions.", "esp32.", "text.", "data.", "bss.", "stack.")):
            assert r["value"] is None and r["source"].startswith("not measured"), r
        elif r["key"].startswith("ram.work"):
            # the work array the API passes: none (0 B) where the generated C keeps its
            # work in local scalars, as CasADi does for these functions
            assert isinstance(r["value"], float) and r["value"] >= 0, r
        else:
            assert isinstance(r["value"], float) and r["value"] > 0, r
    v = {r["key"]: r["value"] for r in rows}
    # the RAM as a whole: both state structs and the larger work array (never live together)
    assert v["ram.total"] == v["ram.state"] + v["ram.swing_state"] + max(v["ram.work_thrust"], v["ram.work_step"])


def _arm_ops(obj: Path) -> dict[str, dict[str, int]]:
    """vdiv.f32 and vsqrt.f32 per function in the disassembly of ``obj``."""
    out = subprocess.run(["arm-none-eabi-objdump", "-d", str(obj)], capture_output=True, text=True, check=True).stdout
    ops: dict[str, dict[str, int]] = {}
    fn = ""
    for line in out.splitlines():
        m = re.match(r"^[0-9a-f]+ <(\w+)>:$", line)
        if m:
            fn = m.group(1)
            ops[fn] = {"vdiv.f32": 0, "vsqrt.f32": 0}
        for op in ("vdiv.f32", "vsqrt.f32"):
            if re.search(rf"\s{re.escape(op)}\s", line):
                ops[fn][op] += 1
    return ops


def _c_ops(source: str) -> dict[str, dict[str, int]]:
    """Division operators and sqrtf calls per generated function, read from the C text:
    each exported aerobat_gen_* wrapper's ``return casadi_fN(...)`` names its body."""
    out = {}
    for name, body_fn in re.findall(
        r"int (aerobat_gen_\w+)\(const casadi_real\*\* arg.*?\n  return (casadi_f\d+)\(", source, re.S
    ):
        start = source.index(f"static int {body_fn}(")
        body = re.sub(r"/\*.*?\*/", "", source[start : source.index("\n}\n", start)], flags=re.S)
        out[name] = {"div": len(re.findall(r"[\w)]\s*/\s*[\w(]", body)), "sqrt": len(re.findall(r"\bsqrtf\(", body))}
    return out


def test_divisions_and_square_roots_match_an_independent_count(paper_component, tmp_path) -> None:
    """The manifest's counts against the division operators and sqrtf calls of the C text
    (the allocation's step, alloc_step in aerobat_guard.c, at most ALLOC_STEPS times per
    period, every generated function once: the worst case) and against the FPU
    instructions of the Cortex-M4F objects: the same square roots, no more divisions (gcc
    turns a division by a power of two held in a variable into a multiplication, which the
    C count keeps); in the hand-written API the step's one division only."""
    comp, folder = paper_component
    guard = comp.files["src/aerobat_guard.c"]
    steps = int(re.search(r"#define ALLOC_STEPS (\d+)", guard).group(1))  # type: ignore[union-attr]
    rows = {r["key"]: r["value"] for r in json.loads(comp.files["manifest.json"])["resources"]}
    c_ops = _c_ops(comp.files["src/aerobat_gen.c"])
    parts = ("thrust_pre", "thrust_post", "observe")
    assert set(c_ops) == {f"aerobat_gen_{n}" for n in parts}
    start = guard.index("static int alloc_step(")
    step_body = re.sub(r"/\*.*?\*/", "", guard[start : guard.index("\n}\n", start)], flags=re.S)
    step_c = {"div": len(re.findall(r"[\w)]\s*/\s*[\w(]", step_body)), "sqrt": len(re.findall(r"\bsqrtf\(", step_body))}
    assert step_c == {"div": 1, "sqrt": 0}  # the ratio test's alpha
    per_c = {op: sum(v[op] for v in c_ops.values()) + steps * step_c[op] for op in ("div", "sqrt")}
    assert (rows["divisions"], rows["square_roots"]) == (per_c["div"], per_c["sqrt"]), per_c
    assert rows["divisions"] == comp.divisions_per_step
    require(T.ARM_CC, "arm-none-eabi-objdump")
    rep = T.compile_objects(folder, tmp_path, "arm")
    gen, guard_o, swing_o = (_arm_ops(o) for o in rep.objects)  # aerobat_gen.c, then the hand-written API
    assert all(v == {"vdiv.f32": 0, "vsqrt.f32": 0} for v in swing_o.values()), swing_o
    # the step's division, where gcc put alloc_step (inlined into aerobat_thrust or not)
    api = {op: sum(v[op] for v in guard_o.values()) for op in ("vdiv.f32", "vsqrt.f32")}
    assert api == {"vdiv.f32": 1, "vsqrt.f32": 0}, guard_o
    per = {op: sum(v[op] for v in gen.values()) + steps * api[op] for op in ("vdiv.f32", "vsqrt.f32")}
    assert per["vsqrt.f32"] == rows["square_roots"], per
    assert 0 < per["vdiv.f32"] <= rows["divisions"], per


def test_worst_case_and_typical_come_from_qemu(measured, tmp_path) -> None:
    """Both measured on qemu, worst >= typical for each entry point; the typical period
    equals the median of a separate harness run without the fuzz set (the emulation is
    deterministic: instruction counting, not timing)."""
    folder, table = measured
    rows = {r.key: r for r in table}
    for entry in ("swing", "thrust", "step", "period"):
        typ, worst = rows[f"instructions.{entry}.typical"], rows[f"instructions.{entry}.worst"]
        assert typ.value is not None and worst.value is not None
        assert worst.value >= typ.value > 0
        assert "qemu" in typ.source and "qemu" in worst.source and "5000 fuzz steps" in worst.source
    rc, out = T.run_qemu(T.build_arm_harness(folder, tmp_path / "plain.elf", icount=True), icount=True)
    assert rc == 0
    plain = T.icounts(out)
    assert plain.fuzz == [] and len(plain.vectors) == 64  # the 64 test vectors of esp_idf.test_vectors
    assert rows["instructions.period.typical"].value == statistics.median(sum(p) for p in plain.vectors)
    # the ESP32 estimate is its formula: instructions + 169 per division + 150 per square root, at 240 MHz
    n, d, q = (rows[k].value for k in ("instructions.period.typical", "divisions", "square_roots"))
    assert rows["esp32.typical"].value == pytest.approx((n + 169 * d + 150 * q) / 240, abs=0.05 + 1e-9)  # type: ignore[operator]
    assert all(r.value is not None for r in table), [r.key for r in table if r.value is None]


def test_the_allocation_table_row_is_the_symbol_in_the_objects(measured, tmp_path) -> None:
    """The counted size of ALLOC_K (2^6 sets x 6 x 5 floats: 7,680 B on the paper's layout)
    is the size of the symbol in the Cortex-M4F object (arm-none-eabi-nm -S), and within
    the .text + .rodata row."""
    folder, table = measured
    rows = {r.key: r.value for r in table}
    assert rows["rodata.allocation_table"] == 2**6 * 6 * 5 * 4
    rep = T.compile_objects(folder, tmp_path, "arm")
    guard = next(o for o in rep.objects if o.name.startswith("aerobat_guard"))
    nm = subprocess.run(["arm-none-eabi-nm", "-S", str(guard)], capture_output=True, text=True, check=True).stdout
    sizes = {ln.split()[-1]: int(ln.split()[1], 16) for ln in nm.splitlines() if len(ln.split()) == 4}
    assert sizes["ALLOC_K"] == rows["rodata.allocation_table"]
    assert rows["rodata.allocation_table"] < rows["text.arm"]


def test_the_readme_and_manifest_list_the_measured_numbers(measured) -> None:
    folder, table = measured
    readme = (folder / "README.md").read_text()
    section = readme.split(report.BEGIN)[1].split(report.END)[0]
    assert "not measured" not in section
    for r in table:
        assert f"| {r.measure} | {report._fmt(r.value)} | {r.unit} |" in section, r
    assert json.loads((folder / "manifest.json").read_text())["resources"] == report.as_json(table)


def test_missing_tools_are_named_not_guessed(paper_component, tmp_path, monkeypatch) -> None:
    monkeypatch.setenv("PATH", str(tmp_path))  # no compiler, no qemu
    comp, folder = paper_component
    m = report.measure(folder, tmp_path / "build")
    table = report.rows(report.counted(json.loads(comp.files["manifest.json"])), m)
    rows = {r.key: r for r in table}
    assert rows["instructions.period.worst"].value is None
    assert "not measured: arm-none-eabi-gcc (Debian: gcc-arm-none-eabi)" in rows["instructions.period.worst"].source
    assert "qemu-system-arm (Debian: qemu-system-arm) missing" in rows["instructions.period.worst"].source
    assert rows["text.xtensa"].source == "not measured: xtensa-lx106-elf-gcc (Debian: gcc-xtensa-lx106) missing"
    assert rows["divisions"].value == comp.divisions_per_step  # counted, not measured


#: minimal ESP-IDF / FreeRTOS declarations the example uses (names and signatures of the
#: ESP-IDF API reference, "High Resolution Timer (ESP Timer)" and "FreeRTOS (IDF)"), and a
#: host implementation: the task runs in app_main's call, three timer notifications (the
#: second reports two elapsed periods: one missed), then the program prints what it saw
STUBS = {
    "esp_err.h": """#pragma once
typedef int esp_err_t;
#define ESP_OK 0
#define ESP_ERROR_CHECK(x) do { if ((x) != ESP_OK) return; } while (0)
""",
    "esp_timer.h": """#pragma once
#include <stdint.h>
#include "esp_err.h"
typedef struct esp_timer *esp_timer_handle_t;
typedef void (*esp_timer_cb_t)(void *arg);
typedef struct { esp_timer_cb_t callback; void *arg; int dispatch_method; const char *name;
                 int skip_unhandled_events; } esp_timer_create_args_t;
esp_err_t esp_timer_create(const esp_timer_create_args_t *create_args, esp_timer_handle_t *out_handle);
esp_err_t esp_timer_start_periodic(esp_timer_handle_t timer, uint64_t period);
int64_t esp_timer_get_time(void);
""",
    "freertos/FreeRTOS.h": """#pragma once
#include <stdint.h>
typedef uint32_t TickType_t;
typedef int BaseType_t;
typedef unsigned int UBaseType_t;
typedef void *TaskHandle_t;
#define pdTRUE 1
#define portMAX_DELAY 0xffffffffu
""",
    "freertos/task.h": """#pragma once
#include "freertos/FreeRTOS.h"
typedef void (*TaskFunction_t)(void *);
BaseType_t xTaskCreatePinnedToCore(TaskFunction_t fn, const char *name, uint32_t stack, void *arg,
                                   UBaseType_t prio, TaskHandle_t *handle, BaseType_t core);
uint32_t ulTaskNotifyTake(BaseType_t clear, TickType_t wait);
BaseType_t xTaskNotifyGive(TaskHandle_t task);
TaskHandle_t xTaskGetCurrentTaskHandle(void);
""",
}
HOST = """#include <stdio.h>
#include <stdlib.h>
#include "esp_timer.h"
#include "freertos/task.h"
extern volatile uint32_t aerobat_overruns;
void app_main(void);
static esp_timer_create_args_t timer;
static uint64_t period_us;
static int64_t now_us;
static int takes, notified;
esp_err_t esp_timer_create(const esp_timer_create_args_t *a, esp_timer_handle_t *h) { timer = *a; *h = 0; return ESP_OK; }
esp_err_t esp_timer_start_periodic(esp_timer_handle_t t, uint64_t p) { (void)t; period_us = p; return ESP_OK; }
int64_t esp_timer_get_time(void) { return now_us += 10; }
BaseType_t xTaskCreatePinnedToCore(TaskFunction_t fn, const char *n, uint32_t s, void *arg, UBaseType_t p,
                                   TaskHandle_t *h, BaseType_t c) { (void)n; (void)s; (void)p; (void)h; (void)c; fn(arg); return 1; }
TaskHandle_t xTaskGetCurrentTaskHandle(void) { return (TaskHandle_t)&takes; }
BaseType_t xTaskNotifyGive(TaskHandle_t t) { notified = t == (TaskHandle_t)&takes; return 1; }
uint32_t ulTaskNotifyTake(BaseType_t clear, TickType_t wait) {
    (void)clear; (void)wait;
    if (takes == 3) {
        timer.callback(timer.arg);
        printf("period %llu name %s overruns %u notify %d\\n", (unsigned long long)period_us, timer.name,
               (unsigned)aerobat_overruns, notified);
        exit(0);
    }
    now_us += 2000;
    return ++takes == 2 ? 2u : 1u;
}
int main(void) { app_main(); return 1; }
"""


def test_the_example_task_runs_on_a_periodic_timer_and_counts_overruns(paper_component, paper_design, tmp_path) -> None:
    """main.c compiled with the component's strict flags (sil.STRICT) against the stubs,
    linked with the host stand-ins and run: the timer's period is the design's sample time
    in µs, the task waits on its notification (not on the tick), and one missed period
    shows in aerobat_overruns."""
    comp, folder = paper_component
    main_c = comp.files["examples/hover_task/main/main.c"]
    assert "vTaskDelayUntil" not in main_c and "pdMS_TO_TICKS" not in main_c
    stubs = tmp_path / "stubs"
    for rel, text in STUBS.items():
        (stubs / rel).parent.mkdir(parents=True, exist_ok=True)
        (stubs / rel).write_text(text)
    (tmp_path / "host.c").write_text(HOST)
    inc = [f"-I{stubs}", f"-I{folder / 'include'}", f"-I{folder / 'src'}"]
    exe = tmp_path / "example"
    srcs = [
        str(folder / "examples/hover_task/main/main.c"),
        *(str(folder / s) for s in T.SOURCES),
    ]
    subprocess.run(["gcc", *STRICT, "-O1", *inc, *srcs, "-c"], cwd=tmp_path, check=True)
    subprocess.run(["gcc", "-std=c99", "-O1", f"-I{stubs}", "-c", "host.c"], cwd=tmp_path, check=True)
    objs = [str(tmp_path / f"{Path(s).stem}.o") for s in [*srcs, "host.c"]]
    subprocess.run(["gcc", *objs, "-lm", "-o", str(exe)], check=True)
    r = subprocess.run([str(exe)], capture_output=True, text=True, timeout=30)
    assert r.returncode == 0, r.stdout + r.stderr
    # 2000 µs: the default design's Ts = 0.002 s; notify 1: the timer callback wakes the task it was created in
    assert r.stdout.strip() == f"period {round(paper_design.sample_time * 1e6)} name aerobat overruns 1 notify 1", (
        r.stdout
    )
