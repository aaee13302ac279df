"""The rubber bands between the guard and Aerobat's body.

Band j runs from ``guard_anchor`` (guard frame) to ``body_anchor`` (body frame). Its
vector in the guard frame, d_j = p_mount + p_A + R_guard_body r_body_anchor - r_guard_anchor,
depends on Aerobat's relative pose only, so the bands' generalized forces appear in the
body rows; the guard feels them through the coupling of the equations of motion.

V_band = sum_j 1/2 k_j (|d_j| - l_j)^2 (docs/design.md, "The model"; the paper's Eq. 7 is
the case of coincident anchors and l_j = 0), Rayleigh damping
R = sum_j 1/2 c_j (d/dt |d_j|)^2 + 1/2 c_lat,j (|d/dt d_j|^2 - (d/dt |d_j|)^2): axial, and across
the band (an equivalent damping, docs/model.md "Band damping"; both zero in Eq. 7).
The length is evaluated as sqrt(d.d + eps^2) with eps = 1e-9 m so that a zero-rest-length
band stays differentiable at |d| = 0 (an error below 1e-18 m^2 in the potential).
"""

from __future__ import annotations

from typing import Any

import casadi as ca
import numpy as np

from aerobat.config import Config
from aerobat.symbolic.kinematics import KinematicTree, forward_kinematics

EPS_LENGTH = 1e-9  # m, regularisation of |d| (see module docstring)


def band_vectors(cfg: Config, tree: KinematicTree, q: Any, body_anchor_offsets: Any = None) -> list[ca.SX]:
    """d_j in the guard frame (from guard anchor to body anchor). [m]
    ``body_anchor_offsets`` (optional, one 3-vector per band, body frame [m]) moves the body
    anchors (the Monte Carlo draws of :mod:`aerobat.symbolic.perturbed`)."""
    # the body's pose relative to the guard link: involves q_u only
    b = forward_kinematics(tree, q, root=tree.link_of("guard"))[tree.link_of("body")]
    R_guard_body, p_guard_body = b.R, b.p
    out = []
    for j, band in enumerate(cfg.bands):
        rb = ca.DM(np.asarray(band.body_anchor, float))
        if body_anchor_offsets is not None:
            rb = rb + body_anchor_offsets[j]
        rg = ca.DM(np.asarray(band.guard_anchor, float))
        out.append(p_guard_body + R_guard_body @ rb - rg)
    return out


def _length(d: Any) -> Any:
    return ca.sqrt(ca.dot(d, d) + EPS_LENGTH**2)


def band_potential(
    cfg: Config, tree: KinematicTree, q: Any, stiffness_scales: Any = None, body_anchor_offsets: Any = None
) -> ca.SX:
    """V_band(q). [J] (``stiffness_scales``: a factor per band on k, optional.)"""
    V: Any = 0
    for j, (band, d) in enumerate(zip(cfg.bands, band_vectors(cfg, tree, q, body_anchor_offsets), strict=True)):
        if band.stiffness:
            k = band.stiffness if stiffness_scales is None else band.stiffness * stiffness_scales[j]
            V = V + 0.5 * k * (_length(d) - band.rest_length) ** 2
    return V


def band_rayleigh(cfg: Config, tree: KinematicTree, q: Any, dq: Any, body_anchor_offsets: Any = None) -> ca.SX:
    """Rayleigh dissipation function R(q, dq) of the bands' axial and lateral damping. [W]"""
    Rf: Any = 0
    for band, d in zip(cfg.bands, band_vectors(cfg, tree, q, body_anchor_offsets), strict=True):
        if not (band.damping or band.lateral_damping):
            continue
        L = _length(d)
        dd = ca.jtimes(d, q, dq)  # relative velocity of the anchors, guard frame
        Ldot = ca.dot(d, dd) / L
        Rf = Rf + 0.5 * band.damping * Ldot**2
        if band.lateral_damping:
            # the part of dd across the band: |dd|^2 - Ldot^2 (exact for |d| >> EPS_LENGTH)
            Rf = Rf + 0.5 * band.lateral_damping * (ca.dot(dd, dd) - Ldot**2)
    return Rf


def equivalent_damping(stiffness: float, loss_factor: float, frequency: float) -> float:
    """Viscous damping that dissipates what the rubber's hysteresis does at one frequency. [N s/m]

    Hysteretic (structural) damping with loss factor eta, a force eta k x in phase with the
    velocity, dissipates pi eta k X^2 per cycle of amplitude X, as a dashpot of
    c_eq = eta k / omega does at omega = 2 pi ``frequency`` (docs/model.md, "Band damping").

    Parameters
    ----------
    stiffness : float
        The band's stiffness k [N/m].
    loss_factor : float
        The material's loss factor eta (tan delta) [-].
    frequency : float
        The frequency of the motion [Hz].

    Returns
    -------
    float
        c_eq = eta k / (2 pi f) [N s/m].
    """
    if stiffness < 0 or loss_factor < 0 or frequency <= 0:
        raise ValueError(
            f"stiffness = {stiffness} N/m, loss_factor = {loss_factor}, frequency = {frequency} Hz: "
            "need stiffness >= 0, loss_factor >= 0, frequency > 0"
        )
    return loss_factor * stiffness / (2.0 * np.pi * frequency)
