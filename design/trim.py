"""Hover trim: the thrusts that hold the guard at the reference against the gait's
cycle-mean forces, and Aerobat's mean pose in the bands.

With the guard held at the reference pose and Aerobat's body at q_u, the wings flapping
and the aerodynamic states on their periodic orbit (:func:`held_gait`), the mean
generalized force needed to hold the free coordinates still is
W(q_u) = mean_t [D_fa dda + H_f - Q_aero,f] (bands and gravity inside H). The trim is

    W_u(q_u*) = 0                       (the bands balance Aerobat's mean load)
    B_g u* = W_g(q_u*),  f_min <= u* <= f_max   (the thrusters balance the guard's)

solved by Newton steps on q_u with a finite-difference Jacobian of the true residual
(bands, gravity, wing inertia and aerodynamics) and backtracking, then a bounded
least-squares allocation. The mean disturbance on the guard is then
x_3* = h_G(x_1*, 0) - B_g u* (the guard's own equation at rest).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np
from scipy.optimize import lsq_linear

from aerobat.design.body import held_guard_run
from aerobat.design.extended_state import ExtendedStateModel
from aerobat.errors import AerobatError
from aerobat.symbolic import coordinates as co
from aerobat.symbolic import state as st
from aerobat.symbolic.aero.flapping import HeldGaitResult, held_gait
from aerobat.symbolic.model import Model
from aerobat.symbolic.spatial import rot_zyx_np


class TrimError(AerobatError):
    """No hover trim within the thrust limits (or Newton did not converge)."""


HELD_BODY = "held body: cycle-mean forces with Aerobat held at its mean pose"


@dataclass(frozen=True)
class HoverTrim:
    """The hover trim, the one trim type of the toolbox: what :func:`hover_trim` and
    :func:`refine_free_body` find, and the ``trim`` table that bounds.json and design.json
    carry (:mod:`aerobat.design.artefacts`).

    Saved: q_f: guard + body coordinates at trim (12) [m, rad] (the guard's roll and
    pitch are the trim attitude); u: thrusts (n_u) [N]; x3: mean generalized force of
    Aerobat on the guard (6) [N, N m]; xi0: aerodynamic states at phase 0 of the periodic
    orbit; dq_u: Aerobat's rates at phase 0 (6) [m/s, rad/s] (zeros for a held-body trim);
    method: how the trim was found.

    Not saved (None on a trim read from a file): h_G, the guard's own gravity term
    h_G(x_1*, 0) [N, N m] (:attr:`guard_bias`; :meth:`with_guard_bias` recomputes it from
    the model); the solver's body_residual, allocation_residual [N, N m] and iterations
    (Newton steps in all).
    """

    q_f: np.ndarray
    u: np.ndarray
    x3: np.ndarray
    xi0: np.ndarray
    dq_u: np.ndarray = field(default_factory=lambda: np.zeros(len(co.BODY)))  # Aerobat's rates at phase 0
    method: str = HELD_BODY
    h_G: np.ndarray | None = None
    body_residual: np.ndarray | None = None
    allocation_residual: np.ndarray | None = None
    iterations: int | None = None

    @property
    def guard_bias(self) -> np.ndarray:
        """h_G(x_1*, 0) [N, N m]; a trim read from a file needs :meth:`with_guard_bias` first."""
        if self.h_G is None:
            raise TrimError(
                "the guard's gravity term h_G(x_1*, 0) is not saved with the trim: "
                "HoverTrim.with_guard_bias(es) recomputes it from the model"
            )
        return self.h_G

    def with_guard_bias(self, es: ExtendedStateModel) -> HoverTrim:
        """This trim with h_G(x_1*, 0) evaluated on the model's extended-state model ``es``."""
        return replace(self, h_G=np.array(es.guard_bias(self.q_f[co.GUARD_IN_FREE], np.zeros(co.NG))).ravel())


