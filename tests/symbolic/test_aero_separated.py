"""The separated-flow strip model (symbolic/aero/separated.py; docs/aerodynamics.md,
"Separated flow at high incidence").

Sources of the expected numbers: the elliptic wing's lift slope 2 pi / (1 + 2/AR)
(Prandtl; Anderson, Fundamentals of Aerodynamics, eq. 5.69 with e = 1); Wagner's function
in Jones's form (symbolic/aero/wagner.py); broadside flat plates C_D = 1.17 (square) to
1.98 (infinitely long), translating steadily (Hoerner, Fluid-Dynamic Drag, 1965); the
revolving robofly wing's C_D(90 deg) = 1.92 - 1.55 cos(2.04 * 90 deg - 9.82 deg) = 3.46 of
Dickinson, Lehmann & Sane (Science 284, 1999), the fit in symbolic/aero/models.py; the
section constant K_v = 2.4 (separated.py: Wang, Birch & Dickinson, J. Exp. Biol. 207, 2004).
"""

from __future__ import annotations

import json
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from aerobat.cli import main
from aerobat.symbolic.aero.models import dickinson_coefficients
from aerobat.symbolic.aero.section import Section
from aerobat.symbolic.aero.select import make_strip_model
from aerobat.symbolic.aero.separated import BROADSIDE_NORMAL_COEFFICIENT, SeparatedLiftingLine
from aerobat.symbolic.aero.strips import StripKinematics, strip_layout
from aerobat.symbolic.aero.wing3d import Planform, simulate_wing, steady_lift_coefficient

RHO = 1.225  # kg/m^3, the default of simulate_wing and Section

# Hoerner (1965): broadside flat plates, square (AR 1) to infinitely long, translating steadily
TRANSLATING_PLATE_CD = (1.17, 1.98)
# Dickinson, Lehmann & Sane (1999): revolving wing at 90 deg, their C_D fit
REVOLVING_WING_CD = float(dickinson_coefficients(90.0)[1])


def _ar3_plate() -> Planform:
    """Rectangular, half span 0.15 m, chord 0.1 m: AR = (2 * 0.15)^2 / (0.3 * 0.1) = 3."""
    return Planform.rectangular(half_span=0.15, chord=0.1, n_strips=10)


def _one_strip(u_t: float, u_n: float, xi: np.ndarray | None = None) -> tuple[np.ndarray, float]:
    """World force on the first strip of a 2-strip wing, strip axes = world axes, and its Gamma."""
    wing = Planform.rectangular(0.5, 0.1, 1)
    line = wing.line(downwash=False)
    model = SeparatedLiftingLine(line, np.concatenate([wing.widths, wing.widths]), RHO)
    e = [ca.DM([1, 0, 0]), ca.DM([0, 1, 0]), ca.DM([0, 0, 1])]
    v = ca.DM([u_t, 0.0, u_n])
    kin = StripKinematics.from_frames([ca.DM.zeros(3)] * 2, [ca.horzcat(*e)] * 2, [v, v])
    steady = np.array([u_n / 0.0455, u_n / 0.3] * 2) if xi is None else xi  # z_k = q / eps_k
    ev = model.evaluate(kin, ca.DM(steady))
    return np.array(ev.forces[0]).ravel(), float(ev.circulation[0])


def test_small_incidence_lift_slope_is_the_lifting_lines() -> None:
    """Elliptic AR 6: the same slope as `unsteady` and Prandtl's 2 pi / (1 + 2/AR)."""
    wing = Planform.elliptic(0.5, 8 * 0.5 / (np.pi * 6), 12)
    alpha = 1e-3
    sep = steady_lift_coefficient(wing, alpha, model="separated") / alpha
    att = steady_lift_coefficient(wing, alpha, model="unsteady") / np.sin(alpha)
    assert sep == pytest.approx(att, rel=1e-3)  # the vortex term adds O(alpha): K_v/(2 pi) alpha = 4e-4
    assert sep == pytest.approx(2 * np.pi / (1 + 2 / 6), rel=5e-3)


def test_circulation_at_half_a_degree_matches_unsteady_steady_and_along_a_wagner_step() -> None:
    """Impulsive start at 0.5 deg on the AR-3 plate: Gamma within 1 % of `unsteady`'s at
    every step (Wagner's rise) and at the end (steady state, Phi(2 U t / c = 120) = 0.998)."""
    wing, alpha = _ar3_plate(), np.radians(0.5)
    runs = [simulate_wing(wing, 3.0, alpha, t_end=2.0, model=m) for m in ("separated", "unsteady")]
    g_sep, g_att = runs[0]["circulation"], runs[1]["circulation"]
    assert np.max(np.abs(g_sep - g_att)) <= 0.01 * np.max(np.abs(g_att))
    # it is a Wagner rise: from Phi(0) = 1/2 of the 2-D value (0.60 of the steady AR-3 value,
    # whose downwash is larger) monotonically up to the steady state
    assert g_att[0, 0] < 0.65 * g_att[-1, 0] and np.all(np.diff(g_sep[:, 0]) > -1e-12)
    assert np.allclose(g_sep[-1], g_att[-1], rtol=0.01)


