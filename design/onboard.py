"""The law that runs on the guard's flight controller, as CasADi Functions.

Two functions, evaluated once per control period T_s (the simulation calls them, the code
generator exports them as single-precision C):

``thrust(xhat, ref) -> u, status``
    The ESO-compensated controller (paper Eq. 19 completed, DESIGN.md §6; structure from
    the allocation rank, see :mod:`aerobat.design.controller`): u_0 = r'' - K_p (xhat_1 - r)
    - K_d (xhat_2 - r'), the compensation g_1(xhat_1, xhat_2) + g_3(xhat_1) xhat_3, and the
    allocation of the resulting guard-frame wrench within [f_min, f_max].
    xhat = [xhat_1; xhat_2; xhat_3; xbar_3] (24: guard pose, its rates, the generalized
    disturbance, and xbar_3 = xhat_3 low-passed at ``tilt_filter_bandwidth``);
    ref = [r; r'; r''] (18). In the CASCADED structure the roll and pitch entries of r are
    ignored: they are the tilt the law chooses (limited to ``tilt_limit``).

    The compensation uses xbar_3 instead of xhat_3 on the channels of
    ``filtered_compensation`` (default: x, y, roll, pitch, yaw; not z). The wings' 5.5 Hz
    forces and moments cannot be cancelled within the thrust limits: the horizontal ones
    only by tilting the guard at 5.5 Hz (about 0.1 N m of pitch moment for the 0.1 N rms
    horizontal force), the pitching one (about 0.02 N m) by the lift thrusters that the
    hover already loads to 78 % of their maximum. Compensating them unfiltered kept a
    lift thruster at its limit half of the time, and the clipping biased the hover
    (RMS 8.1 mm, 1.5 deg); with the slow part only, the estimate still certified
    and unfiltered, 2.3 mm and 0.54 deg (13 % of the time at a limit).

``observe(xhat, u, y, valid, dt) -> xhat_next, status``
    The discrete extended-state observer (paper Eq. 17) in predictor form, the form the
    discrete LMI certifies: xhat_next = f_dt(xhat, u) + L (y - xhat_1), per channel
    L = [beta_1, beta_2, beta_3] of the discrete design, where f_dt is the exact
    discretisation of the chain with the model's accelerations evaluated at the estimate:
    a = g_1 + g_2 u + g_3 xhat_3, xhat_1 += dt xhat_2 + dt^2/2 a, xhat_2 += dt a.
    u is the thrust commanded over the period that ends now. The filter: xbar_3 +=
    a (xhat_3 - xbar_3), a = dt w_f / (1 + dt w_f) (backward Euler).

Bad input (documented for the firmware, tested):

- a channel's correction is skipped (the observer predicts only, "coasts") when its valid
  flag is 0, its measurement is NaN or infinite, or the measurement is out of range
  (|position| > ``position_range``, |angle| > pi); status bit 1; while coasting, the
  channel's disturbance estimate is its low-passed mean xbar_3;
- dt is clamped to [0, ``dt_max``]; dt <= 0 or NaN predicts nothing (status bit 2),
  dt > dt_max predicts dt_max (status bit 2). The gains L are those of T_s;
- the estimate is kept within ``estimate_limits`` (positions and angles within the
  measurement range, rates within ``rate_limit``, disturbances within twice the wrench
  the thrusters can make); status bit 4 when clamping was needed;
- thrusts are always finite and within [f_min, f_max]: a NaN anywhere in the wrench falls
  back to the thrusts at the lower limits (status bit 8).

The innovation of the yaw channel is wrapped to (-pi, pi]. Each channel's innovation is
compared with ``innovation_limit`` (status bit 16 when exceeded): far beyond the certified
estimation error plus the noise in normal operation (it never acts there), a larger
innovation is a jump (the measurement coming back after a dropout, after the estimate
coasted): the pose estimate is re-anchored on the measurement and the rate and
disturbance estimates are left alone, instead of a kick through the 1e2-1e3 gains that
winds up x_3.

Allocation (:func:`allocate_bounded`): the redistributed pseudo-inverse (Durham,
"Constrained control allocation", 1993): the minimum-norm solution on the free thrusters;
thrusters past a limit are fixed there and the rest of the wrench is redistributed over
the others; then a few projected-gradient steps on the bounded least squares. Fixed
iteration counts (no loop with a data-dependent count: it generates straight-line C).
Tests compare it with bounded-variable least squares (BVLS).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import casadi as ca
import numpy as np

from aerobat.design.controller import Structure
from aerobat.design.extended_state import ExtendedStateModel, extended_state_model
from aerobat.symbolic.spatial import euler_rate_to_body_omega, rot_zyx

if TYPE_CHECKING:
    from aerobat.symbolic.model import Model

NG = 6
NX = 4 * NG  # xhat_1, xhat_2, xhat_3, xbar_3 (xhat_3 low-passed)
#: status bits of both functions
STATUS_MEASUREMENT_REJECTED = 1
STATUS_DT_OUT_OF_RANGE = 2
STATUS_ESTIMATE_CLAMPED = 4
STATUS_THRUST_FALLBACK = 8
STATUS_INNOVATION_LIMITED = 16


@dataclass(frozen=True)
class OnboardParameters:
    """Everything the onboard law needs, in SI units.

    L: (6, 3) discrete observer gains per channel (x, y, z, roll, pitch, yaw); Ts [s];
    Kp [1/s^2], Kd [1/s] (6 each); structure; tilt_limit [rad]; W: (6, n_u) guard-frame
    wrench per newton of thrust; f_min, f_max [N]; guard_mass [kg]; guard_inertia (3, 3)
    [kg m^2]; position_range [m]; rate_limit (6) [m/s, rad/s]; x3_limit (6) [N, N m];
    tilt_filter_bandwidth w_f [rad/s]; innovation_limit (6) per step [m, rad];
    dt_max_factor (dt_max = this x Ts); allocation_passes, allocation_refine
    (:func:`allocate_bounded`); soft_force_weight: weight of the x-force row (target 0)
    in the cascaded allocation.
    """

    L: np.ndarray
    Ts: float
    Kp: np.ndarray
    Kd: np.ndarray
    structure: Structure
    tilt_limit: float
    W: np.ndarray
    f_min: np.ndarray
    f_max: np.ndarray
    guard_mass: float
    guard_inertia: np.ndarray
    position_range: float = 10.0
    rate_limit: tuple[float, ...] = (20.0, 20.0, 20.0, 50.0, 50.0, 50.0)
    x3_limit: tuple[float, ...] | None = None
    tilt_filter_bandwidth: float = 5.0
    filtered_compensation: tuple[bool, ...] = (True, True, False, True, True, True)
    innovation_limit: tuple[float, ...] = (0.002, 0.002, 0.002, 0.035, 0.035, 0.035)
    dt_max_factor: float = 10.0
    allocation_passes: int = 3
    allocation_refine: int = 10
    soft_force_weight: float = 0.1

    @property
    def dt_max(self) -> float:
        return self.dt_max_factor * self.Ts

    def x3_limits(self) -> np.ndarray:
        """Twice the largest force and moment the thrusters can make (or ``x3_limit``)."""
        if self.x3_limit is not None:
            return np.asarray(self.x3_limit, float)
        span = np.abs(self.W) @ np.maximum(np.abs(self.f_min), np.abs(self.f_max))
        return 2.0 * np.concatenate([np.full(3, span[:3].max()), np.full(3, span[3:].max())])

    @staticmethod
    def from_design(
        design: dict[str, Any], W: np.ndarray, f_min: np.ndarray, f_max: np.ndarray, guard: Any
    ) -> OnboardParameters:
        """From design.json content, the thrusters' wrench matrix and limits, and the
        guard's config section (mass, inertia)."""
        ctrl = design["controller"]
        return OnboardParameters(
            L=np.array([ch["discrete"]["L"] for ch in design["observer"]], float),
            Ts=float(design["sample_time"]),
            Kp=np.asarray(ctrl["Kp"], float),
            Kd=np.asarray(ctrl["Kd"], float),
            structure=Structure(ctrl["structure"]),
            tilt_limit=float(design["spec"]["tilt"]),
            tilt_filter_bandwidth=float(design["spec"]["attitude_bandwidth"]) / 4,
            W=np.asarray(W, float),
            f_min=np.asarray(f_min, float),
            f_max=np.asarray(f_max, float),
            guard_mass=float(guard.mass),
            guard_inertia=np.asarray(guard.inertia, float),  # the config stores 3x3
        )


