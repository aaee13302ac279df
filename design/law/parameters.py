"""What the onboard law needs (:class:`OnboardParameters`, SI) and its status bits."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from aerobat.config import RigidBodyConfig
from aerobat.design.artefacts import Design
from aerobat.design.controller import Structure
from aerobat.design.spec import GUARD_CHANNELS, DesignSpec
from aerobat.symbolic import coordinates as co

#: status bits of ``thrust`` and ``observe``
STATUS_MEASUREMENT_REJECTED = 1
STATUS_DT_OUT_OF_RANGE = 2
STATUS_ESTIMATE_CLAMPED = 4
STATUS_THRUST_FALLBACK = 8
STATUS_INNOVATION_LIMITED = 16

#: |yaw reference| [rad] beyond which ``thrust`` falls back (status bit 8), as for a
#: non-finite one: 160 turns, where single precision still resolves 6e-5 rad
YAW_REFERENCE_RANGE = 1000.0


#: the design spec's fields of the swing damper's gains, in the order of its channels
#: (roll, pitch, yaw: :data:`aerobat.design.law.swing.CHANNELS`)
GAIN_FIELDS = ("swing_damping_roll", "swing_damping_pitch", "swing_damping_yaw")


def _per_channel(position: float, attitude: float) -> tuple[float, ...]:
    """A value per guard channel: ``position`` on x, y, z, ``attitude`` on roll, pitch, yaw."""
    return tuple(float(position if co.guard_is_position(k) else attitude) for k in range(co.NG))


def spec_parameters(spec: DesignSpec) -> dict[str, Any]:
    """The onboard law's parameters that follow from the design spec alone, by field name of
    :class:`OnboardParameters`: the one place each is derived from the spec."""
    return {
        "tilt_limit": float(spec.tilt),  # the cascaded law's tilt limit: the hover envelope
        "tilt_filter_bandwidth": float(spec.attitude_bandwidth) / 4,  # w_f of xbar_3
        "position_range": float(spec.position_range),
        "rate_limit": _per_channel(spec.rate_limit_position, spec.rate_limit_attitude),
        "filtered_compensation": tuple(name in spec.filtered_compensation for name in GUARD_CHANNELS),
        "innovation_limit": _per_channel(spec.innovation_limit_position, spec.innovation_limit_attitude),
        "dt_max_factor": float(spec.dt_max_factor),
        "soft_force_weight": float(spec.soft_force_weight),
        "integral_band": float(spec.integral_band),
        "integral_limit": float(spec.integral_limit),
        "swing_gains": tuple(float(getattr(spec, k)) for k in GAIN_FIELDS),
        "swing_rate_bandwidth": float(spec.swing_rate_bandwidth),
    }


#: what the default spec gives: the defaults of parameters built by hand
_DEFAULT = spec_parameters(DesignSpec())


@dataclass(frozen=True)
class OnboardParameters:
    """Everything the onboard law needs, in SI units.

    L: (6, 3) discrete observer gains per channel (x, y, z, roll, pitch, yaw); Ts [s];
    Kp [1/s^2], Kd [1/s] (6 each); structure; tilt_limit [rad]; W: (6, n_u) guard-frame
    wrench per newton of thrust; f_min, f_max [N]; guard_mass [kg]; guard_inertia (3, 3)
    [kg m^2]; position_range [m]; rate_limit (6) [m/s, rad/s]; x3_limit (6) [N, N m];
    tilt_filter_bandwidth w_f [rad/s]; filtered_compensation (6): the channels compensated
    with xbar_3; innovation_limit (6) per step [m, rad]; dt_max_factor (dt_max = this x
    Ts); soft_force_weight: weight of the x-force row (target 0) in the cascaded allocation
    (:class:`~aerobat.design.law.allocation.BoundedAllocation`, whose iteration bound is the
    number of thrusters, no parameter); Ki (6) [1/s^3] the integral gains (zeros: none),
    integral_band [m], integral_limit [m s] (:mod:`aerobat.design.controller`); the swing
    damper's swing_gains (roll, pitch, yaw) [1/s] (all 0: off) and swing_rate_bandwidth
    [rad/s] (:mod:`aerobat.design.law.swing`).

    :meth:`from_design` derives them from a design: the gains from its solutions, the rest
    from its spec (:func:`spec_parameters`); built by hand, what is not given is the
    default spec's.
    """

    L: np.ndarray
    Ts: float
    Kp: np.ndarray
    Kd: np.ndarray
    structure: Structure
    tilt_limit: float
    W: np.ndarray
    f_min: np.ndarray
    f_max: np.ndarray
    guard_mass: float
    guard_inertia: np.ndarray
    position_range: float = _DEFAULT["position_range"]
    rate_limit: tuple[float, ...] = _DEFAULT["rate_limit"]
    x3_limit: tuple[float, ...] | None = None
    tilt_filter_bandwidth: float = _DEFAULT["tilt_filter_bandwidth"]
    filtered_compensation: tuple[bool, ...] = _DEFAULT["filtered_compensation"]
    innovation_limit: tuple[float, ...] = _DEFAULT["innovation_limit"]
    dt_max_factor: float = _DEFAULT["dt_max_factor"]
    soft_force_weight: float = _DEFAULT["soft_force_weight"]
    Ki: np.ndarray = field(default_factory=lambda: np.zeros(co.NG))
    integral_band: float = _DEFAULT["integral_band"]
    integral_limit: float = _DEFAULT["integral_limit"]
    swing_gains: tuple[float, ...] = _DEFAULT["swing_gains"]
    swing_rate_bandwidth: float = _DEFAULT["swing_rate_bandwidth"]

    def integral_limits(self) -> np.ndarray:
        """The clamp of the tracking error's integral per channel: ``integral_limit`` on the
        positions, 0 on the angles (no integral there)."""
        return np.array([self.integral_limit if co.guard_is_position(k) else 0.0 for k in range(co.NG)])

    @property
    def dt_max(self) -> float:
        return self.dt_max_factor * self.Ts

    def x3_limits(self) -> np.ndarray:
        """Twice the largest force and moment the thrusters can make (or ``x3_limit``)."""
        if self.x3_limit is not None:
            return np.asarray(self.x3_limit, float)
        span = np.abs(self.W) @ np.maximum(np.abs(self.f_min), np.abs(self.f_max))
        force, moment = span[co.WRENCH_FORCE].max(), span[co.WRENCH_MOMENT].max()
        return 2.0 * np.array([force if co.guard_is_position(k) else moment for k in range(co.NG)])

    @staticmethod
    def from_design(
        design: Design, W: np.ndarray, f_min: np.ndarray, f_max: np.ndarray, guard: RigidBodyConfig
    ) -> OnboardParameters:
        """From the design (its gains, and its spec through :func:`spec_parameters`), the
        thrusters' wrench matrix and limits, and the guard's config section (mass, inertia)."""
        ctrl = design.controller
        return OnboardParameters(
            L=design.discrete_gains,
            Ts=float(design.sample_time),
            Kp=np.asarray(ctrl.Kp, float),
            Kd=np.asarray(ctrl.Kd, float),
            Ki=np.asarray(ctrl.Ki, float),
            structure=ctrl.structure,
            W=np.asarray(W, float),
            f_min=np.asarray(f_min, float),
            f_max=np.asarray(f_max, float),
            guard_mass=float(guard.mass),
            guard_inertia=np.asarray(guard.inertia, float),  # the config stores 3x3
            **spec_parameters(design.spec),
        )