def test_broadside_plate_gives_drag_within_the_plate_data_and_little_cross_flow() -> None:
    """AR-3 plate, 90 deg, 3 m/s: C_D within Hoerner's translating range (below the
    revolving wing's 3.46); chordwise force and lift < 15 % of the drag."""
    wing, U = _ar3_plate(), 3.0
    res = simulate_wing(wing, U, np.radians(90), t_end=2.0, model="separated")
    F = res["force"][-1] / (0.5 * RHO * U**2 * wing.area)
    drag, chordwise = F[2], abs(F[0])  # the stream is along +z at 90 deg; x is the chord
    assert TRANSLATING_PLATE_CD[0] <= drag <= TRANSLATING_PLATE_CD[1] < REVOLVING_WING_CD
    assert chordwise < 0.15 * drag and abs(F[1]) < 0.15 * drag
    unsteady = simulate_wing(wing, U, np.radians(90), t_end=2.0, model="unsteady")["force"][-1]
    assert abs(unsteady[2]) < 1e-9 * np.linalg.norm(unsteady)  # the attached model's failure: no drag


@pytest.mark.parametrize("alpha_deg", [0.5, 30.0, 60.0, 89.0, 90.0])
def test_the_span_coupling_is_the_attached_share_of_the_dynamic_pressure(alpha_deg: float) -> None:
    """A plate at a uniform incidence alpha: kappa = cos^2(alpha) (separated.py), 1 in
    attached flow and 0 broadside; a wing at rest has kappa = 0 and no force."""
    wing = _ar3_plate()
    widths = np.concatenate([wing.widths, wing.widths])
    model = SeparatedLiftingLine(wing.line(), widths, RHO)
    a = np.radians(alpha_deg)
    e = ca.horzcat(ca.DM([1, 0, 0]), ca.DM([0, 1, 0]), ca.DM([0, 0, 1]))
    n = model.line.n
    v = ca.DM([-3.0 * np.cos(a), 0.0, 3.0 * np.sin(a)])
    kin = StripKinematics.from_frames([ca.DM.zeros(3)] * n, [e] * n, [v] * n)
    assert float(model.span_coupling(kin)) == pytest.approx(np.cos(a) ** 2, abs=1e-12)
    rest = StripKinematics.from_frames([ca.DM.zeros(3)] * n, [e] * n, [ca.DM.zeros(3)] * n)
    assert float(model.span_coupling(rest)) == 0.0


def test_broadside_loading_is_the_planar_lines_and_one_without_downwash() -> None:
    """eta = sum b Gamma / sum b pi c of the steady line under a uniform normal-wash: 1 for
    independent strips; for the AR-3 plate the ratio of its broadside C_D to K_v (the coupled
    line's 1.39 / 2.4 = 0.58, docs/aerodynamics.md)."""
    wing = _ar3_plate()
    widths = np.concatenate([wing.widths, wing.widths])
    assert SeparatedLiftingLine(wing.line(downwash=False), widths, RHO).broadside_loading == 1.0
    eta = SeparatedLiftingLine(wing.line(), widths, RHO).broadside_loading
    assert eta * BROADSIDE_NORMAL_COEFFICIENT == pytest.approx(1.39, abs=0.01)


def test_two_d_section_at_ninety_degrees_gives_the_sections_normal_coefficient() -> None:
    """Steady 2-D plate: C_N(90 deg) = K_v exactly (Gamma = pi c U), all of it drag."""
    sec = Section(chord=0.1, speed=3.0, model="separated")
    res = sec.simulate(lambda t: (0.0, 0.0, 0.0, np.pi / 2, 0.0, 0.0), t_end=40.0, n_out=5)
    q = 0.5 * RHO * 9.0 * 0.1
    # Phi(2 U t / c = 2400) = 1 - 0.165 exp(-109) - ...: steady
    assert res["drag_circulatory"][-1] / q == pytest.approx(BROADSIDE_NORMAL_COEFFICIENT, rel=1e-6)
    assert abs(res["lift_circulatory"][-1]) < 1e-12 * res["drag_circulatory"][-1]


