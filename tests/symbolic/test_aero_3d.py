"""3-D lifting-line validation and the flapping gait (docs/design.md, "Aerodynamics").

Sources: the elliptic wing's lift slope 2 pi / (1 + 2/AR) (Prandtl; Anderson,
Fundamentals of Aerodynamics, eq. 5.69 with e = 1); the rectangular wing's lift slope from
the monoplane equation, a = a0 / (1 + a0 (1 + tau) / (pi AR)) with Glauert's tau ~ 0.17
at AR = 6 read from Anderson's Fig. 5.20 (chart accuracy about +-0.01 in tau, ~0.7 % in a).
"""

from __future__ import annotations

import numpy as np
import pytest

from aerobat.config import load_config
from aerobat.symbolic.aero.flapping import held_gait
from aerobat.symbolic.aero.lifting_line import LiftingLine
from aerobat.symbolic.aero.wing3d import Planform, simulate_wing, steady_lift_coefficient
from aerobat.symbolic.model import derive


@pytest.mark.parametrize("aspect_ratio", [4, 6, 8, 10])
def test_elliptic_wing_lift_slope(aspect_ratio: float) -> None:
    l = 0.5
    wing = Planform.elliptic(l, 8 * l / (np.pi * aspect_ratio), 12)
    alpha = 0.01
    slope = steady_lift_coefficient(wing, alpha) / np.sin(alpha)  # the model is linear in u_n = U sin(alpha)
    assert slope == pytest.approx(2 * np.pi / (1 + 2 / aspect_ratio), rel=5e-3)


def test_rectangular_wing_converges_to_the_monoplane_equation() -> None:
    slopes = [
        steady_lift_coefficient(Planform.rectangular(0.5, 1 / 6, n), 0.01) / np.sin(0.01) for n in (5, 10, 20, 40)
    ]
    diffs = np.abs(np.diff(slopes))
    assert np.all(diffs[1:] < diffs[:-1])  # converging
    assert diffs[-1] < 1e-5 * slopes[-1]
    a0, AR, tau = 2 * np.pi, 6.0, 0.17
    assert slopes[-1] == pytest.approx(a0 / (1 + a0 * (1 + tau) / (np.pi * AR)), rel=0.01)


def test_unsteady_wing_settles_to_the_steady_lifting_line() -> None:
    """After a start at constant speed the lift climbs from the Wagner start (about
    Phi(0) = 1/2 of the steady 2-D value, less the downwash) to the steady solution."""
    wing = Planform.elliptic(0.5, 8 * 0.5 / (np.pi * 6), 8)
    alpha, U = 0.05, 4.0
    res = simulate_wing(wing, speed=U, incidence=alpha, t_end=6.0)
    CL = res["force"][:, 2] / (0.5 * 1.225 * U**2 * wing.area)
    steady = steady_lift_coefficient(wing, alpha)
    assert CL[0] < 0.6 * steady
    assert CL[-1] == pytest.approx(steady, rel=0.01)  # Phi(s = 2 U t / c = 226) = 0.9966 (Jones)
    assert np.all(np.diff(CL[1:]) > -1e-9)  # monotone, like Wagner's function


def test_quasi_steady_wing_api_gives_dickinson_coefficients() -> None:
    """A 2-D-like strip at 30 deg: C_L, C_D of Dickinson et al. (1999) at 30 deg."""
    wing = Planform.rectangular(0.5, 0.05, 4)
    alpha = np.radians(30)
    res = simulate_wing(wing, speed=2.0, incidence=alpha, t_end=0.01, model="quasi_steady")
    F = res["force"][0]
    qS = 0.5 * 1.225 * 4.0 * wing.area
    lift = F[2] * np.cos(alpha) + F[0] * np.sin(alpha)  # perpendicular to the freestream
    drag = -F[0] * np.cos(alpha) + F[2] * np.sin(alpha)  # along it
    CL = 0.225 + 1.58 * np.sin(np.radians(2.13 * 30 - 7.2))
    CD = 1.92 - 1.55 * np.cos(np.radians(2.04 * 30 - 9.82))
    assert lift / qS == pytest.approx(CL, rel=1e-6) and drag / qS == pytest.approx(CD, rel=1e-6)


def test_lifting_line_rejects_bad_geometry() -> None:
    with pytest.raises(ValueError, match="strictly inside"):
        LiftingLine(np.array([0.1, 0.6]), np.array([0.1, 0.1]), 0.5)
    with pytest.raises(ValueError, match="chords must be > 0"):
        LiftingLine(np.array([0.1, 0.2]), np.array([0.1, 0.0]), 0.5)


