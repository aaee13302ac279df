"""The bounds and design stages as functions of saved artefacts (docs/design.md, "Pipeline
and artefacts").

``run_bounds(model, spec) -> Bounds`` (with the hang's stability) and ``run_design(bounds, spec) -> Design`` (the
typed artefacts of :mod:`aerobat.design.artefacts`): per guard coordinate (channel), the
LMI observer in continuous time and at the firmware's sample time, each certificate
re-checked, and the comparison with Gao's bandwidth ESO at equal noise gain; the bounds
measure the simplified g's error over the hover envelope and the design checks it against
what the certificates cover (:mod:`aerobat.design.simplify`).
"""

from __future__ import annotations

import dataclasses
import warnings

import numpy as np

from aerobat import __version__
from aerobat.design.artefacts import (
    CHANNELS,
    Bounds,
    ChannelDesign,
    ContinuousObserver,
    ControllerDesign,
    Design,
    DiscreteObserver,
    GaoComparison,
)
from aerobat.design.artefacts.bounds import Provenance
from aerobat.design.artefacts.check import TOL
from aerobat.design.bounds import BoundsError, DisturbanceBound, DisturbanceMethod, disturbance_bound, g3_range
from aerobat.design.certificate import recheck
from aerobat.design.controller import closed_loop_eigs, pd_gains_lqr, structure_for_rank
from aerobat.design.extended_state import ExtendedStateModel, extended_state_model
from aerobat.design.floquet import hang_stability
from aerobat.design.lmi import analyze_continuous, analyze_discrete, discrete_candidates, synthesize_continuous
from aerobat.design.observer import (
    Certificate,
    ChannelSpec,
    ObserverGains,
    SynthesisError,
    closed_loop,
    discretize,
    gao_gains,
    gao_noise_gains,
    noise_gains,
    worst_case_peak,
)
from aerobat.design.simplify import SIMPLIFIED, GCheck, GErrors, check_g, measure_g, simplified_g, verdicts
from aerobat.design.spec import DesignSpec
from aerobat.design.trim import HoverTrim, hover_trim, refine_free_body
from aerobat.symbolic import coordinates as co
from aerobat.symbolic.aero.body_damping import body_damping
from aerobat.symbolic.model import Model


def run_bounds(model: Model, spec: DesignSpec, stability: bool = True) -> Bounds:
    """The bounds stage: trim, |G| identification, g_3 ranges, the simplified g's error and
    the stability of Aerobat's hang in its bands (``aerobat bounds``).

    Parameters
    ----------
    model : Model
        The derived model.
    spec : DesignSpec
        The design spec: the |G| method and margin, the tilt envelope [rad], the inertia
        uncertainty.
    stability : bool
        Analyse the hang's stability (:func:`aerobat.design.floquet.hang_stability`, Floquet
        multipliers with the guard held; about a second) and the wings' damping of the body
        (:func:`aerobat.symbolic.aero.body_damping.body_damping`; a few seconds): False leaves
        ``hang`` and ``body_damping`` None, as
        ``aerobat bounds --no-stability`` does. A held body has no hang to analyse; an
        analysis that fails leaves ``hang`` None with a
        :class:`~aerobat.design.floquet.HangAnalysisWarning`.

    Returns
    -------
    Bounds
        The bounds.json artefact: the hover trim (thrusts [N], pose [m, rad]), |G| per
        channel [N/s, N m/s], the g_3 ranges and the simplified g's error over the
        envelope (:func:`simplified_g_errors`), with how each was obtained, and the hang's
        stability (:class:`~aerobat.design.artefacts.bounds.HangStability`).

    Raises
    ------
    TrimError, BoundsError
        The thrusters cannot hold the guard at hover, or the identification of |G|
        diverged (Aerobat's motion in its bands unstable in the model).
    """
    es = extended_state_model(model)
    trim = hover_trim(model, es)
    if spec.G_method == "free_body":  # the trim on the free body's periodic orbit
        trim = refine_free_body(model, es, trim)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        G = disturbance_bound(model, trim, method=DisturbanceMethod(spec.G_method))
    b = bounds_artefact(model, es, trim, G, spec)
    if not stability:
        return b
    return dataclasses.replace(b, hang=hang_stability(model, trim), body_damping=body_damping(model))


