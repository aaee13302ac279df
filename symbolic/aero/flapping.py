"""Aerobat's wings flapping with the body held: the gait's aerodynamic force on the body.

The guard and Aerobat's body are held at a pose (default: the nominal one, q_f = 0, the
guard level at the origin); the wings follow the gait; the aerodynamic states are
integrated by fixed-step RK4 (a CasADi ``mapaccum`` over one cycle, so a cycle is one
call). Returns the force and moment on Aerobat (body frame, about the body origin) and
their cycle means, cycle by cycle, to show the periodic steady state.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from aerobat.symbolic import coordinates as co
from aerobat.symbolic.model import Model
from aerobat.symbolic.plant import full_coordinates


@dataclass(frozen=True)
class HeldGaitResult:
    """t (n) [s]; F_body, M_body (n x 3) [N, N m] on Aerobat, body frame; cycle_means_F,
    cycle_means_M (cycles x 3); the last cycle's mean, mean_F / mean_M; weight of Aerobat [N]."""

    t: np.ndarray
    F_body: np.ndarray
    M_body: np.ndarray
    cycle_means_F: np.ndarray
    cycle_means_M: np.ndarray
    weight: float

    @property
    def mean_F(self) -> np.ndarray:
        return self.cycle_means_F[-1]

    @property
    def mean_M(self) -> np.ndarray:
        return self.cycle_means_M[-1]

    def mean_F_world(self, R_world_body: np.ndarray) -> np.ndarray:
        return R_world_body @ self.mean_F


def held_gait(
    model: Model,
    cycles: int = 8,
    steps_per_cycle: int = 400,
    q_f: np.ndarray | None = None,
    periodic_start: bool = False,
) -> HeldGaitResult:
    """Simulate ``cycles`` gait cycles with the body held at ``q_f`` (12, default zeros).

    The lag states start at zero, or with ``periodic_start`` on the periodic orbit: with
    the kinematics prescribed the lag dynamics are linear in xi, so the cycle map is
    xi(T) = Phi xi(0) + b (RK4 keeps it affine) and the orbit xi* = (I - Phi)^-1 b is
    exact for the discretised map. The slowest lag states (inner strips, low
    speed: c / (2 U eps_1) of several seconds) otherwise need tens of cycles to settle.
    """
    if cycles < 1 or steps_per_cycle < 8:
        raise ValueError(f"cycles = {cycles}, steps_per_cycle = {steps_per_cycle}: need >= 1 and >= 8")
    aero, gait = model["aero"], model["gait"]
    n_xi = aero.size_in(2)[0]
    qf = np.zeros(len(co.FREE)) if q_f is None else np.asarray(q_f, float)
    T = 1.0 / model.gait.frequency
    h = T / steps_per_cycle
    xi, t = ca.SX.sym("xi", n_xi), ca.SX.sym("t")
    x_held = ca.vertcat(ca.DM(qf), ca.DM.zeros(len(co.FREE)))

    def f(tt: ca.SX, z: ca.SX) -> tuple[ca.SX, ca.SX, ca.SX]:
        q, dq = full_coordinates(x_held, gait(tt))
        out = aero(q, dq, z)
        return out[0], out[2], out[3]

    k1, F, M = f(t, xi)
    k2 = f(t + h / 2, xi + h / 2 * k1)[0]
    k3 = f(t + h / 2, xi + h / 2 * k2)[0]
    k4 = f(t + h, xi + h * k3)[0]
    step = ca.Function("step", [xi, t], [xi + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4), t + h, ca.vertcat(F, M)])
    cycle = step.mapaccum("cycle", steps_per_cycle, [0, 1], [0, 1])
    z: np.ndarray = np.zeros(n_xi)
    t0 = 0.0
    if periodic_start and n_xi:
        # the map is affine in xi: b = map(0), Phi e_j = map(e_j) - b (one batched call)
        starts = np.hstack([np.zeros((n_xi, 1)), np.eye(n_xi)])
        ends = np.array(cycle.map(n_xi + 1)(starts, 0.0)[0])[:, steps_per_cycle - 1 :: steps_per_cycle]
        b = ends[:, 0]
        Phi = ends[:, 1:] - b[:, None]
        z = np.linalg.solve(np.eye(n_xi) - Phi, b)
    ts, FM = [], []
    for _ in range(cycles):
        res = cycle(z, t0)
        zs, tt, fm = np.array(res[0]), np.array(res[1]).ravel(), np.array(res[2])
        ts.append(np.concatenate([[t0], tt[:-1]]))
        FM.append(fm.T)
        z, t0 = zs[:, -1], float(tt[-1])
    fm_all = np.vstack(FM)
    means = np.array([blk.mean(axis=0) for blk in FM])
    cfg = model.config
    return HeldGaitResult(
        np.concatenate(ts),
        fm_all[:, :3],
        fm_all[:, 3:],
        means[:, :3],
        means[:, 3:],
        cfg.aerobat_mass * cfg.environment.gravity,
    )
