"""The extended-state model of the guard (paper Eq. 16), derived from the Model.

With x_1 = [p_G; eta_G] (the guard coordinates, measured), x_2 = dx_1/dt, and x_3 the
generalized force that Aerobat (bands, wing inertia, aerodynamics) exerts on the guard's
coordinates:

    dx_1 = x_2,   dx_2 = g_1(x_1, x_2) + g_2(x_1) u + g_3(x_1) x_3,   dx_3 = G(t).

The guard alone obeys M_G(x_1) ddx_1 + h_G(x_1, x_2) = B_g(x_1) u + x_3, with M_G, h_G
from the recursive algorithms on the guard's own chain (its six joints, its mass only)
and B_g the guard rows of the thrust map; hence

    g_1 = -M_G^-1 h_G,   g_2 = M_G^-1 B_g,   g_3 = M_G^-1,

and, along a trajectory of the full plant, x_3 = M_G ddq_g + h_G - B_g u (the guard rows
of the 14-DoF equations minus the guard's own terms). Nothing is typed by hand.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca

from aerobat.symbolic import coordinates as co
from aerobat.symbolic import state as st
from aerobat.symbolic.kinematics import KinematicTree
from aerobat.symbolic.linalg import cholesky_solve
from aerobat.symbolic.model import Model
from aerobat.symbolic.plant import full_coordinates
from aerobat.symbolic.recursive import crba, rnea

NG = co.NG


@dataclass(frozen=True)
class ExtendedStateModel:
    """Named CasADi Functions of the extended-state model.

    g1(x1,x2)->g1 (6) [m/s^2, rad/s^2]; g2(x1)->g2 (6 x n_u) [per N];
    g3(x1)->g3 (6 x 6) [1/kg, 1/(kg m^2)]; guard_mass_matrix(x1)->M_G;
    guard_bias(x1,x2)->h_G; true_disturbance(x,u,t)->x3 (6) [N, N m] on the plant state;
    disturbance_rate(x,u,t)->G (6) = dx3/dt at constant u [N/s, N m/s].
    """

    g1: ca.Function
    g2: ca.Function
    g3: ca.Function
    guard_mass_matrix: ca.Function
    guard_bias: ca.Function
    true_disturbance: ca.Function
    disturbance_rate: ca.Function


def guard_tree(tree: KinematicTree) -> KinematicTree:
    """The guard's own chain: its six joints and its rigid body only."""
    joints = tuple(j for j in tree.joints if j.coordinate in co.GUARD)
    return KinematicTree(joints, {"guard": tree.bodies["guard"]})


def extended_state_model(model: Model) -> ExtendedStateModel:
    """Derive g_1, g_2, g_3 and the true x_3 from ``model`` (module docstring)."""
    cfg = model.config
    gt = guard_tree(model.tree)
    x1, x2 = ca.SX.sym("x1", NG), ca.SX.sym("x2", NG)
    zero = ca.SX.zeros(NG)
    M = crba(gt, x1)
    h = rnea(gt, x1, x2, zero, cfg.environment.gravity)
    q = ca.vertcat(x1, ca.SX.zeros(co.NQ - NG))  # B_g depends on the guard coordinates only
    B_g = model.thrust_map(q)[co.GUARD, :]
    Minv = cholesky_solve(M, ca.SX.eye(NG))
    fns = {
        "g1": ca.Function("g1", [x1, x2], [ca.cse(-cholesky_solve(M, h))], ["x1", "x2"], ["g1"]),
        "g2": ca.Function("g2", [x1], [ca.cse(cholesky_solve(M, B_g))], ["x1"], ["g2"]),
        "g3": ca.Function("g3", [x1], [ca.cse(Minv)], ["x1"], ["g3"]),
        "guard_mass_matrix": ca.Function("guard_mass_matrix", [x1], [M], ["x1"], ["M_G"]),
        "guard_bias": ca.Function("guard_bias", [x1, x2], [h], ["x1", "x2"], ["h_G"]),
    }
    x3, G = _true_disturbance(model, fns["guard_mass_matrix"], fns["guard_bias"], model["plant"])
    assert G is not None
    fns["true_disturbance"], fns["disturbance_rate"] = x3, G
    return ExtendedStateModel(**fns)


def _true_disturbance(
    model: Model,
    guard_mass_matrix: ca.Function,
    guard_bias: ca.Function,
    plant: ca.Function,
    name: str = "true_disturbance",
    with_rate: bool = True,
) -> tuple[ca.Function, ca.Function | None]:
    """x_3 = M_G ddq_g + h_G - B_g u and (``with_rate``) its rate along ``plant(x, u, t, *extra)``."""
    x = ca.SX.sym("x", plant.size_in(0)[0])
    u, t = ca.SX.sym("u", plant.size_in(1)[0]), ca.SX.sym("t")
    extra_names = [plant.name_in(k) for k in range(3, plant.n_in())]
    extra = [ca.SX.sym(plant.name_in(k), *plant.size_in(k)) for k in range(3, plant.n_in())]
    dx = plant(x, u, t, *extra)
    xg, dxg = x[st.GUARD_DQ], dx[st.GUARD_DQ]
    qg = x[st.GUARD_Q]
    B = model.thrust_map(full_coordinates(x, model["gait"](t))[0])[co.GUARD, :]
    x3 = guard_mass_matrix(qg) @ dxg + guard_bias(qg, xg) - B @ u
    ins, names = [x, u, t, *extra], ["x", "u", "t", *extra_names]
    x3_fn = ca.Function(name, ins, [ca.cse(x3)], names, ["x3"])
    if not with_rate:
        return x3_fn, None
    G = ca.jtimes(x3, x, dx) + ca.jacobian(x3, t)
    return x3_fn, ca.Function("disturbance_rate", ins, [ca.cse(G)], names, ["G"])


def true_disturbance_along(
    model: Model, es: ExtendedStateModel, plant: ca.Function, name: str = "true_disturbance"
) -> ca.Function:
    """``name(x, u, t, *extra) -> x3`` along another plant (e.g. with a wind input)."""
    return _true_disturbance(model, es.guard_mass_matrix, es.guard_bias, plant, name, with_rate=False)[0]
