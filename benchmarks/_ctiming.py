"""Shared by the benchmark scripts: gcc, the C timing loop, and the calibrated timer.

The scripts run as ``python benchmarks/NAME.py``, so this folder is on sys.path.
"""

from __future__ import annotations

import ctypes
import statistics
import subprocess
import time
from collections.abc import Callable
from pathlib import Path

GCC = ["gcc", "-O2", "-fPIC", "-shared"]
COMPILE_TIMEOUT_S = 300.0
LOOP_C = """typedef int (*fn_t)(const double**, double**, long long*, double*, int);
void bench_loop(void* f, const double** arg, double** res, long long* iw, double* w, long n) {
  fn_t fn = (fn_t)f;
  for (long i = 0; i < n; ++i) fn(arg, res, iw, w, 0);
}
"""


def log(msg: str) -> None:
    print(msg, flush=True)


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


def median_us(run: Callable[[int], float], repeats: int, n0: int) -> float:
    """Median over ``repeats`` of the time per call [µs] of ``run(n)`` (n calls, returns
    seconds), with n calibrated from ``n0`` up to about 0.2 s per repeat."""
    n = n0
    while (t := run(n)) < 0.05:
        n *= 4
    n = max(n0, int(n * 0.2 / t))
    return 1e6 * statistics.median(run(n) / n for _ in range(repeats))


def timing_loop(work: Path) -> Callable[..., None]:
    """Compile and load ``bench_loop(f, arg, res, iw, w, n)``: n calls of a CasADi-convention C function."""
    (work / "loop.c").write_text(LOOP_C)
    _, lib = compile_c(work / "loop.c")
    assert lib is not None, "cannot compile the timing loop with gcc"
    loop = lib.bench_loop
    loop.argtypes, loop.restype = [ctypes.c_void_p] * 5 + [ctypes.c_long], None
    return loop
