"""The simplified g of the onboard law and its check (design/simplify.py; docs/observer.md,
"Simplified g in the firmware")."""

from __future__ import annotations

import dataclasses

import casadi as ca
import numpy as np
import pytest

from aerobat.design.bounds import g3_range
from aerobat.design.extended_state import extended_state_model
from aerobat.design.law import OnboardParameters
from aerobat.design.law.observe import build_observe
from aerobat.design.pipeline import channel_spec, g_check, simplified_g_errors, widened_specs
from aerobat.design.simplify import (
    EXACT,
    PRUNE,
    SIMPLIFIED,
    SimplifiedG,
    euler_rates,
    law_model,
    measure_g,
    prune,
    simplified_g,
    uses_of,
    verdicts,
)
from aerobat.design.spec import DesignSpec
from aerobat.symbolic import coordinates as co
from aerobat.symbolic.spatial import euler_rate_to_body_omega
from aerobat.symbolic.thrusters import wrench_matrix

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def es(paper_model):
    return extended_state_model(paper_model)


@pytest.fixture(scope="module")
def x1_trim(paper_bounds) -> np.ndarray:
    return paper_bounds.trim.q_f[co.GUARD_IN_FREE]


def _random_poses(rng: np.random.Generator, x1_trim: np.ndarray, n: int, tilt: float) -> list[np.ndarray]:
    out = []
    for _ in range(n):
        x1 = x1_trim + rng.uniform(-0.1, 0.1, co.NG)
        x1[co.GUARD_ROLL], x1[co.GUARD_PITCH] = rng.uniform(-tilt, tilt, 2)
        x1[co.GUARD_YAW] = rng.uniform(-np.pi, np.pi)
        out.append(x1)
    return out


def test_the_simplified_g2_is_the_exact_g2_and_g1_is_gravity(paper_config, es, x1_trim) -> None:
    """The guard's centre of mass is its frame origin (preset paper), so g_2 = M_G^-1 B_g
    is R W_F / m on the positions and E^-1 J^-1 W_M on the angles: the trim's g_2 carried
    by the rotation and the Euler-rate map is the exact g_2 at any pose (random poses, any
    yaw, off the check's grid), and g_1 at rest is gravity alone, (0, 0, -g, 0, 0, 0)."""
    sg = simplified_g(es, x1_trim)
    g = paper_config.environment.gravity
    for x1 in _random_poses(np.random.default_rng(3), x1_trim, 20, 0.5):
        assert np.allclose(np.array(sg.g2(x1)), np.array(es.g2(x1)), rtol=1e-12, atol=1e-12)
        assert np.allclose(np.array(es.g1(x1, np.zeros(co.NG))).ravel(), [0, 0, -g, 0, 0, 0], atol=1e-12)
    assert np.allclose(np.array(sg.g1(x1_trim, np.ones(co.NG))).ravel(), [0, 0, -g, 0, 0, 0], atol=1e-12)
    assert np.allclose(sg.g3_hat, np.diag(np.array(es.g3(x1_trim))))


def test_the_g3_ranges_are_those_of_the_bounds(paper_bounds, es, x1_trim) -> None:
    """The same grid as bounds.py's g3_range (41 x 41): the measured ratio range widened by
    the inertia uncertainty and the coupling are the bounds' (a second computation)."""
    spec = DesignSpec()
    errors = simplified_g_errors(es, paper_bounds.trim, paper_bounds.G, spec)
    ref = g3_range(es, paper_bounds.trim, spec.tilt, spec.inertia_uncertainty)
    u = spec.inertia_uncertainty
    assert np.allclose(np.minimum(np.array(errors.g3_ratio_min) / (1 + u), 1), ref.r_min, rtol=1e-12)
    assert np.allclose(np.maximum(np.array(errors.g3_ratio_max) * (1 + u), 1), ref.r_max, rtol=1e-12)
    assert np.allclose(errors.g3_coupling, ref.coupling, rtol=1e-12)
    # translation: g_3 = 1/m_G, g_1 = gravity, g_2 exact: nothing to add on x, y, z
    assert np.allclose(errors.extra_rate[:3], 0.0, atol=1e-12)
    assert all(r > 0 for r in errors.extra_rate[3:])


