"""Software in the loop: the generated component compiled for the host and called
through ctypes, with the same ``tick`` as the simulation's Python controller.

The library is built with the strict flags of the firmware checks (C99, every warning an
error, no double promotion) plus ``-fPIC -shared``; the state struct mirrors
``aerobat_state_t`` of ``include/aerobat_guard.h``, sized from the component's
``manifest.json`` (its ``nx`` estimate entries and ``nu`` thrusters), and
``aerobat_swing_t`` of ``include/aerobat_swing.h`` (its number of notches). The swing
damper of the component (:class:`CSwing`, ``aerobat_swing``) is the controller's
``damper`` when its gains are on: the simulator then runs it in front of ``tick``.
"""

from __future__ import annotations

import ctypes
import shutil
import tempfile
from pathlib import Path

import numpy as np

from aerobat.codegen.abi import c_state, c_swing_state, compile_host, component_sizes, component_swing
from aerobat.codegen.esp_idf import build_component, write_component
from aerobat.design.artefacts import Design
from aerobat.design.law import NG, OnboardLaw
from aerobat.design.law.swing import CHANNELS
from aerobat.symbolic.model import Model


class CSwing:
    """The component's swing damper (``aerobat_swing``) with its own state, called like
    :class:`aerobat.design.law.swing.SwingDamper`: ``reset`` (``aerobat_swing_init``),
    ``add_to(ref, angles, valid)``; ``gains`` [1/s] as compiled in, ``status`` the last
    call's bits."""

    def __init__(self, lib: ctypes.CDLL, notches: int, gains: np.ndarray) -> None:
        self.lib, self.gains = lib, np.asarray(gains, float)
        self.State = c_swing_state(notches)
        fp = ctypes.POINTER(ctypes.c_float)
        lib.aerobat_swing_init.argtypes = [ctypes.POINTER(self.State)]
        lib.aerobat_swing_init.restype = None
        lib.aerobat_swing.argtypes = [ctypes.POINTER(self.State), fp, ctypes.c_uint32, fp]
        lib.aerobat_swing.restype = ctypes.c_uint32
        self._angles, self._ref = np.zeros(3, np.float32), np.zeros(3 * NG, np.float32)
        self._angles_p, self._ref_p = self._angles.ctypes.data_as(fp), self._ref.ctypes.data_as(fp)
        self.status = 0
        self.reset()

    def reset(self) -> None:
        self.state = self.State()
        self._state_p = ctypes.byref(self.state)
        self.lib.aerobat_swing_init(self._state_p)

    def swing(self, angles: np.ndarray, valid: bool, ref: np.ndarray) -> tuple[np.ndarray, int]:
        """(ref after aerobat_swing, as float, and its status bits) for ``ref`` (18) and
        the relative roll, pitch, yaw ``angles`` [rad]."""
        self._angles[:] = angles
        self._ref[:] = ref
        self.status = int(self.lib.aerobat_swing(self._state_p, self._angles_p, 1 if valid else 0, self._ref_p))
        return self._ref.astype(float), self.status

    def add_to(self, ref: np.ndarray, angles: np.ndarray, valid: bool = True) -> np.ndarray:
        """As SwingDamper.add_to: ``ref`` (in place) gets what the C added to its float copy
        (the other entries keep their double values); returns the accelerations [rad/s^2]."""
        before = np.asarray(ref, float).astype(np.float32)
        out, _ = self.swing(angles, valid, ref)
        acc = out - before.astype(float)
        ref += acc
        return acc[[2 * NG + c for c in CHANNELS]]


class CController:
    """The compiled component as a simulation controller (``tick``, and its swing damper
    ``damper``: None when the component's gains are all 0) and for test vectors."""

    _BITS = 1 << np.arange(NG)  # valid flags -> the C API's measurement mask

    def __init__(self, component: Path) -> None:
        nx, self.nu = component_sizes(Path(component))
        self.State = c_state(nx, self.nu)
        self._dir = tempfile.mkdtemp(prefix="aerobat-sil-")
        lib = compile_host(Path(component), Path(self._dir) / "libaerobat_guard.so")
        self.lib = ctypes.CDLL(str(lib))
        fp = ctypes.POINTER(ctypes.c_float)
        self.lib.aerobat_thrust.argtypes = [ctypes.POINTER(self.State), fp, fp]
        self.lib.aerobat_thrust.restype = ctypes.c_uint32
        self.lib.aerobat_step.argtypes = [ctypes.POINTER(self.State), fp, ctypes.c_uint32, ctypes.c_float]
        self.lib.aerobat_step.restype = ctypes.c_uint32
        # buffers and their pointers made once: the per-tick calls only copy into them
        self._ref, self._y = np.zeros(3 * NG, np.float32), np.zeros(NG, np.float32)
        self._f = np.zeros(self.nu, np.float32)
        self._ref_p, self._y_p, self._f_p = (a.ctypes.data_as(fp) for a in (self._ref, self._y, self._f))
        swing = component_swing(Path(component))
        gains = np.array(list(swing["gains_per_s"].values()), float)
        self.swing_damper = CSwing(self.lib, len(swing["notches"]), gains)
        self.damper: CSwing | None = self.swing_damper if swing["on"] else None
        self.reset()

    @classmethod
    def from_law(cls, model: Model, design: Design, law: OnboardLaw | None = None) -> CController:
        """Generate the host component of ``law`` (default: the design's onboard law) into a
        temporary folder and compile it."""
        with tempfile.TemporaryDirectory(prefix="aerobat-component-") as tmp:
            write_component(build_component(model, design, "host", law=law), Path(tmp))
            return cls(Path(tmp))

    def reset(self) -> None:
        """A fresh (zeroed) state, as after construction, and the swing damper at rest:
        the next run starts clean."""
        self.swing_damper.reset()
        self.state = self.State()
        self._state_p = ctypes.byref(self.state)
        self._xhat = np.ctypeslib.as_array(self.state.xhat)

    def __del__(self) -> None:
        shutil.rmtree(getattr(self, "_dir", ""), ignore_errors=True)

    def swing(self, angles: np.ndarray, valid: bool, ref: np.ndarray) -> tuple[np.ndarray, int]:
        """``aerobat_swing`` on a copy of ``ref``: (the reference after it, its status bits)."""
        return self.swing_damper.swing(angles, valid, ref)

    def thrust(self, ref: np.ndarray) -> tuple[np.ndarray, int]:
        self._ref[:] = ref
        st = self.lib.aerobat_thrust(self._state_p, self._ref_p, self._f_p)
        return self._f.astype(float), int(st)

    def step(self, y: np.ndarray, valid_mask: int, dt: float) -> int:
        self._y[:] = y
        return int(self.lib.aerobat_step(self._state_p, self._y_p, valid_mask, dt))

    @property
    def xhat(self) -> np.ndarray:
        return self._xhat.astype(float)

    def set_xhat(self, xhat: np.ndarray) -> None:
        self._xhat[:] = xhat

    def tick(
        self, xhat: np.ndarray, ref: np.ndarray, y: np.ndarray, valid: np.ndarray, dt: float
    ) -> tuple[np.ndarray, np.ndarray, int]:
        """The simulation's controller call (simulate.Controller). The estimate lives in the
        C state; ``xhat`` (the previous return, exactly representable) is written back
        each call so the first call starts from the simulation's initial estimate."""
        self.set_xhat(xhat)
        u, st_t = self.thrust(ref)
        mask = int(self._BITS @ (np.asarray(valid) > 0.5))
        st_o = self.step(y, mask, dt)
        return u, self.xhat, st_t | st_o
