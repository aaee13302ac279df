"""The swing damper (an option of the design, off by default; 15, 1, 1 1/s on a rig with markers on
Aerobat): the guard damps Aerobat's swing in its bands by moving, as a hand damps a pendulum
(docs/design.md, "Swing damper"). The default preset's wings damp its roll swing themselves.

Aerobat's pose is relative to the guard's mount, so a guard roll acceleration alpha_g enters
Aerobat's relative roll theta as a base excitation: I theta'' = -k theta - I alpha_g + (the
bands' other terms and the wings'). The feedback alpha_g = K theta' adds the damping I K to
the swing without touching the bands (the same for pitch and yaw). At the swing's frequency w
the guard turns by K / w times the swing's amplitude (0.7-1.1 for K = 15 1/s at 2-3.5 Hz); as
the swing is held at a few tenths of a degree, so is the guard.

What it needs is Aerobat's relative angular *rates*. The law's own estimate of the bands'
reaction (x_3) cannot give it: on the roll and yaw channels the swing's reaction is below the
attitude noise of the guard's IMU, and the observer lags it by about 0.1 s at the swing's
2-3.5 Hz (docs/design.md has the numbers). Here the rates come from motion capture of markers
on Aerobat (its roll, pitch and yaw relative to the guard, from the guard's frames: same rate,
latency and losses; ``SensorSpec.mocap_noise_body_attitude``), differentiated through a
second-order low-pass:

    v = w_f^2 s / (s^2 + 1.4 w_f s + w_f^2) theta_measured,   w_f = ``swing_rate_bandwidth``,

discretised by the bilinear transform at T_s. Aerobat's pitch swings at the gait frequency
because the wings force it to (about 9 deg on the default preset): that is not a swing to
damp and would cost the lift thrusters their headroom, so the measured pitch first passes
notches at the gait frequency f_g and its harmonics (``NOTCH_HARMONICS``),

    N(s) = (s^2 + w_n^2) / (s^2 + 2 ``NOTCH_DAMPING`` w_n s + w_n^2),   w_n = 2 pi k f_g,

(bilinear, prewarped at w_n: the zero is exact), which leave its swing at about half the
gait frequency (a subharmonic resonance). The accelerations K v are added to the
reference's r'' entries of the guard's roll, pitch and yaw, which the cascaded law's
attitude loop takes as feedforward (:mod:`aerobat.design.law.thrust`). While no fresh frame
arrives (the motion capture's position channels invalid) the damper adds nothing, and it
restarts at rest on the next frame.

A NaN, infinite or out-of-range angle (beyond :data:`ANGLE_MAX`, pi) is taken as no fresh
frame; :attr:`SwingDamper.status` says which (the ``STATUS_*`` bits).

The filters' coefficients come from one place, :func:`filter_coefficients` (in double):
:class:`SwingDamper` runs them in double (Python floats) with the Python law, and the code generator writes
them as float literals into the component's ``aerobat_swing.c``
(:mod:`aerobat.codegen.esp_idf`), whose ``aerobat_swing`` the firmware calls on the
reference before ``aerobat_thrust``. The simulator runs the damper of the controller that
flies (:func:`aerobat.verify.simulate.run`): this one with the Python law, the generated C's
with the generated law (:class:`aerobat.codegen.sil.CSwing`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from aerobat.design.law.parameters import GAIN_FIELDS
from aerobat.design.spec import DesignSpec
from aerobat.symbolic import coordinates as co

if TYPE_CHECKING:
    from aerobat.design.law.parameters import OnboardParameters

#: damping ratio of the rate filter's low-pass
RATE_FILTER_DAMPING = 0.7
#: damping ratio of the poles of the pitch channel's notches
NOTCH_DAMPING = 0.2
#: the harmonics k of the gait frequency that the pitch channel's notches remove
NOTCH_HARMONICS = (1, 2, 3)
#: the guard coordinates whose acceleration reference the damper drives: roll, pitch, yaw
CHANNELS = tuple(co.GUARD_NAMES.index(f"guard_{a}") for a in ("roll", "pitch", "yaw"))
#: the Aerobat coordinates it measures (relative to the mount): roll, pitch, yaw
MEASURED = ("body_roll", "body_pitch", "body_yaw")
#: the largest relative angle taken as a measurement [rad]: pi as a float (what the C compares with)
ANGLE_MAX = float(np.float32(np.pi))
#: status bits of a period (``SwingDamper.status``, the C's ``aerobat_swing``): no fresh frame
STATUS_NOT_VALID = 1
#: an angle NaN/Inf or beyond ANGLE_MAX: taken as not valid
STATUS_REJECTED = 2
#: the filters started at rest on this frame (after the start or a dropout)
STATUS_STARTED = 4
#: every gain 0: nothing added (the generated C's AEROBAT_SWING_ON 0)
STATUS_OFF = 8


def spec_gains(spec: DesignSpec) -> dict[str, float]:
    """The damper's gains in ``spec`` by field name (roll, pitch, yaw) [1/s]; all 0: off."""
    return {k: float(getattr(spec, k)) for k in GAIN_FIELDS}


