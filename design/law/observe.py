"""``observe(xhat, u, y, valid, dt) -> xhat_next, status``: the discrete extended-state
observer of the onboard law (package :mod:`aerobat.design.law`)."""

from __future__ import annotations

import casadi as ca
import numpy as np

from aerobat.design.extended_state import ExtendedStateModel
from aerobat.design.law.ops import shared_function, wrap
from aerobat.design.law.parameters import (
    STATUS_DT_OUT_OF_RANGE,
    STATUS_ESTIMATE_CLAMPED,
    STATUS_INNOVATION_LIMITED,
    STATUS_MEASUREMENT_REJECTED,
    OnboardParameters,
)
from aerobat.design.law.state import NG, NX, unpack
from aerobat.design.simplify import g2_times
from aerobat.symbolic import coordinates as co

#: the largest filter coefficient a = dt w_f / (1 + dt w_f) for which xbar_3 needs no clamp:
#: xbar_3 + a (x_3 - xbar_3) in single precision (three roundings, each by at most a factor
#: 1 + 2^-24) stays within [-l, l] when x_3 and xbar_3 are, for a (1 + 2^-24)^2 <= 1 (the
#: rounded difference and product are at most x_3 - xbar_3 and then x_3, the last rounding
#: is monotone and l a float); dt <= dt_max keeps a far below (0.09 on the preset)
FILTER_BOUND = 1.0 - 2.0**-22

#: the clamp's total move [SI units, summed over the entries] from which the estimate
#: restarts from zero: a NaN or infinite entry moves it that far (NaN compares false),
#: finite entries only when they are beyond their limits by 1e30 in total
RESTART_MOVE = 1e30


#: the largest relative error of the filter coefficient's series (:func:`filter_coefficient`):
#: 2^-24, the unit roundoff of single precision
FILTER_SERIES_ERROR = 2.0**-24
#: the most terms of the series before the division is kept instead
FILTER_SERIES_TERMS = 12


def filter_series_terms(x_max: float) -> int | None:
    """The number of terms n (even) of a = x - x^2 + x^3 - ... + (-1)^(n+1) x^n, the series of
    x / (1 + x), that is within :data:`FILTER_SERIES_ERROR` of it relative for 0 <= x <=
    ``x_max``: the series alternates with decreasing terms for x < 1, so the error after the
    x^n term is at most x^(n+1), x^n relative to a >= x / 2. None: more than
    :data:`FILTER_SERIES_TERMS` terms needed (x_max >= about 0.25), or x_max >= 1."""
    if not 0 <= x_max < 1:
        return None
    for n in range(2, FILTER_SERIES_TERMS + 1, 2):
        if 2 * x_max**n <= FILTER_SERIES_ERROR:
            return n
    return None


def filter_coefficient(x: ca.SX, x_max: float) -> ca.SX:
    """The backward-Euler filter coefficient a = x / (1 + x), x = dt w_f in [0, ``x_max``]:
    the series of :func:`filter_series_terms` in Horner form, x (1 - x (1 - x (...))), no
    division (a software one of about 170 cycles on the ESP32), where it is within single
    precision's rounding of the quotient; else the quotient. Ending on a negative term, the
    series is below the quotient in exact arithmetic, so a stays within the bound of
    :data:`FILTER_BOUND` that the quotient at x_max meets."""
    n = filter_series_terms(x_max)
    if n is None:
        return x / (1 + x)
    t: ca.SX = ca.SX(1)
    for _ in range(n - 1):
        t = 1 - x * t
    return x * t


