"""The guard's rows of the Lagrangian equations equal Newton–Euler (paper Eq. 3),
:func:`aerobat.symbolic.crosscheck.newton_euler_guard_rows`.

For every body b (guard, Aerobat's body, four wing segments): force m_b (a_b + g e_z)
(world) and moment J_b dw_b + w_b x J_b w_b about its centre of mass (body frame), with
a_b, w_b, dw_b from the forward kinematics at (q, dq, ddq). A virtual displacement of
the guard coordinates moves everything rigidly with the guard, so (d'Alembert):

  tau[guard position] = sum_b F_b                                    (world frame)
  tau[guard angles]   = E(eta_G)^T R_world_guard^T sum_b [(p_b - p_G) x F_b + R_world_b M_b]

with E the Euler-rate map, w_guard = E(eta_G) d(eta_G)/dt — the paper's Eq. 3 for the
guard plus the wrench the rest of the system exerts on it. tau = D ddq + H from the model,
on the rigid tree (the default preset without the strips' added mass, conftest.rigid).
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from aerobat.symbolic import coordinates as co
from aerobat.symbolic.crosscheck import newton_euler_guard_rows
from aerobat.symbolic.kinematics import build_tree
from aerobat.symbolic.spatial import euler_rate_to_body_omega, vee
from conftest import random_state


def test_guard_rows_equal_newton_euler(rigid_paper_model) -> None:
    ne = newton_euler_guard_rows(rigid_paper_model.config)
    rng = np.random.default_rng(9)
    pos = [co.INDEX[n] for n in ("guard_x", "guard_y", "guard_z")]
    ang = [co.INDEX[n] for n in ("guard_roll", "guard_pitch", "guard_yaw")]
    for _ in range(10):
        q, dq = random_state(rng)
        ddq = rng.normal(0, 3.0, 14)
        tau = np.array(rigid_paper_model.mass_matrix(q)) @ ddq + np.array(rigid_paper_model.bias_forces(q, dq)).ravel()
        F, tau_eta = (np.array(x).ravel() for x in ne(q, dq, ddq))
        assert np.allclose(tau[pos], F, rtol=1e-11, atol=1e-13)
        assert np.allclose(tau[ang], tau_eta, rtol=1e-11, atol=1e-13)


def test_euler_rate_map_matches_rotation_derivative() -> None:
    """E(eta) from its closed form equals vee(R^T dR/dt) for R = Rz Ry Rx."""
    from aerobat.symbolic.spatial import rot_zyx

    eta, deta = ca.SX.sym("eta", 3), ca.SX.sym("deta", 3)
    R = rot_zyx(eta)
    f = ca.Function("f", [eta, deta], [vee(R.T @ ca.jtimes(R, eta, deta)) - euler_rate_to_body_omega(eta) @ deta])
    rng = np.random.default_rng(0)
    for _ in range(5):
        assert np.abs(np.array(f(rng.normal(size=3), rng.normal(size=3)))).max() < 1e-14


def test_saved_kinematics_agree_with_the_kinetic_energy(rigid_paper_model) -> None:
    """T recomputed from the saved body velocities and poses equals kinetic_energy (the rigid
    tree's: the strips' added mass has its own checks in test_added_mass.py)."""
    tree = build_tree(rigid_paper_model.config)
    rng = np.random.default_rng(8)
    q, dq = random_state(rng)
    vel = rigid_paper_model["body_velocities"](q=q, dq=dq)
    poses = rigid_paper_model["body_poses"](q=q)
    T = 0.0
    for name, b in tree.bodies.items():
        w = np.array(vel[f"omega_{name}"]).ravel()
        R = np.array(poses[f"R_world_{name}"])
        v_com = np.array(vel[f"v_world_{name}"]).ravel() + R @ np.cross(w, b.com)
        T += 0.5 * b.mass * v_com @ v_com + 0.5 * w @ b.inertia @ w
    assert abs(T - float(rigid_paper_model["kinetic_energy"](q, dq))) <= 1e-13 * T