def input_status(angles: np.ndarray | list[float], valid: bool) -> int:
    """The status bits of a frame's input alone: :data:`STATUS_NOT_VALID` without a fresh
    frame, :data:`STATUS_REJECTED` with an angle NaN, infinite or beyond :data:`ANGLE_MAX`."""
    values = angles if isinstance(angles, list) else np.asarray(angles, float).ravel().tolist()
    bad = not all(abs(v) <= ANGLE_MAX for v in values)  # NaN fails the comparison
    return (0 if valid else STATUS_NOT_VALID) | (STATUS_REJECTED if bad else 0)


def _biquad_notch(w: float, zeta: float, Ts: float) -> tuple[np.ndarray, np.ndarray]:
    """(b, a) of (s^2 + w^2) / (s^2 + 2 zeta w s + w^2), bilinear with prewarping at w."""
    c = w / np.tan(w * Ts / 2)
    a0 = c * c + 2 * zeta * w * c + w * w
    b = np.array([c * c + w * w, 2 * w * w - 2 * c * c, c * c + w * w]) / a0
    a = np.array([1.0, (2 * w * w - 2 * c * c) / a0, (c * c - 2 * zeta * w * c + w * w) / a0])
    return b, a


def _biquad_rate(w: float, zeta: float, Ts: float) -> tuple[np.ndarray, np.ndarray]:
    """(b, a) of w^2 s / (s^2 + 2 zeta w s + w^2), bilinear (no prewarping)."""
    c = 2.0 / Ts
    a0 = c * c + 2 * zeta * w * c + w * w
    b = np.array([w * w * c, 0.0, -w * w * c]) / a0
    a = np.array([1.0, (2 * w * w - 2 * c * c) / a0, (c * c - 2 * zeta * w * c + w * w) / a0])
    return b, a


@dataclass(frozen=True)
class FilterCoefficients:
    """The damper's second-order sections in double, each (b, a) with a[0] = 1 (transposed
    direct form II): ``rate``, the band-limited derivative of every channel; ``notches``,
    the pitch channel's, one per harmonic of ``NOTCH_HARMONICS``, in the order applied."""

    rate: tuple[np.ndarray, np.ndarray]
    notches: tuple[tuple[np.ndarray, np.ndarray], ...]


def filter_coefficients(bandwidth: float, Ts: float, gait_frequency: float) -> FilterCoefficients:
    """The damper's filters (module docstring) for the rate filter's bandwidth w_f [rad/s],
    the control period T_s [s] and the gait frequency f_g [Hz]: what :class:`SwingDamper`
    runs in double and the code generator writes into ``aerobat_swing.c`` as float.

    Raises
    ------
    ValueError
        ``bandwidth`` or ``Ts`` not > 0, or the highest notch not below the Nyquist
        frequency 1 / (2 T_s).
    """
    f_nyquist = 0.5 / Ts if Ts > 0 else 0.0
    top = max(NOTCH_HARMONICS) * gait_frequency
    if not (bandwidth > 0 and Ts > 0 and 0 < top < f_nyquist):
        raise ValueError(
            f"bandwidth = {bandwidth!r} rad/s, Ts = {Ts!r} s, gait_frequency = {gait_frequency!r} "
            f"Hz: need bandwidth > 0, Ts > 0 and 0 < {max(NOTCH_HARMONICS)} gait_frequency < 1 / (2 Ts)"
        )
    wg = 2 * np.pi * float(gait_frequency)
    return FilterCoefficients(
        _biquad_rate(float(bandwidth), RATE_FILTER_DAMPING, float(Ts)),
        tuple(_biquad_notch(k * wg, NOTCH_DAMPING, float(Ts)) for k in NOTCH_HARMONICS),
    )


@dataclass
class _Biquad:
    """One second-order section (transposed direct form II) on a few channels, in Python
    floats: the operations of the array form in the same order (the same doubles), without
    NumPy's cost per call, which on three channels was most of the damper's (25 of 31 µs
    a period)."""

    b: tuple[float, float, float]
    a: tuple[float, float, float]
    z: list[list[float]]  # per channel, [z0, z1]

    @staticmethod
    def of(b: np.ndarray, a: np.ndarray, channels: int) -> _Biquad:
        """The section (b, a) at rest (zero state) on ``channels`` channels."""
        bf = (float(b[0]), float(b[1]), float(b[2]))
        af = (float(a[0]), float(a[1]), float(a[2]))
        return _Biquad(bf, af, [[0.0, 0.0] for _ in range(channels)])

    def start(self, x: list[float], y: list[float]) -> None:
        """The state of input x held constant with output y."""
        _, b1, b2 = self.b
        _, a1, a2 = self.a
        for zc, xi, yi in zip(self.z, x, y, strict=True):
            zc[1] = b2 * xi - a2 * yi
            zc[0] = b1 * xi - a1 * yi + zc[1]

    def __call__(self, x: list[float]) -> list[float]:
        b0, b1, b2 = self.b
        _, a1, a2 = self.a
        out = []
        for zc, xi in zip(self.z, x, strict=True):
            yi = b0 * xi + zc[0]
            zc[0] = b1 * xi - a1 * yi + zc[1]
            zc[1] = b2 * xi - a2 * yi
            out.append(yi)
        return out


