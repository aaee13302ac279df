"""The plant: free dynamics of the 14-DoF model with the aerodynamic states appended.

State x = [q_f; dq_f; xi] (12 + 12 + n_aero, the table of :mod:`aerobat.symbolic.state`), input u
(thrusts, N), time t (the gait a(t) is prescribed):

    dx/dt = [dq_f; ddq_f; dxi],   D_ff ddq_f = -D_fa dda - H_f + B_f u + Q_damping,f + Q_aero,f

Q_aero = sum_i J_i(q)^T F_i, the strip forces applied at the strips' reference points.
"""

from __future__ import annotations

from typing import Any

import casadi as ca

from aerobat.config import Config
from aerobat.symbolic import coordinates as co
from aerobat.symbolic import state as st
from aerobat.symbolic.aero.models import StripForceModel
from aerobat.symbolic.aero.select import make_strip_model
from aerobat.symbolic.aero.strips import Strip, strip_kinematics, strip_layout
from aerobat.symbolic.kinematics import KinematicTree, forward_kinematics
from aerobat.symbolic.spatial import cross


def aero_function(
    cfg: Config, tree: KinematicTree, wind_input: bool = False
) -> tuple[ca.Function, list[Strip], StripForceModel]:
    """``aero(q,dq,xi) -> dxi, Q_aero, F_body, M_body, Gamma, downwash``.

    F_body, M_body: total strip force on Aerobat and its moment about the body origin,
    body frame [N, N m]; Gamma, downwash per strip (zeros for models without them).
    With ``wind_input`` the wind (world frame, m/s) is a fourth input ``wind`` instead of
    the configuration's constant ``aero.wind``.
    """
    strips = strip_layout(cfg)
    model = make_strip_model(cfg, strips)
    q, dq = ca.SX.sym("q", co.NQ), ca.SX.sym("dq", co.NQ)
    xi = ca.SX.sym("xi", model.n_states)
    wind = ca.SX.sym("wind", 3) if wind_input else None
    kin = strip_kinematics(tree, strips, q, dq, wind if wind is not None else cfg.aero.wind)
    ev = model.evaluate(kin, xi)
    # Q = sum_i J_i^T F_i in one reverse sweep
    Q = ca.jtimes(ca.vertcat(*kin.p), q, ca.vertcat(*ev.forces), True)
    body = forward_kinematics(tree, q)[tree.link_of("body")]
    F, M = ca.SX.zeros(3), ca.SX.zeros(3)
    for p, f in zip(kin.p, ev.forces, strict=True):
        F = F + f
        M = M + cross(p - body.p, f)
    n = len(strips)
    gamma = ev.circulation if ev.circulation is not None else ca.SX.zeros(n)
    w = ev.downwash if ev.downwash is not None else ca.SX.zeros(n)
    outs = [ev.dxi, Q, body.R.T @ F, body.R.T @ M, gamma, w]
    joint = ca.cse(ca.vertcat(*[ca.vec(o) for o in outs]))  # one CSE pass over all outputs
    parts, k = [], 0
    for o in outs:
        parts.append(ca.reshape(joint[k : k + o.numel()], o.shape))
        k += o.numel()
    ins, names = [q, dq, xi], ["q", "dq", "xi"]
    if wind is not None:
        ins, names = [*ins, wind], [*names, "wind"]
    fn = ca.Function("aero", ins, parts, names, ["dxi", "Q_aero", "F_body", "M_body", "Gamma", "downwash"])
    return fn, strips, model


def plant_functions(
    free_dynamics_ext: ca.Function, gait: ca.Function, aero: ca.Function, n_thrusters: int
) -> dict[str, ca.Function]:
    """``plant(x,u,t)->dx`` and ``aero_forces(x,t)->Q`` (module docstring)."""
    n_aero = aero.size_in(2)[0]
    x = ca.SX.sym("x", st.size(n_aero))
    u, t = ca.SX.sym("u", n_thrusters), ca.SX.sym("t")
    q, dq = full_coordinates(x, gait(t))
    a_t = gait(t)
    _, dq_f, xi = st.unpack(x)
    dxi, Q = aero(q, dq, xi)[0:2]
    ddq_f = free_dynamics_ext(q, dq, u, a_t[2], Q)
    dx = st.pack(dq_f, ddq_f, dxi)
    return {
        "plant": ca.Function("plant", [x, u, t], [ca.cse(dx)], ["x", "u", "t"], ["dx"]),
        "aero_forces": ca.Function("aero_forces", [x, t], [ca.cse(Q)], ["x", "t"], ["Q"]),
    }