def test_the_extra_rate_bound_is_attained_by_finite_differences(es, x1_trim) -> None:
    """The bound on d zeta/dt (module docstring of design/simplify.py) at its worst sample,
    against a finite-difference derivative of zeta along the motion that the bound says is
    the worst there: accelerations and x_3 at the corners of their boxes with the signs of
    the derivatives. x_3 constant (G = 0, the covered part). A second derivation: NumPy
    central differences of zeta, not CasADi's AD."""
    sg = simplified_g(es, x1_trim)
    rate = (0.2, 0.6, 0.2)
    acc = (10.0, 30.0, 10.0)
    lo, hi = -0.05 * np.ones(co.NG), 0.05 * np.ones(co.NG)
    n = 5
    errors = measure_g(es, sg, x1_trim, 0.3, rate, acc, lo, hi, n=n, n_rate=3)
    j = co.GUARD_YAW
    att = co.GUARD_ATTITUDE

    def zeta(x1: np.ndarray, x2: np.ndarray, x3: np.ndarray) -> float:
        d = np.array(es.g1(x1, x2) - sg.g1(x1, x2) + es.g3(x1) @ x3).ravel()
        return float(d[j] / sg.g3_hat[j])

    best = 0.0
    grid = np.linspace(-0.3, 0.3, n)
    for roll in grid:
        for pitch in grid:
            for w in np.array(np.meshgrid(*[[-r, 0, r] for r in rate])).reshape(3, -1).T:
                x1 = x1_trim.copy()
                x1[co.GUARD_ROLL], x1[co.GUARD_PITCH] = roll, pitch
                x2 = np.zeros(co.NG)
                x2[att] = w
                # the signs of the derivatives pick the worst corner of the acceleration and x3 boxes
                h = 1e-6
                d_acc = [
                    (
                        zeta(x1, x2 + h * np.eye(co.NG)[k], np.zeros(co.NG))
                        - zeta(x1, x2 - h * np.eye(co.NG)[k], np.zeros(co.NG))
                    )
                    / (2 * h)
                    for k in att
                ]
                for s in (1.0, -1.0):
                    a = np.zeros(co.NG)
                    a[att] = s * np.sign(d_acc) * np.array(acc)
                    # x3 corner: the sign of d/dx3 of the rate along x2, by differences
                    x3 = np.zeros(co.NG)
                    for k in range(co.NG):
                        e = np.eye(co.NG)[k] * 1e-3
                        dplus = zeta(x1 + h * x2, x2, e) - zeta(x1 - h * x2, x2, e)
                        dminus = zeta(x1 + h * x2, x2, -e) - zeta(x1 - h * x2, x2, -e)
                        x3[k] = hi[k] if s * (dplus - dminus) > 0 else lo[k]
                    t = 1e-6
                    zp = zeta(x1 + t * x2 + t * t / 2 * a, x2 + t * a, x3)
                    zm = zeta(x1 - t * x2 + t * t / 2 * a, x2 - t * a, x3)
                    best = max(best, abs(zp - zm) / (2 * t))
    assert best <= errors.extra_rate[j] * (1 + 1e-5)
    assert best >= 0.999 * errors.extra_rate[j]  # attained: the bound is that of the worst motion


def _check_with(paper_bounds, errors, **spec):
    """The design's check of ``errors`` against the default preset's certificates."""
    return g_check(dataclasses.replace(paper_bounds, g_errors=errors), DesignSpec(**spec))


