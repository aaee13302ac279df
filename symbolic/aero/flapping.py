"""Aerobat's wings flapping with the body held: the gait's aerodynamic force on the body.

The guard and Aerobat's body are held at a pose (default: the nominal one, q_f = 0, the
guard level at the origin); the wings follow the gait; the aerodynamic states are
integrated by fixed-step RK4 (:mod:`aerobat.symbolic.integrate`: a CasADi ``mapaccum``
over one cycle, so a cycle is one call). Returns the force and moment on Aerobat (body
frame, about the body origin) and their cycle means, cycle by cycle, to show the
periodic steady state.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from aerobat.symbolic import coordinates as co
from aerobat.symbolic.integrate import affine_fixed_point, rk4_accumulate
from aerobat.symbolic.model import Model
from aerobat.symbolic.plant import full_coordinates


@dataclass(frozen=True)
class HeldGaitResult:
    """t (n) [s]; F_body, M_body (n x 3) [N, N m] on Aerobat, body frame; cycle_means_F,
    cycle_means_M (cycles x 3); the last cycle's mean, mean_F / mean_M; weight of Aerobat [N];
    cycle_means_hold (cycles x 12): mean generalized force that holds the guard and body
    still, D_fa dda + H_f - Q_aero,f [N, N m] (zero thrust; the bands are inside H)."""

    t: np.ndarray
    F_body: np.ndarray
    M_body: np.ndarray
    cycle_means_F: np.ndarray
    cycle_means_M: np.ndarray
    weight: float
    cycle_means_hold: np.ndarray  # (cycles x 12) mean holding force on the free coordinates [N, N m]
    xi0: np.ndarray  # aerodynamic states at t = 0 (the periodic orbit's, with periodic_start)
    hold: np.ndarray  # (n x 12) the holding force's time series [N, N m]

    @property
    def mean_F(self) -> np.ndarray:
        return self.cycle_means_F[-1]

    @property
    def mean_M(self) -> np.ndarray:
        return self.cycle_means_M[-1]

    @property
    def mean_hold(self) -> np.ndarray:
        return self.cycle_means_hold[-1]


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
    n_xi = model["aero"].size_in(2)[0]
    qf = np.zeros(len(co.FREE)) if q_f is None else np.asarray(q_f, float)
    cycle, cycle_end = _cycle_functions(model, steps_per_cycle)
    z: np.ndarray = np.zeros(n_xi)
    t0 = 0.0
    if periodic_start and n_xi:
        z = affine_fixed_point(lambda Z: np.array(cycle_end.map(n_xi + 1)(Z, 0.0, qf)), n_xi)
    xi_start = np.array(z, dtype=float)
    ts, FM = [], []
    for _ in range(cycles):
        res = cycle(z, t0, qf)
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
        fm_all[:, 3:6],
        means[:, :3],
        means[:, 3:6],
        cfg.aerobat_mass * cfg.environment.gravity,
        means[:, 6:],
        xi_start,
        fm_all[:, 6:],
    )


_CACHE: dict[tuple[int, int], tuple[Model, ca.Function, ca.Function]] = {}


def _cycle_functions(model: Model, steps_per_cycle: int) -> tuple[ca.Function, ca.Function]:
    """(cycle(xi, t0, q_f) -> xi_k, t_k, [F; M; hold]_k, cycle_end(xi, t0, q_f) -> xi(T)),
    one RK4 cycle with the body held at q_f; built once per model and step count."""
    key = (id(model), steps_per_cycle)
    hit = _CACHE.get(key)
    if hit is not None and hit[0] is model:
        return hit[1], hit[2]
    aero, gait = model["aero"], model["gait"]
    n_xi = aero.size_in(2)[0]
    h = 1.0 / (model.gait.frequency * steps_per_cycle)
    xi, t, qf = ca.SX.sym("xi", n_xi), ca.SX.sym("t"), ca.SX.sym("q_f", len(co.FREE))
    x_held = ca.vertcat(qf, ca.SX.zeros(len(co.FREE)))
    D_fn, H_fn = model.mass_matrix, model.bias_forces

    def f(tt: ca.SX, z: ca.SX) -> tuple[ca.SX, ca.SX]:
        g = gait(tt)
        q, dq = full_coordinates(x_held, g)
        out = aero(q, dq, z)
        # generalized force that holds the free coordinates still (bands are inside H)
        hold = D_fn(q)[co.FREE, co.WINGS] @ g[2] + H_fn(q, dq)[co.FREE] - out[1][co.FREE]
        return out[0], ca.vertcat(out[2], out[3], hold)

    dxi, FMH = f(t, xi)
    cycle = rk4_accumulate(ca.Function("held", [xi, t, qf], [dxi, FMH]), h, steps_per_cycle, "cycle", "step")
    acc = rk4_accumulate(ca.Function("held_xi", [xi, t, qf], [dxi]), h, steps_per_cycle, "xi_cycle", "xi_step")
    # MX symbols: calling the mapaccum keeps it one node (SX would unroll every step)
    xi_m, t_m, qf_m = ca.MX.sym("xi", n_xi), ca.MX.sym("t"), ca.MX.sym("q_f", len(co.FREE))
    cycle_end = ca.Function("cycle_end", [xi_m, t_m, qf_m], [acc(xi_m, t_m, qf_m)[0][:, -1]])
    _CACHE[key] = (model, cycle, cycle_end)
    return cycle, cycle_end