def test_state_space_form_matches_evaluate() -> None:
    line = Planform.rectangular(0.3, 0.05, 4).line()
    rng = np.random.default_rng(0)
    xi, un, U = rng.normal(size=line.n_states), rng.normal(size=line.n), rng.uniform(0.5, 3, line.n)
    P1, P2, P3, P4 = line.state_space(U)
    out = line.evaluate(xi, un, U)
    assert np.allclose(np.array(out["dxi"]).ravel(), P1 @ xi + P2 @ un, rtol=1e-12, atol=1e-12)
    assert np.allclose(np.array(out["Gamma"]).ravel(), P3 @ xi + P4 @ un, rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("planform", ["rectangular", "aerobat"])
def test_the_modal_form_of_the_span_coupling_is_the_constant_matrix_form(planform: str, paper_config) -> None:
    """coupling = 1 through the diagonalised downwash operator equals the constant-matrix
    form to round-off; a constant coupling kappa equals state_space(U, kappa) (the matrix
    S + kappa Phi_0 diag(pi c) W inverted directly), on random inputs."""
    if planform == "rectangular":
        line = Planform.rectangular(0.3, 0.05, 4).line()
    else:
        from aerobat.symbolic.aero.select import make_strip_model
        from aerobat.symbolic.aero.strips import strip_layout

        line = make_strip_model(paper_config, strip_layout(paper_config)).line
    rng = np.random.default_rng(1)
    xi, un, U = rng.normal(size=line.n_states), rng.normal(size=line.n), rng.uniform(0.5, 3, line.n)
    ref, modal = line.evaluate(xi, un, U), line.evaluate(xi, un, U, coupling=1.0)
    for key in ("dxi", "Gamma", "w"):
        assert np.allclose(np.array(modal[key]), np.array(ref[key]), rtol=1e-10, atol=1e-12), key
    for kappa in (0.0, 0.3, 0.8):
        P1, P2, P3, P4 = line.state_space(U, kappa)
        out = line.evaluate(xi, un, U, coupling=kappa)
        assert np.allclose(np.array(out["dxi"]).ravel(), P1 @ xi + P2 @ un, rtol=1e-10, atol=1e-10)
        assert np.allclose(np.array(out["Gamma"]).ravel(), P3 @ xi + P4 @ un, rtol=1e-10, atol=1e-10)
    # kappa = 0: independent strips, Gamma_i = pi c_i (Phi_0 u_n + psi_1 eps_1 z_1 + psi_2 eps_2 z_2)
    g0 = np.array(line.evaluate(xi, un, U, coupling=0.0)["Gamma"]).ravel()
    w = line.wagner
    indep = np.pi * line.chords * ((1 - w.psi1 - w.psi2) * un + w.psi1 * w.eps1 * xi[0::2] + w.psi2 * w.eps2 * xi[1::2])
    assert np.allclose(g0, indep, rtol=1e-10, atol=1e-12)


@pytest.fixture(scope="module")
def attached_model():
    """The paper's attached-flow lifting line (paper-attached): its lag states' slow
    transient and its stroke-mean force along the body's x axis."""
    return derive(load_config("paper-attached"))


@pytest.fixture(scope="module")
def gait_result(attached_model):
    return held_gait(attached_model, cycles=3, periodic_start=True)


def test_flapping_gait_reaches_a_periodic_steady_state(attached_model, gait_result) -> None:
    # on the periodic orbit every cycle has the same mean
    m = gait_result.cycle_means_F[:, 0]
    assert np.ptp(m) < 1e-9 * abs(m[-1])
    # started from rest, the transient approaches it; its slowest lag states (inner strips,
    # c / (2 U eps_1) of several seconds) overshoot once near cycle 60 and then close in
    transient = held_gait(attached_model, cycles=150).cycle_means_F[:, 0]
    gap = np.abs(transient - m[-1])
    assert np.all(np.diff(gap[100:]) < 0) and gap[-1] < 1e-3 * abs(m[-1])


def test_flapping_gait_mean_force_is_step_independent(attached_model, gait_result) -> None:
    fine = held_gait(attached_model, cycles=1, steps_per_cycle=800, periodic_start=True)
    assert np.allclose(fine.mean_F, gait_result.mean_F, rtol=1e-5, atol=1e-8)


def test_flapping_gait_gives_upward_force_below_the_weight(attached_model, gait_result) -> None:
    """The nominal mount turns the stroke-mean force along the body's x axis upward (docs);
    per the paper Aerobat cannot hover on its own: 0 < mean lift < its weight. Reported in
    docs/aerodynamics.md, not tuned."""
    from aerobat.symbolic.spatial import rot_zyx_np

    F_guard = rot_zyx_np(attached_model.config.body.mount_rpy) @ gait_result.mean_F
    assert 0 < F_guard[2] < gait_result.weight
    assert abs(F_guard[1]) < 1e-9  # left-right symmetric gait: no side force


def test_edge_cases_stay_finite(paper_model) -> None:
    """Zero velocity everywhere, and a fully folded wing, give finite (zero) rates."""
    aero = paper_model["aero"]
    n_xi = aero.size_in(2)[0]
    q = np.zeros(14)
    out = aero(q, np.zeros(14), np.zeros(n_xi))
    assert all(np.all(np.isfinite(np.array(o))) for o in out)
    assert np.abs(np.array(out[1])).max() == 0.0
    q[13] = np.pi  # distal folded back onto the proximal segment
    dq = np.zeros(14)
    dq[12], dq[13] = 30.0, -30.0
    out = aero(q, dq, np.ones(n_xi))
    assert all(np.all(np.isfinite(np.array(o))) for o in out)


def test_quasi_steady_model_is_selectable(paper_config) -> None:
    cfg = paper_config.with_aero(model="quasi_steady")
    m = derive(cfg)
    assert m["aero"].size_in(2) == (0, 1)
    r = held_gait(m, cycles=2)
    assert np.all(np.isfinite(r.F_body))