def hover_trim(
    model: Model,
    es: ExtendedStateModel,
    reference: np.ndarray | None = None,
    tol: float = 1e-7,
    max_iter: int = 20,
    steps_per_cycle: int = 100,
) -> HoverTrim:
    """The hover trim at guard position and yaw ``reference`` = (x, y, z, yaw) (default zeros).

    The guard's roll and pitch are part of the trim: a force that no thruster can make
    (here a backward or sideways force, the side thrusters pushing only forward) is made
    by tilting, as a multirotor does, so the trim attitude tilts the lift thrusters'
    resultant onto the required force.
    """
    ref = np.zeros(4) if reference is None else np.asarray(reference, float)
    if ref.shape != (4,):
        raise ValueError(f"reference = {ref.tolist()}: must be (x, y, z, yaw) [m, m, m, rad]")
    nf = len(co.FREE)
    g_rows = co.GUARD_IN_FREE
    u_rows = st.BODY_Q
    t = model.config.thrusters
    lo, hi = np.array([x.f_min for x in t]), np.array([x.f_max for x in t])
    q_f = np.zeros(nf)
    tilt = np.zeros(2)  # guard roll, pitch
    iterations = 0
    K: np.ndarray | None = None
    for _outer in range(max_iter):
        pose = np.zeros(co.NG)
        pose[co.GUARD_POSITION], pose[co.GUARD_YAW] = ref[:3], ref[3]  # reference (x, y, z, yaw)
        pose[co.GUARD_ROLL], pose[co.GUARD_PITCH] = tilt
        q_f[g_rows] = pose
        q_f, r, it, K = _body_trim(model, q_f, u_rows, tol, max_iter, steps_per_cycle, K)
        iterations += it
        W = r.mean_hold[g_rows]
        q = np.zeros(co.NQ)
        q[co.GUARD] = q_f[g_rows]
        B_g = np.array(model.thrust_map(q))[co.GUARD]
        sol = lsq_linear(B_g, W, bounds=(lo, hi + 1e-15), method="bvls")
        alloc_res = B_g @ sol.x - W
        if np.max(np.abs(alloc_res)) < 1e-9 * max(1.0, float(np.max(np.abs(W)))):
            break
        # tilt the guard's z axis onto the required force, in the yaw frame
        F = rot_zyx_np([0.0, 0.0, ref[3]]).T @ W[co.GUARD_POSITION]
        n = F / np.linalg.norm(F)
        tilt = np.array([np.arcsin(-n[1]), np.arctan2(n[0], n[2])])
    else:
        raise TrimError(
            "hover trim: the thrusters cannot hold the guard even tilted; needed wrench "
            f"{np.round(W, 4).tolist()} [N, N m], best within limits leaves {np.round(alloc_res, 4).tolist()}"
        )
    h_G = np.array(es.guard_bias(q_f[g_rows], np.zeros(co.NG))).ravel()
    return HoverTrim(
        q_f=q_f,
        u=sol.x,
        x3=h_G - B_g @ sol.x,
        xi0=r.xi0,
        h_G=h_G,
        body_residual=r.mean_hold[u_rows],
        allocation_residual=alloc_res,
        iterations=iterations,
    )


def _body_trim(
    model: Model,
    q_f: np.ndarray,
    u_rows: list[int],
    tol: float,
    max_iter: int,
    steps_per_cycle: int,
    K: np.ndarray | None,
) -> tuple[np.ndarray, HeldGaitResult, int, np.ndarray | None]:
    """Newton on Aerobat's pose in the bands with the guard held (module docstring): a
    finite-difference Jacobian once, then Broyden updates."""
    nf = q_f.size

    def mean_hold(qf: np.ndarray) -> HeldGaitResult:
        return held_gait(model, cycles=1, steps_per_cycle=steps_per_cycle, q_f=qf, periodic_start=True)

    q_f = q_f.copy()
    r = mean_hold(q_f)
    res = r.mean_hold[u_rows]
    it = 0
    while np.max(np.abs(res)) >= tol:
        it += 1
        if it > max_iter:
            raise TrimError(
                f"hover trim: Newton did not converge in {max_iter} steps; body residual "
                f"{np.round(res, 6).tolist()} [N, N m] at q_u = {np.round(q_f[u_rows], 4).tolist()} "
                "(too little rotational stiffness in the bands for the gait's mean moments?)"
            )
        if K is None:
            h = 1e-6  # finite-difference Jacobian of the true residual
            K = np.column_stack([(mean_hold(q_f + h * np.eye(nf)[k]).mean_hold[u_rows] - res) / h for k in u_rows])
        step = -_newton_step(K, res)
        lam = 1.0
        while True:  # backtracking on the residual norm
            trial = q_f.copy()
            trial[u_rows] += lam * step
            r_trial = mean_hold(trial)
            if np.linalg.norm(r_trial.mean_hold[u_rows]) < np.linalg.norm(res) or lam < 1e-3:
                break
            lam *= 0.5
        new_res = r_trial.mean_hold[u_rows]
        dx = lam * step
        K = K + np.outer(new_res - res - K @ dx, dx) / float(dx @ dx)  # Broyden's update
        q_f, r, res = trial, r_trial, new_res
    return q_f, r, it, K


