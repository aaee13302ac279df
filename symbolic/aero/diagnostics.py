"""Is the selected strip force model used inside its domain? The gait's incidence and
Reynolds number per strip over one cycle, with the body held at its mount.

The body and the guard are held at the nominal pose (q_f = 0, Aerobat on its mount); the
wings follow the gait. Per strip and time sample, from the strip kinematics
(:func:`aerobat.symbolic.aero.strips.strip_kinematics`):

    |alpha| = atan2(|u_n|, |u_t|)                 [deg, 0..90]   (the quasi-steady model's alpha)
    Re      = U c / nu,   nu = 1.5e-5 m^2/s (air)
    weight  = U^2 c b     (proportional to the dynamic pressure times the strip area)

The incidence is the kinematic one: the lifting line's induced downwash and Wagner lag are
not subtracted (they change the circulation, not whether the flow is attached at the
stroke's +-90 deg). A sample is outside when :meth:`Domain.contains` says so; the fraction
outside is weighted by ``weight``, because a sample's force, and so the error a model makes
outside its domain, scales with the dynamic pressure: at stroke reversal the incidence is
90 deg but the air is almost still.

Threshold (:data:`THRESHOLD` = 10 % of the cycle's dynamic-pressure-weighted exposure):
outside its domain a model's force coefficient is off by order one (attached-flow theory
keeps rising past stall where the real lift drops and the drag grows several times), so an
exposure of 10 % moves the cycle-mean force by about 10 %: more than the few per cent the
trim and the hover margins are resolved to. Below it the violations are near stroke reversal
where the force is small.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from typing import Any, Protocol

import casadi as ca
import numpy as np

from aerobat.config import Config
from aerobat.symbolic import coordinates as co
from aerobat.symbolic.aero.models import Domain
from aerobat.symbolic.aero.select import make_strip_model
from aerobat.symbolic.aero.strips import strip_kinematics, strip_layout
from aerobat.symbolic.gait import Gait
from aerobat.symbolic.kinematics import KinematicTree

NU_AIR = 1.5e-5  # m^2/s, kinematic viscosity of air at about 20 C
THRESHOLD = 0.10  # weighted fraction of the cycle outside the domain that warns (module docstring)
SAMPLES = 400  # time samples per gait cycle


class DerivedModel(Protocol):
    """What the report reads of a derived model (:class:`aerobat.symbolic.model.Model`, which
    writes the report into its model.json, so this module does not import it)."""

    config: Config
    gait: Gait

    @property
    def tree(self) -> KinematicTree: ...

    def __getitem__(self, name: str) -> ca.Function: ...


class DomainWarning(UserWarning):
    """The selected strip force model is used outside its domain for a meaningful part of the cycle."""


@dataclass(frozen=True)
class DomainReport:
    """The gait's incidence and Reynolds number against the selected model's domain.

    model: ``[aero] model``; domain: its :class:`Domain`; bodies: the segment of each strip;
    per strip (arrays of the strip count): alpha_median_deg, alpha_p95_deg, alpha_max_deg
    (|alpha| over the cycle), reynolds_min, reynolds_max, outside_time (plain fraction of
    the cycle outside the domain), outside_weighted (weighted by dynamic pressure);
    segments: the same pooled per segment, rows (segment, median, p95, max [deg],
    Re min, Re max, fraction outside weighted); outside: the whole wing's weighted
    fraction outside; threshold: :data:`THRESHOLD`.
    """

    model: str
    domain: Domain
    bodies: list[str]
    alpha_median_deg: np.ndarray
    alpha_p95_deg: np.ndarray
    alpha_max_deg: np.ndarray
    reynolds_min: np.ndarray
    reynolds_max: np.ndarray
    outside_time: np.ndarray
    outside_weighted: np.ndarray
    segments: list[tuple[str, float, float, float, float, float, float]]
    outside: float
    threshold: float = THRESHOLD

    @property
    def warns(self) -> bool:
        """More than :attr:`threshold` of the cycle (weighted by dynamic pressure) outside the domain."""
        return self.outside > self.threshold

    def message(self) -> str:
        """The warning's text, with the numbers."""
        worst = max(self.segments, key=lambda r: r[6])
        return (
            f"aero model {self.model!r} is used outside its domain (|alpha| {self.domain.alpha_min_deg:g}-"
            f"{self.domain.alpha_max_deg:g} deg{self._re_text()}) for {self.outside:.0%} of the gait cycle "
            f"weighted by dynamic pressure (threshold {self.threshold:.0%}); worst segment {worst[0]}: "
            f"|alpha| median {worst[1]:.0f}, 95th percentile {worst[2]:.0f}, max {worst[3]:.0f} deg, "
            f"{worst[6]:.0%} outside ({self.domain.source})"
        )

    def _re_text(self) -> str:
        lo, hi = self.domain.reynolds_min, self.domain.reynolds_max
        if lo is None and hi is None:
            return ""
        return f", Re {lo or 0:.0e}-{hi:.0e}" if hi is not None else f", Re >= {lo:.0e}"

    def table(self) -> str:
        """A compact table per segment (the model summary prints it)."""
        d = self.domain
        lines = [
            f"aero domain ({self.model}: |alpha| {d.alpha_min_deg:g}-{d.alpha_max_deg:g} deg{self._re_text()}), "
            f"gait with the body held: {self.outside:.0%} of the cycle outside (weighted by dynamic pressure)",
            f"  {'segment':<15} {'|alpha| med':>11} {'p95':>5} {'max':>5}  {'Re min':>7} {'Re max':>7}  outside",
        ]
        for name, med, p95, mx, rmin, rmax, out in self.segments:
            lines.append(f"  {name:<15} {med:>11.0f} {p95:>5.0f} {mx:>5.0f}  {rmin:>7.0f} {rmax:>7.0f}  {out:>7.0%}")
        return "\n".join(lines)

    def to_json(self) -> dict[str, Any]:
        """The ``domain`` entry of ``model.json``."""
        d = self.domain
        return {
            "model": self.model,
            "domain": {
                "alpha_min_deg": d.alpha_min_deg,
                "alpha_max_deg": d.alpha_max_deg,
                "reynolds_min": d.reynolds_min,
                "reynolds_max": d.reynolds_max,
                "source": d.source,
            },
            "kinematic_viscosity": NU_AIR,
            "outside_weighted": self.outside,
            "threshold": self.threshold,
            "warns": self.warns,
            "strips": [
                {
                    "body": b,
                    "alpha_median_deg": float(self.alpha_median_deg[i]),
                    "alpha_p95_deg": float(self.alpha_p95_deg[i]),
                    "alpha_max_deg": float(self.alpha_max_deg[i]),
                    "reynolds_min": float(self.reynolds_min[i]),
                    "reynolds_max": float(self.reynolds_max[i]),
                    "outside_time": float(self.outside_time[i]),
                    "outside_weighted": float(self.outside_weighted[i]),
                }
                for i, b in enumerate(self.bodies)
            ],
        }


