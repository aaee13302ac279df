"""The kinematic tree and its forward kinematics.

The 14 coordinates drive a tree of 16 single-axis joints (the two wings share the flap
and fold coordinates by symmetry), each joint creating one link frame:

==  ===============  ======  ======  =================  ====================================
 #   joint            kind   parent   coordinate         link frame / attached body
==  ===============  ======  ======  =================  ====================================
 0   guard_x          PX      world   guard_x            (massless)
 1   guard_y          PY      0       guard_y            (massless)
 2   guard_z          PZ      1       guard_z            (massless)
 3   guard_yaw        RZ      2       guard_yaw          (massless)
 4   guard_pitch      RY      3       guard_pitch        (massless)
 5   guard_roll       RX      4       guard_roll         guard frame: guard
 6   body_x           PX      5       body_x             placement: mount point (massless)
 7   body_y           PY      6       body_y             (massless)
 8   body_z           PZ      7       body_z             (massless)
 9   body_yaw         RZ      8       body_yaw           placement: R_guard_mount (massless)
10   body_pitch       RY      9       body_pitch         (massless)
11   body_roll        RX      10      body_roll          body frame: body
12   left_flap        +RX     11      flap               at the left shoulder: left_proximal
13   left_fold        +RX     12      fold               at the left elbow: left_distal
14   right_flap       -RX     11      flap               at the right shoulder: right_proximal
15   right_fold       -RX     14      fold               at the right elbow: right_distal
==  ===============  ======  ======  =================  ====================================

Each link's pose in its parent: ``R_parent_link = R_place @ Rot(axis, sign q)``,
``p_parent_link = p_place + R_place @ (sign q e_axis)`` (prismatic) or ``p_place``
(revolute). The same tree feeds the Lagrangian (:mod:`symbolic.lagrange`), the
recursive algorithms (:mod:`symbolic.recursive`) and the aerodynamics' strip points.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import Enum
from typing import Any

import casadi as ca
import numpy as np

from aerobat.config import Config
from aerobat.symbolic import coordinates as co
from aerobat.symbolic.bodies import RigidBody, bodies_from_config
from aerobat.symbolic.spatial import rot_axis, rot_zyx_np


class JointKind(Enum):
    """Single-axis joint: prismatic or revolute about a coordinate axis of its frame."""

    PX = ("prismatic", 0)
    PY = ("prismatic", 1)
    PZ = ("prismatic", 2)
    RX = ("revolute", 0)
    RY = ("revolute", 1)
    RZ = ("revolute", 2)

    @property
    def revolute(self) -> bool:
        return self.value[0] == "revolute"

    @property
    def axis(self) -> int:
        return int(self.value[1])


@dataclass(frozen=True)
class Joint:
    """One joint of the tree (see the module table)."""

    name: str
    kind: JointKind
    parent: int  # index of the parent joint's link; -1 is the world
    coordinate: int  # index into the 14 coordinates
    sign: float = 1.0  # joint variable = sign * q[coordinate]
    R_place: np.ndarray = field(default_factory=lambda: np.eye(3))  # joint frame in the parent link
    p_place: np.ndarray = field(default_factory=lambda: np.zeros(3))  # its origin in the parent link
    body: str | None = None  # rigid body attached to this joint's link


@dataclass(frozen=True)
class KinematicTree:
    """Joints in topological order (parents first) and the rigid bodies on them."""

    joints: tuple[Joint, ...]
    bodies: dict[str, RigidBody]

    @property
    def n_joints(self) -> int:
        return len(self.joints)

    def link_of(self, body: str) -> int:
        """Index of the link carrying rigid body ``body``."""
        for i, j in enumerate(self.joints):
            if j.body == body:
                return i
        raise KeyError(f"no link carries body {body!r}; bodies: {', '.join(self.bodies)}")

    def selection(self) -> np.ndarray:
        """S (n_joints x 14): joint velocities = S q_dot (signs included)."""
        S = np.zeros((self.n_joints, co.NQ))
        for i, j in enumerate(self.joints):
            S[i, j.coordinate] = j.sign
        return S


def _snap(R: np.ndarray, tol: float = 1e-12) -> np.ndarray:
    """Round entries within ``tol`` of -1, 0 or 1 (e.g. cos(pi/2) = 6e-17), so that the
    structural zeros of a quarter-turn mount fold away in the expression graph."""
    out = R.copy()
    for v in (-1.0, 0.0, 1.0):
        out[np.abs(out - v) < tol] = v
    return out


def build_tree(cfg: Config) -> KinematicTree:
    """The tree of the module table for configuration ``cfg``."""
    I = co.INDEX
    shoulder = np.asarray(cfg.wing.shoulder, dtype=float)
    mirror = np.array([1.0, -1.0, 1.0])
    elbow = np.array([0.0, cfg.wing.proximal.span, 0.0])
    K = JointKind
    joints = (
        Joint("guard_x", K.PX, -1, I["guard_x"]),
        Joint("guard_y", K.PY, 0, I["guard_y"]),
        Joint("guard_z", K.PZ, 1, I["guard_z"]),
        Joint("guard_yaw", K.RZ, 2, I["guard_yaw"]),
        Joint("guard_pitch", K.RY, 3, I["guard_pitch"]),
        Joint("guard_roll", K.RX, 4, I["guard_roll"], body="guard"),
        Joint("body_x", K.PX, 5, I["body_x"], p_place=np.asarray(cfg.body.mount_position, float)),
        Joint("body_y", K.PY, 6, I["body_y"]),
        Joint("body_z", K.PZ, 7, I["body_z"]),
        Joint("body_yaw", K.RZ, 8, I["body_yaw"], R_place=_snap(rot_zyx_np(cfg.body.mount_rpy))),
        Joint("body_pitch", K.RY, 9, I["body_pitch"]),
        Joint("body_roll", K.RX, 10, I["body_roll"], body="body"),
        Joint("left_flap", K.RX, 11, I["flap"], p_place=shoulder, body="left_proximal"),
        Joint("left_fold", K.RX, 12, I["fold"], p_place=elbow, body="left_distal"),
        Joint("right_flap", K.RX, 11, I["flap"], -1.0, p_place=mirror * shoulder, body="right_proximal"),
        Joint("right_fold", K.RX, 14, I["fold"], -1.0, p_place=mirror * elbow, body="right_distal"),
    )
    return KinematicTree(joints, bodies_from_config(cfg))


def joint_transform(j: Joint, qj: Any) -> tuple[Any, Any]:
    """(R_parent_link, p_parent_link) of joint ``j`` at joint variable ``qj`` (sign applied)."""
    x = j.sign * qj
    Rp = ca.DM(j.R_place)
    pp = ca.DM(j.p_place)
    if j.kind.revolute:
        R = rot_axis(j.kind.axis, x)
        return (R if np.allclose(j.R_place, np.eye(3)) else Rp @ R), pp
    e = ca.DM.zeros(3, 1)
    e[j.kind.axis] = 1.0
    return Rp, pp + Rp @ (e * x)


@dataclass(frozen=True)
class Pose:
    """World pose of a link: R_world_link (3x3) and p_world_link (3)."""

    R: ca.SX
    p: ca.SX


def forward_kinematics(tree: KinematicTree, q: Any, root: int = -1) -> list[Pose]:
    """Poses of every link in the world (``root = -1``) or relative to link ``root``.

    With a ``root`` link, only its descendants get a pose (others are ``None``); their
    expressions then do not involve the coordinates above the root at all.
    """
    poses: list[Any] = []
    for i, j in enumerate(tree.joints):
        if root >= 0 and i <= root:
            poses.append(None)
            continue
        R, p = joint_transform(j, q[j.coordinate])
        if j.parent == root:
            poses.append(Pose(R, p))
        elif j.parent < 0 or poses[j.parent] is None:
            poses.append(None)
        else:
            par = poses[j.parent]
            poses.append(Pose(par.R @ R, par.p + par.R @ p))
    return poses


def point_world(pose: Pose, r_body: Any) -> Any:
    """World position of a point fixed in a body of world pose ``pose``, given in that
    body's frame."""
    return pose.p + pose.R @ ca.DM(np.asarray(r_body, dtype=float))