def test_two_d_section_small_incidence_matches_unsteady() -> None:
    motion = lambda t: (0.0, 0.0, 0.0, np.radians(0.5), 0.0, 0.0)  # noqa: E731
    out = [Section(0.1, 3.0, model=m).simulate(motion, 1.0, n_out=50) for m in ("separated", "unsteady")]
    # Gamma: sin(0.5 deg) / 0.5 deg = 1 - 1.3e-5; lift adds the vortex term K_v/(2 pi) tan(alpha) = 0.3 %
    assert np.allclose(out[0]["alpha_eff"], out[1]["alpha_eff"], rtol=1e-4)
    assert np.allclose(out[0]["lift"], out[1]["lift"], rtol=0.01)
    with pytest.raises(ValueError, match="model = 'bogus'"):
        Section(0.1, 3.0, model="bogus")


@pytest.mark.parametrize(("u_t", "u_n"), [(-3.0, 1.0), (-3.0, -1.0), (3.0, 1.0), (3.0, -1.0), (0.0, 2.0)])
def test_force_is_normal_and_along_the_normal_wash_for_any_sign(u_t: float, u_n: float) -> None:
    """Forward (u_t < 0: air from the leading edge) and reversed flow, either incidence: the
    force is normal to the strip and pushes it along the normal-wash (a flat plate's
    symmetry), magnitude rho Gamma b (|u_t| + K_v / (2 pi) |u_n|) with Gamma = pi c u_n."""
    F, gamma = _one_strip(u_t, u_n)
    assert gamma == pytest.approx(np.pi * 0.1 * u_n, rel=1e-12)
    assert F[0] == 0.0 and F[1] == 0.0
    assert np.sign(F[2]) == np.sign(u_n)
    width = 0.5  # one strip per half span of 0.5 m
    expected = RHO * gamma * width * (abs(u_t) + BROADSIDE_NORMAL_COEFFICIENT / (2 * np.pi) * abs(u_n))
    # |x| is sqrt(x^2 + eps^2), eps = 1e-6 m/s, in each of the two speeds
    assert F[2] == pytest.approx(expected, abs=RHO * abs(gamma) * width * 2.5e-6)


def test_at_rest_the_force_is_zero_and_smooth() -> None:
    F, gamma = _one_strip(0.0, 0.0)
    assert gamma == 0.0 and np.all(F == 0.0)
    # the force's Jacobian in the velocity exists (finite) at rest
    wing = Planform.rectangular(0.5, 0.1, 1)
    model = SeparatedLiftingLine(wing.line(), np.concatenate([wing.widths, wing.widths]), RHO)
    v = ca.SX.sym("v", 3)
    e = ca.DM.eye(3)
    kin = StripKinematics.from_frames([ca.DM.zeros(3)] * 2, [e, e], [v, v])
    xi = ca.SX.sym("xi", model.n_states)
    J = ca.Function("J", [v, xi], [ca.jacobian(ca.vertcat(*model.evaluate(kin, xi).forces), ca.vertcat(v, xi))])
    assert np.all(np.isfinite(np.array(J(np.zeros(3), np.zeros(model.n_states)))))


def test_plant_factory_builds_the_separated_model(paper_config) -> None:
    cfg = paper_config.with_aero(model="separated")
    model = make_strip_model(cfg, strip_layout(cfg))
    assert isinstance(model, SeparatedLiftingLine) and model.name == "separated"
    assert model.n_states == 2 * len(strip_layout(cfg))  # the same lag states as "unsteady"


def test_derive_with_a_config_selecting_the_model(tmp_path: Path) -> None:
    cfg = tmp_path / "separated.toml"
    cfg.write_text('preset = "paper"\n\n[aero]\nmodel = "separated"\n')
    out = tmp_path / "out"
    assert main(["derive", "--config", str(cfg), "--out", str(out)]) == 0
    meta = json.loads(next(out.rglob("model.json")).read_text())
    assert meta["aero"]["model"] == "separated" and meta["parameters"]["aero"]["model"] == "separated"
    n_strips = len(meta["aero"]["strips"])
    assert len(meta["plant_state"]) == 24 + 2 * n_strips  # q_f, dq_f (12 each) and two lag states per strip


def test_held_gait_force_is_the_documented_one(paper_config) -> None:
    """Default gait, body held: the numbers of docs/aerodynamics.md, section 5 (separated):
    mean (0, 0, +0.0043) N and peak 0.033 N, along body z (normal to the unfeathered plates)."""
    from aerobat.symbolic.aero.flapping import held_gait
    from aerobat.symbolic.model import derive

    cfg = paper_config.with_aero(model="separated")
    r = held_gait(derive(cfg), cycles=2, periodic_start=True)
    assert np.allclose(r.mean_F, [0.0, 0.0, 0.0043], atol=5e-5)
    last = r.F_body[len(r.t) // 2 :]
    assert np.linalg.norm(last, axis=1).max() == pytest.approx(0.033, abs=5e-4)
    assert np.abs(last[:, 0]).max() < 1e-9  # no chordwise (body x) force: the suction is lost
