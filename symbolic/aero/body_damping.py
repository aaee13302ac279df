"""The wings' damping of Aerobat's body: flapping counter-torque, cycle-mean, per body axis.

A flapping wing resists a motion of the body it is on (flapping counter-torque and
counter-force: Hedrick, Cheng & Deng, Science 324, 2009, "Wingbeat time and the scaling of
passive rotational damping in flapping flight"; Cheng & Deng, IEEE Transactions on
Robotics 27, 2011, "Translational and rotational damping of flapping flight and its
dynamics and stability at hovering"). A body rate adds normal velocity to one part of the
stroke and takes it from another; a normal force that grows as |u_n| u_n then opposes
the rate on the cycle's mean.

Two numbers per body coordinate k of the six (body_x, body_y, body_z, body_roll,
body_pitch, body_yaw), the guard and the body held at the mount (q_f = 0), the wings on
the gait, still air:

- :func:`strip_model_damping`: the selected strip force model's own damping,
  c_k = -(Q_k(+r) - Q_k(-r)) / (2 r) cycle-mean, Q_k the aerodynamic generalized force on
  coordinate k with the body moving at a small constant rate r on k (the pose frozen at the
  mount: a stability derivative), the lag states integrated along the gait (RK4) on their
  periodic orbit for each rate.
- :func:`blade_element_damping`: an independent quasi-steady blade-element reference on
  the same kinematics, built from the wing corners only (the model's named points: the
  leading and trailing edges at each segment's root and tip). Per element (mid-chord
  point p, area A, normal n = span x chord), the normal force F = 1/2 rho C_N A u_n |u_n| n
  with u_n = -(dp/dt).n in still air, and the generalized force Q_k = F.(dp/dq_k). Its
  derivative in the rate dq_k is exact:

      c_k = rho C_N sum_elements A |u_n| (dp/dq_k . n)^2     (cycle-mean, >= 0)

  the flapping counter-torque formula of the papers above. It shares nothing with the
  strip models but the forward kinematics.

C_N is the strip model's own broadside normal-force coefficient on this wing
(:func:`aerobat.symbolic.aero.models.broadside_coefficient`), so the two numbers compare
like for like. Units: N s/m for the translations, N m s/rad for the rotations.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from aerobat.symbolic import coordinates as co
from aerobat.symbolic.aero.select import broadside_coefficient, make_strip_model
from aerobat.symbolic.aero.strips import strip_layout
from aerobat.symbolic.integrate import affine_fixed_point, rk4_accumulate
from aerobat.symbolic.kinematics import named_points
from aerobat.symbolic.model import Model
from aerobat.symbolic.plant import full_coordinates

#: the body coordinates, in the order of the damping vectors
AXES: tuple[str, ...] = tuple(co.NAMES[i] for i in co.index_set("body"))
#: units of the damping per axis
UNITS: tuple[str, ...] = ("N s/m",) * 3 + ("N m s/rad",) * 3
#: the rate of the finite difference: 0.2 rad/s on the rotations, 0.02 m/s on the
#: translations (a few per cent of the strips' flapping speeds of about 1-5 m/s; the
#: central difference cancels the quadratic term)
RATES: tuple[float, ...] = (0.02,) * 3 + (0.2,) * 3


@dataclass(frozen=True)
class BodyDamping:
    """The wings' cycle-mean damping of the body per axis (:data:`AXES`, units :data:`UNITS`).

    model: ``[aero] model``; strip_model, blade_element: the damping per axis (6,) from the
    strip model and from the blade-element reference; broadside_coefficient: the C_N of
    the reference; body_inertia: the body block's diagonal of the mass matrix at the mount,
    cycle-mean (Aerobat's mass [kg] and its inertia about the body axes with the wings
    [kg m^2]), the damping's scale: strip_model / body_inertia is a rate [1/s]."""

    model: str
    strip_model: np.ndarray
    blade_element: np.ndarray
    broadside_coefficient: float
    body_inertia: np.ndarray

    @property
    def ratio(self) -> np.ndarray:
        """strip_model / blade_element per axis (NaN where the reference is 0)."""
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(self.blade_element > 0, self.strip_model / self.blade_element, np.nan)

    @property
    def rate(self) -> np.ndarray:
        """strip_model / body_inertia per axis: the damping rate c / I [1/s]."""
        return self.strip_model / self.body_inertia

    def table(self) -> str:
        """The per-axis table the model summary prints."""
        lines = [
            f"wings' cycle-mean damping of the body ({self.model}; blade-element reference with "
            f"C_N = {self.broadside_coefficient:.2f}, flapping counter-torque)",
            f"  {'axis':<11} {'model':>10} {'blade el.':>10} {'ratio':>6} {'c/I [1/s]':>10}  unit",
        ]
        for i, name in enumerate(AXES):
            lines.append(
                f"  {name:<11} {self.strip_model[i]:>10.3e} {self.blade_element[i]:>10.3e} "
                f"{self.ratio[i]:>6.2f} {self.rate[i]:>10.3f}  {UNITS[i]}"
            )
        return "\n".join(lines)

    def to_json(self) -> dict[str, Any]:
        """The ``body_damping`` entry of ``bounds.json`` (ratio and rate are derived; a ratio
        without a reference, on body x, is null)."""
        return {
            "model": self.model,
            "axes": list(AXES),
            "units": list(UNITS),
            "strip_model": [float(v) for v in self.strip_model],
            "blade_element": [float(v) for v in self.blade_element],
            "broadside_coefficient": self.broadside_coefficient,
            "body_inertia": [float(v) for v in self.body_inertia],
            "ratio": [None if np.isnan(v) else float(v) for v in self.ratio],
            "rate": [float(v) for v in self.rate],
            "method": METHOD,
        }


