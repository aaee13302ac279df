"""Extended-state model (paper Eq. 16), hover trim and linearisation."""

from __future__ import annotations

import numpy as np
import pytest

from aerobat.design.extended_state import extended_state_model
from aerobat.design.linearize import design_model, linearize_plant, structural_report
from aerobat.design.trim import TrimError, hover_trim
from aerobat.symbolic import coordinates as co
from aerobat.symbolic.model import derive
from aerobat.symbolic.spatial import euler_rate_to_body_omega, rot_zyx_np
from aerobat.symbolic.thrusters import wrench_matrix


@pytest.fixture(scope="module")
def es(paper_model):
    return extended_state_model(paper_model)


@pytest.fixture(scope="module")
def trim(paper_model, es):
    return hover_trim(paper_model, es)


def test_g_functions_match_newton_euler_of_the_guard(paper_config, es) -> None:
    """Paper Eq. 3 for the guard alone through the Euler-rate map: M_G = diag(m I, E^T J E),
    g_1 at rest = -g e_z, g_2 = M_G^-1 [R W_F; E^T W_M], g_3 = M_G^-1."""
    rng = np.random.default_rng(0)
    m, J = paper_config.guard.mass, np.array(paper_config.guard.inertia)
    W = wrench_matrix(paper_config)
    for _ in range(5):
        x1 = np.concatenate([rng.normal(size=3), rng.uniform(-0.8, 0.8, 3)])
        eta = x1[3:]
        E = np.array(euler_rate_to_body_omega(eta), dtype=float)
        M = np.block([[m * np.eye(3), np.zeros((3, 3))], [np.zeros((3, 3)), E.T @ J @ E]])
        assert np.allclose(np.array(es.guard_mass_matrix(x1)), M, rtol=1e-12, atol=1e-15)
        assert np.allclose(np.array(es.g3(x1)), np.linalg.inv(M), rtol=1e-10)
        g2 = np.linalg.solve(M, np.vstack([rot_zyx_np(eta) @ W[:3], E.T @ W[3:]]))
        assert np.allclose(np.array(es.g2(x1)), g2, rtol=1e-10, atol=1e-12)
        assert np.allclose(np.array(es.g1(x1, np.zeros(6))).ravel(), [0, 0, -paper_config.environment.gravity, 0, 0, 0])
        # rotating guard, body-frame Euler equation: E^T (J dw + w x J w), dw = E d2eta + dE deta
        deta = rng.normal(size=3)
        w = E @ deta
        import casadi as ca

        e = ca.SX.sym("e", 3)
        dE = np.array(ca.Function("dE", [e], [ca.jtimes(euler_rate_to_body_omega(e), e, ca.DM(deta))])(eta))
        h_rot = E.T @ (J @ (dE @ deta) + np.cross(w, J @ w))
        x2 = np.concatenate([rng.normal(size=3), deta])
        h = np.array(es.guard_bias(x1, x2)).ravel()
        assert np.allclose(h[3:], h_rot, rtol=1e-10, atol=1e-12)


def test_true_disturbance_at_rest_is_aerobats_weight(paper_model, es) -> None:
    """Nothing flapping yet at t = 0 from rest, bands at their design point: Aerobat's
    weight hangs on the guard, x_3 = -m_A g e_z (paper: the guard carries Aerobat)."""
    n = paper_model["plant"].size_in(0)[0]
    x = np.zeros(n)
    x3 = np.array(es.true_disturbance(x, np.zeros(6), 0.0)).ravel()
    cfg = paper_model.config
    assert x3[2] == pytest.approx(-cfg.aerobat_mass * cfg.environment.gravity, rel=0.05)


def test_true_disturbance_closes_the_guard_equation(paper_model, es) -> None:
    """Along any plant state, ddx_1 = g_1 + g_2 u + g_3 x_3 exactly (the definition of x_3)."""
    rng = np.random.default_rng(4)
    n = paper_model["plant"].size_in(0)[0]
    nf = len(co.FREE)
    for _ in range(3):
        x = rng.normal(0, 0.1, n)
        u, t = rng.uniform(0, 0.3, 6), rng.uniform(0, 0.2)
        dx = np.array(paper_model["plant"](x, u, t)).ravel()
        g = [co.FREE.index(i) for i in co.GUARD]
        x1, x2, ddx1 = x[g], x[[nf + k for k in g]], dx[[nf + k for k in g]]
        x3 = np.array(es.true_disturbance(x, u, t)).ravel()
        rhs = np.array(es.g1(x1, x2)).ravel() + np.array(es.g2(x1)) @ u + np.array(es.g3(x1)) @ x3
        assert np.allclose(ddx1, rhs, rtol=1e-9, atol=1e-9)


def test_hover_trim_balances_within_limits(paper_model, trim) -> None:
    cfg = paper_model.config
    lo = np.array([t.f_min for t in cfg.thrusters])
    hi = np.array([t.f_max for t in cfg.thrusters])
    assert np.all(trim.u >= lo - 1e-12) and np.all(trim.u <= hi + 1e-12)
    assert np.abs(trim.body_residual).max() < 1e-7 and np.abs(trim.allocation_residual).max() < 1e-9
    # vertical balance: lift thrust + mean aerodynamic lift carry the total weight
    weight = cfg.total_mass * cfg.environment.gravity
    aero_lift = trim.x3[2] + cfg.aerobat_mass * cfg.environment.gravity  # x3_z = -(W_A - L_aero)
    assert aero_lift > 0
    assert trim.u[:4].sum() * np.cos(trim.q_f[4]) + aero_lift == pytest.approx(weight, rel=0.02)


@pytest.mark.slow
def test_trim_fails_clearly_without_rotational_stiffness(lumped_model) -> None:
    """The paper's Eq. 7 bands have no rotational stiffness: with the attached-flow lifting
    line the gait's mean pitching moment (-0.014 N m) cannot be balanced, and the trim says
    so instead of returning nonsense. (The separated-flow model's symmetric gait has almost
    none, and paper-lumped trims: its body pitches until the gait's mean moment vanishes,
    and its yaw, which nothing restores, stays at the mount's, the Newton step's least-norm
    solution in that neutral direction.)"""
    m = derive(lumped_model.config.with_aero(model="unsteady", added_mass=False))
    with pytest.raises(TrimError, match=r"rotational stiffness|cannot hold"):
        hover_trim(m, extended_state_model(m), max_iter=6)
    trim = hover_trim(lumped_model, extended_state_model(lumped_model))
    assert trim.q_f[co.FREE.index(co.INDEX["body_yaw"])] == pytest.approx(0.0, abs=1e-9)


def test_linearisations_and_structure(paper_model, es, trim) -> None:
    P = linearize_plant(paper_model, trim)
    assert P.nstates == 24 and P.ninputs == 6 and P.noutputs == 6
    assert P.state_labels[0] == "guard_x" and P.input_labels[0] == "f1"
    Dm = design_model(es, trim, 6)
    rep = structural_report(Dm, inputs=list(range(6)))
    # observable from the guard pose; with a rank-5 allocation and x_3 an integrator chain
    # driven only by G, exactly the six x_3 modes and the unreachable Fy are not controllable by u
    assert rep.unobservable == []
    assert len(rep.uncontrollable) >= 1
    # the design model's B rows for x_2 are g_2 at the trim attitude
    g = [co.FREE.index(i) for i in co.GUARD]
    assert np.allclose(Dm.B[6:12, :6], np.array(es.g2(trim.q_f[g])), rtol=1e-12)
