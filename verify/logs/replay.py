"""Replay: the onboard law run on a flight log's inputs, its thrusts compared with the
logged ones. This is the check that the firmware on the robot computes what the design
says it should.

The law is started as the firmware's ``aerobat_init`` starts it (the generated
``aerobat_guard.c``): the pose it was given (the log's ``initial_pose``, else the first
row's measurement), any non-finite entry replaced by the trim pose, rates zero, the
disturbance estimate and its low-passed copy at the trim's x_3*. Then, per row k, what
the firmware's loop does: u_k = ``aerobat_thrust(ref_k)``, then ``aerobat_step(y_k,
valid_k, dt_k)``, with the logged reference, measurement, flags and dt. The logged
reference is the one ``aerobat_thrust`` got, after the swing damper's ``aerobat_swing``
(docs/flight_logs.md): the damper is not re-run, its output is in the log.

Two laws: the onboard law through CasADi in double precision (:class:`PythonReplay`,
``onboard_law(model, design)``), or the generated C of ``aerobat codegen`` compiled for
the host and called through ctypes (:class:`CReplay`, :mod:`aerobat.codegen.sil`): its
own ``aerobat_init``, its own constants, single precision.

A row diverges when a thruster's replayed thrust differs from the logged one by more than
``tolerance`` (default 1e-4 N); the first divergence names the row, time, thruster and
both values. The status bits are compared too (reported, not a divergence).
"""

from __future__ import annotations

import ctypes
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from aerobat.design.artefacts import Design
from aerobat.design.law import NG, OnboardLaw
from aerobat.errors import ConfigError
from aerobat.jit import FastCall
from aerobat.symbolic import coordinates as co
from aerobat.verify.logs.flightlog import FlightLog

DEFAULT_TOLERANCE = 1e-4  # N


class Replayer(Protocol):
    """A law as the firmware calls it: ``start`` (``aerobat_init``), then per period
    ``period`` (``aerobat_thrust`` then ``aerobat_step``) -> (thrusts, status bits)."""

    name: str

    def start(self, pose: np.ndarray) -> None: ...

    def period(self, ref: np.ndarray, y: np.ndarray, valid: np.ndarray, dt: float) -> tuple[np.ndarray, int]: ...


def trim_pose(design: Design) -> np.ndarray:
    """The guard's pose at the design's hover trim (what ``aerobat_init`` puts in place of a
    non-finite measurement)."""
    return np.asarray(design.trim.q_f, float)[co.GUARD_IN_FREE]


class PythonReplay:
    """The onboard law through CasADi (double precision)."""

    name = "python"

    def __init__(self, law: OnboardLaw, design: Design) -> None:
        self.law, self.design = law, design
        self._tick = FastCall(law.tick)
        self.xhat = np.zeros(law.tick.nnz_in(0))

    def start(self, pose: np.ndarray) -> None:
        pose = np.asarray(pose, float)
        pose = np.where(np.isfinite(pose), pose, trim_pose(self.design))
        self.xhat = self.law.initial_estimate(pose, np.asarray(self.design.trim.x3, float))

    def period(self, ref: np.ndarray, y: np.ndarray, valid: np.ndarray, dt: float) -> tuple[np.ndarray, int]:
        u, xn, s = self._tick(self.xhat, ref, y, valid, dt)
        self.xhat = xn.copy()
        return u.copy(), int(s[0])


class CReplay:
    """The generated C of a component folder (``aerobat codegen``), compiled for the host."""

    name = "c"

    def __init__(self, component: Path) -> None:
        from aerobat.codegen.sil import CController

        self.c = CController(Path(component))
        fp = ctypes.POINTER(ctypes.c_float)
        self.c.lib.aerobat_init.argtypes = [ctypes.POINTER(self.c.State), fp]
        self.c.lib.aerobat_init.restype = None
        self._pose = np.zeros(NG, np.float32)
        manifest = json.loads((Path(component) / "manifest.json").read_text())
        self.design_hash = str(manifest.get("design_hash", ""))
        self.model_hash = str(manifest.get("model_hash", ""))

    def start(self, pose: np.ndarray) -> None:
        self.c.reset()
        self._pose[:] = pose
        self.c.lib.aerobat_init(self.c._state_p, self._pose.ctypes.data_as(ctypes.POINTER(ctypes.c_float)))

    def period(self, ref: np.ndarray, y: np.ndarray, valid: np.ndarray, dt: float) -> tuple[np.ndarray, int]:
        u, st_t = self.c.thrust(ref)
        mask = int(self.c._BITS @ (np.asarray(valid) > 0.5))
        st_o = self.c.step(y, mask, dt)
        return u, st_t | st_o


@dataclass(frozen=True)
class Divergence:
    """The first row where a replayed thrust differs from the logged one by more than the
    tolerance: ``row`` (0-based row of the log; ``line`` the telemetry file's line when
    known), ``time`` [s], ``thruster`` (1-based, the f-column), the two values [N]."""

    row: int
    line: int | None
    time: float
    thruster: int
    logged: float
    replayed: float

    @property
    def error(self) -> float:
        return abs(self.replayed - self.logged)

    def describe(self) -> str:
        where = f"row {self.row}" + (f" (line {self.line} of the telemetry)" if self.line is not None else "")
        return (
            f"{where}, t = {self.time:.6f} s, thruster f{self.thruster}: logged {self.logged:.9g} N, replayed "
            f"{self.replayed:.9g} N (error {self.error:.3g} N)"
        )


