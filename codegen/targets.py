"""Cross-compilation and the emulated MCU (docs/design.md, "Code generation",
verifications 3 and 4; the benchmark).

- ARM Cortex-M4F (``arm-none-eabi-gcc``, hard float, single-precision FPU) with picolibc:
  the component's objects and a harness linked with picolibc's float-only printf
  (``-DPICOLIBC_FLOAT_PRINTF_SCANF``) so the linked ELF holds no double routine either.
- Xtensa lx106 (``xtensa-lx106-elf-gcc``, an Xtensa core like the ESP32's but without FPU:
  every float operation is a ``__*sf3`` call, every double one a ``__*df3`` call). Debian's
  toolchain has no C library headers: a shim ``math.h`` declares the float functions.
- qemu ``-M mps2-an386 -cpu cortex-m4`` with semihosting on stdout (``--crt0=semihost``
  so that ``main``'s return ends qemu with its exit status); instruction counts with
  ``-icount shift=8`` and SysTick (25 MHz, 40 ns per tick, 2^8 ns per instruction; exact
  on calibration loops).
"""

from __future__ import annotations

import re
import shutil
import subprocess
from dataclasses import dataclass
from pathlib import Path

from aerobat.codegen.abi import SOURCES, STRICT, FirmwareBuildError

ARM_CC = "arm-none-eabi-gcc"
XTENSA_CC = "xtensa-lx106-elf-gcc"
QEMU = "qemu-system-arm"
WARN = STRICT  # the host build's strict flags (sil.py)
ARM_CPU = ("-mcpu=cortex-m4", "-mthumb", "-mfloat-abi=hard", "-mfpu=fpv4-sp-d16")
PICOLIBC = ("--specs=picolibc.specs", "--oslib=semihost", "--crt0=semihost")
ARM_MEMORY = (
    "-Wl,--defsym=__flash=0x00000000",
    "-Wl,--defsym=__flash_size=0x400000",
    "-Wl,--defsym=__ram=0x20000000",
    "-Wl,--defsym=__ram_size=0x400000",
)
XTENSA = ("-mlongcalls", "-ffreestanding")
ICOUNT_SHIFT = 8
XTENSA_MATH_SHIM = """/* shim for the compile check: Debian's lx106 toolchain ships no C library headers */
#ifndef AEROBAT_SHIM_MATH_H
#define AEROBAT_SHIM_MATH_H
float sinf(float); float cosf(float); float tanf(float); float asinf(float); float acosf(float);
float atanf(float); float atan2f(float, float); float sqrtf(float); float expf(float); float logf(float);
float powf(float, float); float fabsf(float); float fminf(float, float); float fmaxf(float, float);
float floorf(float); float ceilf(float); float fmodf(float, float); float tanhf(float);
#endif
"""


#: picolibc's specs file for the Cortex-M4F build: a "tool" of its own, because Debian ships it
#: apart from the compiler (a common embedded set-up has gcc-arm-none-eabi without it)
PICOLIBC_SPECS = "picolibc.specs"
#: the Debian package that provides each tool the targets use
PACKAGES = {
    ARM_CC: "gcc-arm-none-eabi",
    "arm-none-eabi-nm": "binutils-arm-none-eabi",
    "arm-none-eabi-size": "binutils-arm-none-eabi",
    PICOLIBC_SPECS: "picolibc-arm-none-eabi",
    XTENSA_CC: "gcc-xtensa-lx106",
    QEMU: "qemu-system-arm",
}


def have(tool: str) -> bool:
    """Whether ``tool`` (a program on PATH, or :data:`PICOLIBC_SPECS`) is installed."""
    if tool == PICOLIBC_SPECS:
        if shutil.which(ARM_CC) is None:
            return False
        r = subprocess.run([ARM_CC, f"-print-file-name={PICOLIBC_SPECS}"], capture_output=True, text=True)
        # gcc prints the bare name back when it finds no such file
        return r.returncode == 0 and Path(r.stdout.strip()).is_absolute() and Path(r.stdout.strip()).is_file()
    return shutil.which(tool) is not None


def missing(*tools: str) -> list[str]:
    """The tools among ``tools`` that are not installed, each with its Debian package."""
    return [f"{t} (Debian: {PACKAGES.get(t, '?')})" for t in tools if not have(t)]