@dataclass(frozen=True)
class OnboardLaw:
    """``thrust``, ``observe`` (module docstring), both in one ``tick``, and the parameters."""

    thrust: ca.Function
    observe: ca.Function
    tick: ca.Function  # thrust, then observe with that thrust: (xhat, ref, y, valid, dt) -> u, xhat_next, status
    # the pieces of thrust that the firmware runs (pre, refine x allocation_refine, post)
    thrust_pre: ca.Function
    thrust_refine: ca.Function
    thrust_post: ca.Function
    params: OnboardParameters

    def initial_estimate(self, y: np.ndarray, x3: np.ndarray) -> np.ndarray:
        """xhat at start-up: the pose measured, rates zero, the disturbance ``x3`` (the
        trim's x_3*, what the firmware's init uses)."""
        x3 = np.asarray(x3, float)
        return np.concatenate([np.asarray(y, float), np.zeros(NG), x3, x3])


def _wrap(a: Any) -> Any:
    return ca.atan2(ca.sin(a), ca.cos(a))


def _is_finite(v: Any) -> Any:
    """1 where v is a finite number: NaN fails v == v, +-Inf fails |v| < 1e30."""
    return ca.logic_and(v == v, ca.fabs(v) < 1e30)


def ldl_solve(A: Any, b: Any) -> Any:
    """x with A x = b for symmetric positive definite A, by A = L D L^T: no square root
    (the ESP32 computes them in software), n divisions."""
    n = A.shape[0]
    L: list[list[Any]] = [[0] * n for _ in range(n)]
    D: list[Any] = [0] * n
    inv: list[Any] = [0] * n
    for j in range(n):
        s = A[j, j]
        for k in range(j):
            s = s - L[j][k] * L[j][k] * D[k]
        D[j] = s
        inv[j] = 1 / s
        for i in range(j + 1, n):
            t = A[i, j]
            for k in range(j):
                t = t - L[i][k] * L[j][k] * D[k]
            L[i][j] = t * inv[j]
    y: list[Any] = [0] * n
    for i in range(n):
        t = b[i]
        for k in range(i):
            t = t - L[i][k] * y[k]
        y[i] = t
    x: list[Any] = [0] * n
    for i in range(n - 1, -1, -1):
        t = y[i] * inv[i]
        for k in range(i + 1, n):
            t = t - L[k][i] * x[k]
        x[i] = t
    return ca.vertcat(*x)


