"""The guard's thrusters: wrench map from geometry, allocation rank, generalized forces.

Thruster i at r_i (guard frame) along unit d_i with reaction-torque coefficient kappa_i
(spin sign included) exerts on the guard, per newton, the body-frame wrench
w_i = [d_i; r_i x d_i + kappa_i d_i] (force; moment about the guard origin; docs/design.md,
"The model").
The generalized force on the 14 coordinates is the Jacobian transpose of that wrench:
B(q) = J_v(q)^T R_world_guard W_F + J_w(q)^T W_M, with J_v the world-frame Jacobian of the
guard origin and J_w that of the guard's body-frame angular velocity.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from aerobat.config import Config
from aerobat.symbolic.coordinates import NW, WRENCH_FORCE, WRENCH_LABELS, WRENCH_MOMENT
from aerobat.symbolic.kinematics import KinematicTree, forward_kinematics
from aerobat.symbolic.spatial import vee


def wrench_matrix(cfg: Config) -> np.ndarray:
    """W (6 x n_thrusters): guard-frame wrench [F; M] per newton of each thruster."""
    cols = []
    for t in cfg.thrusters:
        d = np.asarray(t.direction, float)
        r = np.asarray(t.position, float)
        cols.append(np.concatenate([d, np.cross(r, d) + t.reaction_torque_coefficient * d]))
    return np.array(cols).T


def lift_thrusters(cfg: Config) -> np.ndarray:
    """The indices of the lift thrusters: those whose thrust pushes along the guard's +z
    (a positive z force in :func:`wrench_matrix`)."""
    return np.flatnonzero(wrench_matrix(cfg)[2] > 0)


@dataclass(frozen=True)
class Allocation:
    """What the thrusters can do: rank of W and the wrench directions they cannot reach.

    rank: rank of W (6 = every guard coordinate directly actuated);
    singular_values: of W, descending [N per N, N m per N];
    unreachable: orthonormal basis (6 x (6 - rank)) of wrenches no thrust combination makes.
    """

    rank: int
    singular_values: np.ndarray
    unreachable: np.ndarray

    def describe(self) -> str:
        if self.rank == NW:
            return "rank 6: all six guard coordinates directly actuated"
        names = []
        for k in range(self.unreachable.shape[1]):
            v = self.unreachable[:, k]
            names.append(" ".join(f"{c:+.2f}{lbl}" for c, lbl in zip(v, WRENCH_LABELS, strict=True) if abs(c) > 1e-6))
        return f"rank {self.rank}: no thrust combination produces {'; '.join(names)} (reached by tilting)"


def allocation(cfg: Config, rtol: float = 1e-9) -> Allocation:
    """Rank and null directions of the wrench map."""
    W = wrench_matrix(cfg)
    U, s, _ = np.linalg.svd(W)
    rank = int(np.sum(s > rtol * max(s[0], 1e-300)))
    return Allocation(rank, s, U[:, rank:])


def thrust_map(cfg: Config, tree: KinematicTree, q: Any, dq: Any) -> ca.SX:
    """B(q) (14 x n_thrusters): generalized force per newton of each thruster.

    ``dq`` is a symbol used to extract the velocity Jacobians; B does not depend on it.
    """
    pose = forward_kinematics(tree, q)[tree.link_of("guard")]
    W = ca.DM(wrench_matrix(cfg))
    J_v = ca.jacobian(pose.p, q)  # world-frame linear velocity of the guard origin
    Rdot = ca.jtimes(pose.R, q, dq)
    omega_body = vee(pose.R.T @ Rdot)  # guard angular velocity, guard frame
    J_w = ca.jacobian(omega_body, dq)
    return J_v.T @ (pose.R @ W[WRENCH_FORCE, :]) + J_w.T @ W[WRENCH_MOMENT, :]
