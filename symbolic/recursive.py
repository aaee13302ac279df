"""Recursive multibody algorithms on the kinematic tree, traced into CasADi SX.

These are the structure-exploiting forms the toolbox generates code from; the
Lagrangian of :mod:`symbolic.lagrange` is the definition they are tested against.

- :func:`rnea` — recursive Newton–Euler (Featherstone, *Rigid Body Dynamics
  Algorithms*, 2008, Table 5.1): tau = D(q) ddq + C(q, dq) dq + G_gravity(q).
- :func:`crba` — composite-rigid-body algorithm (ibid., Table 6.2): D(q).

Vectors are in link frames and split into 3-vectors (angular, linear) so that the
structural zeros of single-axis joints fold away when CasADi builds the graph. Joint
quantities live on the 16 joints; the maps to the 14 coordinates are ``S`` (velocities)
and ``S^T`` (forces), see :meth:`KinematicTree.selection`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import casadi as ca

from aerobat.symbolic.kinematics import Joint, KinematicTree, joint_transform
from aerobat.symbolic.spatial import cross


@dataclass
class _Inertia:
    """Spatial inertia about a frame origin: mass m, first moment h = m c,
    rotational inertia Io about the origin (all in that frame)."""

    m: Any
    h: Any
    Io: Any

    def apply(self, w: Any, v: Any) -> tuple[Any, Any]:
        """Momentum (n, f) of motion (w, v): n = Io w + h x v, f = m v - h x w."""
        return self.Io @ w + cross(self.h, v), self.m * v - cross(self.h, w)


def _body_inertia(tree: KinematicTree, j: Joint) -> _Inertia | None:
    if j.body is None:
        return None
    b = tree.bodies[j.body]
    return _Inertia(b.mass, ca.DM(b.mass * b.com), ca.DM(b.inertia_origin))


def _motion_subspace(j: Joint) -> tuple[ca.DM, ca.DM]:
    e = ca.DM.zeros(3, 1)
    e[j.kind.axis] = 1.0
    z = ca.DM.zeros(3, 1)
    return (e, z) if j.kind.revolute else (z, e)


def _to_child(R: Any, p: Any, w: Any, v: Any) -> tuple[Any, Any]:
    """Motion vector from parent to child frame: w' = R^T w, v' = R^T (v + w x p)."""
    return R.T @ w, R.T @ (v + cross(w, p))


def _to_parent(R: Any, p: Any, n: Any, f: Any) -> tuple[Any, Any]:
    """Force vector from child to parent frame: f' = R f, n' = R n + p x f'."""
    fp = R @ f
    return R @ n + cross(p, fp), fp


def _dot(a: Any, b: Any) -> Any:
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def rnea(tree: KinematicTree, q: Any, dq: Any, ddq: Any, gravity: float) -> ca.SX:
    """Generalized forces tau (14) = D ddq + C dq + G_gravity, for gravity along -z."""
    n = tree.n_joints
    X: list[tuple[Any, Any]] = []
    vel: list[tuple[Any, Any]] = []
    acc: list[tuple[Any, Any]] = []
    frc: list[list[Any]] = []
    zero = ca.DM.zeros(3, 1)
    for j in tree.joints:
        R, p = joint_transform(j, q[j.coordinate])
        X.append((R, p))
        sw, sv = _motion_subspace(j)
        qd = j.sign * dq[j.coordinate]
        qdd = j.sign * ddq[j.coordinate]
        if j.parent < 0:
            # the world does not move; gravity enters as an upward acceleration of it
            w0, v0 = zero, zero
            a0w, a0v = zero, ca.DM([0.0, 0.0, gravity])
        else:
            w0, v0 = vel[j.parent]
            a0w, a0v = acc[j.parent]
        w, v = _to_child(R, p, w0, v0)
        aw, av = _to_child(R, p, a0w, a0v)
        w = w + sw * qd
        v = v + sv * qd
        # a = X a_parent + S qdd + v x (S qd); motion cross (w, v) x (sw, sv)
        aw = aw + sw * qdd + cross(w, sw * qd)
        av = av + sv * qdd + cross(w, sv * qd) + cross(v, sw * qd)
        vel.append((w, v))
        acc.append((aw, av))
        inertia = _body_inertia(tree, j)
        if inertia is None:
            frc.append([zero, zero])
        else:
            na, fa = inertia.apply(aw, av)
            nv, fv = inertia.apply(w, v)
            # f = I a + v x* (I v); force cross (w, v) x* (n, f) = (w x n + v x f, w x f)
            frc.append([na + cross(w, nv) + cross(v, fv), fa + cross(w, fv)])
    tau_joint: list[Any] = [None] * n
    for i in range(n - 1, -1, -1):
        j = tree.joints[i]
        sw, sv = _motion_subspace(j)
        ni, fi = frc[i]
        tau_joint[i] = _dot(sw, ni) + _dot(sv, fi)
        if j.parent >= 0:
            R, p = X[i]
            nn, ff = _to_parent(R, p, ni, fi)
            frc[j.parent][0] = frc[j.parent][0] + nn
            frc[j.parent][1] = frc[j.parent][1] + ff
    return _joint_to_coordinates(tree, tau_joint)