@dataclass(frozen=True)
class BoundedAllocation:
    """Thrusts f within [lo, hi] with W f close to w (module docstring), in three SX pieces
    so that the firmware runs the refinement as a loop (one step's code, ``refine`` times):

    - :meth:`initial` (w -> f_0, w_s): the rows of W scaled to unit norm (forces and
      moments then weigh alike and W W^T is well conditioned in single precision), times
      ``weights`` (a soft row: a small weight), then ``passes`` of the redistributed
      pseudo-inverse (LDL^T solves), clipped;
    - :meth:`refine_step` (f, w_s -> f): one projected-gradient step
      f <- clip(f - W_s^T (W_s f - w_s) / sigma_max^2) on the scaled least squares;
    - :meth:`__call__`: both, ``refine`` steps.

    On the paper's layout (2,000 random wrenches, tests/test_onboard.py) the residual is
    within 5e-3 of bounded least squares (BVLS), and exact when the wrench is reachable
    and the last pass within limits.
    """

    W: np.ndarray
    lo: np.ndarray
    hi: np.ndarray
    passes: int = 3
    weights: np.ndarray | None = None

    @property
    def scale(self) -> np.ndarray:
        s = 1.0 / np.linalg.norm(self.W, axis=1)
        return s * np.asarray(self.weights, float) if self.weights is not None else s

    @property
    def Ws(self) -> np.ndarray:
        return np.asarray(self.W, float) * self.scale[:, None]

    def initial(self, w: Any) -> tuple[Any, Any]:
        Ws = self.Ws
        nr, n = Ws.shape
        ws = w * ca.DM(self.scale)
        lo, hi = ca.DM(self.lo), ca.DM(self.hi)
        free: Any = ca.SX.ones(n)
        fixed: Any = ca.SX.zeros(n)
        f: Any = None
        for p in range(self.passes + 1):
            Wf = ca.mtimes(ca.DM(Ws), ca.diag(free))
            # ridge 1e-5 (rows of unit norm): above single precision's eps, so a row whose
            # thrusters are all fixed stays solvable in float too
            lam = ldl_solve(Wf @ Wf.T + 1e-5 * ca.DM.eye(nr), ws - ca.DM(Ws) @ fixed)
            f = fixed + free * (Wf.T @ lam)
            if p == self.passes:
                break
            above, below = f > hi, f < lo
            fixed = ca.if_else(above, hi, ca.if_else(below, lo, fixed))
            free = free * (1 - ca.logic_or(above, below))
        return ca.fmin(ca.fmax(f, lo), hi), ws

    def refine_step(self, f: Any, ws: Any) -> Any:
        Ws = self.Ws
        G = ca.DM(Ws.T / np.linalg.svd(Ws, compute_uv=False)[0] ** 2)
        return ca.fmin(ca.fmax(f - G @ (ca.DM(Ws) @ f - ws), ca.DM(self.lo)), ca.DM(self.hi))

    def __call__(self, w: Any, refine: int) -> Any:
        f, ws = self.initial(w)
        for _ in range(refine):
            f = self.refine_step(f, ws)
        return f