#: how the numbers were found (bounds.json's ``body_damping.method``)
METHOD = (
    "cycle-mean aerodynamic generalized force under a constant body rate (0.02 m/s, 0.2 rad/s; central "
    "difference), guard and body held at the mount, lag states on their periodic orbit; reference: "
    "quasi-steady blade elements 1/2 rho C_N A u_n|u_n| on the wing corners"
)


def _body_inertia(model: Model, samples: int = 64) -> np.ndarray:
    """The body block's diagonal of the mass matrix D(q) at the mount, cycle-mean over the
    gait (6,) [kg, kg m^2]: Aerobat's mass and its inertia about the body axes with the wings
    (and their added mass, where the model has it)."""
    ts = np.arange(samples) / (samples * model.gait.frequency)
    a = np.array(model["gait"].map(samples)(ts[None, :])[0])
    Q = np.zeros((co.NQ, samples))
    Q[co.WINGS, :] = a
    D = np.array(model.mass_matrix.map(samples)(Q))  # (NQ, NQ * samples)
    body = co.index_set("body")
    diag = np.array([np.diag(D[:, k * co.NQ : (k + 1) * co.NQ]) for k in range(samples)])
    return diag[:, body].mean(axis=0)


def strip_model_damping(model: Model, steps_per_cycle: int = 400) -> np.ndarray:
    """The strip model's cycle-mean damping per body axis (module docstring) (6,)."""
    aero, gait = model["aero"], model["gait"]
    n_xi = aero.size_in(2)[0]
    nf = len(co.FREE)
    body = co.index_set("body")
    h = 1.0 / (model.gait.frequency * steps_per_cycle)
    xi, t, dqf = ca.SX.sym("xi", n_xi), ca.SX.sym("t"), ca.SX.sym("dq_f", nf)
    q, dq = full_coordinates(ca.vertcat(ca.SX.zeros(nf), dqf), gait(t))
    out = aero(q, dq, xi)
    rhs = ca.Function("moving", [xi, t, dqf], [out[0], out[1][body]])
    cycle = rk4_accumulate(rhs, h, steps_per_cycle, "cycle", "step")
    damping = np.zeros(len(body))
    for k, i in enumerate(body):
        means = []
        for sign in (1.0, -1.0):
            v = np.zeros(nf)
            v[co.FREE.index(i)] = sign * RATES[k]
            z = _periodic_start(cycle, n_xi, v)
            Qk = np.array(cycle(z, 0.0, v)[2])[k]
            means.append(float(np.mean(Qk)))
        damping[k] = -(means[0] - means[1]) / (2.0 * RATES[k])
    return damping


