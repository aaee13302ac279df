"""What a closed-loop run reports: metrics, the time-series file and the figures.

Metrics (:class:`~aerobat.verify.metrics.Metrics`, ``metrics.json``), over the settled
window t >= ``settle_time``:

- per axis (x, y, z [m], roll, pitch, yaw [rad]): RMS and peak of the tracking error
  x_1 - r (roll and pitch against the trim's tilt: in the cascaded structure the law picks
  the tilt itself, the lab sees "level" as the trim), and the settling time: the first
  time after which |error| stays within ``band`` (5 mm, 1 deg) until the end;
- thrust: the fraction of control periods with a thruster at its upper limit, and with a
  lift thruster (:func:`aerobat.symbolic.thrusters.lift_thrusters`) at its lower limit;
  the largest excursion outside [f_min, f_max] (must be 0);
- estimation: per channel the peak |xhat_3 - x_3| over the settled window (and over
  the whole run after the first second), against the discrete certificate's bound.

The time series (``timeseries.npz``) has one array per column with its name and unit in
``columns`` / ``units``; ``timeseries.csv`` is the same at 1/5 of the rows (every
10 ms) with a ``name [unit]`` header.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from aerobat.design.artefacts import Design
from aerobat.design.extended_state import ExtendedStateModel
from aerobat.design.law import STATUS_MEASUREMENT_REJECTED
from aerobat.design.law.state import NG, OBSERVER_STATE, block
from aerobat.io import write_json
from aerobat.symbolic import coordinates as co
from aerobat.verify.metrics import AxisTracking, ChannelEstimation, Metrics, ThrustUsage
from aerobat.verify.scenario import AXES
from aerobat.verify.simulate import SimResult
from aerobat.verify.target import HOVER_TARGET

SETTLE_BAND = HOVER_TARGET.settle_band()  # per axis: 5 mm, 1 deg
UNITS = tuple(co.COORDINATES[i].unit for i in co.GUARD)  # per axis: m, rad
X3_UNITS = tuple(e.unit for e in OBSERVER_STATE[block("x3")])  # per axis: N, N m


def settling_time(t: np.ndarray, err: np.ndarray, band: float) -> float | None:
    """First time after which |err| <= band until the end (None: never settles)."""
    outside = np.nonzero(np.abs(err) > band)[0]
    if len(outside) == 0:
        return float(t[0])
    if outside[-1] == len(t) - 1:
        return None
    return float(t[outside[-1] + 1])


def tracking_error(r: SimResult) -> np.ndarray:
    """x_1 - r (N, 6) [m, rad], the yaw error wrapped to (-pi, pi]."""
    e = r.x1 - r.ref
    yaw = co.GUARD_YAW
    e[:, yaw] = np.arctan2(np.sin(e[:, yaw]), np.cos(e[:, yaw]))
    return e


def metrics(r: SimResult, design: Design) -> Metrics:
    """The metrics of run ``r`` (module docstring; metrics.json is their
    :meth:`~aerobat.verify.metrics.Metrics.to_json`); ``design`` supplies the certified
    bounds the estimation errors are compared with."""
    sc = r.scenario
    w = r.t >= sc.settle_time
    e = tracking_error(r)
    axes = {
        a: AxisTracking(
            unit=UNITS[j],
            rms=float(np.sqrt(np.mean(e[w, j] ** 2))),
            peak=float(np.abs(e[w, j]).max()),
            mean=float(np.mean(e[w, j])),
            settling_time=settling_time(r.t, e[:, j], float(SETTLE_BAND[j])),
        )
        for j, a in enumerate(AXES)
    }
    tol = 1e-9
    at_max = r.u >= r.f_max - 1e-6
    lift = r.lift
    outside = float(max(0.0, (r.u - r.f_max).max(), (r.f_min - r.u).max()))
    e3 = np.abs(r.xhat[:, block("x3")] - r.x3)
    after1 = r.t >= min(1.0, sc.settle_time)
    bounds = [float(ch.discrete.certificate.bound_e3) for ch in design.observer]
    est = {
        a: ChannelEstimation(
            peak_settled=float(e3[w, j].max()),
            peak_after_1s=float(e3[after1, j].max()),
            certified_bound=bounds[j],
            within_bound=bool(e3[w, j].max() <= bounds[j]),
            unit=X3_UNITS[j],
        )
        for j, a in enumerate(AXES)
    }
    return Metrics(
        scenario=sc.name,
        duration=sc.duration,
        settle_time=sc.settle_time,
        settling_band=dict(zip(AXES, SETTLE_BAND.tolist(), strict=True)),
        tracking=axes,
        rms_position_m=float(np.sqrt(np.mean(np.sum(e[w][:, co.GUARD_POSITION] ** 2, axis=1)))),
        rms_attitude_rad=float(np.sqrt(np.mean(np.sum(e[w][:, co.GUARD_ATTITUDE] ** 2, axis=1)))),
        thrust=ThrustUsage(
            fraction_any_at_upper_limit=float(np.mean(at_max.any(axis=1))),
            fraction_lift_at_zero=float(np.mean((r.u[:, lift] <= r.f_min[lift] + 1e-6).any(axis=1))),
            largest_excursion_outside_limits=outside if outside > tol else 0.0,
        ),
        estimation=est,
        estimation_within_bound=all(v.within_bound for v in est.values()),
        measurement_rejected_fraction=float(np.mean(r.status & STATUS_MEASUREMENT_REJECTED > 0)),
        real_time_factor=sc.duration / r.wall_seconds,
        timing_seconds=r.timing,
    )


def columns(r: SimResult) -> dict[str, tuple[np.ndarray, str]]:
    """The time-series columns of run ``r``: name -> (values (N,), unit), in file order."""
    out: dict[str, tuple[np.ndarray, str]] = {"t": (r.t, "s")}
    for j, a in enumerate(AXES):
        out[f"{a}"] = (r.x1[:, j], UNITS[j])
        out[f"{a}_ref"] = (r.ref[:, j], UNITS[j])
        out[f"{a}_meas"] = (r.y[:, j], UNITS[j])
        out[f"{a}_valid"] = (r.valid[:, j], "")
        out[f"{a}_hat"] = (r.xhat[:, block("x1")][:, j], UNITS[j])
    for j, a in enumerate(AXES):
        out[f"x3_{a}"] = (r.x3[:, j], X3_UNITS[j])
        out[f"x3_{a}_hat"] = (r.xhat[:, block("x3")][:, j], X3_UNITS[j])
    for k in range(r.u.shape[1]):
        out[f"f{k + 1}"] = (r.u[:, k], "N")
    for k, a in enumerate(("p", "q", "r")):
        out[f"gyro_{a}"] = (r.gyro[:, k], "rad/s")
    for k, i in enumerate(co.BODY):
        out[co.NAMES[i]] = (r.body[:, k], co.COORDINATES[i].unit)
    out["status"] = (r.status.astype(float), "bits")
    return out


def write_timeseries(r: SimResult, folder: Path) -> None:
    """Write ``timeseries.npz`` (every row) and ``timeseries.csv`` (every 5th row) of run
    ``r`` into ``folder`` (module docstring)."""
    cols = columns(r)
    names = list(cols)
    arrays: dict[str, Any] = {n: cols[n][0] for n in names}
    arrays["columns"] = np.array(names)
    arrays["units"] = np.array([cols[n][1] for n in names])
    np.savez_compressed(folder / "timeseries.npz", **arrays)
    every = 5
    data = np.column_stack([cols[n][0][::every] for n in names])
    header = ",".join(f"{n} [{cols[n][1]}]" if cols[n][1] else n for n in names)
    np.savetxt(folder / "timeseries.csv", data, delimiter=",", header=header, comments="", fmt="%.9g")


def contributions(r: SimResult, es: ExtendedStateModel) -> tuple[np.ndarray, np.ndarray]:
    """(N, n_u) thrust-unit contributions g_2^+ g_1 and g_2^+ g_3 xhat_3 at the estimate
    (the paper's generalized inertial and aerodynamic terms; g_2^+ the pseudo-inverse,
    since g_2 has rank 5 on the paper's layout)."""
    n = len(r.t)
    x1, x2, x3 = r.xhat[:, block("x1")].T, r.xhat[:, block("x2")].T, r.xhat[:, block("x3")]
    g1 = np.array(es.g1.map(n)(x1, x2)).T
    g2 = np.array(es.g2.map(n)(x1))  # (NG, n * n_u)
    g3 = np.array(es.g3.map(n)(x1))  # (NG, n * NG)
    nu = g2.shape[1] // n
    G2 = g2.reshape(NG, n, nu).transpose(1, 0, 2)
    G3 = g3.reshape(NG, n, NG).transpose(1, 0, 2)
    pinv = np.linalg.pinv(G2)  # (n, n_u, NG)
    inertial = np.einsum("nij,nj->ni", pinv, g1)
    aero = np.einsum("nij,nj->ni", pinv, np.einsum("nij,nj->ni", G3, x3))
    return inertial, aero


def figures(r: SimResult, m: Metrics, es: ExtendedStateModel, folder: Path) -> list[str]:
    """tracking.png, contributions.png, estimation.png; returns the file names."""
    # Figure, not pyplot: no global backend switch (a notebook keeps its inline plots)
    from matplotlib.figure import Figure

    t = r.t
    names = []
    # tracking: six panels like the paper's figure
    fig = Figure(figsize=(12, 6))
    ax = fig.subplots(2, 3, sharex=True)
    order = [*co.GUARD_ATTITUDE, *co.GUARD_POSITION]  # roll, pitch, yaw / x, y, z
    for p, j in enumerate(order):
        a = ax.flat[p]
        scale, unit = (100.0, "cm") if co.guard_is_position(j) else (np.degrees(1), "deg")
        a.plot(t, r.x1[:, j] * scale, lw=0.8, label="guard")
        a.plot(t, r.ref[:, j] * scale, "k--", lw=1.0, label="reference")
        a.set_title(f"{AXES[j]} [{unit}]")
        a.grid(alpha=0.3)
        if p >= 3:
            a.set_xlabel("t [s]")
    ax.flat[0].legend(loc="best", fontsize=8)
    fig.suptitle(
        f"{r.scenario.name}: RMS position {m.rms_position_m * 1e3:.1f} mm, "
        f"attitude {np.degrees(m.rms_attitude_rad):.2f} deg (t >= {r.scenario.settle_time:g} s)"
    )
    fig.tight_layout()
    fig.savefig(folder / "tracking.png", dpi=110)
    names.append("tracking.png")
    # contributions
    inertial, aero = contributions(r, es)
    nu = r.u.shape[1]
    fig = Figure(figsize=(10, 6))
    ax = fig.subplots(2, 1, sharex=True)
    for k in range(nu):
        ax[0].plot(t, inertial[:, k], lw=0.7, label=f"f{k + 1}")
        ax[1].plot(t, aero[:, k], lw=0.7, label=f"f{k + 1}")
    ax[0].set_ylabel("g2+ g1 [N]")
    ax[0].set_title("generalized inertial contribution to the thrust command")
    ax[1].set_ylabel("g2+ g3 x3hat [N]")
    ax[1].set_title("generalized aerodynamic (Aerobat) contribution to the thrust command")
    ax[1].set_xlabel("t [s]")
    ax[0].legend(ncol=nu, fontsize=8)
    for a in ax:
        a.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(folder / "contributions.png", dpi=110)
    names.append("contributions.png")
    # estimation
    fig = Figure(figsize=(12, 6))
    ax = fig.subplots(2, 3, sharex=True)
    for j in range(NG):
        a = ax.flat[j]
        b = m.estimation[AXES[j]].certified_bound
        a.plot(t, r.x3[:, j], lw=0.7, label="true x3")
        a.plot(t, r.xhat[:, block("x3")][:, j], lw=0.7, label="estimate")
        a.fill_between(t, r.x3[:, j] - b, r.x3[:, j] + b, color="grey", alpha=0.2, label="certified bound")
        a.set_title(f"x3 {AXES[j]} [{X3_UNITS[j]}]")
        a.grid(alpha=0.3)
    ax.flat[0].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(folder / "estimation.png", dpi=110)
    names.append("estimation.png")
    return names


def write_results(r: SimResult, design: Design, es: ExtendedStateModel, folder: Path) -> Metrics:
    """Everything into ``folder`` (the caller makes it atomic); returns the metrics, with
    the figures written."""
    m = metrics(r, design)
    write_timeseries(r, folder)
    m = m.with_figures(figures(r, m, es, folder))
    write_json(folder / "metrics.json", m.to_json())
    return m
