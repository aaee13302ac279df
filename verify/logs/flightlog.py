"""One lab session's logs on one timeline: the hand-off between the log readers
(:mod:`aerobat.verify.logs`) and what consumes them (identification, replay).

The timeline is the flight controller's: one row per control period, at the telemetry's
timestamps. The pose is what the law was given at that period (motion-capture position,
IMU attitude) in the guard's world frame (z up, ZYX Euler angles), so that a replay feeds
the law exactly its inputs. Dropped motion-capture frames are NaN with ``valid`` 0; gaps
and time jumps found by the readers are listed in ``gaps``, never filled in.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from aerobat.symbolic import coordinates as co

if TYPE_CHECKING:
    from aerobat.verify.simulate import SimResult


@dataclass(frozen=True)
class LogSource:
    """A file a log was read from: its name, format and SHA-256 of its bytes."""

    name: str
    format: str  # "motive-csv" or "aerobat-telemetry-csv"
    sha256: str


@dataclass(frozen=True)
class Gap:
    """A stretch the readers found missing or irregular: [start, end) in s on the log's
    timeline, which file, and what (``"dropped frames"``, ``"time jump"``, ...)."""

    start: float
    end: float
    source: str
    kind: str


@dataclass(frozen=True)
class MocapTrack:
    """The motion-capture frames (M) on the controller's timeline, guard frame.

    - ``t`` (M,) [s]: each frame's exposure time on the controller's clock (the take's
      time plus ``offset``);
    - ``position`` (M, 3) [m], ``attitude`` (M, 3) [rad]: the guard's pose (world frame,
      ZYX Euler angles) at that frame, NaN on dropped frames;
    - ``valid`` (M,): False on dropped frames;
    - ``offset`` [s]: controller time minus take time of the freshest frame the
      controller used (the clock offset plus the transport latency);
    - ``residual`` [m]: RMS of the logged positions against the frames they were matched
      with (0 up to the files' precision when the controller logged the frames it got);
      ``matched``: the fraction of rows with a valid position that matched a frame.
    """

    t: np.ndarray
    position: np.ndarray
    attitude: np.ndarray
    valid: np.ndarray
    offset: float
    residual: float
    matched: float


@dataclass(frozen=True)
class FlightLog:
    """Time series at the control instants t_k (N rows). Units SI, angles in rad.

    - ``t`` (N,) [s]: the control instants, increasing;
    - ``y`` (N, 6) [m, rad]: the pose the law was given (x, y, z, roll, pitch, yaw of the
      guard, world frame); NaN where not available;
    - ``valid`` (N, 6): 1 where ``y`` is a fresh measurement, 0 where the law coasted;
    - ``u`` (N, n_u) [N]: the thrusts commanded at t_k (held over [t_k, t_k+1));
    - ``status`` (N,): the law's status bits (:mod:`aerobat.design.law`);
    - ``gyro`` (N, 3) [rad/s]: IMU body rates (NaN when not logged);
    - ``dt`` (N,) [s]: the period the law was told at t_k (t_k - t_k-1 on the controller's clock);
    - ``sources``, ``gaps``: where it came from, what is missing;
    - ``ref`` (N, 18) [m, rad, and their first and second derivatives]: the reference
      (r, r', r'') the law was given at t_k (None when not logged);
    - ``initial_pose`` (6,) [m, rad]: the pose the law's initialisation was given (the
      firmware's ``aerobat_init``; non-finite entries are replaced by the trim pose
      there); None: the first row's ``y``;
    - ``mocap``: the motion-capture frames on this timeline (None when not read).
    """

    t: np.ndarray
    y: np.ndarray
    valid: np.ndarray
    u: np.ndarray
    status: np.ndarray
    gyro: np.ndarray
    dt: np.ndarray
    sources: tuple[LogSource, ...] = ()
    gaps: tuple[Gap, ...] = field(default=())
    ref: np.ndarray | None = None
    initial_pose: np.ndarray | None = None
    mocap: MocapTrack | None = None

    def __post_init__(self) -> None:
        n = len(self.t)
        shapes = {
            "y": (self.y, (n, co.NG)),
            "valid": (self.valid, (n, co.NG)),
            "status": (self.status, (n,)),
            "gyro": (self.gyro, (n, 3)),
            "dt": (self.dt, (n,)),
        }
        if self.ref is not None:
            shapes["ref"] = (self.ref, (n, 3 * co.NG))
        if self.initial_pose is not None:
            shapes["initial_pose"] = (self.initial_pose, (co.NG,))
        for name, (a, shape) in shapes.items():
            if np.shape(a) != shape:
                raise ValueError(f"FlightLog.{name} has shape {np.shape(a)}, expected {shape} for {n} rows")
        if np.ndim(self.u) != 2 or len(self.u) != n:
            raise ValueError(f"FlightLog.u has shape {np.shape(self.u)}, expected ({n}, n_thrusters)")
        if n > 1 and not np.all(np.diff(self.t) > 0):
            raise ValueError("FlightLog.t must be strictly increasing")

    @property
    def n_thrusters(self) -> int:
        return int(np.shape(self.u)[1])

    @property
    def duration(self) -> float:
        return float(self.t[-1] - self.t[0]) if len(self.t) else 0.0

    @classmethod
    def from_simulation(cls, r: SimResult, Ts: float) -> FlightLog:
        """The log a perfect lab session of run ``r`` would give (control period ``Ts``):
        what the law was given and what it commanded, on the simulator's timeline."""
        n = len(r.t)
        y = np.where(np.asarray(r.valid) > 0, r.y, np.nan)
        return cls(
            t=np.asarray(r.t, float).copy(),
            y=y,
            valid=np.asarray(r.valid, float).copy(),
            u=np.asarray(r.u, float).copy(),
            status=np.asarray(r.status).astype(int),
            gyro=np.asarray(r.gyro, float).copy(),
            dt=np.full(n, float(Ts)),
            sources=(LogSource(f"simulation:{r.scenario.name}", "simulation", ""),),
            # the reference as the law got it (r, r' = 0, r'' = 0 plus the swing damper's
            # accelerations when it is on), and the law started at x1 = y_0
            ref=np.asarray(r.ref_law, float).copy(),
            initial_pose=np.asarray(r.xhat[0, : co.NG], float).copy(),
        )