def strip_flow(model: DerivedModel, samples: int = SAMPLES) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(|alpha| [deg], Re, U [m/s]), each (strips x samples), over one gait cycle with the
    body held at its mount (module docstring)."""
    cfg = model.config
    strips = strip_layout(cfg)
    q, dq = ca.SX.sym("q", co.NQ), ca.SX.sym("dq", co.NQ)
    kin = strip_kinematics(model.tree, strips, q, dq, cfg.aero.wind)
    fn = ca.Function("strip_flow", [q, dq], [kin.u_t, kin.u_n, kin.U])
    ts = np.arange(samples) / (samples * model.gait.frequency)
    a, da, _ = (np.array(o) for o in model["gait"].map(samples)(ts[None, :]))
    # the free coordinates held at zero (the mount), the wings on the gait
    Q, dQ = np.zeros((co.NQ, samples)), np.zeros((co.NQ, samples))
    Q[co.WINGS, :], dQ[co.WINGS, :] = a, da
    ut, un, U = (np.array(o) for o in fn.map(samples)(Q, dQ))
    alpha = np.degrees(np.arctan2(np.abs(un), np.abs(ut)))
    chords = np.array([s.chord for s in strips])
    return alpha, U * chords[:, None] / NU_AIR, U


_CACHE: dict[int, tuple[DerivedModel, DomainReport]] = {}


def domain_report(model: DerivedModel, warn: bool = True) -> DomainReport:
    """The gait's incidence and Reynolds number per strip against the model's domain.

    Parameters
    ----------
    model : DerivedModel
        The derived model; its ``[aero] model`` selects the :class:`Domain`.
    warn : bool
        Issue a :class:`DomainWarning` (a ``UserWarning``, with the numbers) when more
        than :data:`THRESHOLD` of the cycle, weighted by dynamic pressure, is outside.

    Returns
    -------
    DomainReport
        Per strip and per segment: median, 95th percentile and max |alpha| [deg], the
        Reynolds number range, the fraction of the cycle outside the domain.
    """
    hit = _CACHE.get(id(model))
    if hit is not None and hit[0] is model:
        report = hit[1]
    else:
        report = _report(model)
        _CACHE[id(model)] = (model, report)
    if warn and report.warns:
        warnings.warn(report.message(), DomainWarning, stacklevel=2)
    return report


def _report(model: DerivedModel) -> DomainReport:
    cfg = model.config
    strips = strip_layout(cfg)
    domain = make_strip_model(cfg, strips).domain
    alpha, re, U = strip_flow(model)
    areas = np.array([s.chord * s.width for s in strips])
    weight = U**2 * areas[:, None]
    out = ~domain.contains(alpha, re)

    def frac(mask: np.ndarray, w: np.ndarray) -> float:
        return float(np.sum(w * mask) / np.sum(w)) if np.sum(w) > 0 else 0.0

    bodies = [s.body for s in strips]
    segments = []
    for name in dict.fromkeys(bodies):
        rows = np.array([b == name for b in bodies])
        a = alpha[rows]
        segments.append(
            (
                name,
                float(np.median(a)),
                float(np.percentile(a, 95)),
                float(a.max()),
                float(re[rows].min()),
                float(re[rows].max()),
                frac(out[rows], weight[rows]),
            )
        )
    return DomainReport(
        cfg.aero.model,
        domain,
        bodies,
        np.median(alpha, axis=1),
        np.percentile(alpha, 95, axis=1),
        alpha.max(axis=1),
        re.min(axis=1),
        re.max(axis=1),
        out.mean(axis=1),
        np.array([frac(out[i], weight[i]) for i in range(len(strips))]),
        segments,
        frac(out, weight),
    )
