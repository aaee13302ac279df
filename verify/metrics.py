"""The metrics of a closed-loop run as typed, frozen objects (:class:`Metrics`), and their
JSON (``metrics.json``, :meth:`Metrics.to_json`: the keys and their order as written
before the type). :func:`aerobat.verify.results.metrics` computes them."""

from __future__ import annotations

from dataclasses import asdict, dataclass, field, replace
from typing import Any


@dataclass(frozen=True)
class AxisTracking:
    """The tracking error x_1 - r on one axis over the settled window: its ``rms``, ``peak``
    (of the magnitude) and ``mean`` in ``unit`` (m or rad), and the settling time [s] (the
    first time after which it stays within the settling band; None: it never does)."""

    unit: str
    rms: float
    peak: float
    mean: float
    settling_time: float | None


@dataclass(frozen=True)
class ThrustUsage:
    """The fraction of control periods with a thruster at its upper limit and with a lift
    thruster at 0, and the largest excursion outside [f_min, f_max] [N] (0 when within
    1e-9 N)."""

    fraction_any_at_upper_limit: float
    fraction_lift_at_zero: float
    largest_excursion_outside_limits: float


@dataclass(frozen=True)
class ChannelEstimation:
    """The estimation error |xhat_3 - x_3| on one channel, in ``unit`` (N or N m): its peak
    over the settled window and over the run after the first second, the discrete
    certificate's bound and whether the settled peak is within it."""

    peak_settled: float
    peak_after_1s: float
    certified_bound: float
    within_bound: bool
    unit: str


@dataclass(frozen=True)
class Metrics:
    """What ``metrics.json`` holds for one run (:mod:`aerobat.verify.results`): the
    scenario's name, ``duration`` [s] and ``settle_time`` [s]; the settling band per axis
    [m, rad]; per axis the tracking (:class:`AxisTracking`); the RMS position [m] and
    attitude [rad] errors (the norms over the axes); the thrusts
    (:class:`ThrustUsage`); per channel the estimation (:class:`ChannelEstimation`) and
    whether every channel is within its bound; the fraction of periods with a measurement
    rejected; the real-time factor and the wall time per part of the loop [s]; the
    figures written beside (none until :func:`~aerobat.verify.results.write_results`).

    ``m["key"]`` reads the JSON's entry (:meth:`to_json`), as the dict of metrics.json.
    """

    scenario: str
    duration: float
    settle_time: float
    settling_band: dict[str, float]
    tracking: dict[str, AxisTracking]
    rms_position_m: float
    rms_attitude_rad: float
    thrust: ThrustUsage
    estimation: dict[str, ChannelEstimation]
    estimation_within_bound: bool
    measurement_rejected_fraction: float
    real_time_factor: float
    timing_seconds: dict[str, float]
    figures: tuple[str, ...] = field(default=())

    def with_figures(self, names: list[str] | tuple[str, ...]) -> Metrics:
        """The same metrics with the figures written beside them."""
        return replace(self, figures=tuple(names))

    def to_json(self) -> dict[str, Any]:
        """The content of metrics.json (``figures`` only once there are figures)."""
        out = asdict(self)
        figures = out.pop("figures")
        if figures:
            out["figures"] = list(figures)
        return out

    def __getitem__(self, key: str) -> Any:
        return self.to_json()[key]