def bounds_artefact(
    model: Model,
    es: ExtendedStateModel,
    trim: HoverTrim,
    G: DisturbanceBound,
    spec: DesignSpec,
    tilt: float | None = None,
    provenance: Provenance | None = None,
) -> Bounds:
    """bounds.json from a trim and a bound on |G| (the model's, :func:`run_bounds`, or one
    measured from flight logs): the g_3 ranges over the tilt envelope ``tilt`` (default:
    the spec's) and the simplified g's error against that |G|."""
    g3 = g3_range(es, trim, tilt=spec.tilt if tilt is None else tilt, inertia_uncertainty=spec.inertia_uncertainty)
    return Bounds(
        channels=CHANNELS,
        G=G,
        G_margin=spec.G_margin,
        g3=g3,
        trim=trim,
        allocation_rank=model.allocation.rank,
        toolbox_version=__version__,
        config_hash=model.config.digest(),
        spec=spec,
        g_errors=simplified_g_errors(es, trim, G, spec),
        provenance=provenance or Provenance(),
    )


def simplified_g_errors(es: ExtendedStateModel, trim: HoverTrim, G: DisturbanceBound, spec: DesignSpec) -> GErrors:
    """The simplified g (:mod:`aerobat.design.simplify`) against the exact one over the
    spec's tilt box and rate and acceleration envelopes, with x_3 within its trim value
    plus or minus the |G| peak / (2 pi x the lowest gait frequency of the
    identification): the amplitude of an oscillation at the wingbeat whose rate peaks at |G|."""
    x1 = trim.q_f[co.GUARD_IN_FREE]
    amp = np.asarray(G.peak) / (2 * np.pi * min(G.frequencies))
    return measure_g(
        es,
        simplified_g(es, x1),
        x1,
        spec.tilt,
        spec.rate_envelope,
        spec.acceleration_envelope,
        trim.x3 - amp,
        trim.x3 + amp,
        n=41,
    )


def g_check(bounds: Bounds, spec: DesignSpec, specs: list[ChannelSpec] | None = None) -> GCheck:
    """The measured error of the simplified g (``bounds.g_errors``) against what each
    channel's certificate covers (:func:`aerobat.design.simplify.check_g`); ``specs``:
    the channels' design data if the caller has them."""
    specs = specs or [channel_spec(bounds, j, spec) for j in range(len(bounds.channels))]
    if bounds.g_errors is None:
        raise BoundsError(
            "bounds.json has no g_simplified (it was written before the simplified g): re-run `aerobat bounds`"
        )
    g3 = bounds.g3
    return check_g(
        bounds.g_errors,
        spec.law_g,
        g3.r_min,
        g3.r_max,
        g3.coupling,
        [cs.G_bar for cs in specs],
        _identified_G(bounds),
        spec.inertia_uncertainty,
    )


def _identified_G(bounds: Bounds) -> list[float]:
    """Per channel the identified |G| peak with the coupling folded in (as
    :func:`channel_spec` folds it into G_bar, without the margin and the floor)."""
    peak, g3 = bounds.G.peak, bounds.g3
    return [peak[j] + g3.coupling[j] * max(peak[k] for k in co.guard_same_kind(j)) for j in range(co.NG)]


def design_specs(bounds: Bounds, spec: DesignSpec) -> list[ChannelSpec]:
    """The channels' design data the observers are designed for: :func:`channel_spec`
    per channel, widened where the simplified g needs it (:func:`widened_specs`)."""
    specs = [channel_spec(bounds, j, spec) for j in range(len(bounds.channels))]
    return widened_specs(bounds, spec, specs, g_check(bounds, spec, specs))


def widened_specs(bounds: Bounds, spec: DesignSpec, specs: list[ChannelSpec], check: GCheck) -> list[ChannelSpec]:
    """The channels' design data with the G bound widened where the simplified g fails its
    check by the extra disturbance rate alone (spec ``law_g_uncovered = "widen"``): G_bar
    = G_margin (G identified + extra rate / r_max), so that the margin r_max (G_bar - G
    identified) covers the extra rate with the spec's margin on it. The observer is then
    designed for the wider bound (its certified error grows with it) and the law
    evaluates the simplified g there. Channels that pass, or fail on anything else, are
    unchanged (docs/observer.md, "Simplified g in the firmware")."""
    if spec.law_g != SIMPLIFIED or spec.law_g_uncovered != "widen":
        return specs
    others = verdicts(dataclasses.replace(check, extra_rate=[0.0] * co.NG))
    ident = _identified_G(bounds)
    out = []
    for j, cs in enumerate(specs):
        if check.verdict[j] != "pass" and others[j] == "pass":
            need = spec.G_margin * (ident[j] + check.extra_rate[j] / check.r_max[j])
            cs = dataclasses.replace(cs, G_bar=max(cs.G_bar, need))
        out.append(cs)
    return out


