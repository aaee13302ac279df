"""The prescribed wing gait a(t) = (flap theta, fold phi) as a truncated Fourier series.

The packaged cycle ``aerobat/data/aerobat_gait_joint_angles.csv`` (source: the public
Aerobat MuJoCo model, see the README beside it) samples one closed cycle of the humerus
angle theta_1 and the absolute hand-wing angle theta_2 at 1001 points (last = first),
with rates for a 2 Hz cycle. The model's coordinates are flap = theta_1 and the relative
fold phi = theta_2 - theta_1. With phase s = f t (cycles),

    a(t) = c_0 + sum_{n=1..N} [c_n cos(2 pi n s) + s_n sin(2 pi n s)],

fitted by linear least squares to the 1000 distinct samples (for uniform samples this is
the truncated DFT); da/dt and d2a/dt2 are the analytic derivatives, scaling with f and f^2.
"""

from __future__ import annotations

from dataclasses import dataclass
from importlib import resources
from typing import Any

import casadi as ca
import numpy as np

DATA_FREQUENCY = 2.0  # Hz, the frequency at which the data's rate columns are given


def load_gait_samples() -> np.ndarray:
    """The packaged samples as an array (1001 x 4): theta_1, theta_2, rates at 2 Hz."""
    text = (resources.files("aerobat") / "data" / "aerobat_gait_joint_angles.csv").read_text()
    return np.loadtxt(text.splitlines(), delimiter=",")


def samples_as_coordinates(raw: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(a, da_at_2Hz), each (n x 2): flap = theta_1, fold = theta_2 - theta_1."""
    a = np.column_stack([raw[:, 0], raw[:, 1] - raw[:, 0]])
    da = np.column_stack([raw[:, 2], raw[:, 3] - raw[:, 2]])
    return a, da


@dataclass(frozen=True)
class Gait:
    """Fourier gait. coefficients: (2, 2N+1) rows (flap, fold), columns
    [c_0, c_1, s_1, ..., c_N, s_N] [rad]; frequency [Hz]."""

    coefficients: np.ndarray
    frequency: float

    @property
    def harmonics(self) -> int:
        return (self.coefficients.shape[1] - 1) // 2

    @property
    def period(self) -> float:
        return 1.0 / self.frequency

    def _basis(self, t: Any, order: int) -> Any:
        """Basis row values of the ``order``-th time derivative at times t (numpy)."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        cols = [np.ones_like(t) if order == 0 else np.zeros_like(t)]
        for n in range(1, self.harmonics + 1):
            w = 2 * np.pi * n * self.frequency
            c, s = np.cos(w * t), np.sin(w * t)
            # d^k/dt^k of (cos, sin)(w t): rotates by k quarter turns, scales by w^k
            derivs = [(c, s), (-w * s, w * c), (-(w**2) * c, -(w**2) * s)]
            cols.extend(derivs[order])
        return np.column_stack(cols)

    def evaluate(self, t: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(a, da, dda) at times t, each (len(t), 2). [rad, rad/s, rad/s^2]"""
        a, da, dda = (self._basis(t, k) @ self.coefficients.T for k in range(3))
        return a, da, dda

    def symbolic(self, t: Any) -> tuple[Any, Any, Any]:
        """(a, da, dda) as CasADi expressions of the time symbol ``t``."""
        C = ca.DM(self.coefficients)
        out = []
        for order in range(3):
            terms = [ca.DM(1.0 if order == 0 else 0.0)]
            for n in range(1, self.harmonics + 1):
                w = 2 * np.pi * n * self.frequency
                c, s = ca.cos(w * t), ca.sin(w * t)
                derivs = [(c, s), (-w * s, w * c), (-(w**2) * c, -(w**2) * s)]
                terms.extend(derivs[order])
            out.append(C @ ca.vertcat(*terms))
        return out[0], out[1], out[2]

    def with_frequency(self, frequency: float) -> Gait:
        """The same cycle flapped at another frequency."""
        return Gait(self.coefficients, float(frequency))


def fit_gait(harmonics: int, frequency: float, raw: np.ndarray | None = None) -> Gait:
    """Least-squares Fourier fit of the packaged (or given) cycle."""
    raw = load_gait_samples() if raw is None else raw
    a, _ = samples_as_coordinates(raw)
    n = a.shape[0] - 1  # last sample repeats the first
    phase = np.arange(n) / n
    unit = Gait(np.zeros((2, 2 * harmonics + 1)), 1.0)
    A = unit._basis(phase, 0)
    coef, *_ = np.linalg.lstsq(A, a[:n], rcond=None)
    return Gait(coef.T.copy(), float(frequency))