def named_points(cfg: Config) -> dict[str, tuple[str, np.ndarray]]:
    """Named points: (body, position in that body's frame) for band anchors, thruster
    mounts, and the wing points (shoulders, elbows, tips, leading/trailing edges)."""
    pts: dict[str, tuple[str, np.ndarray]] = {}
    for k, b in enumerate(cfg.bands):
        pts[f"band{k}_guard_anchor"] = ("guard", np.asarray(b.guard_anchor, float))
        pts[f"band{k}_body_anchor"] = ("body", np.asarray(b.body_anchor, float))
    for t in cfg.thrusters:
        pts[f"thruster_{t.name}"] = ("guard", np.asarray(t.position, float))
    w = cfg.wing
    for side, s in (("left", 1.0), ("right", -1.0)):
        pts[f"{side}_shoulder"] = (f"{side}_proximal", np.zeros(3))
        pts[f"{side}_elbow"] = (f"{side}_distal", np.zeros(3))
        pts[f"{side}_tip"] = (f"{side}_distal", np.array([0.0, s * w.distal.span, 0.0]))
        for seg_name, seg in (("proximal", w.proximal), ("distal", w.distal)):
            # leading edge on the joint axis, trailing edge at -chord (segment frame)
            pts[f"{side}_{seg_name}_root_trailing_edge"] = (
                f"{side}_{seg_name}",
                np.array([-seg.chord_root, 0.0, 0.0]),
            )
            pts[f"{side}_{seg_name}_tip_trailing_edge"] = (
                f"{side}_{seg_name}",
                np.array([-seg.chord_tip, s * seg.span, 0.0]),
            )
    return pts