@dataclass(frozen=True)
class ReplayResult:
    """Logged and replayed thrusts (N, n_u) [N] and status bits, their comparison."""

    controller: str
    t: np.ndarray
    u_logged: np.ndarray
    u_replayed: np.ndarray
    status_logged: np.ndarray
    status_replayed: np.ndarray
    tolerance: float
    first_divergence: Divergence | None
    first_line: int | None = None

    @property
    def error(self) -> np.ndarray:
        return np.abs(self.u_replayed - self.u_logged)

    @property
    def diverged(self) -> bool:
        return self.first_divergence is not None

    @property
    def max_error(self) -> np.ndarray:
        return self.error.max(axis=0)

    @property
    def rms_error(self) -> np.ndarray:
        return np.sqrt(np.mean(self.error**2, axis=0))

    @property
    def status_mismatch(self) -> np.ndarray:
        """Rows whose replayed status bits differ from the logged ones."""
        return np.nonzero(self.status_logged != self.status_replayed)[0]

    def summary(self) -> dict[str, Any]:
        d = self.first_divergence
        sm = self.status_mismatch
        return {
            "controller": self.controller,
            "rows": len(self.t),
            "tolerance_N": self.tolerance,
            "diverged": self.diverged,
            "rows_beyond_tolerance": int((self.error > self.tolerance).any(axis=1).sum()),
            "per_thruster": {
                f"f{k + 1}": {"max_error_N": float(self.max_error[k]), "rms_error_N": float(self.rms_error[k])}
                for k in range(self.u_logged.shape[1])
            },
            "first_divergence": None
            if d is None
            else {
                "row": d.row,
                "line": d.line,
                "time_s": d.time,
                "thruster": f"f{d.thruster}",
                "logged_N": d.logged,
                "replayed_N": d.replayed,
                "error_N": d.error,
            },
            "status_mismatch_rows": len(sm),
            "first_status_mismatch_row": int(sm[0]) if len(sm) else None,
        }

    def figure(self, path: Path) -> None:
        """Logged and replayed thrusts per thruster, and the error against the tolerance."""
        from matplotlib.figure import Figure

        nu = self.u_logged.shape[1]
        fig = Figure(figsize=(11, 6.5))
        ax = fig.subplots(2, 1, sharex=True)
        for k in range(nu):
            (line,) = ax[0].plot(self.t, self.u_logged[:, k], lw=1.6, alpha=0.5, label=f"f{k + 1} logged")
            ax[0].plot(self.t, self.u_replayed[:, k], "--", lw=0.8, color=line.get_color(), label=f"f{k + 1} replayed")
            err = np.maximum(self.error[:, k], 1e-12)  # log axis: an exact match drawn at 1e-12
            ax[1].semilogy(self.t, err, lw=0.7, color=line.get_color(), label=f"f{k + 1}")
        ax[1].axhline(self.tolerance, color="k", ls=":", label="tolerance")
        d = self.first_divergence
        if d is not None:
            for a in ax:
                a.axvline(d.time, color="r", lw=0.8)
            ax[1].annotate(f"first divergence: f{d.thruster}, row {d.row}", (d.time, d.error), color="r", fontsize=8)
        ax[0].set_ylabel("thrust [N]")
        ax[0].set_title(f"replay ({self.controller}): logged (solid) and replayed (dashed) thrusts")
        ax[1].set_ylabel("|replayed - logged| [N]")
        ax[1].set_xlabel("t [s]")
        ax[0].legend(ncol=nu, fontsize=7)
        ax[1].legend(ncol=nu + 1, fontsize=7)
        for a in ax:
            a.grid(alpha=0.3)
        fig.tight_layout()
        fig.savefig(path, dpi=110)


def replay(
    log: FlightLog, law: Replayer, tolerance: float = DEFAULT_TOLERANCE, first_line: int | None = None
) -> ReplayResult:
    """Run ``law`` on ``log``'s inputs (module docstring) and compare its thrusts.

    ``first_line``: the telemetry file's line of the log's first row (for the message).

    Raises
    ------
    ConfigError
        The log has no reference (it cannot be replayed), or ``tolerance`` is not > 0.
    """
    if log.ref is None:
        raise ConfigError(["the log has no reference columns (x_ref ... yaw_ddref): it cannot be replayed"])
    if not tolerance > 0:
        raise ConfigError([f"--tolerance {tolerance!r}: must be > 0 N"])
    n = len(log.t)
    pose = log.initial_pose if log.initial_pose is not None else log.y[0]
    law.start(pose)
    U = np.empty_like(np.asarray(log.u, float))
    S = np.empty(n, dtype=np.int64)
    for k in range(n):
        U[k], S[k] = law.period(log.ref[k], log.y[k], log.valid[k], float(log.dt[k]))
    err = np.abs(U - log.u)
    over = np.nonzero((err > tolerance).any(axis=1))[0]
    first = None
    if len(over):
        k = int(over[0])
        j = int(np.argmax(err[k] > tolerance))
        line = None if first_line is None else first_line + k
        first = Divergence(k, line, float(log.t[k]), j + 1, float(log.u[k, j]), float(U[k, j]))
    return ReplayResult(law.name, np.asarray(log.t), np.asarray(log.u, float), U, np.asarray(log.status), S,
                        tolerance, first, first_line)  # fmt: skip