@dataclass
class SwingDamper:
    """Per control period: :meth:`add_to` the reference's r'' the damper's accelerations
    [rad/s^2] from the measured relative roll, pitch and yaw [rad] (module docstring)."""

    gains: np.ndarray  # (3,) K_roll, K_pitch, K_yaw [1/s]
    bandwidth: float  # w_f [rad/s]
    Ts: float  # [s]
    gait_frequency: float  # f_g [Hz], the pitch notches' first frequency
    rate: _Biquad = field(init=False)
    notches: tuple[_Biquad, ...] = field(init=False)
    started: bool = field(init=False, default=False)
    status: int = field(init=False, default=0)  # the status bits of the last add_to

    def __post_init__(self) -> None:
        f = filter_coefficients(self.bandwidth, self.Ts, self.gait_frequency)
        self.rate = _Biquad.of(*f.rate, len(CHANNELS))
        self.notches = tuple(_Biquad.of(b, a, 1) for b, a in f.notches)

    @staticmethod
    def of(gains: Sequence[float], bandwidth: float, Ts: float, gait_frequency: float) -> SwingDamper | None:
        """The damper of ``gains`` (roll, pitch, yaw) [1/s], its rate filter's ``bandwidth``
        [rad/s], the period ``Ts`` [s] and a gait of ``gait_frequency`` [Hz]; None when every
        gain is 0 (the law without it)."""
        g = np.array(gains, float)
        if not np.any(g > 0):
            return None
        return SwingDamper(g, float(bandwidth), float(Ts), float(gait_frequency))

    @staticmethod
    def from_parameters(params: OnboardParameters, gait_frequency: float) -> SwingDamper | None:
        """The damper of the onboard law's parameters (a design's, :meth:`OnboardParameters.from_design
        <aerobat.design.law.parameters.OnboardParameters.from_design>`) for a gait of
        ``gait_frequency`` [Hz], or None when every gain is 0."""
        return SwingDamper.of(params.swing_gains, params.swing_rate_bandwidth, params.Ts, gait_frequency)

    @staticmethod
    def from_spec(spec: DesignSpec, gait_frequency: float) -> SwingDamper | None:
        """The damper of a design spec for a gait of ``gait_frequency`` [Hz], or None when
        every gain is 0 (the law without it)."""
        gains = list(spec_gains(spec).values())
        return SwingDamper.of(gains, spec.swing_rate_bandwidth, spec.sample_time, gait_frequency)

    def rates(self, angles: np.ndarray) -> np.ndarray:
        """One period of the filters: the relative roll, pitch and yaw rates [rad/s] from
        the measured angles [rad] (pitch notched). The first call starts the filters at rest
        on their input (no step from 0)."""
        return np.array(self._rates(np.asarray(angles, float).ravel().tolist()))

    def _rates(self, x: list[float]) -> list[float]:
        """:meth:`rates` on a list of floats (``x`` is changed: its pitch notched)."""
        p = x[1:2]
        if not self.started:
            for n in self.notches:  # a notch passes a constant unchanged
                n.start(p, p)
            self.rate.start(x, [0.0] * len(x))  # a derivative: 0 for a constant
            self.started = True
        for n in self.notches:
            p = n(p)
        x[1] = p[0]
        return self.rate(x)

    def reset(self) -> None:
        """At rest: the next valid frame starts the filters (the C's ``aerobat_swing_init``)."""
        self.started = False

    def add_to(self, ref: np.ndarray, angles: np.ndarray, valid: bool = True) -> np.ndarray:
        """Add K v to the r'' entries of the guard's roll, pitch and yaw of ``ref`` =
        [r; r'; r''] (in place) and return the accelerations added [rad/s^2]. With
        ``valid`` False (no fresh frame), or an angle NaN, infinite or beyond
        :data:`ANGLE_MAX`, it adds nothing and restarts at rest on the next valid
        measurement: the jump of a measurement after a dropout is not a rate. ``status``
        holds the period's bits (:func:`input_status`, :data:`STATUS_STARTED`)."""
        x = np.asarray(angles, float).ravel().tolist()
        self.status = input_status(x, valid)
        if self.status:
            self.started = False
            return np.zeros(len(CHANNELS))
        if not self.started:
            self.status |= STATUS_STARTED
        acc = [float(g) * v for g, v in zip(self.gains, self._rates(x), strict=True)]
        ng = co.NG
        for j, c in enumerate(CHANNELS):
            ref[2 * ng + c] += acc[j]
        return np.array(acc)
