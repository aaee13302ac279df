"""The onboard law (design/law/): allocation against BVLS, bad input, the tick."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest
from scipy.optimize import lsq_linear

from aerobat.design.extended_state import extended_state_model
from aerobat.design.law import (
    NX,
    STATUS_DT_OUT_OF_RANGE,
    STATUS_ESTIMATE_CLAMPED,
    STATUS_MEASUREMENT_REJECTED,
    STATUS_THRUST_FALLBACK,
    YAW_REFERENCE_RANGE,
    BoundedAllocation,
    OnboardParameters,
    allocate_bounded,
    build_onboard_law,
)
from aerobat.design.law.allocation import RIDGE, flat
from aerobat.design.law.observe import FILTER_BOUND, filter_coefficient, filter_series_terms
from aerobat.design.law.ops import ODD_POLYNOMIAL_ERROR, SIN_COS_ERROR, odd_polynomial, sin_cos, wrap
from aerobat.design.law.state import block
from aerobat.design.law.thrust import tilt
from aerobat.symbolic.thrusters import wrench_matrix


def _limits(cfg):
    return np.array([t.f_min for t in cfg.thrusters]), np.array([t.f_max for t in cfg.thrusters])


def _allocation_steps(alloc: BoundedAllocation, w: ca.SX) -> ca.Function:
    """w -> (f after the initial clip and after each of the n steps, done after each)."""
    f, free, ws, done, _ = alloc.initial(w)
    fs, dones = [f], [done]
    for _ in range(alloc.iterations):
        f, free, done = alloc.step(f, free, ws, flat(alloc.solve_gain(free)))
        fs.append(f)
        dones.append(done)
    return ca.Function("steps", [w], [ca.horzcat(*fs), ca.vertcat(*dones)])


@pytest.mark.parametrize("cascaded", [False, True])
def test_allocation_against_bounded_least_squares(paper_config, cascaded: bool) -> None:
    """2,000 random wrenches (some beyond the limits: unreachable), the rows of both
    structures (the cascaded ones with the soft x-force row). Within its bound of n steps
    the active-set allocation is done (KKT) and at the optimum: the residual of BVLS
    (scipy.optimize.lsq_linear; row-scaled units, about newtons) to 1e-8 (the ridge's
    O(rho)), the thrusts of BVLS on the same least squares with the ridge written as
    extra rows sqrt(rho) I to 1e-6 (that solver's tolerance on a problem this flat along
    W's null direction); its thrusts within limits after every step."""
    W = wrench_matrix(paper_config)
    lo, hi = _limits(paper_config)
    rows, weights = ([0, 2, 3, 4, 5], np.array([0.1, 1, 1, 1, 1])) if cascaded else ([2, 3, 4, 5], None)
    alloc = BoundedAllocation(W[rows], lo, hi, weights)
    assert alloc.iterations == W.shape[1]
    A = alloc.A
    steps = _allocation_steps(alloc, ca.SX.sym("w", len(rows)))
    one = ca.Function("a", [w := ca.SX.sym("w", len(rows))], [allocate_bounded(W[rows], w, lo, hi, weights)])
    A_ridge = np.vstack([A, np.sqrt(RIDGE) * np.eye(W.shape[1])])
    rng = np.random.default_rng(1)
    excess, feasible, needed = [], [], []
    for _ in range(2000):
        u_true = rng.uniform(lo, hi * 1.3)
        wr = W[rows] @ u_true
        fs, done = (np.array(v) for v in steps(wr))
        u = fs[:, -1]
        assert np.all(fs >= lo[:, None]) and np.all(fs <= hi[:, None])
        assert done[-1] > 0.5
        needed.append(int(np.argmax(done.ravel() > 0.5)))
        np.testing.assert_allclose(np.array(one(wr)).ravel(), u, rtol=0, atol=1e-12)
        ws = A @ u_true
        exact = lsq_linear(A_ridge, np.concatenate([ws, np.zeros(W.shape[1])]), (lo, hi + 1e-15), "bvls", tol=1e-14).x
        np.testing.assert_allclose(u, exact, rtol=0, atol=1e-6)
        ub = lsq_linear(A, ws, bounds=(lo, hi + 1e-15), method="bvls").x
        r_ours, r_best = np.linalg.norm(A @ u - ws), np.linalg.norm(A @ ub - ws)
        excess.append(r_ours - r_best)
        if r_best < 1e-9:
            feasible.append(r_ours)
    assert max(excess) <= 1e-8  # at the BVLS optimum (far inside the 5e-3 of the old allocation)
    assert max(feasible) <= 1e-8  # reachable: met
    assert len(feasible) > 200 and len(feasible) < 2000  # both kinds were drawn
    assert max(needed) <= alloc.iterations and max(needed) >= 2  # the bound holds, and is needed at times


def test_allocation_table_holds_the_solve_gain_of_every_set(paper_config) -> None:
    """Each row of the firmware's table, as an n x m matrix K: K (A_F A_F^T + rho I) = A^T
    for the set of its bits (the bit convention of the C template; rows of the free
    thrusters equal A_F^+ as rho -> 0), and the symbolic gain of the Python law equals it."""
    W = wrench_matrix(paper_config)
    lo, hi = _limits(paper_config)
    alloc = BoundedAllocation(W[[2, 3, 4, 5]], lo, hi)
    table = alloc.table()
    n, m = W.shape[1], 4
    assert table.shape == (2**n, n * m)
    free_s = ca.SX.sym("free", n)
    sym = ca.Function("K", [free_s], [flat(alloc.solve_gain(free_s))])
    A = alloc.A
    for k in (0, 1, 5, 42, 2**n - 1):
        free = np.array([(k >> j) & 1 for j in range(n)], float)
        K = table[k].reshape(n, m)
        G = (A * free) @ A.T + RIDGE * np.eye(m)
        # backward error of a solve in double: eps times |K| |G| (K has entries of 1/rho
        # in the rows of the fixed thrusters when fewer are free than rows)
        tol = 1e-13 * np.abs(K).max() * np.abs(G).max()
        np.testing.assert_allclose(K @ G, A.T, rtol=0, atol=tol)
        Ks = np.array(sym(free)).reshape(n, m)  # the law's LDL^T, the table's NumPy inverse
        np.testing.assert_allclose(Ks @ G, A.T, rtol=0, atol=tol)
        # the free thrusters' rows are bounded (1 / sigma(A_F)) but formed through the 1/rho
        # eigenvalues when fewer are free than rows: both solves lose double's eps / rho =
        # 2e-6 there, so they agree to 1e-5
        free_rows = free > 0.5
        np.testing.assert_allclose(Ks[free_rows], K[free_rows], rtol=0, atol=1e-5)


@pytest.fixture(scope="module")
def law(paper_model, paper_design):
    cfg = paper_model.config
    lo, hi = _limits(cfg)
    es = extended_state_model(paper_model)
    return build_onboard_law(
        es, OnboardParameters.from_design(paper_design, wrench_matrix(cfg), lo, hi, cfg.guard)
    ), paper_design


@pytest.mark.solver
def test_bad_measurements_are_rejected_and_the_estimate_coasts(law) -> None:
    law, design = law
    x3 = design.trim.x3
    xh = law.initial_estimate(design.trim.q_f[:6], x3)
    u = design.trim.u
    Ts = law.params.Ts
    good = np.array(law.observe(xh, u, xh[:6], np.ones(6), Ts)[0]).ravel()
    for y, valid in (
        (np.full(6, np.nan), np.ones(6)),
        (np.full(6, np.inf), np.ones(6)),
        (np.full(6, 1e6), np.ones(6)),  # out of range
        (xh[:6] + 0.5, np.zeros(6)),  # flagged invalid
    ):
        xn, st = law.observe(xh, u, y, valid, Ts)
        xn = np.array(xn).ravel()
        assert int(st) & STATUS_MEASUREMENT_REJECTED
        assert np.all(np.isfinite(xn))
        # no correction at all: the prediction only, the same as with a zero innovation
        assert np.allclose(xn, good, rtol=0, atol=1e-12)


@pytest.mark.parametrize("dt", [0.0, -1.0, np.nan, 10.0])
@pytest.mark.solver
def test_bad_dt_is_flagged_and_bounded(law, dt: float) -> None:
    law, design = law
    xh = law.initial_estimate(np.zeros(6), np.zeros(6))
    xn, st = law.observe(xh, design.trim.u, np.zeros(6), np.ones(6), dt)
    assert int(st) & STATUS_DT_OUT_OF_RANGE
    assert np.all(np.isfinite(np.array(xn)))


@pytest.mark.parametrize("entry", [0, 4, 7, 14, 20])
@pytest.mark.solver
def test_an_estimate_out_of_limits_is_clamped_and_a_non_finite_one_restarts(law, entry: int) -> None:
    """Status bit 4 both ways. A finite entry beyond its limit (rate 1e3 on entry 7) is
    clamped to the limit and the rest is the estimate's usual update; a NaN or infinite
    entry (only an estimate passed in can have one) restarts the estimate from zero
    (package docstring), finite whatever reached the other entries; the integral z
    passes through (integrate clamps it)."""
    law, design = law
    t = design.trim
    xh = law.initial_estimate(t.q_f[:6], t.x3)
    y, ones, Ts = xh[:6].copy(), np.ones(6), law.params.Ts
    good = np.array(law.observe(xh, t.u, y, ones, Ts)[0]).ravel()
    if entry == 7:
        xh[7] = 1e3
        xn, st = law.observe(xh, t.u, y, ones, Ts)
        xn = np.array(xn).ravel()
        assert int(st) & STATUS_ESTIMATE_CLAMPED and xn[7] == law.params.rate_limit[1]
        assert np.allclose(np.delete(xn, [1, 7]), np.delete(good, [1, 7]), rtol=0, atol=1e-12)  # x_1 moves with x_2
        return
    for bad in (np.nan, np.inf, -np.inf):
        xh[entry] = bad
        xn, st = law.observe(xh, t.u, y, ones, Ts)
        assert int(st) & STATUS_ESTIMATE_CLAMPED
        np.testing.assert_array_equal(np.array(xn).ravel()[:24], np.zeros(24))
        np.testing.assert_array_equal(np.array(xn).ravel()[24:], xh[24:])  # z: integrate's, passed through


@pytest.mark.solver
def test_the_unclamped_low_passed_disturbance_stays_within_its_limits(law) -> None:
    """observe clamps x_1, x_2 and x_3 but not xbar_3 (observe.FILTER_BOUND): its update
    xbar + a (x_3 - xbar), a = dt w_f / (1 + dt w_f) (its series, observe.filter_coefficient:
    6 terms at the preset's dt_max w_f = 0.05), is a convex combination in exact
    arithmetic, and in single precision too for a <= FILTER_BOUND. Checked in float32
    with the generated C's order of operations (a as x (1 - x (1 - ...)), a13 = x3 - xbar,
    a13 = a * a13, xbar + a13)
    on 10^6 pairs within the limits, the largest dt (dt_max, the largest a) and random dt,
    a third of the pairs at or one float inside the limits; and on the law itself: an
    estimate at its limits (every x_3 and xbar_3 entry at +-l, the other entries at the
    trim, the measurement equal to the pose) gives xbar_3 within them, no status bit 4."""
    law, design = law
    P = law.params
    w = np.float32(P.tilt_filter_bandwidth)
    terms = filter_series_terms(P.dt_max * P.tilt_filter_bandwidth)
    x_max = P.dt_max * P.tilt_filter_bandwidth  # 0.05 on the preset: 6 terms
    assert terms is not None and 2 * x_max**terms <= 2.0**-24 < 2 * x_max ** (terms - 2)

    def coefficient(x: np.ndarray) -> np.ndarray:
        t = np.ones_like(x)
        for _ in range(terms - 1):
            t = np.float32(1) - x * t
        return x * t

    a_max = coefficient(np.float32(P.dt_max) * w)
    exact = P.dt_max * P.tilt_filter_bandwidth / (1 + P.dt_max * P.tilt_filter_bandwidth)
    assert abs(a_max - exact) <= 2.0**-23 * exact  # the series and float32's rounding of it
    assert a_max <= FILTER_BOUND  # about 0.048 on the preset
    lim = P.x3_limits().astype(np.float32)
    rng = np.random.default_rng(11)
    n = 10**6
    k = rng.integers(len(lim), size=n)
    l = lim[k]
    edges = np.stack([l, -l, np.nextafter(l, np.float32(0)), -np.nextafter(l, np.float32(0))])
    x3 = (rng.uniform(-1, 1, n) * l).astype(np.float32)
    xbar = (rng.uniform(-1, 1, n) * l).astype(np.float32)
    for v in (x3, xbar):
        pick = rng.integers(3, size=n) == 0
        v[pick] = edges[rng.integers(4, size=n), np.arange(n)][pick]
    h = np.where(rng.integers(2, size=n) == 0, np.float32(P.dt_max), rng.uniform(0, P.dt_max, n)).astype(np.float32)
    a = coefficient(h * w)
    assert a.dtype == np.float32 and np.all(a <= FILTER_BOUND)
    nxt = xbar + a * (x3 - xbar)
    assert nxt.dtype == np.float32
    assert np.all(np.abs(nxt) <= l)
    t = design.trim
    for sign in (1, -1):
        xh = law.initial_estimate(t.q_f[:6], t.x3)
        xh[block("x3")] = sign * P.x3_limits()
        xh[block("xbar3")] = -sign * P.x3_limits()
        xn, st = law.observe(xh, t.u, xh[:6], np.ones(6), P.dt_max)
        xb = np.array(xn).ravel()[block("xbar3")]
        assert np.all(np.abs(xb) <= P.x3_limits()) and np.all(xb * sign > -P.x3_limits())
        assert not int(st) & STATUS_ESTIMATE_CLAMPED  # no innovation: x_3 stays at its limits, not beyond


@pytest.mark.solver
def test_thrusts_always_finite_and_within_limits(law, paper_config) -> None:
    law, _ = law
    lo, hi = _limits(paper_config)
    rng = np.random.default_rng(3)
    for k in range(200):
        xh = rng.normal(0, 1, NX) * rng.choice([1e-3, 1.0, 1e3, 1e30])
        if k % 7 == 0:
            xh[rng.integers(NX)] = np.nan
        u, _ = law.thrust(xh, rng.normal(0, 1, 18))
        u = np.array(u).ravel()
        assert np.all(np.isfinite(u)) and np.all(u >= lo) and np.all(u <= hi)


@pytest.mark.solver
def test_hover_thrust_at_the_trim_matches_the_trim_allocation(law) -> None:
    """At the trim (estimate = truth, x3 = x3*) the law asks for the trim's lift: the sum of
    the lift thrusts equals the trim's (hover_trim solves the same balance by BVLS)."""
    law, design = law
    t = design.trim
    xh = law.initial_estimate(t.q_f[:6], t.x3)
    ref = np.concatenate([t.q_f[:6], np.zeros(12)])
    u = np.array(law.thrust(xh, ref)[0]).ravel()
    assert u[:4].sum() == pytest.approx(sum(t.u[:4]), rel=2e-3)


@pytest.mark.solver
def test_yaw_reference_is_wrapped_and_bounded(law) -> None:
    """A yaw reference and the same plus whole turns give the same thrusts (wrapped before
    the trigonometry); beyond +-YAW_REFERENCE_RANGE or not finite: the fallback (all at
    f_min, status bit 8), as for a NaN reference."""
    law, design = law
    t = design.trim
    xh = law.initial_estimate(t.q_f[:6], t.x3)
    ref = np.concatenate([t.q_f[:6], np.zeros(12)])
    ref[5] = 0.3
    u0, st0 = law.thrust(xh, ref)
    assert int(st0) & STATUS_THRUST_FALLBACK == 0
    for turns in (1, -3, 100):
        ref[5] = 0.3 + 2 * np.pi * turns
        u, st = law.thrust(xh, ref)
        assert int(st) == int(st0)
        np.testing.assert_allclose(np.array(u).ravel(), np.array(u0).ravel(), atol=1e-9)
    for bad in (np.nan, np.inf, -np.inf, 1.01 * YAW_REFERENCE_RANGE, 1e30):
        ref[5] = bad
        u, st = law.thrust(xh, ref)
        assert int(st) & STATUS_THRUST_FALLBACK
        np.testing.assert_array_equal(np.array(u).ravel(), law.params.f_min)


def test_wrap_matches_atan2() -> None:
    """wrap(a) = atan2(sin a, cos a) (the textbook wrap) away from the +-pi edge, where the
    two conventions differ ([-pi, pi) here, (-pi, pi] for atan2)."""
    a = ca.SX.sym("a")
    f = ca.Function("w", [a], [wrap(a)])
    x = np.linspace(-50.0, 50.0, 10001)
    x = x[np.abs(np.abs(np.arctan2(np.sin(x), np.cos(x))) - np.pi) > 1e-9]
    np.testing.assert_allclose(np.array(f(x.reshape(1, -1))).ravel(), np.arctan2(np.sin(x), np.cos(x)), atol=1e-12)
    assert float(f(np.pi)) == pytest.approx(-np.pi) and np.isnan(float(f(np.nan))) and np.isnan(float(f(np.inf)))


@pytest.mark.parametrize("entry", [0, 2, 5, 8, 14])
@pytest.mark.solver
def test_a_non_finite_wrench_falls_back_to_the_lower_limits(law, entry: int) -> None:
    """A NaN in an estimate entry that reaches the wrench (position, yaw, a rate, a
    disturbance): all thrusters at f_min and status bit 8 (package docstring)."""
    law, design = law
    t = design.trim
    xh = law.initial_estimate(t.q_f[:6], t.x3)
    xh[entry] = np.nan
    u, st = law.thrust(xh, np.concatenate([t.q_f[:6], np.zeros(12)]))
    assert int(st) & STATUS_THRUST_FALLBACK
    np.testing.assert_array_equal(np.array(u).ravel(), law.params.f_min)


def test_sin_cos_polynomials_within_their_error_on_the_clamped_range() -> None:
    """ops.sin_cos against NumPy's sin and cos on |a| <= pi (the estimate's angles are
    clamped there), 100,001 points: within SIN_COS_ERROR (1.4e-8; measured 1.33e-8 on
    cos near +-pi), and the error grows beyond pi (it is not a range-reduced sine)."""
    a = ca.SX.sym("a")
    f = ca.Function("sc", [a], list(sin_cos(a)))
    x = np.linspace(-np.pi, np.pi, 100001).reshape(1, -1)
    s, c = (np.array(v).ravel() for v in f(x))
    assert np.abs(s - np.sin(x.ravel())).max() <= SIN_COS_ERROR
    assert np.abs(c - np.cos(x.ravel())).max() <= SIN_COS_ERROR
    assert abs(float(f(2 * np.pi)[0])) > 1e3 * SIN_COS_ERROR


@pytest.mark.parametrize("limit", [0.1, 0.3, 0.6, 0.9])
def test_the_tilt_polynomials_match_the_clipped_library_functions(limit: float) -> None:
    """thrust.tilt: asin(x) and atan(x) limited to +-limit, by an odd polynomial on the
    clipped x (ops.odd_polynomial) where one of at most 8 terms is within 1e-8 (limits
    0.1, 0.3 (the default) and 0.6: 3-7 terms), by the library function beyond (0.9).
    Against NumPy on 20,001 points past both edges and at NaN (-limit, as before): within
    ODD_POLYNOMIAL_ERROR (1e-8), and in float32 (the coefficients and each operation
    rounded as in the generated C) within 2 ulp of the limit's angle."""
    x = ca.SX.sym("x")
    cases = ((np.sin, np.arcsin, ca.asin, 1.0, 1.5), (np.tan, np.arctan, ca.atan, None, 4.0))
    for forward, inverse, library, domain, span in cases:
        f = ca.Function("t", [x], [tilt(x, limit, forward, inverse, library, domain)])
        coefficients = odd_polynomial(inverse, float(forward(limit)))
        assert (coefficients is None) == (limit == 0.9)
        xs = np.linspace(-span, span, 20001)
        got = np.array(f(xs.reshape(1, -1))).ravel()
        want = np.clip(inverse(np.clip(xs, -1, 1) if domain else xs), -limit, limit)
        assert np.abs(got - want).max() <= ODD_POLYNOMIAL_ERROR
        assert float(f(np.nan)) == pytest.approx(-limit, abs=ODD_POLYNOMIAL_ERROR)
        if coefficients is not None:
            edge = np.float32(forward(limit))
            c32 = np.float32(np.clip(xs, -edge, edge))
            acc = np.float32(coefficients[-1])
            for a in coefficients[-2::-1]:
                acc = np.float32(a) + (c32 * c32) * acc
            assert np.abs((c32 * acc).astype(float) - want).max() <= 2 * np.spacing(np.float32(limit))


def test_odd_polynomial_refuses_a_range_that_is_not_positive() -> None:
    for bad in (0.0, -1.0, np.nan, np.inf):
        with pytest.raises(ValueError, match="x_max"):
            odd_polynomial(np.arctan, bad)


def test_the_filter_coefficient_series_against_the_quotient() -> None:
    """observe.filter_coefficient: x / (1 + x) by its alternating series where 2 x_max^n
    <= 2^-24 (n even; closed form of the series' remainder, at most x^(n+1)), the quotient
    beyond. Checked on a dense grid against the quotient: relative error <= 2^-24 and the
    terms the bound gives (6 at 0.05, 8 at 0.1, none at 0.3 or 1)."""
    assert [filter_series_terms(v) for v in (0.05, 0.1, 0.3, 1.0)] == [6, 8, None, None]
    x = ca.SX.sym("x")
    for x_max in (0.05, 0.1, 0.2):
        f = ca.Function("a", [x], [filter_coefficient(x, x_max)])
        xs = np.linspace(0, x_max, 20001)
        a, q = np.array(f(xs)).ravel(), xs / (1 + xs)
        assert np.all(np.abs(a - q) <= 2.0**-24 * q + 1e-300), x_max
    f = ca.Function("a", [x], [filter_coefficient(x, 0.3)])
    assert "/" in str(f.call([x])[0]) or float(f(0.3)) == 0.3 / 1.3


@pytest.mark.solver
def test_every_parameter_of_the_law_comes_from_the_design(paper_design, paper_config) -> None:
    """OnboardParameters.from_design: the gains from the design's solutions, every other
    parameter from its spec (design.json's spec table), derived there once; parameters
    built by hand default to the default spec's."""
    import dataclasses

    from aerobat.design.law.parameters import OnboardParameters, spec_parameters
    from aerobat.design.spec import DesignSpec

    spec = dataclasses.replace(
        paper_design.spec,
        position_range=4.0,
        rate_limit_position=5.0,
        rate_limit_attitude=30.0,
        innovation_limit_position=0.004,
        innovation_limit_attitude=0.05,
        filtered_compensation=("guard_z",),
        dt_max_factor=5.0,
        soft_force_weight=0.2,
        integral_band=0.03,
        swing_damping_pitch=2.0,
    )
    cfg = paper_config
    lo, hi = np.array([t.f_min for t in cfg.thrusters]), np.array([t.f_max for t in cfg.thrusters])
    P = OnboardParameters.from_design(
        dataclasses.replace(paper_design, spec=spec), wrench_matrix(cfg), lo, hi, cfg.guard
    )
    assert P.position_range == 4.0 and P.rate_limit == (5.0, 5.0, 5.0, 30.0, 30.0, 30.0)
    assert P.innovation_limit == (0.004, 0.004, 0.004, 0.05, 0.05, 0.05)
    assert P.filtered_compensation == (False, False, True, False, False, False)
    assert P.dt_max == 5.0 * P.Ts and P.soft_force_weight == 0.2 and P.integral_band == 0.03
    assert P.swing_gains == (spec.swing_damping_roll, 2.0, spec.swing_damping_yaw) and P.tilt_limit == spec.tilt
    assert P.tilt_filter_bandwidth == spec.attitude_bandwidth / 4
    assert np.array_equal(P.L, paper_design.discrete_gains) and np.array_equal(P.Kp, paper_design.controller.Kp)
    default = spec_parameters(DesignSpec())
    hand = OnboardParameters(**{k: getattr(P, k) for k in ("L", "Ts", "Kp", "Kd", "structure", "tilt_limit", "W")},
                             f_min=lo, f_max=hi, guard_mass=1.0, guard_inertia=np.eye(3))  # fmt: skip
    assert all(getattr(hand, k) == v for k, v in default.items() if k != "tilt_limit")
