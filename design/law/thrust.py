"""``thrust(xhat, ref) -> u, status``: the ESO-compensated controller of the onboard law
(package :mod:`aerobat.design.law`), with the allocation in the three pieces the firmware
runs (``pre``, ``step`` at most n times, ``post``)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from aerobat.design.controller import Structure
from aerobat.design.extended_state import ExtendedStateModel
from aerobat.design.law.allocation import BoundedAllocation, flat
from aerobat.design.law.ops import odd, odd_polynomial, shared_function, sin_cos, wrap
from aerobat.design.law.parameters import STATUS_THRUST_FALLBACK, YAW_REFERENCE_RANGE, OnboardParameters
from aerobat.design.law.state import NG, NX, unpack
from aerobat.design.simplify import rotation
from aerobat.symbolic import coordinates as co
from aerobat.symbolic.spatial import euler_rate_to_body_omega


@dataclass(frozen=True)
class ThrustFunctions:
    """``thrust`` (xhat, ref) -> (u, status), and its pieces (the allocation's, see
    :class:`~aerobat.design.law.allocation.BoundedAllocation`): ``pre`` (xhat, ref) ->
    (f, free, ws, done, ok, set); ``step`` (f, free, ws, m) -> (f_next, free_next, done,
    set_next), at most ``allocation.iterations`` times (the firmware stops at ``done``; m:
    the set's solve gain, from ``allocation.table()`` in the firmware, whose row ``set``
    is, sum 2^j free_j: the index comes out of the generated code, no loop over the flags
    in C); ``post`` (f, ok) -> (u, status). The firmware runs ``step`` as C written for
    the layout (codegen/allocation_c.py: the same operations, with branches where ``step``
    selects).
    ``integrate`` (xhat, ref) -> xint_next: the tracking error's integral after this period
    (conditional integration within ``integral_band``, clamped to ``integral_limit``)."""

    thrust: ca.Function
    pre: ca.Function
    step: ca.Function
    post: ca.Function
    allocation: BoundedAllocation
    integrate: ca.Function


def set_index(free: ca.SX) -> ca.SX:
    """The index of a free set in ``allocation.table()``: sum 2^j free_j (0/1 flags; exact
    in float up to 2^24)."""
    out = ca.SX(0)
    for j in range(free.numel()):
        out = out + 2.0**j * free[j]
    return out


def tilt(x: Any, limit: float, forward: Any, inverse: Any, library: Any, domain: float | None) -> Any:
    """inverse(x) limited to +-``limit`` [rad] (``inverse`` asin or atan: odd and
    increasing; ``forward`` its inverse, sin or tan). The same as clipping x to
    +-forward(limit) first, so on that range an odd polynomial
    (:func:`~aerobat.design.law.ops.odd_polynomial`, within 1e-8 rad) replaces the library
    call (asinf and atanf: a rational approximation each, with a division, about 45
    instructions on the Cortex-M4F, and the division a software one on the ESP32); a
    NaN x gives -limit either way (C99 fmax). Where no polynomial of at most 8 terms is
    within 1e-8 (limits beyond about 0.7 rad) the library function is kept, x first
    clipped to +-``domain`` (asin's, 1; None: no clip)."""
    coefficients = odd_polynomial(inverse, float(forward(limit)))
    if coefficients is not None:
        edge = float(forward(limit))
        return odd(ca.fmin(ca.fmax(x, -edge), edge), coefficients)
    if domain is not None:
        x = ca.fmin(ca.fmax(x, -domain), domain)
    return ca.fmin(ca.fmax(library(x), -limit), limit)


def build_thrust(es: ExtendedStateModel, P: OnboardParameters) -> ThrustFunctions:
    """The thrust law (package docstring) from the extended-state model and the parameters."""
    xhat = ca.SX.sym("xhat", NX)
    x1, x2, x3, xbar, xint = unpack(xhat)
    ref = ca.SX.sym("ref", 3 * NG)
    r, dr, ddr = ref[:NG], ref[NG : 2 * NG], ref[2 * NG :]
    cascaded = P.structure is Structure.CASCADED
    use_bar = P.filtered_compensation
    x3_used = ca.vertcat(*[xbar[k] if use_bar[k] else x3[k] for k in range(NG)])
    comp = es.g1(x1, x2) + es.g3(x1) @ x3_used  # generalized drift and disturbance [m/s^2, rad/s^2]
    Kp, Kd, Ki = ca.DM(P.Kp), ca.DM(P.Kd), ca.DM(P.Ki)
    pos, att = co.GUARD_POSITION, co.GUARD_ATTITUDE
    # the attitude's sines and cosines from the half-angle polynomials (ops.sin_cos, valid
    # on the estimate's clamped |angle| <= pi; no library call, no data-dependent path)
    sc = [sin_cos(x1[att][k]) for k in range(3)]
    s_eta, c_eta = ca.vertcat(*[v[0] for v in sc]), ca.vertcat(*[v[1] for v in sc])
    R = rotation(s_eta, c_eta)
    E = euler_rate_to_body_omega(x1[att], (s_eta, c_eta))
    J = ca.DM(P.guard_inertia)
    e_pos = x1[pos] - r[pos]
    u0_pos = ddr[pos] - Kp[pos] * e_pos - Kd[pos] * (x2[pos] - dr[pos]) - Ki[pos] * xint[pos]
    F = P.guard_mass * (u0_pos - comp[pos])  # world-frame force the translation asks for [N]
    # the yaw reference within +-YAW_REFERENCE_RANGE, then wrapped to [-pi, pi): the
    # trigonometry's cost stays that of its fast range (a huge argument takes the slow
    # range reduction); beyond the range, or not finite, the thrusts fall back (bit 8)
    yaw_raw = r[co.GUARD_YAW]
    yaw_ok = ca.fabs(yaw_raw) <= YAW_REFERENCE_RANGE  # false for NaN
    yaw = wrap(ca.fmin(ca.fmax(yaw_raw, -YAW_REFERENCE_RANGE), YAW_REFERENCE_RANGE))
    if cascaded:
        # tilt the guard's z axis onto F (in the yaw-aligned frame), collective along z
        sy, cy = sin_cos(yaw)  # the wrapped yaw reference: |yaw| <= pi
        Fy = ca.vertcat(cy * F[0] + sy * F[1], -sy * F[0] + cy * F[1], F[2])
        # the unit vector n = Fy / N: roll = asin(-n_y), pitch = atan2(n_x, max(n_z, 1e-6))
        # = atan(F_x / max(F_z, 1e-6 N)) (the same for N > 0; atan of the quotient is
        # what atan2 does for a positive second argument, without its quadrant logic)
        N = ca.fmax(ca.norm_2(Fy), 1e-6)
        roll_d = tilt(-Fy[1] * (1 / N), P.tilt_limit, np.sin, np.arcsin, ca.asin, 1.0)
        pitch_d = tilt(Fy[0] / ca.fmax(Fy[2], 1e-6 * N), P.tilt_limit, np.tan, np.arctan, ca.atan, None)
        eta_d = ca.vertcat(roll_d, pitch_d, yaw)
        # lift and the three moments; plus the x force with a small weight and target 0:
        # the side thrusters push forward only, so without it the allocation may fire both
        # against each other (a null direction of the four rows: same yaw moment, a
        # forward force the law did not ask for)
        rows = [co.WRENCH_FX, co.WRENCH_FZ, *co.WRENCH_MOMENT]
    else:
        eta_d = ca.vertcat(*[yaw if c == co.GUARD_YAW else r[c] for c in att])
        rows = list(range(co.NW))
    e_att = x1[att] - eta_d
    yaw_k = att.index(co.GUARD_YAW)  # the yaw entry of the attitude error: wrapped
    e_att[yaw_k] = wrap(e_att[yaw_k])
    u0_att = ddr[att] - Kp[att] * e_att - Kd[att] * (x2[att] - dr[att])
    # generalized moments on the Euler angles tau = E^T J E (u0 - comp); the body-frame
    # moment that makes them is E^-T tau = J E (u0 - comp) (no solve)
    M_body = J @ (E @ (u0_att - comp[att]))
    if cascaded:
        lift = ca.dot(F, R[:, 2])
        wrench = ca.vertcat(0, 0, lift, M_body)
    else:
        wrench = ca.vertcat(R.T @ F, M_body)
    wrench_rows = wrench[rows]
    lo, hi = P.f_min, P.f_max
    weights = np.array([P.soft_force_weight if k == co.WRENCH_FX else 1.0 for k in rows]) if cascaded else None
    alloc = BoundedAllocation(P.W[rows], lo, hi, weights)
    f0, free0, ws, done0, ok = alloc.initial(wrench_rows)
    # flags as products (allocation.step): ok and yaw_ok; done0 or not yaw_ok
    ok = ok * yaw_ok
    done0 = 1 - yaw_ok * (1 - done0)
    n_u, n_r = P.W.shape[1], len(rows)
    # one CSE pass (g_1 and g_3 share the trigonometry)
    pre = shared_function(
        "aerobat_thrust_pre",
        [xhat, ref],
        [f0, free0, ws, done0, ok, set_index(free0)],
        ["xhat", "ref"],
        ["f", "free", "ws", "done", "ok", "set"],
    )
    f_s, free_s, ws_s = ca.SX.sym("f", n_u), ca.SX.sym("free", n_u), ca.SX.sym("ws", n_r)
    m_s = ca.SX.sym("m", n_u * n_r)
    f1, free1, done1 = alloc.step(f_s, free_s, ws_s, m_s)
    step = shared_function(
        "aerobat_thrust_step",
        [f_s, free_s, ws_s, m_s],
        [f1, free1, done1, set_index(free1)],
        ["f", "free", "ws", "m"],
        ["f_next", "free_next", "done", "set_next"],
    )
    # the solve gain of a free set: the firmware reads it from alloc.table()
    solve_gain = ca.Function("aerobat_thrust_solve_gain", [free_s], [flat(alloc.solve_gain(free_s))])
    ok_s = ca.SX.sym("ok")
    # the thrusts are finite and within the limits by construction: every iterate of the
    # allocation is a clip fmin(fmax(., lo), hi), which gives lo for NaN (C99 fmin/fmax
    # return the other argument, CasADi's and the generated C's alike); the fallback is
    # the wrench's and the yaw reference's (ok)
    good = ok_s > 0.5
    post = ca.Function(
        "aerobat_thrust_post",
        [f_s, ok_s],
        [ca.if_else(good, f_s, ca.DM(lo)), ca.if_else(good, 0, STATUS_THRUST_FALLBACK)],
        ["f", "ok"],
        ["u", "status"],
    )
    # the composition for Python: all the steps (one after done changes nothing)
    fk, freek, wk, _, okk, _ = pre(xhat, ref)
    for _ in range(alloc.iterations):
        fk, freek, _, _ = step(fk, freek, wk, solve_gain(freek))
    u, status_t = post(fk, okk)
    thrust = ca.Function("aerobat_thrust", [xhat, ref], [u, status_t], ["xhat", "ref"], ["u", "status"])
    # the integral of the position error, conditional on |e| < integral_band (a NaN error
    # fails the test: nothing is integrated), clamped; zero on the angles
    lim = ca.DM(P.integral_limits())
    xint_next = ca.SX.zeros(NG)
    for j, k in enumerate(pos):
        inside = ca.fabs(e_pos[j]) < P.integral_band
        xint_next[k] = ca.fmin(ca.fmax(xint[k] + ca.if_else(inside, P.Ts * e_pos[j], 0.0), -lim[k]), lim[k])
    integrate = ca.Function("aerobat_integrate", [xhat, ref], [xint_next], ["xhat", "ref"], ["xint_next"])
    return ThrustFunctions(thrust, pre, step, post, alloc, integrate)
