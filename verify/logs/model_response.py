"""The model's x_3 along a logged guard motion: what the model predicts Aerobat exerts on
the guard when the guard moves as it was measured to (docs/identification.md, "The
model's x_3").

The guard's coordinates are prescribed (the smoothed pose, rates and accelerations of the
log, linearly interpolated between rows); Aerobat is free in its bands under gravity, the
bands' damping, the wings' inertia (the prescribed gait) and the aerodynamics, integrated
by RK4 with ``substeps`` steps per period from the trim's periodic orbit at t = 0 (the
simulator's start: the log's t = 0 is taken as the gait's phase 0). From the guard rows of
the 14-DoF equations, as in :func:`aerobat.design.body.held_guard_run` but with the guard
moving (the one builder, :func:`aerobat.design.body.body_dynamics`),

    D_uu ddq_u = -D_ug ddq_g - D_ua dda - H_u + Q_u,
    x_3 = [Q - D ddq - H]_g + M_G(q_g) ddq_g + h_G(q_g, dq_g),

the definition of x_3 of :mod:`aerobat.design.extended_state` (x_3 = M_G ddq_g + h_G - B_g u
with the guard rows of the plant substituted for B_g u).
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from aerobat.design.body import body_dynamics, body_symbols
from aerobat.design.extended_state import ExtendedStateModel
from aerobat.design.trim import HoverTrim
from aerobat.symbolic import coordinates as co
from aerobat.symbolic import state as st
from aerobat.symbolic.integrate import rk4_accumulate
from aerobat.symbolic.model import Model


def _body_rhs(model: Model, es: ExtendedStateModel) -> ca.Function:
    """rhs(state, t, guard) -> (dstate, x_3): state = (q_u, dq_u, xi), guard = (q_g, dq_g, ddq_g)."""
    qu, dqu, xi = body_symbols(model)
    t = ca.SX.sym("t")
    g = ca.SX.sym("guard", 3 * co.NG)
    qg, dqg, ddqg = g[: co.NG], g[co.NG : 2 * co.NG], g[2 * co.NG :]
    b = body_dynamics(model, model["gait"](t), qg, dqg, qu, dqu, xi, ddq_g=ddqg)
    x3 = b.guard_force + es.guard_mass_matrix(qg) @ ddqg + es.guard_bias(qg, dqg)
    state = ca.vertcat(qu, dqu, xi)
    return ca.Function("guard_driven", [state, t, g], [ca.vertcat(dqu, b.ddq_u, b.dxi), x3])


def model_disturbance_along(
    model: Model,
    es: ExtendedStateModel,
    trim: HoverTrim,
    t: np.ndarray,
    x1: np.ndarray,
    x2: np.ndarray,
    ddx1: np.ndarray,
    substeps: int = 4,
) -> np.ndarray:
    """The model's x_3 (N, 6) [N, N m] at the log's rows t (evenly spaced, from 0 or later)
    with the guard moving along (x1, x2, ddx1) (N, 6) (module docstring)."""
    n = len(t)
    Ts = float(np.median(np.diff(t)))
    h = Ts / substeps
    ts = t[0] + np.arange(n * substeps) * h
    guard = np.hstack(
        [np.stack([np.interp(ts, t, v[:, j]) for j in range(co.NG)], axis=1) for v in (x1, x2, ddx1)]
    )  # (n * substeps, 18)
    run = rk4_accumulate(_body_rhs(model, es), h, n * substeps, "guard_driven_run", "guard_driven_step")
    s0 = np.concatenate([trim.q_f[st.BODY_Q], trim.dq_u, trim.xi0])
    _, _, X3 = run(s0, float(t[0]), guard.T)
    return np.array(X3).T[::substeps]