#: a direction of Aerobat's pose whose stiffness is below this fraction of the largest is
#: neutral (no restoring force or moment): the Newton step leaves it where it is
NEUTRAL = 1e-10


def _newton_step(K: np.ndarray, res: np.ndarray) -> np.ndarray:
    """K^-1 res; where K is singular (a neutral direction of Aerobat's pose: the paper's Eq. 7
    lumped bands give no rotational stiffness, so with a symmetric gait the body's yaw has no
    restoring moment), the least-norm step, which leaves the neutral directions at the mount's
    pose instead of drifting along them."""
    sv = np.linalg.svd(K, compute_uv=False)
    if sv[-1] > NEUTRAL * sv[0]:
        return np.asarray(np.linalg.solve(K, res))
    return np.asarray(np.linalg.lstsq(K, res, rcond=NEUTRAL)[0])


def refine_free_body(
    model: Model, es: ExtendedStateModel, trim: HoverTrim, cycles: int = 12, mean_cycles: int = 4, rounds: int = 2
) -> HoverTrim:
    """The trim on the free body's periodic orbit (guard held, Aerobat free in its damped
    bands): the held-body trim predicts Aerobat's mean load with Aerobat held at one
    pose, but rocking in its bands at the wingbeat it hangs at another mean pose and
    loads the guard differently (docs/observer.md, "Hover trim and linearisation", has the
    numbers for the default preset). Each round: simulate ``cycles`` gait cycles from the current trim, take
    the mean of x_3 over the last ``mean_cycles``, re-solve the guard's balance
    B_g u = h_G - x_3 (tilting for what no thruster makes), and restart from the state
    reached at a whole number of cycles (phase 0), which is then on the periodic orbit."""

    f0 = model.gait.frequency
    t_model = model.config.thrusters
    lo, hi = np.array([x.f_min for x in t_model]), np.array([x.f_max for x in t_model])
    g_rows = co.GUARD_IN_FREE
    u_rows = st.BODY_Q
    nb = len(u_rows)
    for _ in range(rounds):
        t, x3, states = held_guard_run(model, trim, f0, cycles=cycles)
        if not np.all(np.isfinite(x3)):
            raise TrimError("free-body trim: Aerobat's motion in its bands diverged (undamped bands?)")
        keep = t >= (cycles - mean_cycles) / f0
        x3_mean = x3[keep].mean(axis=0)
        end = states[-1]
        q_f = trim.q_f.copy()
        q_f[u_rows] = end[:nb]
        ref_pose = q_f[g_rows]
        sol_u, q_f, alloc_res = _guard_balance(model, es, q_f, g_rows, x3_mean, lo, hi, ref_pose)
        h_G = np.array(es.guard_bias(q_f[g_rows], np.zeros(co.NG))).ravel()
        trim = replace(
            trim,
            q_f=q_f,
            u=sol_u,
            xi0=end[2 * nb :],
            dq_u=end[nb : 2 * nb],
            x3=x3_mean,
            allocation_residual=alloc_res,
            h_G=h_G,
            method=f"free body: mean of {mean_cycles} cycles of the periodic orbit, guard held, Aerobat free",
        )
    return trim


def _guard_balance(
    model: Model,
    es: ExtendedStateModel,
    q_f: np.ndarray,
    g_rows: list[int],
    x3: np.ndarray,
    lo: np.ndarray,
    hi: np.ndarray,
    ref_pose: np.ndarray,
    max_iter: int = 20,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Thrusts (and the tilt) with B_g u = h_G(x_1) - x_3 within the limits."""
    q_f = q_f.copy()
    for _ in range(max_iter):
        q = np.zeros(co.NQ)
        q[co.GUARD] = q_f[g_rows]
        B_g = np.array(model.thrust_map(q))[co.GUARD]
        W = np.array(es.guard_bias(q_f[g_rows], np.zeros(co.NG))).ravel() - x3
        sol = lsq_linear(B_g, W, bounds=(lo, hi + 1e-15), method="bvls")
        res = B_g @ sol.x - W
        if np.max(np.abs(res)) < 1e-9 * max(1.0, float(np.max(np.abs(W)))):
            return sol.x, q_f, res
        F = rot_zyx_np([0.0, 0.0, ref_pose[co.GUARD_YAW]]).T @ W[co.GUARD_POSITION]
        n = F / np.linalg.norm(F)
        q_f[g_rows[co.GUARD_ROLL]], q_f[g_rows[co.GUARD_PITCH]] = np.arcsin(-n[1]), np.arctan2(n[0], n[2])
    raise TrimError(f"free-body trim: the thrusters cannot hold the guard; residual {np.round(res, 4).tolist()}")