def _periodic_start(cycle: ca.Function, n_xi: int, dqf: np.ndarray) -> np.ndarray:
    """The lag states at t = 0 on the periodic orbit (the cycle map is affine in xi with the
    kinematics prescribed, :func:`aerobat.symbolic.integrate.affine_fixed_point`)."""
    steps = cycle.size_out(0)[1]
    return affine_fixed_point(lambda Z: np.array(cycle.map(n_xi + 1)(Z, 0.0, dqf)[0])[:, steps - 1 :: steps], n_xi)


def blade_element_damping(
    model: Model, broadside: float, elements_per_segment: int = 20, samples: int = 400
) -> np.ndarray:
    """The quasi-steady blade-element reference per body axis (module docstring) (6,),
    with the normal-force coefficient ``broadside`` (C_N at 90 deg)."""
    cfg = model.config
    rho = cfg.environment.air_density
    names = list(named_points(cfg))
    corners = []  # (segment) -> indices of LE root, LE tip, TE root, TE tip among the points
    for side in ("left", "right"):
        for seg, le_root, le_tip in (("proximal", "shoulder", "elbow"), ("distal", "elbow", "tip")):
            corners.append(
                tuple(
                    names.index(n)
                    for n in (
                        f"{side}_{le_root}",
                        f"{side}_{le_tip}",
                        f"{side}_{seg}_root_trailing_edge",
                        f"{side}_{seg}_tip_trailing_edge",
                    )
                )
            )
    q = ca.SX.sym("q", co.NQ)
    P = ca.horzcat(*model["points"].call([q]))
    pts = ca.Function("corners", [q], [P, ca.jacobian(ca.vec(P), q)])
    ts = np.arange(samples) / (samples * model.gait.frequency)
    a, da, _ = (np.array(o) for o in model["gait"].map(samples)(ts[None, :]))
    body = co.index_set("body")
    s = (np.arange(elements_per_segment) + 0.5) / elements_per_segment
    total = np.zeros(len(body))
    for j in range(samples):
        qj, dqj = np.zeros(co.NQ), np.zeros(co.NQ)
        qj[co.WINGS], dqj[co.WINGS] = a[:, j], da[:, j]
        Pj, Jj = (np.array(o) for o in pts(qj))
        Jj = Jj.reshape(3, -1, co.NQ, order="F")  # (xyz, point, coordinate)
        for i_le0, i_le1, i_te0, i_te1 in corners:
            le = Pj[:, i_le0, None] + s * (Pj[:, i_le1, None] - Pj[:, i_le0, None])
            te = Pj[:, i_te0, None] + s * (Pj[:, i_te1, None] - Pj[:, i_te0, None])
            J_le = Jj[:, i_le0, None, :] + s[:, None] * (Jj[:, i_le1, None, :] - Jj[:, i_le0, None, :])
            J_te = Jj[:, i_te0, None, :] + s[:, None] * (Jj[:, i_te1, None, :] - Jj[:, i_te0, None, :])
            chord = le - te  # (3, n)
            span = (Pj[:, [i_le1]] + Pj[:, [i_te1]] - Pj[:, [i_le0]] - Pj[:, [i_te0]]) / (2 * elements_per_segment)
            normal = np.cross(span.T, chord.T).T  # span x chord: |.| = area
            area = np.linalg.norm(normal, axis=0)
            n_hat = normal / area
            J_mid = 0.5 * (J_le + J_te)  # (3, n, NQ)
            v = np.einsum("xnq,q->xn", J_mid, dqj)
            u_n = -np.einsum("xn,xn->n", v, n_hat)
            arm = np.einsum("xnq,xn->nq", J_mid[:, :, body], n_hat)  # dp/dq_k . n
            total += rho * broadside * np.einsum("n,n,nk->k", area, np.abs(u_n), arm**2)
    return total / samples


def body_damping(model: Model, steps_per_cycle: int = 400) -> BodyDamping:
    """The strip model's damping of the body per axis against the blade-element reference
    with the model's own broadside coefficient (module docstring)."""
    cfg = model.config
    C_N = broadside_coefficient(make_strip_model(cfg, strip_layout(cfg)))
    return BodyDamping(
        cfg.aero.model,
        strip_model_damping(model, steps_per_cycle),
        blade_element_damping(model, C_N),
        C_N,
        _body_inertia(model),
    )