def plant_with_wind(
    free_dynamics_ext: ca.Function,
    gait: ca.Function,
    cfg: Config,
    tree: KinematicTree,
    free_dynamics_perturbed: ca.Function | None = None,
    forcing: bool = False,
) -> ca.Function:
    """``plant_w(x, u, t, wind, p) -> dx``: the plant with the wind (world frame, m/s) and the
    plant perturbations ``p`` as inputs, for gusts and Monte Carlo draws in simulation (the
    saved ``plant`` has the configuration's constant wind and no perturbation).

    p = (aero_scale, gait_rate, thrust_scale_1..n_u) (:func:`perturbation_names`), nominal
    all ones: the aerodynamic generalized force is multiplied by aero_scale; the gait runs
    at gait_rate times its frequency (a(t) -> a(rho t), da -> rho da, dda -> rho^2 dda, exact
    for the periodic gait); thruster i delivers thrust_scale_i times its command. With
    ``free_dynamics_perturbed`` (:mod:`aerobat.symbolic.perturbed`) p continues with its
    physical parameters (masses, inertias, bands) and the plant uses it.

    With ``forcing`` a sixth input ``forcing`` = (a_1..a_6, omega, phase) adds the external
    generalized force a_j sin(omega t + phase) on guard coordinate j [N, N m] (a scenario's
    ``forcing``, :class:`aerobat.verify.scenario.Forcing`)."""
    aero_w = aero_function(cfg, tree, wind_input=True)[0]
    n_aero = aero_w.size_in(2)[0]
    nu = len(cfg.thrusters)
    x = ca.SX.sym("x", st.size(n_aero))
    u, t, wind = ca.SX.sym("u", nu), ca.SX.sym("t"), ca.SX.sym("wind", 3)
    n_phys = 0 if free_dynamics_perturbed is None else free_dynamics_perturbed.size_in(5)[0]
    p = ca.SX.sym("p", 2 + nu + n_phys)
    rho = p[1]
    a, da, dda = gait(rho * t)
    a_t = (a, rho * da, rho**2 * dda)
    q, dq = full_coordinates(x, a_t)
    _, dq_f, xi = st.unpack(x)
    dxi, Q = aero_w(q, dq, xi, wind)[0:2]
    Q = p[0] * Q
    ins, names = [x, u, t, wind, p], ["x", "u", "t", "wind", "p"]
    if forcing:
        fo = ca.SX.sym("forcing", co.NG + 2)
        f_ext = fo[: co.NG] * ca.sin(fo[co.NG] * t + fo[co.NG + 1])
        Q_ext = ca.SX.zeros(co.NQ)
        for k, i in enumerate(co.GUARD):
            Q_ext[i] = f_ext[k]
        Q = Q + Q_ext
        ins, names = [*ins, fo], [*names, "forcing"]
    if free_dynamics_perturbed is None:
        ddq_f = free_dynamics_ext(q, dq, p[2 : 2 + nu] * u, a_t[2], Q)
    else:
        ddq_f = free_dynamics_perturbed(q, dq, p[2 : 2 + nu] * u, a_t[2], Q, p[2 + nu :])
    dx = st.pack(dq_f, ddq_f, dxi)
    return ca.Function("plant_w", ins, [ca.cse(dx)], names, ["dx"])


def full_coordinates(x: Any, gait_at_t: Any) -> tuple[Any, Any]:
    """(q, dq) of the 14 coordinates from the plant state (its q_f and dq_f, :mod:`aerobat.symbolic.state`)
    and the gait's (a, da, dda)."""
    parts_q: list[Any] = [None] * co.NQ
    parts_dq: list[Any] = [None] * co.NQ
    for i in co.FREE:
        parts_q[i], parts_dq[i] = x[st.q_row(i)], x[st.dq_row(i)]
    for k, i in enumerate(co.WINGS):
        parts_q[i], parts_dq[i] = gait_at_t[0][k], gait_at_t[1][k]
    return ca.vertcat(*parts_q), ca.vertcat(*parts_dq)