def channel_spec(bounds: Bounds, j: int, spec: DesignSpec) -> ChannelSpec:
    """The observer design spec of channel ``j``: its |G| bound from the bounds with the
    cross-coupling folded in and a floor, its g_3 range, the disk radius and the noise of
    the design spec."""
    g3 = bounds.g3
    nominal = g3.nominal[j]
    G_peak = bounds.design_G_bar
    # cross-coupling through off-diagonal g_3 terms (rotation channels) folds into this
    # channel's disturbance: G_eff = G_j + coupling_j * max_k G_k over the same kind
    same_kind = [G_peak[k] for k in co.guard_same_kind(j)]
    G_eff = G_peak[j] + g3.coupling[j] * max(same_kind)
    # floor: the symmetric gait identifies G = 0 on the lateral, roll and yaw channels; a
    # design for exactly no disturbance is meaningless, so use 5 % of the same-kind peak
    G_eff = max(G_eff, 0.05 * max(same_kind), 1e-9)
    radius = spec.radius_factor / spec.sample_time
    noise = spec.noise_position if co.guard_is_position(j) else spec.noise_attitude
    return ChannelSpec(
        g3_hat=nominal,
        r_range=(g3.r_min[j], g3.r_max[j]),
        G_bar=G_eff,
        bandwidth=radius / 2,
        decay=spec.decay,
        radius=radius,
        noise_bound=noise,
    )


def run_design(bounds: Bounds, spec: DesignSpec) -> Design:
    """The design stage: per-channel observer synthesis, re-check and Gao comparison
    (``aerobat design``).

    Parameters
    ----------
    bounds : Bounds
        The output of :func:`run_bounds` (bounds.json).
    spec : DesignSpec
        The design spec: the sample time [s], the observer's decay rate [1/s] and pole
        region, the measurement noise it covers [m, rad] and the controller's bandwidths
        [rad/s].

    Returns
    -------
    Design
        The design.json artefact: per channel the continuous and discrete observer
        gains with their re-checked certificates, the controller, the trim and which g
        the onboard law evaluates (``law_g``: the check of the simplified g against
        what the certificates cover, :func:`g_check`).

    Raises
    ------
    SynthesisError
        An LMI problem is infeasible, a certificate fails its re-check, or the closed
        loop with the observer is unstable at a thrust vertex.
    BoundsError
        ``bounds`` has no measurement of the simplified g (a bounds.json written before it).
    """
    channels = []
    specs = design_specs(bounds, spec)
    G_from_bounds = [channel_spec(bounds, j, spec).G_bar for j in range(len(bounds.channels))]
    law_g = dataclasses.replace(g_check(bounds, spec, specs), G_bar_from_bounds=G_from_bounds)
    for j, name in enumerate(bounds.channels):
        cs = specs[j]
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)
            Lc, cc = synthesize_continuous(cs)
            cc = _rechecked_continuous(cs, Lc, cc)
            Ld, cd = _rechecked_discrete(cs, spec)
            hinf, h2 = noise_gains(cs.A, Lc.L)
            w0 = float(np.sqrt(hinf * 3 * np.sqrt(3) * cs.g3_hat / 2))  # Gao at equal H-inf noise gain
            gao = ObserverGains(gao_gains(w0, cs.g3_hat), "continuous", method="gao")
            cg = recheck(cs, gao, analyze_continuous(cs, gao))
        r_max = cs.r_range[1]
        channels.append(
            ChannelDesign(
                channel=name,
                spec=cs,
                continuous=ContinuousObserver(
                    L=Lc.L,
                    certificate=cc,
                    poles=np.linalg.eigvals(closed_loop(cs.A, Lc.L)),
                    worst_case_e3=float(worst_case_peak(cs.A, Lc.L, cs.G_bar, r_max)[2]),
                    noise_hinf=hinf,
                    noise_h2=h2,
                ),
                discrete=DiscreteObserver(L=Ld.L, Ts=spec.sample_time, certificate=cd),
                gao_equal_noise=GaoComparison(
                    omega0=w0,
                    L=gao.L,
                    exact_e3=3 * cs.G_bar * r_max / w0,
                    certified_e3=cg.bound_e3,
                    noise_hinf=float(gao_noise_gains(w0, cs.g3_hat)[0]),
                ),
            )
        )
    return Design(
        toolbox_version=__version__,
        config_hash=bounds.config_hash,
        sample_time=spec.sample_time,
        spec=spec,
        trim=bounds.trim,
        observer=tuple(channels),
        controller=_controller(bounds, spec, channels),
        law_g=law_g,
    )


