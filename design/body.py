"""Aerobat's dynamics in its bands with the guard's motion given: the one builder of the
body's equations that the bounds (guard held, :func:`held_guard_dynamics`), the hang's
Floquet analysis (:mod:`aerobat.design.floquet`) and the model's response to a logged
guard motion (:mod:`aerobat.verify.logs.model_response`) integrate.

From the body rows of the 14-DoF equations, with the guard's coordinates and the wings'
gait prescribed,

    D_uu ddq_u = -D_ua dda - D_ug ddq_g - H_u + Q_u,

where Q holds the aerodynamic force and the bands' damping; the generalized force on the
guard's coordinates that Aerobat and its wings exert is the guard rows

    [Q - D ddq - H]_g

(x_3 of :mod:`aerobat.design.extended_state` adds M_G(q_g) ddq_g + h_G(q_g, dq_g)).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Protocol

import casadi as ca
import numpy as np

from aerobat.symbolic import coordinates as co
from aerobat.symbolic import state as st
from aerobat.symbolic.integrate import rk4_accumulate
from aerobat.symbolic.linalg import cholesky_solve
from aerobat.symbolic.plant import full_coordinates

if TYPE_CHECKING:
    from aerobat.symbolic.model import Model


class HeldTrim(Protocol):
    """What the held-guard dynamics read of a hover trim (:class:`aerobat.design.trim.HoverTrim`,
    whose stage runs these dynamics, so this module does not import it): the free coordinates
    q_f (12), Aerobat's rates dq_u (6) and the lag states xi0 at phase 0, and the guard's
    gravity term h_G(x_1*, 0) [N, N m]."""

    @property
    def q_f(self) -> np.ndarray: ...

    @property
    def dq_u(self) -> np.ndarray: ...

    @property
    def xi0(self) -> np.ndarray: ...

    @property
    def guard_bias(self) -> np.ndarray: ...


@dataclass(frozen=True)
class BodyDynamics:
    """Aerobat's equations at one symbolic instant: ``ddq_u`` (6) [m/s^2, rad/s^2], the
    aerodynamic states' rate ``dxi``, and ``guard_force`` (6) [N, N m], the guard rows of
    Q - D ddq - H (module docstring)."""

    ddq_u: Any
    dxi: Any
    guard_force: Any


def body_dynamics(
    model: Model,
    gait: tuple[Any, Any, Any],
    q_g: Any,
    dq_g: Any,
    q_u: Any,
    dq_u: Any,
    xi: Any,
    ddq_g: Any = None,
) -> BodyDynamics:
    """Aerobat's equations (module docstring) at the gait's ``(a, da, dda)``, the guard's
    pose ``q_g``, rates ``dq_g`` and accelerations ``ddq_g`` (None: held, ddq_g = 0),
    Aerobat's pose ``q_u`` and rates ``dq_u`` in its bands and the aerodynamic states ``xi``
    (CasADi SX or numbers)."""
    a, da, dda = gait
    x = st.pack_free(q_g, dq_g, q_u, dq_u)
    q, dq = full_coordinates(x, (a, da, dda))
    D, H = model.mass_matrix(q), model.bias_forces(q, dq)
    dxi, Q = model["aero"](q, dq, xi)[0:2]
    Q = Q + model["damping_forces"](q, dq)  # the bands' damping (zero on the guard rows)
    U, W, G = co.BODY, co.WINGS, co.GUARD
    rhs = -D[U, W] @ dda - H[U] + Q[U] if ddq_g is None else -D[U, W] @ dda - D[U, G] @ ddq_g - H[U] + Q[U]
    ddq_u = cholesky_solve(D[U, U], rhs)
    ddq = ca.SX.zeros(co.NQ)
    for k, i in enumerate(U):
        ddq[i] = ddq_u[k]
    for k, i in enumerate(W):
        ddq[i] = dda[k]
    if ddq_g is not None:
        for k, i in enumerate(G):
            ddq[i] = ddq_g[k]
    return BodyDynamics(ddq_u=ddq_u, dxi=dxi, guard_force=(Q - D @ ddq - H)[G])


def body_symbols(model: Model) -> tuple[ca.SX, ca.SX, ca.SX]:
    """The symbols of Aerobat's state s = (q_u, dq_u, xi): q_u, dq_u (6 each) and xi."""
    nb, n_xi = len(co.BODY), model["aero"].size_in(2)[0]
    return ca.SX.sym("q_u", nb), ca.SX.sym("dq_u", nb), ca.SX.sym("xi", n_xi)


def held_guard_dynamics(model: Model, trim: HeldTrim, frequency: float) -> tuple[ca.Function, np.ndarray]:
    """``(f, s_0)``: the guard held at the trim and Aerobat free in its bands, as
    f(s, t) -> (s', x_3 without the guard's gravity term) on the body state s = (q_u, dq_u, xi),
    and the trim's body state s_0 (on the periodic orbit when the trim was refined by
    :func:`aerobat.design.trim.refine_free_body`)."""
    gmodel = model.gait.with_frequency(frequency)
    qu, dqu, xi = body_symbols(model)
    t = ca.SX.sym("t")
    q_g = ca.DM(trim.q_f[st.GUARD_Q])
    b = body_dynamics(model, gmodel.symbolic(t), q_g, np.zeros(co.NG), qu, dqu, xi)
    state = ca.vertcat(qu, dqu, xi)
    s0 = np.concatenate([trim.q_f[st.BODY_Q], trim.dq_u, trim.xi0])
    return ca.Function("held_guard", [state, t], [ca.vertcat(dqu, b.ddq_u, b.dxi), b.guard_force]), s0


def held_guard_run(
    model: Model, trim: HeldTrim, frequency: float, cycles: int = 6, steps_per_cycle: int = 400
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(t, x_3(t), body states (q_u, dq_u, xi) at t) with the guard held at the trim and
    Aerobat free in its bands (:func:`held_guard_dynamics`), started from the trim's body state."""
    f, s0 = held_guard_dynamics(model, trim, frequency)
    h = 1.0 / (frequency * steps_per_cycle)
    run = rk4_accumulate(f, h, cycles * steps_per_cycle, "run", "step")  # x_3 at each step's start
    S, ts, X3 = run(s0, 0.0)
    tt = np.concatenate([[0.0], np.array(ts).ravel()[:-1]])
    states = np.hstack([s0[:, None], np.array(S)[:, :-1]]).T  # state at tt
    return tt, np.array(X3).T + trim.guard_bias, np.vstack([states, np.array(S)[:, -1:].T])