def _joint_to_coordinates(tree: KinematicTree, tau_joint: list[Any]) -> ca.SX:
    """tau_q = S^T tau_joint."""
    out: list[Any] = [0] * (max(j.coordinate for j in tree.joints) + 1)
    for j, t in zip(tree.joints, tau_joint, strict=True):
        out[j.coordinate] = out[j.coordinate] + j.sign * t
    return ca.vertcat(*out)


def crba(tree: KinematicTree, q: Any) -> ca.SX:
    """The joint-space inertia matrix D(q) (14 x 14, symmetric), Featherstone Table 6.2."""
    n = tree.n_joints
    X = [joint_transform(j, q[j.coordinate]) for j in tree.joints]
    comp: list[_Inertia | None] = [_body_inertia(tree, j) for j in tree.joints]
    for i in range(n - 1, -1, -1):
        par = tree.joints[i].parent
        ci = comp[i]
        if par < 0 or ci is None:
            continue
        moved = _inertia_to_parent(ci, *X[i])
        cp = comp[par]
        comp[par] = moved if cp is None else _Inertia(cp.m + moved.m, cp.h + moved.h, cp.Io + moved.Io)
    nq = max(j.coordinate for j in tree.joints) + 1
    Dj: dict[tuple[int, int], Any] = {}
    for i in range(n):
        ci = comp[i]
        if ci is None:
            continue
        sw, sv = _motion_subspace(tree.joints[i])
        nF, fF = ci.apply(sw, sv)
        Dj[i, i] = _dot(sw, nF) + _dot(sv, fF)
        k = i
        while tree.joints[k].parent >= 0:
            R, p = X[k]
            nF, fF = _to_parent(R, p, nF, fF)
            k = tree.joints[k].parent
            swk, svk = _motion_subspace(tree.joints[k])
            Dj[k, i] = _dot(swk, nF) + _dot(svk, fF)
    # D_q = S^T D_joint S (S is a signed selection: sum the joint entries per coordinate)
    D = ca.SX.zeros(nq, nq)
    acc: dict[tuple[int, int], Any] = {}
    for (a, b), val in Dj.items():
        ja, jb = tree.joints[a], tree.joints[b]
        r, c = ja.coordinate, jb.coordinate
        s = ja.sign * jb.sign
        for key in [(r, c), (c, r)] if a != b else [(r, c)]:
            acc[key] = acc.get(key, 0) + s * val
    for (r, c), val in acc.items():
        D[r, c] = val
    return D


def _inertia_to_parent(c: _Inertia, R: Any, p: Any) -> _Inertia:
    """Spatial inertia from a child frame to its parent (child pose R, p in the parent).

    h' = R h + m p;  Io' = R Io R^T - (p a^T + a p^T - 2 (a.p) 1) + m (|p|^2 1 - p p^T),
    a = R h (parallel-axis theorem written about the parent origin).
    """
    a = R @ c.h
    Io = R @ c.Io @ R.T
    if not (isinstance(p, ca.DM) and float(ca.norm_2(p)) == 0.0):
        ap = _dot(a, p)
        pp = _dot(p, p)
        Io = Io - (p @ a.T + a @ p.T) + (2 * ap + c.m * pp) * ca.DM.eye(3) - c.m * (p @ p.T)
    return _Inertia(c.m, a + c.m * p, Io)