def _rechecked_discrete(cs: ChannelSpec, spec: DesignSpec) -> tuple[ObserverGains, Certificate]:
    """The best discrete solution that the independent re-check accepts and whose poles lie
    in the spec's disk as design.json's reader checks them (the best one nearly always; see
    :func:`aerobat.design.lmi.discrete_candidates`). When the solver's disk constraint is
    off by more than the reader's tolerance on every solution (a badly scaled channel), the
    synthesis is repeated with the disk 0.1 % and then 0.5 % smaller: a tighter disk is
    still inside the spec's. When no certificate of the solver re-checks (a channel whose
    solutions all lie a hair outside their LMI), the gains within the disk get the
    analysis certificate, P re-solved with L fixed (:func:`aerobat.design.lmi.analyze_discrete`),
    best first: repaired, never accepted."""
    Phi = discretize(cs.A, spec.sample_time)
    first: SynthesisError | None = None
    repairable: list[ObserverGains] = []  # in the disk, their certificate a hair outside its LMI
    for shrink in (1.0, 0.999, 0.995):
        for gains, cert in discrete_candidates(cs, spec.sample_time, spec.disk_radius * shrink):
            z = float(np.abs(np.linalg.eigvals(Phi - np.outer(gains.L, [1, 0, 0]))).max())
            if z > spec.disk_radius * (1 + TOL):
                first = first or SynthesisError(
                    f"discrete observer: largest pole |z| = {z:.6g} outside the disk {spec.disk_radius:g}"
                )
                continue
            try:
                return gains, recheck(cs, gains, cert)
            except SynthesisError as e:
                first = first or e
            repairable.append(gains)
    # the analysis certificate of the same gains (P re-solved with L fixed), best first
    for gains in repairable:
        try:
            return gains, recheck(cs, gains, analyze_discrete(cs, gains))
        except SynthesisError:
            continue
    assert first is not None
    raise first


def _rechecked_continuous(cs: ChannelSpec, gains: ObserverGains, cert: Certificate) -> Certificate:
    """The synthesis certificate if it passes the independent re-check; otherwise the
    analysis certificate of the same gains (P re-solved with L fixed, tighter and better
    conditioned), which must pass it. A synthesis point a hair outside the LMI (the
    solver's tolerance; seen with margins of 1e-4 on small-|G| channels) is thereby
    repaired, never accepted: the gains only come with a certificate that re-checks."""
    try:
        return recheck(cs, gains, cert)
    except SynthesisError as first:
        try:
            return recheck(cs, gains, analyze_continuous(cs, gains))
        except SynthesisError as second:
            raise SynthesisError(f"{first}; the analysis certificate of the same gains fails too: {second}") from None


def _controller(bounds: Bounds, spec: DesignSpec, channels: list[ChannelDesign]) -> ControllerDesign:
    """PD gains by LQR per channel, the integral gains on the position channels (K_i =
    integral_rate K_p) and the closed-loop check with the observer at the
    thrust-coefficient vertices (1 -+ thrust_uncertainty)."""
    Kp, Kd, Ki, checks = [], [], [], []
    for j, ch in enumerate(channels):
        position = co.guard_is_position(j)
        w = spec.position_bandwidth if position else spec.attitude_bandwidth
        kp, kd = pd_gains_lqr(w**4, 0.0, 1.0)
        ki = spec.integral_rate * kp if position else 0.0
        Kp.append(kp)
        Kd.append(kd)
        Ki.append(ki)
        worst = max(
            float(closed_loop_eigs(kp, kd, ch.continuous.L, ch.spec.g3_hat, s, ki).real.max())
            for s in (1 - spec.thrust_uncertainty, 1.0, 1 + spec.thrust_uncertainty)
        )
        checks.append(worst)
    if max(checks) >= 0:
        bad = [c.channel for c, v in zip(channels, checks, strict=True) if v >= 0]
        raise SynthesisError(f"controller: closed loop with the observer unstable at a thrust vertex on {bad}")
    return ControllerDesign(
        structure=structure_for_rank(bounds.allocation_rank),
        Kp=np.array(Kp),
        Kd=np.array(Kd),
        method="LQR per channel on the double integrator (q_p = w^4, q_d = 0, r = 1)",
        closed_loop_max_real_eig=tuple(checks),
        thrust_vertices=(1 - spec.thrust_uncertainty, 1.0, 1 + spec.thrust_uncertainty),
        Ki=np.array(Ki),
    )


def design_table(design: Design) -> str:
    """The comparison table printed by the CLI."""
    lines = [
        f"{'channel':<12} {'certified e3':>13} {'worst e3':>10} {'Gao exact':>10} {'noise Hinf':>11} "
        f"{'disc. bound':>11} {'disc. worst':>11} {'recheck':>8}"
    ]
    for ch in design.observer:
        c, d, g = ch.continuous, ch.discrete, ch.gao_equal_noise
        exact = d.certificate.recheck.get("exact_worst_e3", float("nan"))
        lines.append(
            f"{ch.channel:<12} {c.certificate.bound_e3:>13.4g} {c.worst_case_e3:>10.4g} "
            f"{g.exact_e3:>10.4g} {c.noise_hinf:>11.4g} {d.certificate.bound_e3:>11.4g} "
            f"{exact:>11.4g} {'ok':>8}"
        )
    return "\n".join(lines)