def allocate_bounded(
    W: np.ndarray,
    w: Any,
    lo: np.ndarray,
    hi: np.ndarray,
    passes: int = 3,
    refine: int = 10,
    weights: np.ndarray | None = None,
) -> Any:
    """:class:`BoundedAllocation` in one SX expression."""
    return BoundedAllocation(np.asarray(W, float), np.asarray(lo), np.asarray(hi), passes, weights)(w, refine)


def onboard_law(model: Model, design: dict[str, Any], es: ExtendedStateModel | None = None) -> OnboardLaw:
    """The law the firmware runs for ``model`` and ``design`` (design.json): the one
    definition the simulator and the code generator share. ``es``: the model's
    extended-state model when the caller has it already."""
    from aerobat.symbolic.thrusters import wrench_matrix

    cfg = model.config
    lo = np.array([t.f_min for t in cfg.thrusters])
    hi = np.array([t.f_max for t in cfg.thrusters])
    params = OnboardParameters.from_design(design, wrench_matrix(cfg), lo, hi, cfg.guard)
    return build_onboard_law(es or extended_state_model(model), params)


def build_onboard_law(es: ExtendedStateModel, params: OnboardParameters) -> OnboardLaw:
    """Build ``thrust`` and ``observe`` (module docstring) from the extended-state model."""
    P = params
    xhat = ca.SX.sym("xhat", NX)
    x1, x2, x3, xbar = xhat[:NG], xhat[NG : 2 * NG], xhat[2 * NG : 3 * NG], xhat[3 * NG :]
    ref = ca.SX.sym("ref", 3 * NG)
    r, dr, ddr = ref[:NG], ref[NG : 2 * NG], ref[2 * NG :]
    use_bar = P.filtered_compensation
    x3_used = ca.vertcat(*[xbar[k] if use_bar[k] else x3[k] for k in range(NG)])
    comp = es.g1(x1, x2) + es.g3(x1) @ x3_used  # generalized drift and disturbance [m/s^2, rad/s^2]
    Kp, Kd = ca.DM(P.Kp), ca.DM(P.Kd)
    R = rot_zyx(x1[3:])
    E = euler_rate_to_body_omega(x1[3:])
    J = ca.DM(P.guard_inertia)
    u0_pos = ddr[:3] - Kp[:3] * (x1[:3] - r[:3]) - Kd[:3] * (x2[:3] - dr[:3])
    F = P.guard_mass * (u0_pos - comp[:3])  # world-frame force the translation asks for [N]
    if P.structure is Structure.CASCADED:
        # tilt the guard's z axis onto F (in the yaw-aligned frame), collective along z
        yaw = r[5]
        cy, sy = ca.cos(yaw), ca.sin(yaw)
        Fy = ca.vertcat(cy * F[0] + sy * F[1], -sy * F[0] + cy * F[1], F[2])
        n = Fy / ca.fmax(ca.norm_2(Fy), 1e-6)
        roll_d = ca.fmin(ca.fmax(ca.asin(ca.fmin(ca.fmax(-n[1], -1), 1)), -P.tilt_limit), P.tilt_limit)
        pitch_d = ca.fmin(ca.fmax(ca.atan2(n[0], ca.fmax(n[2], 1e-6)), -P.tilt_limit), P.tilt_limit)
        eta_d = ca.vertcat(roll_d, pitch_d, r[5])
        # lift and the three moments; plus the x force with a small weight and target 0:
        # the side thrusters push forward only, so without it the allocation may fire both
        # against each other (a null direction of the four rows: same yaw moment, a
        # forward force the law did not ask for)
        rows = [0, 2, 3, 4, 5]
    else:
        eta_d = r[3:]
        rows = list(range(6))
    e_att = x1[3:] - eta_d
    e_att[2] = _wrap(e_att[2])
    u0_att = ddr[3:] - Kp[3:] * e_att - Kd[3:] * (x2[3:] - dr[3:])
    # generalized moments on the Euler angles tau = E^T J E (u0 - comp); the body-frame
    # moment that makes them is E^-T tau = J E (u0 - comp) (no solve)
    M_body = J @ (E @ (u0_att - comp[3:]))
    if P.structure is Structure.CASCADED:
        lift = ca.dot(F, R[:, 2])
        wrench = ca.vertcat(0, 0, lift, M_body)
    else:
        wrench = ca.vertcat(R.T @ F, M_body)
    wrench_rows = wrench[rows]
    lo, hi = P.f_min, P.f_max
    weights = np.array([P.soft_force_weight, 1, 1, 1, 1]) if P.structure is Structure.CASCADED else None
    alloc = BoundedAllocation(P.W[rows], lo, hi, P.allocation_passes, weights)
    f0, ws = alloc.initial(wrench_rows)
    n_u, n_r = P.W.shape[1], len(rows)
    pre_out = ca.cse(ca.vertcat(f0, ws))  # one CSE pass (g_1 and g_3 share the trigonometry)
    pre = ca.Function("aerobat_thrust_pre", [xhat, ref], [pre_out[:n_u], pre_out[n_u:]], ["xhat", "ref"], ["f", "ws"])
    f_s, ws_s = ca.SX.sym("f", n_u), ca.SX.sym("ws", n_r)
    refine = ca.Function("aerobat_thrust_refine", [f_s, ws_s], [alloc.refine_step(f_s, ws_s)], ["f", "ws"], ["f_next"])
    ok = ca.SX(1)
    for k in range(n_u):
        ok = ca.logic_and(ok, _is_finite(f_s[k]))
    post = ca.Function(
        "aerobat_thrust_post",
        [f_s],
        [ca.if_else(ok, f_s, ca.DM(lo)), ca.if_else(ok, 0, STATUS_THRUST_FALLBACK)],
        ["f"],
        ["u", "status"],
    )
    # the composition (what the firmware's loop computes), for Python
    fk, wk = pre(xhat, ref)
    for _ in range(P.allocation_refine):
        fk = refine(fk, wk)
    u, status_t = post(fk)
    thrust = ca.Function("aerobat_thrust", [xhat, ref], [u, status_t], ["xhat", "ref"], ["u", "status"])

    # --- observer -----------------------------------------------------------------
    u_in = ca.SX.sym("u", n_u)
    y = ca.SX.sym("y", NG)
    valid = ca.SX.sym("valid", NG)
    dt = ca.SX.sym("dt")
    dt_ok = ca.logic_and(dt > 0, dt <= P.dt_max)  # False for NaN
    h = ca.if_else(dt > P.dt_max, P.dt_max, ca.if_else(dt > 0, dt, 0.0))
    a = es.g1(x1, x2) + es.g2(x1) @ u_in + es.g3(x1) @ x3
    x1p = x1 + h * x2 + (h * h / 2) * a
    x2p = x2 + h * a
    innov = y - x1
    innov[5] = _wrap(innov[5])
    rng = ca.DM([P.position_range] * 3 + [np.pi] * 3)
    use = ca.SX.zeros(NG)
    for k in range(NG):
        use[k] = ca.logic_and(ca.logic_and(valid[k] > 0.5, _is_finite(y[k])), ca.fabs(y[k]) <= rng[k])
    rejected = ca.SX(0)
    for k in range(NG):
        rejected = ca.logic_or(rejected, ca.logic_not(use[k]))
    for k in range(NG):  # if_else, not a product: NaN * 0 is NaN
        innov[k] = ca.if_else(use[k], innov[k], 0.0)
    ilim = ca.DM(P.innovation_limit)
    jump = ca.SX.zeros(NG)
    limited = ca.SX(0)
    for k in range(NG):
        jump[k] = ca.fabs(innov[k]) > ilim[k]
        limited = ca.logic_or(limited, jump[k])
    Lm = ca.DM(P.L)
    x1n, x2n, x3n = ca.SX(x1p), ca.SX(x2p), ca.SX(x3)
    for k in range(NG):
        # a jump re-anchors the pose on the measurement and leaves x2, x3 alone
        x1n[k] = ca.if_else(jump[k], x1p[k] + innov[k], x1p[k] + Lm[k, 0] * innov[k])
        x2n[k] = ca.if_else(jump[k], x2p[k], x2p[k] + Lm[k, 1] * innov[k])
        x3n[k] = ca.if_else(jump[k], x3[k], x3[k] + Lm[k, 2] * innov[k])
        # coasting (no usable measurement): the disturbance's wingbeat oscillation cannot be
        # followed blind, so predict with its low-passed mean, not a value frozen at a
        # random phase of the oscillation (that drifted the position estimate by 19 mm in
        # 150 ms of dropout)
        x3n[k] = ca.if_else(use[k], x3n[k], xbar[k])
    af = h * P.tilt_filter_bandwidth / (1 + h * P.tilt_filter_bandwidth)
    xbarn = xbar + af * (x3 - xbar)
    nxt = ca.vertcat(x1n, x2n, x3n, xbarn)
    x3lim = P.x3_limits()
    lim = ca.DM(np.concatenate([np.asarray(rng).ravel(), P.rate_limit, x3lim, x3lim]))
    # a NaN that slipped in (through u) is reset to zero, everything else clamped
    finite = ca.SX.zeros(NX)
    for k in range(NX):
        finite[k] = _is_finite(nxt[k])
    safe = ca.SX(nxt)
    for k in range(NX):
        safe[k] = ca.if_else(finite[k], nxt[k], 0.0)
    clamped = ca.fmin(ca.fmax(safe, -lim), lim)
    was_clamped = ca.SX(0)
    for k in range(NX):
        was_clamped = ca.logic_or(was_clamped, ca.logic_or(clamped[k] != nxt[k], ca.logic_not(finite[k])))
    status_o = (
        ca.if_else(rejected, STATUS_MEASUREMENT_REJECTED, 0)
        + ca.if_else(dt_ok, 0, STATUS_DT_OUT_OF_RANGE)
        + ca.if_else(was_clamped, STATUS_ESTIMATE_CLAMPED, 0)
        + ca.if_else(limited, STATUS_INNOVATION_LIMITED, 0)
    )
    out_o = ca.cse(ca.vertcat(clamped, status_o))
    observe = ca.Function(
        "aerobat_observe",
        [xhat, u_in, y, valid, dt],
        [out_o[:NX], out_o[NX]],
        ["xhat", "u", "y", "valid", "dt"],
        ["xhat_next", "status"],
    )
    # one call per control period: thrust from the current estimate, then the update
    yk, vk, dtk = ca.SX.sym("y", NG), ca.SX.sym("valid", NG), ca.SX.sym("dt")
    uk, st_t = thrust(xhat, ref)
    xn, st_o = observe(xhat, uk, yk, vk, dtk)
    out_k = ca.cse(ca.vertcat(uk, xn, st_o + st_t))  # thrust and observe share subexpressions
    nu_k = uk.numel()
    tick = ca.Function(
        "aerobat_tick",
        [xhat, ref, yk, vk, dtk],
        [out_k[:nu_k], out_k[nu_k : nu_k + NX], out_k[nu_k + NX]],
        ["xhat", "ref", "y", "valid", "dt"],
        ["u", "xhat_next", "status"],
    )
    return OnboardLaw(thrust, observe, tick, pre, refine, post, P)