def _run(cmd: list[str], timeout: float = 300) -> subprocess.CompletedProcess[str]:
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)
    if r.returncode != 0:
        raise FirmwareBuildError(f"{' '.join(cmd)}\n{r.stdout[-1500:]}{r.stderr[-3000:]}")
    return r


@dataclass(frozen=True)
class ObjectReport:
    """The component compiled for one target: objects, undefined symbols, section sizes
    (text = .text + .rodata, data, bss; bytes) and the largest static stack frame."""

    target: str
    objects: list[Path]
    undefined: list[str]
    text: int
    data: int
    bss: int
    stack: dict[str, int]
    text_by_source: dict[str, int]  # source file (as in SOURCES) -> its object's .text + .rodata [B]


def _sizes(size_tool: str, objects: list[Path]) -> tuple[int, int, int]:
    text = data = bss = 0
    for o in objects:
        out = _run([size_tool, "-A", str(o)]).stdout
        for line in out.splitlines():
            m = re.match(r"^(\.\S+)\s+(\d+)\s+\d+", line)
            if not m:
                continue
            name, n = m.group(1), int(m.group(2))
            if name.startswith((".text", ".rodata", ".literal")):
                text += n
            elif name.startswith(".data"):
                data += n
            elif name.startswith(".bss"):
                bss += n
    return text, data, bss


def _stack(su_files: list[Path]) -> dict[str, int]:
    out: dict[str, int] = {}
    for f in su_files:
        if f.is_file():
            for line in f.read_text().splitlines():
                parts = line.split("\t")
                if len(parts) >= 2:
                    out[parts[0].split(":")[-1]] = int(parts[1])
    return out


def compile_objects(component: Path, build: Path, target: str) -> ObjectReport:
    """Compile the component's sources for ``target`` ('arm' or 'xtensa') at -Os with the
    strict warnings; report their undefined symbols, sizes and stack frames."""
    build.mkdir(parents=True, exist_ok=True)
    inc = [f"-I{component / 'include'}", f"-I{component / 'src'}"]
    if target == "arm":
        cc, nm, size = ARM_CC, "arm-none-eabi-nm", "arm-none-eabi-size"
        flags = [*ARM_CPU, "--specs=picolibc.specs"]
    elif target == "xtensa":
        cc, nm, size = XTENSA_CC, "xtensa-lx106-elf-nm", "xtensa-lx106-elf-size"
        shim = build / "shim"
        shim.mkdir(exist_ok=True)
        (shim / "math.h").write_text(XTENSA_MATH_SHIM)
        flags = [*XTENSA, f"-isystem{shim}"]
    else:
        raise ValueError(f"target = {target!r}: must be 'arm' or 'xtensa'")
    if not have(cc):
        raise FirmwareBuildError(f"{cc} not found: install Debian's gcc-arm-none-eabi / gcc-xtensa-lx106")
    objects, sus = [], []
    for src in SOURCES:
        obj = build / f"{Path(src).stem}.{target}.o"
        _run([cc, *WARN, "-Os", "-fstack-usage", *flags, *inc, "-c", str(component / src), "-o", str(obj)])
        objects.append(obj)
        sus.append(obj.with_suffix(".su"))
    undefined = sorted({ln.split()[-1] for o in objects for ln in _run([nm, "-u", str(o)]).stdout.splitlines() if ln})
    text, data, bss = _sizes(size, objects)
    by_source = {src: _sizes(size, [o])[0] for src, o in zip(SOURCES, objects, strict=True)}
    return ObjectReport(target, objects, undefined, text, data, bss, _stack(sus), by_source)


