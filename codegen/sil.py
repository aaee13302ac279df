"""Software in the loop: the generated component compiled for the host and called
through ctypes, with the same ``tick`` as the simulation's Python controller.

The library is built with the strict flags of the firmware checks (C99, every warning an
error, no double promotion) plus ``-fPIC -shared``; the state struct mirrors
``aerobat_state_t`` of ``include/aerobat_guard.h``.
"""

from __future__ import annotations

import ctypes
import shutil
import subprocess
import tempfile
from pathlib import Path

import numpy as np

from aerobat.design.onboard import NX
from aerobat.errors import AerobatError

STRICT = ("-std=c99", "-Wall", "-Wextra", "-Werror", "-Wdouble-promotion", "-Wfloat-conversion", "-Wshadow")
SOURCES = ("src/aerobat_gen.c", "src/aerobat_guard.c")


class FirmwareBuildError(AerobatError):
    """The generated C did not compile (or the compiler is missing)."""


def compile_host(component: Path, out: Path, extra: tuple[str, ...] = (), compiler: str = "gcc") -> Path:
    """Compile the component in ``component`` into the shared library ``out``."""
    if shutil.which(compiler) is None:
        raise FirmwareBuildError(f"C compiler {compiler!r} not found on PATH")
    cmd = [
        compiler,
        *STRICT,
        "-O2",
        "-fPIC",
        "-shared",
        *extra,
        f"-I{component / 'include'}",
        f"-I{component / 'src'}",
        *[str(component / s) for s in SOURCES],
        "-lm",
        "-o",
        str(out),
    ]
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        raise FirmwareBuildError(f"{' '.join(cmd)}\n{r.stderr[-3000:]}")
    return out


class CState(ctypes.Structure):
    _fields_ = [("xhat", ctypes.c_float * NX), ("u", ctypes.c_float * 6), ("status", ctypes.c_uint32)]


class CController:
    """The compiled component as a simulation controller (``tick``) and for test vectors."""

    def __init__(self, component: Path, nx: int = NX, nu: int = 6) -> None:
        if (nx, nu) != (NX, 6):
            raise FirmwareBuildError(f"the ctypes mirror is for NX = {NX}, NU = 6, not {nx}, {nu}")
        self._dir = tempfile.mkdtemp(prefix="aerobat-sil-")
        lib = compile_host(Path(component), Path(self._dir) / "libaerobat_guard.so")
        self.lib = ctypes.CDLL(str(lib))
        fp = ctypes.POINTER(ctypes.c_float)
        self.lib.aerobat_thrust.argtypes = [ctypes.POINTER(CState), fp, fp]
        self.lib.aerobat_thrust.restype = ctypes.c_uint32
        self.lib.aerobat_step.argtypes = [ctypes.POINTER(CState), fp, ctypes.c_uint32, ctypes.c_float]
        self.lib.aerobat_step.restype = ctypes.c_uint32
        self.lib.aerobat_init.argtypes = [ctypes.POINTER(CState), fp]
        self.state = CState()
        self._ref = np.zeros(18, np.float32)
        self._y = np.zeros(6, np.float32)
        self._f = np.zeros(nu, np.float32)

    def reset(self) -> None:
        """A fresh (zeroed) state, as after construction: the next run starts clean."""
        self.state = CState()

    def __del__(self) -> None:
        shutil.rmtree(getattr(self, "_dir", ""), ignore_errors=True)

    @staticmethod
    def _p(a: np.ndarray) -> ctypes._Pointer[ctypes.c_float]:
        return a.ctypes.data_as(ctypes.POINTER(ctypes.c_float))

    def init(self, pose: np.ndarray) -> None:
        p = np.asarray(pose, np.float32)
        self.lib.aerobat_init(ctypes.byref(self.state), self._p(p))

    def thrust(self, ref: np.ndarray) -> tuple[np.ndarray, int]:
        self._ref[:] = ref
        st = self.lib.aerobat_thrust(ctypes.byref(self.state), self._p(self._ref), self._p(self._f))
        return self._f.astype(float), int(st)

    def step(self, y: np.ndarray, valid_mask: int, dt: float) -> int:
        self._y[:] = y
        return int(self.lib.aerobat_step(ctypes.byref(self.state), self._p(self._y), valid_mask, dt))

    @property
    def xhat(self) -> np.ndarray:
        return np.ctypeslib.as_array(self.state.xhat).astype(float)

    def set_xhat(self, xhat: np.ndarray) -> None:
        np.ctypeslib.as_array(self.state.xhat)[:] = np.asarray(xhat, np.float32)

    def tick(
        self, xhat: np.ndarray, ref: np.ndarray, y: np.ndarray, valid: np.ndarray, dt: float
    ) -> tuple[np.ndarray, np.ndarray, int]:
        """The simulation's controller call (simulate.Controller). The estimate lives in the
        C state; ``xhat`` (the previous return, exactly representable) is written back
        each call so the first call starts from the simulation's initial estimate."""
        self.set_xhat(xhat)
        u, st_t = self.thrust(ref)
        mask = int(sum(1 << k for k in range(6) if valid[k] > 0.5))
        st_o = self.step(y, mask, dt)
        return u, self.xhat, st_t | st_o
