"""Thruster map from geometry against hand-computed wrenches of the paper's Eq. 1 layout."""

from __future__ import annotations

import numpy as np
import pytest

from aerobat.symbolic import coordinates as co
from aerobat.symbolic.spatial import rot_zyx_np
from aerobat.symbolic.thrusters import allocation, lift_thrusters, wrench_matrix

# Hand-computed from the preset geometry (aerobat/presets/paper.toml): w = [d; r x d + kappa d]
# columns f1..f6; rows Fx Fy Fz Mx My Mz (guard frame). Eq. 1: m_x = 0.236 (f4 - f2),
# m_y = 0.175 f3 - 0.148 f1 (L_y differs fore and aft), m_z = 0.283 (f6 - f5).
W_HAND = np.array([
    #  f1      f2      f3      f4      f5      f6
    [0.0,    0.0,    0.0,    0.0,    1.0,    1.0],    # Fx
    [0.0,    0.0,    0.0,    0.0,    0.0,    0.0],    # Fy
    [1.0,    1.0,    1.0,    1.0,    0.0,    0.0],    # Fz
    [0.0,   -0.236,  0.0,    0.236,  0.006, -0.006],  # Mx: L_x (f4 - f2), side reaction torques
    [-0.148, 0.0,    0.175,  0.0,    0.0,    0.0],    # My
    [0.006, -0.006,  0.006, -0.006, -0.283,  0.283],  # Mz: L_z (f6 - f5), lift reaction torques
])  # fmt: skip


def test_wrench_matrix_matches_hand_computation(paper_config) -> None:
    assert np.allclose(wrench_matrix(paper_config), W_HAND, atol=1e-15)


def test_the_lift_thrusters_are_those_pushing_up(paper_config) -> None:
    """f1..f4 push along the guard's z, f5 and f6 along its x (Eq. 1)."""
    np.testing.assert_array_equal(lift_thrusters(paper_config), [0, 1, 2, 3])


def test_thrust_map_at_hover_is_the_wrench(paper_model) -> None:
    B = np.array(paper_model.thrust_map(np.zeros(14)))
    assert B.shape == (14, 6)
    assert np.allclose(B[co.GUARD], W_HAND, atol=1e-15)  # at eta = 0: E = I, R = I
    assert np.all(B[co.BODY] == 0) and np.all(B[co.WINGS] == 0)


def test_thrust_map_tilted_goes_through_rotation_and_euler_map(paper_model) -> None:
    q = np.zeros(14)
    eta = np.array([0.2, -0.3, 0.7])
    q[[co.INDEX["guard_roll"], co.INDEX["guard_pitch"], co.INDEX["guard_yaw"]]] = eta
    q[co.BODY] = 0.1  # Aerobat's pose does not change the guard's thrust map
    B = np.array(paper_model.thrust_map(q))
    R = rot_zyx_np(eta)
    r, p = eta[0], eta[1]
    E = np.array([[1, 0, -np.sin(p)], [0, np.cos(r), np.sin(r) * np.cos(p)], [0, -np.sin(r), np.cos(r) * np.cos(p)]])
    pos = [co.INDEX[n] for n in ("guard_x", "guard_y", "guard_z")]
    ang = [co.INDEX[n] for n in ("guard_roll", "guard_pitch", "guard_yaw")]
    assert np.allclose(B[pos], R @ W_HAND[:3], atol=1e-14)
    assert np.allclose(B[ang], E.T @ W_HAND[3:], atol=1e-14)


def test_allocation_rank_of_the_paper_layout(paper_config) -> None:
    a = allocation(paper_config)
    # Fy has no thruster: rank 5, the unreachable wrench is the pure lateral force
    assert a.rank == 5
    assert np.allclose(np.abs(a.unreachable[:, 0]), [0, 1, 0, 0, 0, 0], atol=1e-12)
    assert "Fy" in a.describe()


def test_tilted_hexarotor_gives_full_rank(tmp_path) -> None:
    """Six thrusters 60 deg apart, tilted +-20 deg tangentially in turn (the classic fully
    actuated hexarotor): rank 6, every guard coordinate directly actuated."""
    from aerobat.config import load_config

    text = ""
    for i in range(6):
        psi, s, tilt = i * np.pi / 3, (-1) ** i, np.radians(20)
        pos = [float(0.2 * np.cos(psi)), float(0.2 * np.sin(psi)), 0.0]
        d = [float(-np.sin(psi) * s * np.sin(tilt)), float(np.cos(psi) * s * np.sin(tilt)), float(np.cos(tilt))]
        text += (
            f'[[thrusters]]\nname = "t{i}"\nposition = {pos}\ndirection = {d}\n'
            f"reaction_torque_coefficient = {0.006 * s}\nf_min = 0.0\nf_max = 0.3\n"
        )
    f = tmp_path / "hex.toml"
    f.write_text(text)
    assert allocation(load_config("paper", f)).rank == 6


def test_hover_thrust_report(paper_model) -> None:
    weight, available = paper_model.hover_thrust()
    assert weight == pytest.approx((0.070 + 0.0408) * 9.8)  # masses and g of the preset
    assert available == pytest.approx(4 * 0.35)  # four lift thrusters at 0.35 N