def build_arm_harness(component: Path, out: Path, fuzz: int = 0, icount: bool = False, strict: bool = True) -> Path:
    """The test harness (test/test_main.c) linked for the Cortex-M4F, float-only printf.
    ``strict=False`` drops -Werror and the float warnings (for the baseline benchmark)."""
    if not have(ARM_CC):
        raise FirmwareBuildError(f"{ARM_CC} not found: install Debian's gcc-arm-none-eabi and picolibc-arm-none-eabi")
    defs = ["-DPICOLIBC_FLOAT_PRINTF_SCANF"]
    if fuzz:
        defs.append(f"-DAEROBAT_FUZZ={fuzz}")
    if icount:
        defs += ["-DAEROBAT_ICOUNT", f"-DICOUNT_SHIFT={ICOUNT_SHIFT}"]
    srcs = [str(component / s) for s in SOURCES] + [str(component / "test/test_main.c")]
    inc = [f"-I{component / d}" for d in ("include", "src", "test")]
    warn = WARN if strict else ("-std=c99",)
    _run([ARM_CC, *warn, "-Os", *ARM_CPU, *PICOLIBC, *ARM_MEMORY, *defs, *inc, *srcs, "-o", str(out)])
    return out


#: the entry points counted per period, in the order of :class:`Counts`' tuples
COUNTED = ("swing", "thrust", "step")


@dataclass(frozen=True)
class Counts:
    """Instructions per call on the emulated Cortex-M4F, the measuring overhead removed:
    one entry per counted period of the harness (``vectors``: the test vectors, in order;
    ``fuzz``: the fuzz steps), each (swing, thrust, step) (:data:`COUNTED`)."""

    vectors: list[tuple[int, int, int]]
    fuzz: list[tuple[int, int, int]]


_ICOUNT = re.compile(r"^icount (vector|fuzz) \d+ swing (\d+) thrust (\d+) step (\d+)$", re.MULTILINE)


def icounts(stdout: str) -> Counts:
    """The harness's 'icount empty E' and 'icount vector|fuzz N swing W thrust T step S'
    lines (test_main.c built with ``icount=True``) as :class:`Counts`."""
    m = re.search(r"^icount empty (\d+)$", stdout, re.MULTILINE)
    if not m:
        raise FirmwareBuildError(f"no 'icount empty' line in the harness output:\n{stdout[-500:]}")
    e = int(m.group(1))
    got: dict[str, list[tuple[int, int, int]]] = {"vector": [], "fuzz": []}
    for kind, w, t, s in _ICOUNT.findall(stdout):
        got[kind].append((int(w) - e, int(t) - e, int(s) - e))
    if not got["vector"]:
        raise FirmwareBuildError(f"no 'icount vector' line in the harness output:\n{stdout[-500:]}")
    return Counts(got["vector"], got["fuzz"])


def icount(stdout: str) -> dict[str, int]:
    """Instructions of the first test vector's swing, thrust and step and their sum (the period)."""
    w, t, s = icounts(stdout).vectors[0]
    return {"swing": w, "thrust": t, "step": s, "total": w + t + s}


def run_qemu(elf: Path, icount: bool = False, timeout: float = 120) -> tuple[int, str]:
    """(exit status, stdout) of ``elf`` on the emulated Cortex-M4F."""
    if not have(QEMU):
        raise FirmwareBuildError(f"{QEMU} not found: install Debian's qemu-system-arm")
    cmd = [QEMU, "-M", "mps2-an386", "-cpu", "cortex-m4", "-display", "none", "-serial", "none", "-monitor", "none"]
    cmd += ["-chardev", "stdio,id=c0", "-semihosting-config", "enable=on,target=native,chardev=c0"]
    if icount:
        cmd += ["-icount", f"shift={ICOUNT_SHIFT}"]
    cmd += ["-kernel", str(elf)]
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, stdin=subprocess.DEVNULL)
    return r.returncode, r.stdout


def parse_swing(stdout: str) -> list[tuple[list[float], int]]:
    """Per case: (r'' of the guard's roll, pitch, yaw after aerobat_swing, its status) from
    the harness's 'swing k a b c status' lines."""
    out = []
    for line in stdout.splitlines():
        if line.startswith("swing "):
            parts = line.split()
            out.append(([float(v) for v in parts[2:5]], int(parts[5])))
    return out


def parse_harness(stdout: str) -> list[tuple[list[float], list[float]]]:
    """Per case: (thrusts, next estimate) from the harness's 'case k u ... x ...' lines."""
    out = []
    for line in stdout.splitlines():
        if line.startswith("case "):
            u_part, x_part = line.split(" u ", 1)[1].split(" x ")
            out.append(([float(v) for v in u_part.split()], [float(v) for v in x_part.split()]))
    return out