@pytest.mark.solver
def test_the_default_design_widens_the_thin_G_bounds_of_roll_and_yaw(paper_bounds, paper_design, es) -> None:
    """At the bounds' G, x, y, z and pitch pass and roll and yaw fail by their extra rate
    alone: the symmetric gait gives them no disturbance (|G| ~ 1e-13), so their G bound is
    the coupling alone, a thin margin that the simplified g's error over the default rate
    and acceleration envelope exceeds. The default spec (law_g_uncovered = "widen") then
    widens those two bounds to G_margin (G identified + extra rate / r_max), the closed
    form that gives the margin r_max (G_bar - G identified) = G_margin extra rate + (G_margin
    - 1) r_max G identified, and every channel evaluates the simplified g; with "exact"
    they keep their exact rows at the bounds' G. At a quarter of the envelope every channel
    passes without widening (the check follows the envelope, not a fixed answer)."""
    at_bounds = _check_with(paper_bounds, paper_bounds.g_errors)
    assert at_bounds.verdict[:3] == ["pass"] * 3 and at_bounds.verdict[4] == "pass"
    for j in (3, 5):
        assert at_bounds.verdict[j].startswith("fail: extra rate") and ";" not in at_bounds.verdict[j]
    peak = np.asarray(paper_bounds.G.peak)
    assert np.abs(peak[[3, 5]]).max() < 1e-9 * np.abs(peak).max()
    c = paper_design.law_g
    assert c is not None and c.law == SIMPLIFIED and c.verdict == ["pass"] * 6
    assert paper_design.g_uses == (SIMPLIFIED,) * 6
    specs = [channel_spec(paper_bounds, j, paper_design.spec) for j in range(6)]
    assert c.G_bar_from_bounds == [cs.G_bar for cs in specs]
    spec = paper_design.spec
    g3 = paper_bounds.g3
    for j, ch in enumerate(paper_design.observer):
        if j in (3, 5):
            ident = peak[j] + g3.coupling[j] * max(peak[k] for k in co.guard_same_kind(j))
            expected = spec.G_margin * (ident + at_bounds.extra_rate[j] / g3.r_max[j])
            assert ch.spec.G_bar == pytest.approx(expected, rel=1e-12) and expected > specs[j].G_bar
            assert c.extra_rate_budget[j] >= spec.G_margin * c.extra_rate[j] * (1 - 1e-12)
        else:
            assert ch.spec.G_bar == specs[j].G_bar
    keep = dataclasses.replace(spec, law_g_uncovered=EXACT)
    assert widened_specs(paper_bounds, keep, specs, at_bounds) == specs
    assert uses_of(SIMPLIFIED, at_bounds.verdict) == [SIMPLIFIED] * 3 + [EXACT, SIMPLIFIED, EXACT]
    narrow = dict(
        rate_envelope=tuple(r / 4 for r in spec.rate_envelope),
        acceleration_envelope=tuple(a / 4 for a in spec.acceleration_envelope),
    )
    errors = simplified_g_errors(es, paper_bounds.trim, paper_bounds.G, DesignSpec(**narrow))
    assert _check_with(paper_bounds, errors, **narrow).uses == [SIMPLIFIED] * 6


def test_a_channel_failing_on_more_than_its_rate_is_not_widened(paper_bounds) -> None:
    """Widening the G bound covers an extra disturbance rate, nothing else: a channel whose
    g_3 ratio also falls outside [r_min, r_max] keeps its bound and its exact rows."""
    spec = DesignSpec()
    c = _check_with(paper_bounds, paper_bounds.g_errors)
    bad = dataclasses.replace(c, g3_ratio_high=[*c.g3_ratio_high[:3], 10.0, *c.g3_ratio_high[4:]])
    bad = dataclasses.replace(bad, verdict=verdicts(bad))
    specs = [channel_spec(paper_bounds, j, spec) for j in range(6)]
    out = widened_specs(paper_bounds, spec, specs, bad)
    assert out[3] == specs[3] and out[5].G_bar > specs[5].G_bar


def test_a_frozen_g2_is_refused(paper_bounds, es, x1_trim) -> None:
    """Too crude: g_2 frozen at the trim. Tilted, the lift has a horizontal part that the
    frozen g_2 misses (an input-gain error, not a disturbance the observer may track):
    refused, and the exact rows kept."""
    x1 = ca.SX.sym("x1", co.NG)
    frozen = SimplifiedG(
        g1=simplified_g(es, x1_trim).g1,
        g2=ca.Function("g2", [x1], [ca.SX(ca.DM(es.g2(x1_trim)))]),
        g3_hat=simplified_g(es, x1_trim).g3_hat,
    )
    amp = np.asarray(paper_bounds.G.peak) / (2 * np.pi * min(paper_bounds.G.frequencies))
    t = paper_bounds.trim
    spec = DesignSpec()
    errors = measure_g(
        es, frozen, x1_trim, spec.tilt, spec.rate_envelope, spec.acceleration_envelope, t.x3 - amp, t.x3 + amp
    )
    c = _check_with(paper_bounds, errors)
    # x row, a lift thruster at pitch 0.3 rad: -sin(0.3) / m_G against the trim's
    # -sin(0.036) / m_G; the row's largest entry is a side thruster's cos(pitch) / m_G <= 1 / m_G
    assert errors.g2_residual[0] >= np.sin(0.3) - np.sin(-x1_trim[co.GUARD_PITCH]) - 1e-9
    # every row moves with the tilt: all refused by their g2 residual, all exact
    assert all(r > 1e-3 for r in errors.g2_residual)
    assert all(v.startswith("fail: g2 residual") for v in c.verdict)
    assert c.uses == [EXACT] * 6