def build_observe(es: ExtendedStateModel, P: OnboardParameters) -> ca.Function:
    """The observer (package docstring) from the extended-state model and the parameters.

    Written for the firmware's cost: comparisons on floats cost several instructions each
    in the generated C (compare, flag transfer, select, conversion), arithmetic one, so a
    flag (0 or 1) is used as a factor where the product is exact (0 x and 1 x of a finite
    x), and the checks over all channels or entries are one sum compared once."""
    xhat = ca.SX.sym("xhat", NX)
    x1, x2, x3, xbar, xint = unpack(xhat)
    n_u = P.W.shape[1]
    u_in = ca.SX.sym("u", n_u)
    y = ca.SX.sym("y", NG)
    valid = ca.SX.sym("valid", NG)
    dt = ca.SX.sym("dt")
    dt_ok = (dt > 0) * (dt <= P.dt_max)  # 0 for NaN; a product of flags is their and
    h = ca.fmin(ca.fmax(dt, 0.0), P.dt_max)  # C99 fmax: a NaN dt gives 0
    a = es.g1(x1, x2) + g2_times(es, x1, u_in) + es.g3(x1) @ x3
    x1p = x1 + h * x2 + (h * h / 2) * a
    x2p = x2 + h * a
    rng = ca.DM([P.position_range if co.guard_is_position(k) else np.pi for k in range(NG)])
    # y within range (C99 fmin/fmax: NaN gives -range), so the innovation is finite and a
    # flag times it is exact (CasADi pushes a product into a select, select(c, v) w ->
    # select(c, v w): each gain would cost one more select)
    y_in = ca.fmin(ca.fmax(y, -rng), rng)
    d = y_in - x1
    d[co.GUARD_YAW] = wrap(d[co.GUARD_YAW])
    ilim = ca.DM(P.innovation_limit)
    Lm = ca.DM(P.L)
    x1n, x2n, x3n = ca.SX(x1p), ca.SX(x2p), ca.SX(x3)
    n_used, n_kept = ca.SX(0), ca.SX(0)
    for k in range(NG):
        # usable: flagged valid and within range (y_in == y is false for NaN, +-Inf and
        # beyond the range)
        use = (valid[k] > 0.5) * (y_in[k] == y[k])
        innov = use * d[k]
        keep = ca.fabs(innov) <= ilim[k]  # 0: a jump (the innovation beyond its limit)
        corr = keep * innov  # the correction's innovation, 0 on a jump
        # a jump re-anchors the pose on the measurement (innov - corr = innov) and leaves
        # x2, x3 alone; each line is exactly the old select's result (0 x, 1 x, + 0 exact)
        x1n[k] = x1p[k] + Lm[k, 0] * corr + (innov - corr)
        x2n[k] = x2p[k] + Lm[k, 1] * corr
        # coasting (no usable measurement): the disturbance's wingbeat oscillation cannot be
        # followed blind, so predict with its low-passed mean, not a value frozen at a
        # random phase of the oscillation (that drifted the position estimate off during a
        # dropout; tests/verify/test_simulate.py runs the dropout scenario)
        x3n[k] = use * (x3[k] + Lm[k, 2] * corr) + (1 - use) * xbar[k]
        n_used += use
        n_kept += keep
    if P.dt_max * P.tilt_filter_bandwidth / (1 + P.dt_max * P.tilt_filter_bandwidth) > FILTER_BOUND:
        raise ValueError(
            f"dt_max x tilt_filter_bandwidth = {P.dt_max * P.tilt_filter_bandwidth:g}: the filter coefficient "
            f"must stay <= {FILTER_BOUND} (observe.FILTER_BOUND) for the unclamped xbar_3 to stay within its limits"
        )
    af = filter_coefficient(h * P.tilt_filter_bandwidth, P.dt_max * P.tilt_filter_bandwidth)
    xbarn = xbar + af * (x3 - xbar)
    nxt = ca.vertcat(x1n, x2n, x3n)
    x3lim = P.x3_limits()
    lim = ca.DM(np.concatenate([np.asarray(rng).ravel(), P.rate_limit, x3lim]))
    clamped = ca.fmin(ca.fmax(nxt, -lim), lim)  # C99 fmax: a NaN entry gives -lim (finite)
    # how far the clamp moved the estimate: 0 when nothing was clamped, NaN or +Inf when an
    # entry was not finite (then the estimate restarts from zero: possible only from an
    # estimate passed in that was not finite, never from the firmware's own state)
    moved = ca.sum1(ca.fabs(clamped - nxt))
    kept = moved < RESTART_MOVE  # 0: restart
    # xbar_3 is not clamped (FILTER_BOUND): within the limits when x_3 and xbar_3 were. A
    # NaN or infinite xbar_3 reaches x3n (0 NaN = NaN on a used channel, 1 NaN on the
    # others), so it restarts the estimate too; xbarn itself is then not finite, hence the
    # select (a product with the flag would keep the NaN)
    # the integral passes through: it is the thrust law's (integrate clamps it, and the
    # firmware's aerobat_thrust runs it before aerobat_step)
    xn = ca.vertcat(clamped * kept, ca.if_else(kept, xbarn, 0.0), xint)
    status_o = (
        STATUS_MEASUREMENT_REJECTED * (n_used < NG - 0.5)
        + STATUS_DT_OUT_OF_RANGE * (1 - dt_ok)
        + STATUS_ESTIMATE_CLAMPED * (moved != 0)
        + STATUS_INNOVATION_LIMITED * (n_kept < NG - 0.5)
    )
    return shared_function(
        "aerobat_observe",
        [xhat, u_in, y, valid, dt],
        [xn, status_o],
        ["xhat", "u", "y", "valid", "dt"],
        ["xhat_next", "status"],
    )
