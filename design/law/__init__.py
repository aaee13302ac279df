"""The law that runs on the guard's flight controller, as CasADi Functions.

Modules: :mod:`~aerobat.design.law.state` (the estimate's table),
:mod:`~aerobat.design.law.parameters`, :mod:`~aerobat.design.law.thrust`,
:mod:`~aerobat.design.law.observe`, :mod:`~aerobat.design.law.allocation`; the g they
evaluate: :mod:`aerobat.design.simplify`. The design's optional swing damper, which adds to the
reference in front of the law (in Python, in double, and in the component as its own C module
``aerobat_swing``, not a CasADi Function): :mod:`~aerobat.design.law.swing`.

Two functions, evaluated once per control period T_s (the simulation calls them, the code
generator exports them as single-precision C):

``thrust(xhat, ref) -> u, status``
    The ESO-compensated controller (paper Eq. 19 completed, docs/design.md, "Observer and
    controller"; structure from the allocation rank, see :mod:`aerobat.design.controller`): u_0 = r'' - K_p (xhat_1 - r)
    - K_d (xhat_2 - r') - K_i z, the compensation g_1(xhat_1, xhat_2) + g_3(xhat_1) xhat_3, and the
    allocation of the resulting guard-frame wrench within [f_min, f_max].
    xhat = [xhat_1; xhat_2; xhat_3; xbar_3; z] (30: guard pose, its rates, the generalized
    disturbance, xbar_3 = xhat_3 low-passed at ``tilt_filter_bandwidth``, and z the
    integral of the position error, :mod:`aerobat.design.law.state`);
    ref = [r; r'; r''] (18). In the CASCADED structure the roll and pitch entries of r are
    ignored: they are the tilt the law chooses (limited to ``tilt_limit``).

    The compensation uses xbar_3 instead of xhat_3 on the channels of
    ``filtered_compensation`` (default: x, y, roll, pitch, yaw; not z). The wings' 5.5 Hz
    forces and moments cannot be cancelled within the thrust limits: the horizontal ones
    only by tilting the guard at 5.5 Hz, the pitching one by the lift thrusters that the
    hover already loads near their maximum. Compensating them unfiltered keeps a lift
    thruster at its limit much of the time, and the clipping biases the hover; the slow
    part only is fed forward, while the estimate itself stays certified and unfiltered
    (docs/observer.md, "Hover", has the measured effect).

``integrate(xhat, ref) -> z_next``
    The integral's update after the period, z += T_s (xhat_1 - r) on the positions while
    |xhat_1 - r| < ``integral_band``, clamped to ``integral_limit`` (the firmware's
    ``aerobat_thrust`` runs it; ``observe`` passes z through; ``tick`` has both).

``observe(xhat, u, y, valid, dt) -> xhat_next, status``
    The discrete extended-state observer (paper Eq. 17) in predictor form, the form the
    discrete LMI certifies: xhat_next = f_dt(xhat, u) + L (y - xhat_1), per channel
    L = [beta_1, beta_2, beta_3] of the discrete design, where f_dt is the exact
    discretisation of the chain with the model's accelerations evaluated at the estimate:
    a = g_1 + g_2 u + g_3 xhat_3, xhat_1 += dt xhat_2 + dt^2/2 a, xhat_2 += dt a.
    u is the thrust commanded over the period that ends now. The filter: xbar_3 +=
    a (xhat_3 - xbar_3), a = dt w_f / (1 + dt w_f) (backward Euler; by its series where that is
    within single precision, :func:`~aerobat.design.law.observe.filter_coefficient`).

The g it evaluates (:mod:`aerobat.design.simplify`, chosen by the spec's ``law_g``, recorded
with its check in design.json's ``law_g``): by default the simplified g on every channel
whose check passes, g_1 = g_1(x_1*, 0) and g_3 = diag g_3(x_1*) = g3_hat constant (the
nominal of the observer's LMI, which is then exactly the observer that runs), and g_2 =
T(eta) g_2(x_1*), the trim's g_2 carried to the estimated attitude by the rotation and
the Euler-rate map (on the default preset equal to the exact g_2: the guard's centre of
mass is its frame origin), g_2 u evaluated as T(eta) (C u) with the constant C and the
coefficients single precision cannot see dropped (:func:`aerobat.design.simplify.prune`)
and the sines and cosines of the estimated attitude from polynomials valid for angles
within +-pi, where the estimate is clamped (:func:`~aerobat.design.law.ops.sin_cos`, error
1.4e-8; an estimate passed in with an angle beyond gets a wrong but finite or restarted
update);
the exact g_1(xhat_1, xhat_2), g_2(xhat_1), g_3(xhat_1) rows on
the channels whose check fails, or everywhere with ``law_g = "exact"``. Why the
simplified g is certified: docs/observer.md, "Simplified g in the firmware".

Bad input (documented for the firmware, tested):

- a channel's correction is skipped (the observer predicts only, "coasts") when its valid
  flag is 0, its measurement is NaN or infinite, or the measurement is out of range
  (|position| > ``position_range``, |angle| > pi); status bit 1; while coasting, the
  channel's disturbance estimate is its low-passed mean xbar_3;
- dt is clamped to [0, ``dt_max``]; dt <= 0 or NaN predicts nothing (status bit 2),
  dt > dt_max predicts dt_max (status bit 2). The gains L are those of T_s;
- the estimate is kept within ``estimate_limits`` (positions and angles within the
  measurement range, rates within ``rate_limit``, disturbances within twice the wrench
  the thrusters can make); status bit 4 when clamping was needed. x_1, x_2 and x_3 are
  clamped; xbar_3 needs no clamp, its update being a convex combination of x_3 and
  itself (also in single precision: :data:`~aerobat.design.law.observe.FILTER_BOUND`), so
  it stays within its limits whenever the estimate passed in was within them (the
  firmware's own always is); a finite xbar_3 passed in beyond them decays at the filter's
  rate instead of being clamped. An estimate passed in
  with a NaN or infinite entry (the law's own never has one: measurements, dt and the
  estimate are bounded before they are used) restarts from zero, every entry but the
  integral z, status bit 4: the clamp's total move is NaN or infinite then (or beyond
  1e30). z passes through ``observe``: ``integrate`` clamps it (the firmware's
  ``aerobat_thrust`` runs it before ``aerobat_step``);
- thrusts are always finite and within [f_min, f_max]: a NaN or infinite entry anywhere in
  the wrench, or one beyond :data:`~aerobat.design.law.allocation.WRENCH_LIMIT` (10^6 in
  the allocation's row-scaled units, about N and N m: a million times what the thrusters
  can make), or a yaw reference that is not finite or beyond +-``YAW_REFERENCE_RANGE``
  (1000 rad), falls back to the thrusts at the lower limits (status bit 8). Within that
  range the yaw reference is wrapped to [-pi, pi) before the trigonometry.

The innovation of the yaw channel is wrapped to [-pi, pi) (:func:`~aerobat.design.law.ops.wrap`:
one floor, a cost that does not depend on the angle). Each channel's innovation is
compared with ``innovation_limit`` (status bit 16 when exceeded): far beyond the certified
estimation error plus the noise in normal operation (it never acts there), a larger
innovation is a jump (the measurement coming back after a dropout, after the estimate
coasted): the pose estimate is re-anchored on the measurement and the rate and
disturbance estimates are left alone, instead of a kick through the 1e2-1e3 gains that
winds up x_3.

Allocation (:class:`~aerobat.design.law.allocation.BoundedAllocation`): the exact optimum
of the row-scaled bounded least squares with a ridge of 1e-10 (strictly convex: one
optimum, that of bounded-variable least squares, BVLS, with the least-norm thrusts where W
has a null direction), by a primal active-set
method: the unconstrained optimum (a constant matrix, no division) clipped, then at most
n (the number of thrusters) active-set steps, each one LDL^T solve on the rows, that fix
the first thruster to reach a limit or release one whose multiplier has the wrong sign.
The thrusts are within limits after every step; the firmware stops at the step that
finds the optimum, so the typical period runs one or two steps and the worst case n.
Tests compare it with BVLS (scipy) and check the bound.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import casadi as ca
import numpy as np

from aerobat.design.extended_state import ExtendedStateModel, extended_state_model
from aerobat.design.law.allocation import BoundedAllocation, allocate_bounded
from aerobat.design.law.observe import build_observe
from aerobat.design.law.ops import shared_function
from aerobat.design.law.parameters import (
    STATUS_DT_OUT_OF_RANGE,
    STATUS_ESTIMATE_CLAMPED,
    STATUS_INNOVATION_LIMITED,
    STATUS_MEASUREMENT_REJECTED,
    STATUS_THRUST_FALLBACK,
    YAW_REFERENCE_RANGE,
    OnboardParameters,
)
from aerobat.design.law.state import NG, NX, block, pack
from aerobat.design.law.thrust import build_thrust
from aerobat.design.simplify import law_model, simplified_g
from aerobat.symbolic import coordinates as co

if TYPE_CHECKING:
    from aerobat.design.artefacts import Design
    from aerobat.symbolic.model import Model

__all__ = [
    "NG",
    "NX",
    "STATUS_DT_OUT_OF_RANGE",
    "STATUS_ESTIMATE_CLAMPED",
    "STATUS_INNOVATION_LIMITED",
    "STATUS_MEASUREMENT_REJECTED",
    "STATUS_THRUST_FALLBACK",
    "YAW_REFERENCE_RANGE",
    "BoundedAllocation",
    "OnboardLaw",
    "OnboardParameters",
    "allocate_bounded",
    "build_onboard_law",
    "onboard_law",
]


@dataclass(frozen=True)
class OnboardLaw:
    """``thrust``, ``observe`` (module docstring), both in one ``tick``, and the parameters."""

    thrust: ca.Function
    observe: ca.Function
    tick: ca.Function  # thrust, then observe with that thrust: (xhat, ref, y, valid, dt) -> u, xhat_next, status
    # the pieces of thrust that the firmware runs (pre, step at most
    # allocation.iterations times with the solve matrices of allocation.table(), post)
    thrust_pre: ca.Function
    thrust_step: ca.Function
    thrust_post: ca.Function
    allocation: BoundedAllocation
    params: OnboardParameters
    # (xhat, ref) -> xint_next: the integral's update, which the firmware's aerobat_thrust runs
    integrate: ca.Function

    def next_estimate(self, xhat: Any, ref: Any, u: Any, y: Any, valid: Any, dt: float) -> tuple[np.ndarray, int]:
        """(xhat_next, observe's status) after a period that commanded ``u``: what the
        firmware's aerobat_thrust (the integral) then aerobat_step (observe) leave in the
        state; with u = thrust(xhat, ref) it is ``tick``'s."""
        xn, st = self.observe(np.asarray(xhat, float), np.asarray(u, float), y, valid, dt)
        out = np.array(xn).ravel()
        out[block("xint")] = np.array(self.integrate(np.asarray(xhat, float), np.asarray(ref, float))).ravel()
        return out, int(st)

    def initial_estimate(self, y: np.ndarray, x3: np.ndarray) -> np.ndarray:
        """xhat at start-up: the pose measured, rates zero, the disturbance ``x3`` (the
        trim's x_3*, what the firmware's init uses), no integral yet."""
        x3 = np.asarray(x3, float)
        return pack(np.asarray(y, float), np.zeros(NG), x3, x3, np.zeros(NG))


def onboard_law(model: Model, design: Design, es: ExtendedStateModel | None = None) -> OnboardLaw:
    """The law the firmware runs for ``model`` and ``design``: the one
    definition the simulator and the code generator share. ``es``: the model's
    extended-state model when the caller has it already. The g it evaluates per channel
    is the design's choice (:attr:`~aerobat.design.artefacts.Design.g_uses`: the
    simplified g of :mod:`aerobat.design.simplify` where its check passed, else exact)."""
    from aerobat.symbolic.thrusters import wrench_matrix

    cfg = model.config
    lo = np.array([t.f_min for t in cfg.thrusters])
    hi = np.array([t.f_max for t in cfg.thrusters])
    params = OnboardParameters.from_design(design, wrench_matrix(cfg), lo, hi, cfg.guard)
    es = es or extended_state_model(model)
    x1_trim = design.trim.q_f[co.GUARD_IN_FREE]
    return build_onboard_law(law_model(es, simplified_g(es, x1_trim), design.g_uses), params)


def build_onboard_law(es: ExtendedStateModel, params: OnboardParameters) -> OnboardLaw:
    """Build ``thrust``, ``observe`` and ``tick`` (package docstring) from the extended-state model."""
    t = build_thrust(es, params)
    thrust, observe = t.thrust, build_observe(es, params)
    xhat = ca.SX.sym("xhat", NX)
    ref = ca.SX.sym("ref", 3 * NG)
    # one call per control period: thrust from the current estimate, then the update
    yk, vk, dtk = ca.SX.sym("y", NG), ca.SX.sym("valid", NG), ca.SX.sym("dt")
    uk, st_t = thrust(xhat, ref)
    xn, st_o = observe(xhat, uk, yk, vk, dtk)
    xi = block("xint")
    xn = ca.vertcat(xn[: xi.start], t.integrate(xhat, ref), xn[xi.stop :])  # the integral: thrust's update
    tick = shared_function(  # thrust and observe share subexpressions
        "aerobat_tick",
        [xhat, ref, yk, vk, dtk],
        [uk, xn, st_o + st_t],
        ["xhat", "ref", "y", "valid", "dt"],
        ["u", "xhat_next", "status"],
    )
    return OnboardLaw(thrust, observe, tick, t.pre, t.step, t.post, t.allocation, params, t.integrate)
