"""Identification from a flight log: the generalized disturbance x_3(t), the statistics of
G = dx_3/dt per channel with confidence intervals, the thrust scales, and bounds.json
marked as measured (docs/identification.md has the method and the sources).

1. x_3 by a Rauch-Tung-Striebel smoother on the extended-state chain, per channel
   (:mod:`aerobat.verify.logs.smoother`): the model's g_1 + g_2 u evaluated along the
   smoothed pose and rates (two passes: first along the measured pose at rest), the
   disturbance in acceleration units d = g_3 x_3 smoothed with its rate; then
   x_3 = M_G d and G = M_G dd + (dM_G/dt) d (g_3 = M_G^-1, design/extended_state.py),
   with variances Var(x_3j) = sum_k M_jk^2 Var(d_k) (the channels' smoothers independent).
   Measurement noise: the uniform sensor noise of :class:`~aerobat.verify.scenario.SensorSpec`
   (defaults, or the one given), variance b^2 / 3; a position row is used only when it is
   a new frame (a held frame repeats the previous row exactly) and valid.
2. Statistics over the log without its first and last ``edge`` seconds (the smoother's
   start-up and end): the peak and the 50, 90, 99, 99.9th percentiles of |G| per channel.
   Confidence intervals (95 %): :mod:`aerobat.verify.logs.statistics`.
3. Thrust scales: :mod:`aerobat.verify.logs.thrust_scale`.
4. Bounds (bounds.json, the schema of ``aerobat bounds``, marked measured with the logs'
   SHA-256): G.peak = the upper confidence bound of the peak |G| per channel, G.p99 that of
   the 99th percentile, norm_peak the upper bound of max_k ||G_k||; the design's G_bar =
   G_margin x peak as for the model's bounds (the spec's margin, default 1.2). g_3: the
   model's ranges (:func:`aerobat.design.bounds.g3_range`, g_3 = M_G^-1 depends on the
   guard's own mass and inertia only, which the log cannot separate from x_3) over the
   larger of the spec's tilt envelope and the largest |roll|, |pitch| flown.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from aerobat import __version__
from aerobat.design.artefacts import Bounds, Design
from aerobat.design.artefacts.bounds import Provenance
from aerobat.design.bounds import DisturbanceBound
from aerobat.design.compat import check_compatible
from aerobat.design.extended_state import extended_state_model
from aerobat.design.pipeline import bounds_artefact
from aerobat.design.spec import DesignSpec
from aerobat.design.trim import HoverTrim
from aerobat.errors import AerobatError
from aerobat.io import write_json
from aerobat.symbolic import coordinates as co
from aerobat.symbolic.model import Model
from aerobat.verify.logs.flightlog import FlightLog
from aerobat.verify.logs.identify_figure import X3_UNITS, identify_figure
from aerobat.verify.logs.model_response import model_disturbance_along
from aerobat.verify.logs.smoother import Chain, SmoothedChannels, smooth_channels
from aerobat.verify.logs.statistics import Z_BAND, ChannelStats, g_statistics
from aerobat.verify.logs.thrust_scale import ThrustScale, fit_thrust_scales
from aerobat.verify.scenario import AXES, SensorSpec

#: wingbeat harmonics in the smoother's model (:mod:`aerobat.verify.logs.smoother`)
#: 0: the wingbeat's harmonics as resonators capture what motion capture resolves of it
#: (harmonics 1-3) and leave the peak |G|, made by harmonics 4-8, to a prior the likelihood
#: then makes too tight (docs/identification.md, "Why no harmonic states", has the numbers)
HARMONICS = 0
#: the grids of the process-noise densities, decades around the model's scale (:func:`_q_grid`)
Q_E_DECADES, Q_H_DECADES = (-6.0, 6.0), (-6.0, 2.0)
#: the thrust fit's low-pass, in gait frequencies (:mod:`aerobat.verify.logs.thrust_scale`)
THRUST_CUTOFF = 1.5


class IdentificationError(AerobatError):
    """The log cannot be identified (too short, no valid measurement on a channel, a
    design for another configuration)."""


@dataclass(frozen=True)
class Identification:
    """What :func:`identify` found.

    ``bounds``: the measured bounds (:class:`~aerobat.design.artefacts.Bounds`, provenance
    "measured"); ``stats``: per channel; ``thrust_scales``: per thruster; ``t`` (N,) [s];
    ``x3``, ``x3_sigma``, ``G``, ``G_sigma`` (N, 6): the smoothed x_3 [N, N m] and
    G [N/s, N m/s] with their posterior standard deviations; ``window`` (N,) bool: the
    samples the statistics use; ``observer_x3`` (N, 6) or None: the onboard observer's
    estimate replayed on the log (with a design); ``model_G_bar`` (6,): the model's bound
    on |G| per channel (the design's, or the model bounds' widened as the design widens them); ``model_x3``, ``model_G``
    (N, 6): the model's x_3 along the measured motion and its rate
    (:mod:`aerobat.verify.logs.model_response`); ``thrust_fit_residual`` (6,): the standard
    deviation of the thrust fit's residual [N, N m]; ``gait_frequency`` [Hz]; ``log``: the
    log identified.
    """

    bounds: Bounds
    stats: tuple[ChannelStats, ...]
    thrust_scales: tuple[ThrustScale, ...]
    t: np.ndarray
    x3: np.ndarray
    x3_sigma: np.ndarray
    G: np.ndarray
    G_sigma: np.ndarray
    window: np.ndarray
    observer_x3: np.ndarray | None
    model_G_bar: np.ndarray
    model_x3: np.ndarray
    model_G: np.ndarray
    thrust_fit_residual: np.ndarray
    gait_frequency: float
    log: FlightLog = field(repr=False)
    smoother: SmoothedChannels = field(repr=False)

    def to_json(self) -> dict[str, Any]:
        """The content of identify.json."""
        iv = dataclasses.asdict
        return {
            "schema_version": 1,
            "toolbox_version": __version__,
            "config_hash": self.bounds.config_hash,
            "sources": [iv(s) for s in self.log.sources],
            "gaps": [iv(g) for g in self.log.gaps],
            "duration_s": self.log.duration,
            "window_s": [float(self.t[self.window][0]), float(self.t[self.window][-1])],
            "gait_frequency_hz": self.gait_frequency,
            "confidence": "95 %: pointwise band z = 2.24 on the smoother's posterior, plus a moving-block "
            "bootstrap for the percentiles (docs/identification.md)",
            "channels": {
                s.channel: {
                    "unit": f"{X3_UNITS[j]}/s",
                    "peak": iv(s.peak),
                    "percentiles": {k: iv(v) for k, v in s.percentiles.items()},
                    "model_G_bar": float(self.model_G_bar[j]),
                    "measured_G_bar": float(self.bounds.design_G_bar[j]),
                    "resolved": s.resolved,
                    "smoother": {
                        "q_e": s.q[0],
                        "q_h": s.q[1],
                        "log_likelihood_gain": s.log_likelihood_gain,
                        "nis": s.nis,
                        "updates": s.updates,
                    },
                }
                for j, s in enumerate(self.stats)
            },
            "thrust_scales": [iv(s) for s in self.thrust_scales],
            "thrust_fit_residual_sd": dict(zip(AXES, self.thrust_fit_residual.tolist(), strict=True)),
            "bounds_digest": self.bounds.digest(),
        }

    def table(self) -> str:
        """Identified against model bounds per channel (the CLI prints it)."""
        lines = [
            f"{'channel':<8} {'peak |G|':>10} {'95% CI':>22} {'p99':>10} {'resolved':>9} "
            f"{'measured G_bar':>15} {'model G_bar':>12}"
        ]
        for j, s in enumerate(self.stats):
            ci = f"[{s.peak.lower:.4g}, {s.peak.upper:.4g}]"
            lines.append(
                f"{s.channel:<8} {s.peak.value:>10.4g} {ci:>22} {s.percentiles['p99'].value:>10.4g} "
                f"{'yes' if s.resolved else 'no':>9} {self.bounds.design_G_bar[j]:>15.4g} {self.model_G_bar[j]:>12.4g}"
            )
        return "\n".join(lines)

    def write(self, out_dir: str | Path) -> list[Path]:
        """bounds.json, identify.json and identify.png into ``out_dir`` (created); returns
        the paths. Each file is written atomically."""
        out = Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)
        paths = [self.bounds.save(out / "bounds.json")]
        write_json(out / "identify.json", self.to_json())
        paths.append(out / "identify.json")
        paths.append(identify_figure(self, out / "identify.png"))
        return paths


def identify(
    log: FlightLog,
    model: Model,
    *,
    design: Design | None = None,
    progress: bool = True,
    sensors: SensorSpec | None = None,
    edge: float = 0.25,
) -> Identification:
    """Identify x_3, G, the thrust scales and the bounds from ``log`` (module docstring).

    Parameters
    ----------
    log : FlightLog
        The lab session's logs on the controller's timeline.
    model : Model
        The derived model the guard flew with (its g_1, g_2, g_3, thrust map, gait).
    design : Design or None
        The design the law ran: its trim, spec (margin, tilt envelope) and the onboard
        observer replayed for comparison. None: the model's bounds stage is run for the
        trim and the model's G_bar, with the default spec.
    progress : bool
        Report the steps on stderr.
    sensors : SensorSpec or None
        The measurement noise (uniform half-widths); None: the defaults.
    edge : float
        Seconds left out of the statistics at each end of the log [s].

    Returns
    -------
    Identification

    Raises
    ------
    IncompatibleDesign
        The design was made for another model (:func:`aerobat.design.compat.check_compatible`).
    IdentificationError
        The log is shorter than the two edges and a gait cycle, or a channel has no valid
        measurement.
    """
    say = _Reporter(progress)
    cfg = model.config
    if design is not None:
        check_compatible(cfg, design)
    f_gait = float(model.gait.frequency)
    n = len(log.t)
    if log.duration < 2 * edge + 1.0 / f_gait or n < 10:
        raise IdentificationError(
            f"the log lasts {log.duration:.3g} s ({n} rows): identification needs more than 2 x edge = "
            f"{2 * edge:g} s plus one gait cycle ({1 / f_gait:.3g} s)"
        )
    if log.n_thrusters != len(cfg.thrusters):
        raise IdentificationError(f"the log has {log.n_thrusters} thrusters, the model {len(cfg.thrusters)}")
    es = extended_state_model(model)
    spec = design.spec if design is not None else DesignSpec()
    if design is not None:
        trim, model_G_bar = design.trim, np.array([ch.spec.G_bar for ch in design.observer])
    else:
        from aerobat.design.pipeline import design_specs, run_bounds

        say("model bounds (trim and the model's |G|)")
        mb = run_bounds(model, spec, stability=False)  # the trim and |G| only
        trim = mb.trim
        model_G_bar = np.array([cs.G_bar for cs in design_specs(mb, spec)])  # as the design widens them
    t = np.asarray(log.t, float)
    y, use = _measurements(log)
    for j in range(co.NG):
        if not use[:, j].any():
            raise IdentificationError(f"channel {AXES[j]}: no valid measurement in the log")
    s = sensors or SensorSpec()
    half = [s.mocap_noise_position if co.guard_is_position(j) else s.imu_noise_attitude for j in range(co.NG)]
    r = np.array(half) ** 2 / 3  # uniform within +-b: variance b^2 / 3
    r = np.maximum(r, 1e-14)
    chain = Chain(HARMONICS, 2 * np.pi * f_gait)
    grid = _q_grid(es, trim, model_G_bar, f_gait)
    # the position rows are frames taken delay s before the row's time (latency, and on
    # average half a period until the controller's next tick): their chain runs delay s early
    Ts = float(np.median(np.diff(t)))
    delay = np.array([s.mocap_latency + Ts / 2 if co.guard_is_position(j) else 0.0 for j in range(co.NG)])
    # pass 1: g_1 + g_2 u along the measured pose at rest; pass 2: along the smoothed state
    x1, x2 = _filled(t, y, use), np.zeros((n, co.NG))
    sm: SmoothedChannels | None = None
    for k in (1, 2):
        say(f"smoother, pass {k} of 2")
        a = _known_acceleration(es, x1, x2, log.u)
        sm = smooth_channels(t, y, use, _held_at(t, a, delay), r, chain, grid)
        x1, x2 = _shifted(t, sm.x1, delay), _shifted(t, sm.x2, delay)
    assert sm is not None
    d, dd = _shifted(t, sm.d, delay), _shifted(t, sm.dd, delay)
    var_d, var_dd = _shifted(t, sm.var_d, delay), _shifted(t, sm.var_dd, delay)
    M = np.array(es.guard_mass_matrix.map(n)(x1.T)).reshape(co.NG, n, co.NG).transpose(1, 0, 2)
    Mdot = np.gradient(M, t, axis=0)
    x3 = np.einsum("kij,kj->ki", M, d)
    G = np.einsum("kij,kj->ki", M, dd) + np.einsum("kij,kj->ki", Mdot, d)
    M2 = M**2
    x3_sigma = np.sqrt(np.einsum("kij,kj->ki", M2, var_d))
    G_sigma = np.sqrt(np.einsum("kij,kj->ki", M2, var_dd))
    window = (t >= t[0] + edge) & (t <= t[-1] - edge)
    say("statistics of |G|")
    stats = g_statistics(t, G, G_sigma, window, f_gait, sm)
    say("the model's x_3 along the measured motion")
    x3_model = model_disturbance_along(model, es, trim, t, x1, x2, a + d)
    say("thrust scales")
    B = _thrust_map(model, x1)
    scales, fit_sd = fit_thrust_scales(
        t[window],
        (x3 - x3_model)[window],
        np.asarray(log.u, float)[window],
        B[window],
        cutoff=THRUST_CUTOFF * f_gait,
        lag_window=2 / f_gait,
    )
    obs = None
    if design is not None:
        say("the onboard observer on the log")
        obs = _observer_x3(model, design, es, log)
    say("bounds")
    bounds = _bounds(model, es, trim, spec, stats, model_G_bar, G, G_sigma, window, x1, log)
    return Identification(
        bounds=bounds,
        stats=stats,
        thrust_scales=scales,
        t=t,
        x3=x3,
        x3_sigma=x3_sigma,
        G=G,
        G_sigma=G_sigma,
        window=window,
        observer_x3=obs,
        model_G_bar=model_G_bar,
        model_x3=x3_model,
        model_G=np.gradient(x3_model, t, axis=0),
        thrust_fit_residual=fit_sd,
        gait_frequency=f_gait,
        log=log,
        smoother=sm,
    )


class _Reporter:
    def __init__(self, on: bool) -> None:
        self.on = on

    def __call__(self, what: str) -> None:
        if self.on:
            import sys

            print(f"identify: {what}", file=sys.stderr)


def _measurements(log: FlightLog) -> tuple[np.ndarray, np.ndarray]:
    """(y, use): the pose with the yaw unwrapped, and the rows to update on: valid, finite,
    and for the motion-capture position a new frame (not the previous row repeated)."""
    y = np.array(log.y, float)
    use = (np.asarray(log.valid) > 0) & np.isfinite(y)
    for j in co.GUARD_POSITION:
        same = np.zeros(len(y), bool)
        same[1:] = y[1:, j] == y[:-1, j]
        use[:, j] &= ~same
    yaw = co.GUARD_NAMES.index("guard_yaw")
    ok = use[:, yaw]
    if ok.any():
        y[ok, yaw] = np.unwrap(y[ok, yaw])
    return np.where(use, y, 0.0), use


def _q_grid(es: Any, trim: HoverTrim, G_bar: np.ndarray, f_gait: float) -> np.ndarray:
    """The candidate (q_e, q_h) per channel (6, P, 2), in the units of the model's bound:
    q_0 = (g3_jj G_bar_j)^2 omega (omega = 2 pi f_gait) is the density whose G wanders by
    the model's bound G_bar within 1/omega; q_e from Q_E_DECADES around it. h_0 =
    (g3_jj G_bar_j / omega)^2 f_gait lets a harmonic's amplitude wander by the model's
    largest x_3 swing per cycle; q_h from Q_H_DECADES around it."""
    g3 = np.diag(np.array(es.g3(trim.q_f[co.GUARD_IN_FREE])))
    w = 2 * np.pi * f_gait
    q0 = (g3 * np.asarray(G_bar)) ** 2 * w
    h0 = (g3 * np.asarray(G_bar) / w) ** 2 * f_gait
    qe = 10.0 ** np.arange(Q_E_DECADES[0], Q_E_DECADES[1] + 0.25, 0.5)
    qh = 10.0 ** np.arange(Q_H_DECADES[0], Q_H_DECADES[1] + 1, 2) if HARMONICS else np.ones(1)
    pairs = np.array([(a, b) for a in qe for b in qh])
    return np.stack([np.stack([q0[j] * pairs[:, 0], h0[j] * pairs[:, 1]], axis=1) for j in range(co.NG)])


def _held_at(t: np.ndarray, a: np.ndarray, delay: np.ndarray) -> np.ndarray:
    """a (held from each row's time) at t - delay per channel."""
    out = np.empty_like(a)
    for j in range(a.shape[1]):
        k = np.searchsorted(t, t - delay[j] + 1e-12, side="right") - 1
        out[:, j] = a[np.maximum(k, 0), j]
    return out


def _shifted(t: np.ndarray, v: np.ndarray, delay: np.ndarray) -> np.ndarray:
    """v computed on the times t - delay (per channel) interpolated back onto t."""
    out = np.empty_like(v)
    for j in range(v.shape[1]):
        out[:, j] = v[:, j] if delay[j] == 0 else np.interp(t, t - delay[j], v[:, j])
    return out


def _filled(t: np.ndarray, y: np.ndarray, use: np.ndarray) -> np.ndarray:
    """y linearly interpolated over the rows not used (for evaluating the model only)."""
    out = np.empty_like(y)
    for j in range(y.shape[1]):
        out[:, j] = np.interp(t, t[use[:, j]], y[use[:, j], j])
    return out


def _known_acceleration(es: Any, x1: np.ndarray, x2: np.ndarray, u: np.ndarray) -> np.ndarray:
    """g_1(x1, x2) + g_2(x1) u per sample (N, 6)."""
    n = len(x1)
    g1 = np.array(es.g1.map(n)(x1.T, x2.T)).T
    g2 = np.array(es.g2.map(n)(x1.T)).reshape(co.NG, n, -1).transpose(1, 0, 2)
    return g1 + np.einsum("kij,kj->ki", g2, np.asarray(u, float))


def _thrust_map(model: Model, x1: np.ndarray) -> np.ndarray:
    """B_g (N, 6, n_u): the thrust map's guard rows along the pose x1 (N, 6) (it depends on
    the guard's coordinates only)."""
    n = len(x1)
    q = np.zeros((co.NQ, n))
    q[co.GUARD] = x1.T
    B = np.array(model.thrust_map.map(n)(q))  # (NQ, n * n_u)
    return B.reshape(co.NQ, n, -1)[co.GUARD].transpose(1, 0, 2)


def _bounds(
    model: Model,
    es: Any,
    trim: HoverTrim,
    spec: DesignSpec,
    stats: tuple[ChannelStats, ...],
    model_G_bar: np.ndarray,
    G: np.ndarray,
    sigma: np.ndarray,
    window: np.ndarray,
    x1: np.ndarray,
    log: FlightLog,
) -> Bounds:
    """bounds.json from the statistics (module docstring, item 4)."""
    resolved = np.array([st.resolved for st in stats])
    model_peak = np.asarray(model_G_bar) / spec.G_margin
    upper = np.abs(G[window]) + Z_BAND * sigma[window]
    upper[:, ~resolved] = model_peak[~resolved]
    unresolved = [st.channel for st in stats if not st.resolved]
    flown = float(np.abs(x1[window][:, [co.GUARD_ROLL, co.GUARD_PITCH]]).max())
    tilt = max(spec.tilt, float(np.ceil(flown * 100) / 100))
    Gb = DisturbanceBound(
        frequencies=[float(model.gait.frequency)],
        peak=[st.peak.upper if st.resolved else float(model_peak[j]) for j, st in enumerate(stats)],
        p99=[st.percentiles["p99"].upper if st.resolved else float(model_peak[j]) for j, st in enumerate(stats)],
        norm_peak=float(np.linalg.norm(upper, axis=1).max()),
        method="measured: upper 95 % confidence bounds of |G| from the RTS smoother of the flight log "
        f"({log.duration:.3g} s, {window.sum()} samples; docs/identification.md)"
        + (f"; not resolved by the log, the model's bound kept: {', '.join(unresolved)}" if unresolved else ""),
    )
    # the g_3 ranges over the tilt flown, the simplified g's error against the measured |G|
    # (what aerobat design checks the firmware's g with, as for model bounds)
    provenance = Provenance.measured(tuple((s.name, s.format, s.sha256) for s in log.sources))
    return bounds_artefact(model, es, trim, Gb, spec, tilt=tilt, provenance=provenance)


def _observer_x3(model: Model, design: Design, es: Any, log: FlightLog) -> np.ndarray:
    """The onboard observer's x_3 estimate replayed on the logged measurements (the
    real-time comparison): xhat_k+1 = observe(xhat_k, u_k, y_k, valid_k, dt_k)."""
    from aerobat.design.law import onboard_law
    from aerobat.design.law.state import block
    from aerobat.jit import FastCall

    law = onboard_law(model, design, es)
    obs = FastCall(law.observe)
    y = np.asarray(log.y, float)
    valid = np.asarray(log.valid, float)
    u = np.asarray(log.u, float)
    # the start: the first valid value of each channel (the firmware starts on its first frame)
    ok = (valid > 0) & np.isfinite(y)
    y0 = np.array([y[ok[:, j], j][0] if ok[:, j].any() else design.trim.q_f[co.GUARD_IN_FREE][j] for j in range(co.NG)])
    xhat = law.initial_estimate(y0, design.trim.x3)
    out = np.empty((len(y), co.NG))
    b = block("x3")
    for k in range(len(y)):
        out[k] = xhat[b]
        xhat = obs(xhat, u[k], y[k], valid[k], float(log.dt[k]))[0].copy()
    return out
