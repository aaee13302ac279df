"""The simplified g_1, g_2, g_3 the firmware may evaluate instead of the exact ones, what
their error is over the hover envelope, and whether the observer's certificate covers it
(docs/observer.md, "Simplified g in the firmware").

The simplification (:func:`simplified_g`), about the hover trim x_1*:

- g_3 -> diag g_3(x_1*) = g3_hat, the nominal of every channel's LMI (constant);
- g_1 -> g_1(x_1*, 0) (constant: gravity);
- g_2 -> T(eta) g_2(x_1*), T = blockdiag(R(eta) R(eta*)^T, E(eta)^-1 E(eta*)): the trim's
  g_2 carried to the current attitude by the rotation R and the Euler-rate map E, the
  trigonometry the thrust law computes anyway, and no inverse of M_G. The law evaluates
  g_2 u as T(eta) (C u), C = blockdiag(R(eta*)^T, E(eta*)) g_2(x_1*) constant, E^-1 in
  closed form (:func:`euler_rates`); the coefficients of C and g_1 that single precision
  cannot see are dropped (:func:`prune`).

What the certificate covers, per channel j (docs/observer.md, sections 4 and "Simplified
g"): the firmware then estimates the total disturbance
z_j = g3_hat_j^-1 [(g_1 - g_1s)_j + ((g_2 - g_2s) u)_j + (g_3 x_3)_j], and the LMI
certifies |e_3| for dz_j/dt = r G with r in [r_min, r_max] and |G| <= G_bar_j (the
channel's G with the couplings folded in). Hence:

- g_3 (it multiplies x_3): its ratio g_3jj(x_1) / g3_hat_j over the box, widened by the
  inertia uncertainty, must lie in [r_min, r_max], and its largest off-diagonal ratio
  within the coupling the design folds into G_bar. With g_3s = g3_hat this is the
  observer the LMI models (the exact law differs from it: its g_3 varies with the tilt);
- g_2 u (it multiplies the command, whose rate no bound limits): it must equal the exact
  g_2 over the box (relative residual <= :data:`G2_RESIDUAL`); a g_2 that differs would be
  an input-gain error, not a disturbance the observer tracks;
- g_1 and the variation of g_3 with the tilt: they add to dz_j/dt the extra rate
  d/dt[g3_hat^-1 (g_1 - g_1s)] + g3_hat^-1 (dg_3/dt) x_3, bounded here over the tilt box,
  the hover envelope of the attitude rates and accelerations (the spec's
  ``rate_envelope``, ``acceleration_envelope``, per roll, pitch, yaw; the hover
  simulation checks that the flight stays inside, as it checks |G|) and x_3 within
  x_3* +- |G| peak / (2 pi f_low) (an oscillation at the wingbeat whose rate peaks at
  |G|); it must fit in the margin of the G bound, r_max (G_bar_j - G_j identified)
  (:func:`check_g`).

A channel that fails any of these keeps the exact g_1, g_2, g_3 rows
(:func:`law_model`).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import casadi as ca
import numpy as np

from aerobat.design.extended_state import ExtendedStateModel
from aerobat.symbolic import coordinates as co
from aerobat.symbolic.spatial import euler_rate_to_body_omega, rot_zyx

NG = co.NG
#: largest relative residual |g_2 - g_2s| / |g_2| per row accepted as "the same g_2"
#: (the check runs in double precision, where rounding is ~1e-15; a modelling difference,
#: such as a centre of mass off the guard's frame origin, is far above)
G2_RESIDUAL = 1e-6
#: what a channel uses
SIMPLIFIED, EXACT = "simplified", "exact"


#: coefficients of the constant factors (g_1, and C of g_2 = T(eta) C) at most this times
#: the largest of their block (per thruster for C) are zero in the law: 2^-24, the unit
#: roundoff of single precision (:func:`prune`)
PRUNE = 2.0**-24


@dataclass(frozen=True)
class SimplifiedG:
    """The firmware's g: ``g1(x1, x2)`` (6) and ``g2(x1)`` (6 x n_u) as CasADi Functions,
    ``g3_hat`` (6) the constant diagonal of g_3 [1/kg, 1/(kg m^2)]; ``g2u(x1, u)`` (6)
    the product g_2 u in the factored form T(eta) (C u) (:func:`simplified_g`; None: the
    law evaluates ``g2(x1) @ u``)."""

    g1: ca.Function
    g2: ca.Function
    g3_hat: np.ndarray
    g2u: ca.Function | None = None


@dataclass(frozen=True)
class LawModel(ExtendedStateModel):
    """The extended-state model the law evaluates (:func:`law_model`), with ``g2u(x1, u)``
    (6): g_2(x1) u in the cheapest form of each row (factored on the simplified rows)."""

    g2u: ca.Function | None = None


def g2_times(es: ExtendedStateModel, x1: ca.SX, u: ca.SX) -> ca.SX:
    """g_2(x1) u: ``es.g2u`` of a :class:`LawModel`, else the product of ``es.g2``."""
    if isinstance(es, LawModel) and es.g2u is not None:
        return es.g2u(x1, u)
    return es.g2(x1) @ u


def prune(C: np.ndarray, blocks: tuple[slice, ...], tol: float = PRUNE) -> np.ndarray:
    """``C`` with every entry at most ``tol`` times the largest |entry| of its column within
    its row block set to zero (a vector: one column).

    Why it cannot change a float result beyond rounding: each column of a block of C is
    multiplied by one input (a thrust, or 1 for g_1) and mixed within the block by T(eta)
    (a rotation, or the inverse Euler-rate map, whose entries are at most 1 and 1/cos(pitch)
    apart within the hover's tilt); a dropped entry changes the block's outputs by at most
    tol = 2^-24 of that column's largest term, half an ulp of it in single precision, less
    than the rounding the firmware already commits on that term. The entries dropped on
    the default preset are 1e-16 to 1e-28 of their column (the rounding residues of the
    trim's 8e-12 rad roll in R(eta*)^T and E(eta*))."""
    C = np.array(C, float)
    col = C.reshape(C.shape[0], -1)
    out = col.copy()
    for b in blocks:
        scale = np.abs(col[b]).max(axis=0, keepdims=True)
        out[b] = np.where(np.abs(col[b]) <= tol * scale, 0.0, col[b])
    return out.reshape(C.shape)


def euler_rates(eta: ca.SX, omega: ca.SX | ca.DM, trig: tuple[ca.SX, ca.SX] | None = None) -> ca.SX:
    """d(eta)/dt = E(eta)^-1 omega (ZYX, :func:`~aerobat.symbolic.spatial.euler_rate_to_body_omega`)
    in closed form: one division by cos(pitch) (singular at pitch = +-pi/2, as E).
    ``trig``: (sin eta, cos eta) when the caller has them (default: sin, cos)."""
    s, c = trig if trig is not None else (ca.sin(eta), ca.cos(eta))
    sr, cr, sp, cp = s[0], c[0], s[1], c[1]
    d_yaw = (sr * omega[1] + cr * omega[2]) / cp
    return ca.vertcat(omega[0] + sp * d_yaw, cr * omega[1] - sr * omega[2], d_yaw)


def rotation(s: ca.SX, c: ca.SX) -> ca.SX:
    """R(eta) = Rz(yaw) Ry(pitch) Rx(roll) (:func:`~aerobat.symbolic.spatial.rot_zyx`) from
    s = sin eta, c = cos eta."""
    rx = ca.vertcat(ca.horzcat(1, 0, 0), ca.horzcat(0, c[0], -s[0]), ca.horzcat(0, s[0], c[0]))
    ry = ca.vertcat(ca.horzcat(c[1], 0, s[1]), ca.horzcat(0, 1, 0), ca.horzcat(-s[1], 0, c[1]))
    rz = ca.vertcat(ca.horzcat(c[2], -s[2], 0), ca.horzcat(s[2], c[2], 0), ca.horzcat(0, 0, 1))
    return rz @ ry @ rx


def simplified_g(es: ExtendedStateModel, x1_trim: np.ndarray, tol: float = PRUNE) -> SimplifiedG:
    """The simplification about the trim pose ``x1_trim`` (module docstring), with the
    constant factors pruned at ``tol`` (:func:`prune`; 0 keeps every coefficient): g_2 =
    T(eta) C with C = blockdiag(R(eta*)^T, E(eta*)) g_2(x_1*), the g_2 the trim's wrench
    per thrust in the guard frame, and g_2 u evaluated as T(eta) (C u)."""
    from aerobat.design.law.ops import sin_cos  # here: the law's package imports this module

    x1_trim = np.asarray(x1_trim, float)
    x1, x2, u = ca.SX.sym("x1", NG), ca.SX.sym("x2", NG), ca.SX.sym("u", es.g2.size2_out(0))
    pos, att = co.GUARD_POSITION, co.GUARD_ATTITUDE
    g1c = prune(np.array(es.g1(x1_trim, np.zeros(NG))).ravel(), (pos, att), tol)
    eta_t = ca.DM(x1_trim[att])
    G2 = np.array(es.g2(x1_trim))
    C = np.zeros_like(G2)
    C[pos] = np.array(ca.DM(rot_zyx(eta_t))).T @ G2[pos]
    C[att] = np.array(ca.DM(euler_rate_to_body_omega(eta_t))) @ G2[att]
    C = prune(C, (pos, att), tol)
    eta = x1[att]
    R = rot_zyx(eta)
    g2 = ca.SX.zeros(NG, G2.shape[1])
    g2[pos, :] = R @ ca.DM(C[pos])
    for i in range(G2.shape[1]):
        g2[att, i] = euler_rates(eta, ca.DM(C[att, i]))
    # g_2 u: the guard-frame wrench per mass and inertia of the thrusts u, carried by T(eta)
    # with the polynomial sin and cos (ops.sin_cos: within 1.4e-8 for the clamped |angle| <= pi)
    wu = ca.DM(C) @ u
    sc = [sin_cos(eta[k]) for k in range(3)]
    trig = (ca.vertcat(*[v[0] for v in sc]), ca.vertcat(*[v[1] for v in sc]))
    g2u = ca.vertcat(rotation(*trig) @ wu[pos], euler_rates(eta, wu[att], trig))
    return SimplifiedG(
        g1=ca.Function("g1_simplified", [x1, x2], [ca.SX(ca.DM(g1c))], ["x1", "x2"], ["g1"]),
        g2=ca.Function("g2_simplified", [x1], [ca.cse(g2)], ["x1"], ["g2"]),
        g3_hat=np.diag(np.array(es.g3(x1_trim))).copy(),
        g2u=ca.Function("g2u_simplified", [x1, u], [ca.cse(g2u)], ["x1", "u"], ["g2u"]),
    )


def law_model(es: ExtendedStateModel, sg: SimplifiedG, uses: tuple[str, ...]) -> ExtendedStateModel:
    """The extended-state model the law evaluates: per channel (row) the simplified g_1,
    g_2, g_3 where ``uses`` says ``"simplified"``, the exact rows where ``"exact"`` (a
    :class:`LawModel`: with ``g2u``, the product g_2 u row by row in the form of its g;
    ``es`` itself when every channel is exact)."""
    if len(uses) != NG or not set(uses) <= {SIMPLIFIED, EXACT}:
        raise ValueError(f"uses = {uses!r}: must be {NG} of {SIMPLIFIED!r}, {EXACT!r}")
    if all(u == EXACT for u in uses):
        return es
    x1, x2 = ca.SX.sym("x1", NG), ca.SX.sym("x2", NG)
    u = ca.SX.sym("u", es.g2.size2_out(0))
    simple = [c == SIMPLIFIED for c in uses]
    g1e, g2e, g3e = es.g1(x1, x2), es.g2(x1), es.g3(x1)
    g1s, g2s, g3s = sg.g1(x1, x2), sg.g2(x1), ca.DM(np.diag(sg.g3_hat))
    g2us = sg.g2u(x1, u) if sg.g2u is not None else g2s @ u
    g2ue = g2e @ u
    g1 = ca.vertcat(*[g1s[j] if simple[j] else g1e[j] for j in range(NG)])
    g2 = ca.vertcat(*[g2s[j, :] if simple[j] else g2e[j, :] for j in range(NG)])
    g3 = ca.vertcat(*[g3s[j, :] if simple[j] else g3e[j, :] for j in range(NG)])
    g2u = ca.vertcat(*[g2us[j] if simple[j] else g2ue[j] for j in range(NG)])
    fields = {f.name: getattr(es, f.name) for f in dataclasses.fields(es)}
    fields.update(
        g1=ca.Function("g1", [x1, x2], [ca.cse(g1)], ["x1", "x2"], ["g1"]),
        g2=ca.Function("g2", [x1], [ca.cse(g2)], ["x1"], ["g2"]),
        g3=ca.Function("g3", [x1], [ca.cse(g3)], ["x1"], ["g3"]),
        g2u=ca.Function("g2u", [x1, u], [ca.cse(g2u)], ["x1", "u"], ["g2u"]),
    )
    return LawModel(**fields)


@dataclass(frozen=True)
class GErrors:
    """The simplified g against the exact one over the envelope, per channel.

    g2_residual: max |g_2 - g_2s| over the row and the box / max |g_2| of the row;
    g3_ratio_min, g3_ratio_max: g_3jj(x_1) / g3_hat_j over the box (no uncertainty);
    g3_coupling: max over the box of max_{k != j} |g_3jk| / |g_3jj|; extra_rate: the bound
    on the extra disturbance rate (module docstring) [N/s, N m/s]; tilt [rad],
    rate_envelope [rad/s], acceleration_envelope [rad/s^2] (roll, pitch, yaw): the envelope; x3_low,
    x3_high: the x_3 box [N, N m]; method: how.
    """

    g2_residual: list[float]
    g3_ratio_min: list[float]
    g3_ratio_max: list[float]
    g3_coupling: list[float]
    extra_rate: list[float]
    tilt: float
    rate_envelope: list[float]
    acceleration_envelope: list[float]
    x3_low: list[float]
    x3_high: list[float]
    method: str


def measure_g(
    es: ExtendedStateModel,
    sg: SimplifiedG,
    x1_trim: np.ndarray,
    tilt: float,
    rate_envelope: tuple[float, float, float],
    acceleration_envelope: tuple[float, float, float],
    x3_low: np.ndarray,
    x3_high: np.ndarray,
    n: int = 21,
    n_rate: int = 5,
) -> GErrors:
    """Sample the simplified g against the exact one: |roll|, |pitch| <= ``tilt`` on an
    n x n grid at the trim yaw, the roll, pitch and yaw rates on an n_rate^3 grid of the
    box ``rate_envelope`` [rad/s], the accelerations within ``acceleration_envelope``
    [rad/s^2] and x_3 within [x3_low, x3_high] [N, N m] (module docstring).

    g_1 and g_3 of a rigid guard do not depend on its position or on the rates of its
    position (translation invariance, world-frame coordinates), so those stay at the trim
    and at zero."""
    x1_trim = np.asarray(x1_trim, float)
    att = co.GUARD_ATTITUDE
    grid = np.linspace(-tilt, tilt, n)
    RP = np.array(np.meshgrid(grid, grid)).reshape(2, -1)
    X1 = np.tile(x1_trim[:, None], (1, RP.shape[1]))
    X1[co.GUARD_ROLL], X1[co.GUARD_PITCH] = RP[0], RP[1]
    m = X1.shape[1]
    G2 = np.array(es.g2.map(m)(X1)).reshape(NG, m, -1)  # [row, sample, thruster]
    G2s = np.array(sg.g2.map(m)(X1)).reshape(NG, m, -1)
    scale = np.maximum(np.abs(G2).max(axis=(1, 2)), 1e-300)
    g2_residual = np.abs(G2 - G2s).max(axis=(1, 2)) / scale
    G3 = np.array(es.g3.map(m)(X1)).reshape(NG, m, NG)  # [row, sample, column]
    diag = np.stack([G3[j, :, j] for j in range(NG)])
    ratio = diag / sg.g3_hat[:, None]
    coupling = [float(np.max(np.abs(np.delete(G3[j], j, axis=1)).max(axis=1) / np.abs(diag[j]))) for j in range(NG)]

    # the extra rate: zeta = g3_hat^-1 [(g1 - g1s)(x1, x2) + g3(x1) x3]; along the motion
    # d zeta/dt = d zeta/dx1 x2 + d zeta/dx2 ddx1 + g3_hat^-1 g3 G, the last one covered
    x1, x2, x3 = ca.SX.sym("x1", NG), ca.SX.sym("x2", NG), ca.SX.sym("x3", NG)
    zeta = (es.g1(x1, x2) - sg.g1(x1, x2) + es.g3(x1) @ x3) / ca.DM(sg.g3_hat)
    a = ca.jtimes(zeta, x1, x2)  # affine in x3
    C = ca.jacobian(a, x3)
    J2 = ca.jacobian(zeta, x2)[:, att]
    mid = (np.asarray(x3_low, float) + np.asarray(x3_high, float)) / 2
    half = (np.asarray(x3_high, float) - np.asarray(x3_low, float)) / 2
    a_mid = ca.substitute(a, x3, ca.DM(mid))
    acc = ca.DM(np.asarray(acceleration_envelope, float))
    bound = ca.fabs(a_mid) + ca.mtimes(ca.fabs(C), ca.DM(half)) + ca.mtimes(ca.fabs(J2), acc)
    f = ca.Function("extra_rate", [x1, x2], [ca.cse(bound)])
    axes = [np.linspace(-w, w, n_rate) for w in rate_envelope]
    W = np.array(np.meshgrid(*axes)).reshape(3, -1)
    X1r = np.repeat(X1, W.shape[1], axis=1)
    X2r = np.zeros((NG, X1r.shape[1]))
    X2r[att] = np.tile(W, (1, m))
    extra = np.array(f.map(X1r.shape[1])(X1r, X2r)).max(axis=1)
    return GErrors(
        g2_residual=g2_residual.tolist(),
        g3_ratio_min=ratio.min(axis=1).tolist(),
        g3_ratio_max=ratio.max(axis=1).tolist(),
        g3_coupling=coupling,
        extra_rate=extra.tolist(),
        tilt=float(tilt),
        rate_envelope=[float(w) for w in rate_envelope],
        acceleration_envelope=[float(a) for a in acceleration_envelope],
        x3_low=np.asarray(x3_low, float).tolist(),
        x3_high=np.asarray(x3_high, float).tolist(),
        method=f"{n} x {n} grid of |roll|, |pitch| <= {tilt:g} rad at the trim yaw; roll, pitch, yaw rates on a "
        f"{n_rate}^3 grid of |d eta/dt| <= {list(rate_envelope)} rad/s; |d^2 eta/dt^2| <= "
        f"{list(acceleration_envelope)} rad/s^2 and x_3 in its box, where the bound is linear in them; "
        "derivatives by CasADi's AD of the exact and the simplified g",
    )


@dataclass(frozen=True)
class GCheck:
    """design.json's ``law_g``: which g the law evaluates per channel and why.

    law: the spec's ``law_g``; uses: per channel ``"simplified"`` or ``"exact"`` (exact
    where the law is exact or the check fails); per channel the measured value against
    what the certificate covers: g2_residual against :data:`G2_RESIDUAL`; g3_ratio_low,
    g3_ratio_high (the measured ratio widened by the inertia uncertainty, as bounds.py
    widens it) against r_min, r_max; g3_coupling against the coupling folded into G_bar;
    extra_rate against extra_rate_budget = r_max (G_bar - G identified) [N/s, N m/s];
    verdict: ``"pass"`` or ``"fail: "`` and what falls outside; envelope: how it was
    measured (:attr:`GErrors.method`); G_bar_from_bounds: per channel the G bound from
    the bounds before the design widened it (spec ``law_g_uncovered``; the design's
    G_bar, in each observer channel's spec, is larger where it was widened; None: a file
    written before the widening).
    """

    law: str
    uses: list[str]
    g2_residual: list[float]
    g2_residual_limit: float
    g3_ratio_low: list[float]
    g3_ratio_high: list[float]
    r_min: list[float]
    r_max: list[float]
    g3_coupling: list[float]
    g3_coupling_certified: list[float]
    extra_rate: list[float]
    extra_rate_budget: list[float]
    verdict: list[str]
    envelope: str
    G_bar_from_bounds: list[float] | None = None


#: relative slack of the comparisons (the measured and the certified numbers come from
#: the same grid and differ by rounding only where they coincide)
RTOL = 1e-9


def verdicts(c: GCheck) -> list[str]:
    """Per channel ``"pass"`` or ``"fail: ..."`` from the numbers of ``c`` (also what
    reading design.json re-computes)."""
    out = []
    for j in range(NG):
        bad = []
        if not c.g2_residual[j] <= c.g2_residual_limit:
            bad.append(f"g2 residual {c.g2_residual[j]:.3g} > {c.g2_residual_limit:g}")
        if not c.g3_ratio_low[j] >= c.r_min[j] * (1 - RTOL):
            bad.append(f"g3 ratio {c.g3_ratio_low[j]:.4g} < r_min {c.r_min[j]:.4g}")
        if not c.g3_ratio_high[j] <= c.r_max[j] * (1 + RTOL):
            bad.append(f"g3 ratio {c.g3_ratio_high[j]:.4g} > r_max {c.r_max[j]:.4g}")
        if not c.g3_coupling[j] <= c.g3_coupling_certified[j] * (1 + RTOL) + RTOL:
            bad.append(f"g3 coupling {c.g3_coupling[j]:.4g} > {c.g3_coupling_certified[j]:.4g}")
        if not c.extra_rate[j] <= c.extra_rate_budget[j]:
            bad.append(f"extra rate {c.extra_rate[j]:.4g} > margin {c.extra_rate_budget[j]:.4g}")
        out.append("fail: " + "; ".join(bad) if bad else "pass")
    return out


def uses_of(law: str, verdict: list[str]) -> list[str]:
    """What each channel evaluates: simplified where the law is and the check passes."""
    return [SIMPLIFIED if law == SIMPLIFIED and v == "pass" else EXACT for v in verdict]


def check_g(
    errors: GErrors,
    law: str,
    r_min: list[float],
    r_max: list[float],
    coupling: list[float],
    G_bar: list[float],
    G_identified: list[float],
    inertia_uncertainty: float,
) -> GCheck:
    """Compare the measured ``errors`` with what the certificate covers per channel: the
    g_3 range [r_min, r_max] and ``coupling`` of the bounds, the G bound the LMI was
    designed for ``G_bar`` (couplings folded in) and the same from the identified peaks
    ``G_identified`` (module docstring)."""
    u = inertia_uncertainty
    lo = np.minimum(np.asarray(errors.g3_ratio_min) / (1 + u), 1.0)
    hi = np.maximum(np.asarray(errors.g3_ratio_max) * (1 + u), 1.0)
    budget = np.asarray(r_max) * np.maximum(np.asarray(G_bar) - np.asarray(G_identified), 0.0)
    c = GCheck(
        law=law,
        uses=[],
        g2_residual=list(errors.g2_residual),
        g2_residual_limit=G2_RESIDUAL,
        g3_ratio_low=lo.tolist(),
        g3_ratio_high=hi.tolist(),
        r_min=list(r_min),
        r_max=list(r_max),
        g3_coupling=list(errors.g3_coupling),
        g3_coupling_certified=list(coupling),
        extra_rate=list(errors.extra_rate),
        extra_rate_budget=budget.tolist(),
        verdict=[],
        envelope=errors.method,
    )
    v = verdicts(c)
    return dataclasses.replace(c, verdict=v, uses=uses_of(law, v))