def test_a_wider_envelope_or_a_wrong_nominal_is_refused(paper_bounds, es, x1_trim) -> None:
    """Too crude for the envelope: at four times the rates and accelerations the extra rate
    of the roll and yaw channels' simplified g_1 and g_3 exceeds the margin of their G
    bound, so they keep the exact rows; the translations, whose simplified g is exact,
    stay simplified. And a g3_hat taken at the box's corner
    instead of the trim puts the ratio outside [r_min, r_max]."""
    spec = DesignSpec()
    wide = dict(
        rate_envelope=tuple(4 * r for r in spec.rate_envelope),
        acceleration_envelope=tuple(4 * a for a in spec.acceleration_envelope),
    )
    errors = simplified_g_errors(es, paper_bounds.trim, paper_bounds.G, DesignSpec(**wide))
    c = _check_with(paper_bounds, errors, **wide)
    # roll and yaw fail already at the default envelope; at four times it pitch fails too
    assert c.uses == [SIMPLIFIED] * 3 + [EXACT] * 3
    assert all(v.startswith("fail: extra rate") for v in c.verdict[3:])
    # the g_3 term grows with the rates (x4), g_1's with rate x rate and rate x acceleration (x16)
    base = paper_bounds.g_errors.extra_rate
    for j in (3, 4, 5):
        assert 4 * base[j] * (1 - 1e-9) <= errors.extra_rate[j] <= 16 * base[j] * (1 + 1e-9)
    corner = x1_trim.copy()
    corner[co.GUARD_ROLL] = corner[co.GUARD_PITCH] = spec.tilt
    sg = dataclasses.replace(simplified_g(es, x1_trim), g3_hat=np.diag(np.array(es.g3(corner))).copy())
    amp = np.asarray(paper_bounds.G.peak) / (2 * np.pi * min(paper_bounds.G.frequencies))
    t = paper_bounds.trim
    e2 = measure_g(es, sg, x1_trim, spec.tilt, spec.rate_envelope, spec.acceleration_envelope, t.x3 - amp, t.x3 + amp)
    c2 = _check_with(paper_bounds, e2)
    assert any("g3 ratio" in v for v in c2.verdict[3:]) and EXACT in c2.uses[3:]


def test_the_law_model_takes_each_channel_row_from_its_choice(es, x1_trim) -> None:
    """Mixed: the rows marked exact are the exact g's, the others the simplified ones."""
    sg = simplified_g(es, x1_trim)
    uses = (SIMPLIFIED, EXACT, SIMPLIFIED, EXACT, SIMPLIFIED, EXACT)
    lm = law_model(es, sg, uses)
    rng = np.random.default_rng(5)
    for x1 in _random_poses(rng, x1_trim, 5, 0.3):
        x2 = rng.normal(0, 1, co.NG)
        for j, u in enumerate(uses):
            g1 = (es if u == EXACT else sg).g1(x1, x2)
            g2 = (es if u == EXACT else sg).g2(x1)
            g3 = np.array(es.g3(x1))[j] if u == EXACT else np.diag(sg.g3_hat)[j]
            assert float(lm.g1(x1, x2)[j]) == pytest.approx(float(g1[j]), abs=1e-12)
            assert np.allclose(np.array(lm.g2(x1))[j], np.array(g2)[j], atol=1e-12)
            assert np.allclose(np.array(lm.g3(x1))[j], g3, atol=1e-12)
        u = rng.uniform(0, 2, es.g2.size2_out(0))
        # g2u with the polynomial sin and cos (ops.sin_cos, error 1.4e-8): products of up to
        # three of them and 1 / cos(pitch <= 0.3): within 1e-7 of the row's |g_2| |u|
        g2 = np.array(lm.g2(x1))
        atol = 1e-7 * (np.abs(g2) @ u).max()
        np.testing.assert_allclose(np.array(lm.g2u(x1, u)).ravel(), g2 @ u, rtol=0, atol=atol)
    assert law_model(es, sg, (EXACT,) * 6) is es
    with pytest.raises(ValueError, match="uses = "):
        law_model(es, sg, (SIMPLIFIED,) * 5)


