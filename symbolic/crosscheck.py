"""Independent second derivations of the same multibody tree, for the checks.

- :func:`pinocchio_tree`: Pinocchio's numeric CRBA and RNEA (the ``pin`` wheel, a
  test-only dependency) on a Pinocchio model built from the same :class:`KinematicTree`
  data (joint kinds, axes, placements, bodies); the band forces come from Pinocchio's
  frame Jacobians, so none of the toolbox's symbolic code is reused.
- :func:`newton_euler_guard_rows`: the guard's rows of D ddq + H from Newton–Euler (the
  paper's Eq. 3): for every body b, force m_b (a_b + g e_z) (world) and moment
  J_b dw_b + w_b x J_b w_b about its centre of mass (body frame), with a_b, w_b, dw_b from
  the forward kinematics only. A virtual displacement of the guard coordinates moves
  everything rigidly with the guard, so (d'Alembert)
  tau[guard position] = sum_b F_b (world) and
  tau[guard angles] = E(eta_G)^T R_world_guard^T sum_b [(p_b - p_G) x F_b + R_world_b M_b].

Used by the tests, the benchmark and notebook 01.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from aerobat.config import Config
from aerobat.symbolic import coordinates as co
from aerobat.symbolic.kinematics import KinematicTree, build_tree, forward_kinematics
from aerobat.symbolic.spatial import euler_rate_to_body_omega, vee


def _pin() -> Any:
    try:
        import pinocchio
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise ImportError("the Pinocchio cross-check needs the 'pin' wheel: pip install 'aerobat[test]'") from exc
    return pinocchio


@dataclass
class PinocchioTree:
    """A Pinocchio model of the tree, with S (16 x 14) mapping coordinates to joints."""

    config: Config
    model: Any
    data: Any
    S: np.ndarray
    anchor_frames: list[tuple[int, int]]  # (guard frame id, body frame id) per band

    def joint_q(self, q: np.ndarray) -> np.ndarray:
        return self.S @ q

    def mass_matrix(self, q: np.ndarray) -> np.ndarray:
        """D(q) = S^T M(S q) S."""
        pin = _pin()
        M = pin.crba(self.model, self.data, self.joint_q(q))
        M = np.triu(M) + np.triu(M, 1).T
        return self.S.T @ M @ self.S

    def bias_forces(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """H(q, dq) = S^T rnea(S q, S dq, 0) + band forces (Jacobian transposes)."""
        pin = _pin()
        qj, vj = self.joint_q(q), self.S @ dq
        tau = pin.rnea(self.model, self.data, qj, vj, np.zeros_like(vj))
        return self.S.T @ tau - self.band_generalized_forces(q)

    def band_generalized_forces(self, q: np.ndarray) -> np.ndarray:
        """Q_band = -dV_band/dq, as sum_j J_body_anchor^T F_j + J_guard_anchor^T (-F_j)."""
        pin = _pin()
        qj = self.joint_q(q)
        pin.computeJointJacobians(self.model, self.data, qj)
        pin.updateFramePlacements(self.model, self.data)
        Q = np.zeros(self.model.nv)
        frame = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        for band, (fg, fb) in zip(self.config.bands, self.anchor_frames, strict=True):
            d = self.data.oMf[fb].translation - self.data.oMf[fg].translation
            L = np.sqrt(d @ d + 1e-18)  # same regularisation as aerobat.symbolic.bands
            F_body = -band.stiffness * (L - band.rest_length) * d / L  # pulls the body anchor back
            Jb = pin.getFrameJacobian(self.model, self.data, fb, frame)[:3]
            Jg = pin.getFrameJacobian(self.model, self.data, fg, frame)[:3]
            Q += Jb.T @ F_body - Jg.T @ F_body
        return self.S.T @ Q


def pinocchio_tree(cfg: Config, tree: KinematicTree | None = None) -> PinocchioTree:
    """Build the Pinocchio model of ``cfg``'s tree (gravity along -z)."""
    pin = _pin()
    tree = tree or build_tree(cfg)
    model = pin.Model()
    model.gravity.linear = np.array([0.0, 0.0, -cfg.environment.gravity])
    ids: list[int] = []
    for j in tree.joints:
        parent = 0 if j.parent < 0 else ids[j.parent]
        axis = np.zeros(3)
        axis[j.kind.axis] = 1.0  # the sign is in S (joint variable = sign * q)
        jm = pin.JointModelRevoluteUnaligned(axis) if j.kind.revolute else pin.JointModelPrismaticUnaligned(axis)
        placement = pin.SE3(np.asarray(j.R_place, float), np.asarray(j.p_place, float))
        jid = model.addJoint(parent, jm, placement, j.name)
        ids.append(jid)
        if j.body is not None:
            b = tree.bodies[j.body]
            model.appendBodyToJoint(jid, pin.Inertia(b.mass, b.com, b.inertia), pin.SE3.Identity())
    anchor_frames = []
    g_joint, b_joint = ids[tree.link_of("guard")], ids[tree.link_of("body")]
    for k, band in enumerate(cfg.bands):
        fg = model.addFrame(
            pin.Frame(f"band{k}_guard", g_joint, pin.SE3(np.eye(3), np.asarray(band.guard_anchor)), pin.OP_FRAME)
        )
        fb = model.addFrame(
            pin.Frame(f"band{k}_body", b_joint, pin.SE3(np.eye(3), np.asarray(band.body_anchor)), pin.OP_FRAME)
        )
        anchor_frames.append((fg, fb))
    return PinocchioTree(cfg, model, model.createData(), tree.selection(), anchor_frames)


def newton_euler_guard_rows(cfg: Config, tree: KinematicTree | None = None) -> ca.Function:
    """``newton_euler_guard(q, dq, ddq) -> (F, tau_eta)``: the guard's position rows [N] and
    angle rows [N m] of D ddq + H by Newton–Euler (module docstring)."""
    tree = tree or build_tree(cfg)
    q, dq, ddq = (ca.SX.sym(n, co.NQ) for n in ("q", "dq", "ddq"))

    def ddt(expr: Any) -> Any:
        return ca.jtimes(expr, q, dq) + ca.jtimes(expr, dq, ddq)

    poses = forward_kinematics(tree, q)
    guard = poses[tree.link_of("guard")]
    F_sum, M_sum = ca.SX.zeros(3), ca.SX.zeros(3)  # M about the guard origin, world frame
    for name, body in tree.bodies.items():
        pose = poses[tree.link_of(name)]
        p = pose.p + pose.R @ ca.DM(body.com)
        w = vee(pose.R.T @ ca.jtimes(pose.R, q, dq))
        F = body.mass * (ddt(ca.jtimes(p, q, dq)) + ca.DM([0, 0, cfg.environment.gravity]))
        J = ca.DM(body.inertia)
        F_sum += F
        M_sum += ca.cross(p - guard.p, F) + pose.R @ (J @ ddt(w) + ca.cross(w, J @ w))
    eta = q[[co.INDEX["guard_roll"], co.INDEX["guard_pitch"], co.INDEX["guard_yaw"]]]
    tau_angles = euler_rate_to_body_omega(eta).T @ (guard.R.T @ M_sum)
    return ca.Function("newton_euler_guard", [q, dq, ddq], [F_sum, tau_angles], ["q", "dq", "ddq"], ["F", "tau_eta"])
