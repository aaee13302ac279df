"""What a design must meet (:class:`DesignSpec`), read from a spec TOML file."""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from aerobat.schema import OneOf, Range, check, cross_rule, documented, read, read_toml
from aerobat.symbolic import coordinates as co

POSITIVE, NONNEGATIVE = Range(0, lo_open=True), Range(0)
#: the guard's coordinates, the channels of the observer and the controller
GUARD_CHANNELS = tuple(co.NAMES[i] for i in co.GUARD)


@dataclass(frozen=True)
class DesignSpec:
    """What the design must meet (SI), from a spec TOML file (every key optional). Each
    field's meaning, unit and rules are in its metadata (docs/configuration.md is
    generated from them); ``__post_init__`` enforces the rules (:func:`aerobat.schema.check`),
    so a spec built in Python is checked as one read from a file."""

    sample_time: float = documented(
        "firmware control period T_s; the discrete observer is designed and certified at it",
        "s",
        Range(0, 0.1, lo_open=True, hi_open=True),
        default=0.002,
    )
    decay: float = documented(
        "minimum decay rate of the observer error (alpha-stability)",
        "1/s",
        POSITIVE,
        default=2.0,
    )
    radius_factor: float = documented(
        "largest continuous observer pole |s| as a fraction of 1/sample_time, so that the observer's bandwidth "
        "suits the sample rate; half of it is the channel's reference bandwidth (scaling)",
        "",
        Range(0, 1, lo_open=True),
        default=0.2,
    )
    disk_radius: float = documented(
        "the discrete observer's poles lie within |z| <= this", "", Range(0, 1, True, True), default=0.97
    )
    noise_position: float = documented(
        "bound on the position measurement noise that the observer certificate covers", "m", NONNEGATIVE, default=3e-4
    )
    noise_attitude: float = documented(
        "bound on the attitude measurement noise that the observer certificate covers",
        "rad",
        NONNEGATIVE,
        default=0.0035,
    )
    G_margin: float = documented(
        "factor on the identified peak |G| = |dx_3/dt|: the design's G_bar = G_margin x peak", "", Range(1), default=1.2
    )
    tilt: float = documented(
        "hover envelope |roll|, |pitch| over which the range of g_3 is sampled; also the tilt limit "
        "of the cascaded law",
        "rad",
        Range(0, 1.2, lo_open=True, hi_open=True),
        default=0.3,
    )
    inertia_uncertainty: float = documented(
        "relative uncertainty of the guard's mass and inertia, widening the range of g_3", "", NONNEGATIVE, default=0.1
    )
    G_method: str = documented(
        "how |G| is identified (bounds.py): 'free_body', guard held and Aerobat free in its bands "
        "(the trim is then refined on the free body's periodic orbit), or 'held_body', guard and Aerobat "
        "held at the trim",
        "",
        OneOf("held_body", "free_body"),
        default="free_body",
    )
    position_bandwidth: float = documented(
        "natural frequency w of the position loops: LQR with q_p = w^4, q_d = 0, r = 1, so K_p = w^2, K_d = sqrt(2) w. "
        "Default 3: Aerobat (34 g) rides on the guard as a reaction the law feeds forward through the low-pass "
        "at attitude_bandwidth / 4, a lag that takes damping from the x loop; at 4 rad/s its mode (0.6 Hz) keeps "
        "a damping ratio of about 0.04-0.08, at 3 about 0.14-0.2 (docs/design.md, 'Position loops')",
        "rad/s",
        POSITIVE,
        default=3.0,
    )
    attitude_bandwidth: float = documented(
        "the same for the attitude loops; a quarter of it is the bandwidth of the low-pass filter "
        "of the disturbance estimate used in the compensation (design/law/)",
        "rad/s",
        POSITIVE,
        default=10.0,
    )
    thrust_uncertainty: float = documented(
        "relative thrust-coefficient error at which the closed loop with the observer must stay "
        "stable (checked at 1 - this, 1, 1 + this)",
        "",
        Range(0, 1, hi_open=True),
        default=0.3,
    )

    law_g: str = documented(
        "which g_1, g_2, g_3 the onboard law evaluates (design/simplify.py): 'simplified', constant g_1 and "
        "g_3 at the hover trim and g_2 carried from the trim by the attitude's rotation, on every channel whose "
        "error over the hover envelope the observer's certificate covers (the others keep the exact rows; "
        "design.json's law_g has the check), or 'exact', the full nonlinear g at the estimate",
        "",
        OneOf("simplified", "exact"),
        default="simplified",
    )
    law_g_uncovered: str = documented(
        "what a channel does whose simplified g the certificate does not cover by its extra disturbance rate "
        "alone (law_g = 'simplified'): 'widen', its G bound widened to G_margin x (identified |G| + extra rate / "
        "r_max) and the observer designed for it (design.json's law_g records the bound before), or 'exact', "
        "the exact rows kept at the bound from the bounds",
        "",
        OneOf("widen", "exact"),
        default="widen",
    )
    rate_envelope: tuple[float, float, float] = documented(
        "hover envelope |d eta/dt| of the guard's roll, pitch and yaw rates over which the simplified g is "
        "checked, with the tilt box and acceleration_envelope",
        "rad/s",
        NONNEGATIVE,
        default=(0.2, 0.6, 0.2),
    )
    acceleration_envelope: tuple[float, float, float] = documented(
        "hover envelope |d^2 eta/dt^2| of the guard's roll, pitch and yaw accelerations for the same check",
        "rad/s^2",
        NONNEGATIVE,
        default=(10.0, 30.0, 10.0),
    )
    integral_rate: float = documented(
        "integral action on the position loops: K_i = integral_rate x K_p, the integral's pole near "
        "-integral_rate (removes the steady offset an actuation bias leaves; 0: none). Default 0.2: it removes "
        "the offset (|mean| 0.1 mm on hover) with its pole well below the x loop's, which a faster integral "
        "pulls towards instability (docs/design.md, 'Position loops')",
        "1/s",
        Range(0),
        default=0.2,
    )
    integral_band: float = documented(
        "the position error's integral runs only while |xhat_1 - r| is within this (conditional "
        "integration: no wind-up during a large transient)",
        "m",
        POSITIVE,
        default=0.02,
    )
    integral_limit: float = documented(
        "bound on the integral of the position error on each axis (anti-windup clamp)",
        "m s",
        POSITIVE,
        default=0.05,
    )

    swing_damping_roll: float = documented(
        "swing damper (design/law/swing.py), off by default: the guard's roll acceleration reference gets this x "
        "Aerobat's roll rate relative to the guard, measured by motion capture of markers on Aerobat, so it needs "
        "sensing beyond the paper's (the guard's own pose and IMU); it damps Aerobat's swing in its bands through "
        "the guard's motion (in the firmware: the component's aerobat_swing; 0: off, the law without it). The "
        "default preset's wings damp Aerobat's roll themselves (docs/aerodynamics.md, 'Span coupling at high "
        "incidence') and every shipped scenario meets its target without it; for a rig with markers on Aerobat "
        "(docs/design.md, 'Swing damper')",
        "1/s",
        Range(0),
        default=0.0,
    )
    swing_damping_pitch: float = documented(
        "the same for the pitch acceleration reference and Aerobat's relative pitch rate, the measured pitch "
        "first notched at the gait frequency and its second and third harmonics (Aerobat's wingbeat pitching is "
        "forced, not a swing; 0: off, the default)",
        "1/s",
        Range(0),
        default=0.0,
    )
    swing_damping_yaw: float = documented(
        "the same for the yaw acceleration reference and Aerobat's relative yaw rate (0: off, the default)",
        "1/s",
        Range(0),
        default=0.0,
    )
    swing_rate_bandwidth: float = documented(
        "natural frequency of the swing damper's rate filter (the derivative of the measured relative angles "
        "through a second-order low-pass, damping ratio 0.7)",
        "rad/s",
        Range(0, lo_open=True),
        default=31.4,
    )

    # the onboard law's limits (design/law/): each recorded in design.json and derived into
    # the law's parameters in one place (OnboardParameters.from_design)
    position_range: float = documented(
        "largest |position| of the guard the onboard law takes: a position measurement beyond it is rejected "
        "(status bit 1) and the position estimate clamped to it (the attitude's range is pi rad)",
        "m",
        POSITIVE,
        default=10.0,
    )
    rate_limit_position: float = documented(
        "clamp of the estimated velocity of the guard on each axis (status bit 4 when it acts)",
        "m/s",
        POSITIVE,
        default=20.0,
    )
    rate_limit_attitude: float = documented(
        "clamp of the estimated roll, pitch and yaw rates (status bit 4 when it acts)",
        "rad/s",
        POSITIVE,
        default=50.0,
    )
    innovation_limit_position: float = documented(
        "largest position innovation |y - xhat_1| in one period that the observer corrects with: beyond it (a "
        "jump of the measurement) the position estimate is re-anchored on the measurement and its rate and "
        "disturbance left alone (status bit 16); far beyond the certified error",
        "m",
        POSITIVE,
        default=0.002,
    )
    innovation_limit_attitude: float = documented(
        "the same for the roll, pitch and yaw innovations", "rad", POSITIVE, default=0.035
    )
    filtered_compensation: tuple[str, ...] = documented(
        "the channels whose compensation uses the disturbance estimate low-passed at attitude_bandwidth / 4 "
        "(xbar_3) instead of the estimate itself: the wings' wingbeat forces cannot be cancelled within the "
        "thrust limits, so only their slow part is fed forward (design/law/, docs/observer.md, 'Hover')",
        "",
        OneOf(*GUARD_CHANNELS),
        default=("guard_x", "guard_y", "guard_roll", "guard_pitch", "guard_yaw"),
    )
    dt_max_factor: float = documented(
        "the longest period the observer integrates over, as a multiple of sample_time: a longer or "
        "non-positive dt is clamped (status bit 2)",
        "",
        Range(1),
        default=10.0,
    )
    soft_force_weight: float = documented(
        "weight of the x-force row (target 0) in the cascaded law's allocation, against 1 for lift and the "
        "moments: the side thrusters push forward only, and without it the allocation may fire both against "
        "each other",
        "",
        POSITIVE,
        default=0.1,
    )

    def __post_init__(self) -> None:
        check(self)

    @staticmethod
    def load(path: str | Path | None) -> DesignSpec:
        """Defaults, overridden by a TOML file's keys; :class:`ConfigError` listing every
        problem (unknown keys, wrong types, values out of range), each prefixed with the file."""
        if path is None:
            return DesignSpec()
        return read(DesignSpec, read_toml(path, "--spec"), where=str(path))


@cross_rule(
    DesignSpec,
    at="integral_rate",
    needs=("integral_rate", "position_bandwidth"),
    text="< sqrt(2) x position_bandwidth",
)
def _integral_below_the_loop(v: Mapping[str, Any]) -> Iterator[tuple[str, Any, str]]:
    limit = np.sqrt(2.0) * v["position_bandwidth"]  # K_i < K_d K_p with K_d = sqrt(2) w (Routh)
    if not v["integral_rate"] < limit:
        yield "integral_rate", v["integral_rate"], f"must be below K_d = sqrt(2) x position_bandwidth = {limit:g} 1/s"


@cross_rule(
    DesignSpec, at="decay", needs=("decay", "radius_factor", "sample_time"), text="< radius_factor / sample_time"
)
def _decay_inside_the_pole_radius(v: Mapping[str, Any]) -> Iterator[tuple[str, Any, str]]:
    radius = v["radius_factor"] / v["sample_time"]
    if not v["decay"] < radius:
        yield "decay", v["decay"], f"must be below the pole radius radius_factor / sample_time = {radius:g} 1/s"