def test_euler_rates_invert_the_euler_rate_map() -> None:
    """E(eta) euler_rates(eta, omega) = omega (the closed form uses cos^2 + sin^2 = 1: to
    double rounding, 1e-12 with the 1 / cos(pitch) of |pitch| <= 1.4 rad)."""
    rng = np.random.default_rng(7)
    eta, w = ca.SX.sym("eta", 3), ca.SX.sym("w", 3)
    f = ca.Function("f", [eta, w], [euler_rate_to_body_omega(eta) @ euler_rates(eta, w)])
    for _ in range(200):
        e = rng.uniform([-np.pi, -1.4, -np.pi], [np.pi, 1.4, np.pi])
        om = rng.normal(0, 1, 3)
        np.testing.assert_allclose(np.array(f(e, om)).ravel(), om, rtol=0, atol=1e-12)


@pytest.mark.solver
def test_pruning_drops_only_what_single_precision_cannot_see(paper_model, paper_design, es, x1_trim) -> None:
    """prune() drops an entry at most 2^-24 of its column's largest within its block, and
    nothing else; on the preset the dropped coefficients of g_1 and C (g_2 = T(eta) C)
    are at most 1e-15 of their column (rounding residues of an 8e-12 rad roll in the trim),
    and the law with them dropped matches the unpruned law over random states (around
    the hover, bad measurements, dt out of range): the same status, the estimate within
    1e-9 relative (the dropped terms' 1e-15, amplified by the gains' 1e3; measured about
    1e-14, double rounding)."""
    C = np.array([[1.0, 1e-9, 3.0], [1e-8, 2.0, 1e-6], [5.0, 0.0, -1e-30]])
    np.testing.assert_array_equal(
        prune(C, (slice(0, 2), slice(2, 3))), [[1.0, 0.0, 3.0], [0.0, 2.0, 1e-6], [5.0, 0.0, -1e-30]]
    )
    assert prune(np.array([1.0, -0.5 * PRUNE, 2 * PRUNE]), (slice(0, 3),)).tolist() == [1.0, 0.0, 2 * PRUNE]
    # expanded about the trim with the 8e-12 rad roll that a trim's rounding can leave (the
    # default preset's trim is exactly level): the residues that single precision cannot see
    x1_trim = x1_trim.copy()
    x1_trim[co.GUARD_ROLL] = 8e-12
    full, pruned = simplified_g(es, x1_trim, tol=0.0), simplified_g(es, x1_trim)
    g1f, g1p = (np.array(g.g1(x1_trim, np.zeros(co.NG))).ravel() for g in (full, pruned))
    np.testing.assert_array_equal(g1p, g1f)  # g_1 at rest is gravity alone: nothing to drop
    a, b = np.array(full.g2(x1_trim)), np.array(pruned.g2(x1_trim))
    assert 0 < np.abs(a - b).max() <= 1e-15 * np.abs(a).max()  # the roll's residues (4e-25), dropped
    for x1 in _random_poses(rng := np.random.default_rng(11), x1_trim, 20, 0.5):
        a, b = np.array(full.g2(x1)), np.array(pruned.g2(x1))
        np.testing.assert_allclose(b, a, rtol=0, atol=1e-15 * np.abs(a).max())
    cfg = paper_model.config
    lo, hi = np.array([t.f_min for t in cfg.thrusters]), np.array([t.f_max for t in cfg.thrusters])
    P = OnboardParameters.from_design(paper_design, wrench_matrix(cfg), lo, hi, cfg.guard)
    uses = paper_design.g_uses
    obs_full = build_observe(law_model(es, full, uses), P)
    obs_pruned = build_observe(law_model(es, pruned, uses), P)
    for k in range(300):
        xh = np.concatenate([x1_trim, np.zeros(6), paper_design.trim.x3, paper_design.trim.x3, np.zeros(6)])
        xh[:6] += rng.normal(0, [0.02, 0.02, 0.02, 0.2, 0.2, 1.0])
        xh[6:24] += rng.normal(0, 0.3, 18)
        u = rng.uniform(lo, hi)
        y = xh[:6] + rng.normal(0, 0.003, 6)
        if k % 4 == 0:
            y[rng.integers(6)] = np.nan
        dt = P.Ts if k % 5 else rng.choice([0.0, P.Ts / 3, 1.0])
        a, sa = obs_full(xh, u, y, np.ones(6), dt)
        b, sb = obs_pruned(xh, u, y, np.ones(6), dt)
        assert int(sa) == int(sb)
        np.testing.assert_allclose(np.array(b), np.array(a), rtol=1e-9, atol=1e-12)
