"""The strips' added (apparent) mass, ``[aero] added_mass`` (docs/model.md, "Added mass").

Expected values: the flat plate in potential flow has the apparent mass rho pi c^2 b / 4
normal to itself and rho pi c^4 b / 128 in pitch about mid-chord (Theodorsen, NACA Report
496, 1935; Bisplinghoff, Ashley & Halfman, Aeroelasticity, 1955); Theodorsen's
non-circulatory lift in plunge is pi rho (c/2)^2 d2h per unit span (symbolic/aero/section.py
writes it out independently of the strips); the rest are identities of Lagrangian
mechanics (D = D^T > 0, T = 1/2 dq^T D dq, energy conservation, the recursive route equal
to the definition) and closed forms derived by hand in the tests' docstrings.
"""

from __future__ import annotations

import dataclasses
import json
import re

import casadi as ca
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from aerobat.config import AeroConfig, Config, load_config
from aerobat.symbolic import coordinates as co
from aerobat.symbolic.aero.added_mass import added_mass_bodies, impulse_loads
from aerobat.symbolic.aero.section import Section
from aerobat.symbolic.aero.strips import strip_layout
from aerobat.symbolic.aero.wing3d import Planform, added_mass_loads, simulate_wing
from aerobat.symbolic.kinematics import build_tree
from aerobat.symbolic.lagrange import added_mass_energy, euler_lagrange
from aerobat.symbolic.model import Model, derive, model_json
from conftest import REPO, random_state, undamped

RHO = 1.225  # kg/m^3, the presets' air density


def with_added_mass(cfg: Config) -> Config:
    return cfg.with_aero(added_mass=True)


@pytest.fixture(scope="module")
def rigid_model() -> Model:
    """The paper-attached preset (the paper's attached-flow model, nose-up mount), which has
    no added mass: the reference the differences are taken against."""
    return derive(load_config("paper-attached"))


@pytest.fixture(scope="module")
def am_model() -> Model:
    """The same with the strips' apparent mass."""
    return derive(with_added_mass(load_config("paper-attached")))


@pytest.fixture(scope="module")
def am_undamped() -> Model:
    """The same without band damping (the energy-conserving system)."""
    return derive(with_added_mass(undamped(load_config("paper-attached"))))


def _q_flat() -> np.ndarray:
    """q = 0: guard and body at their nominal poses, wings flat (all strip normals parallel)."""
    return np.zeros(co.NQ)


def test_the_flag_is_on_in_the_default_preset_off_by_default_and_model_json_records_it(
    paper_model, rigid_model, am_model
) -> None:
    """The default preset carries the added mass; a configuration whose [aero] table does
    not name it (the field's default) and paper-attached (the paper's model) do not."""
    assert paper_model.config.aero.added_mass is True
    assert AeroConfig().added_mass is False
    assert rigid_model.config.aero.added_mass is False
    assert added_mass_bodies(rigid_model.config) == ()
    assert model_json(rigid_model)["aero"]["added_mass"] is False
    assert model_json(am_model)["aero"]["added_mass"] is True
    assert model_json(paper_model)["aero"]["added_mass"] is True
    assert len(added_mass_bodies(am_model.config)) == len(strip_layout(am_model.config))


def test_the_flag_at_its_default_keeps_the_configuration_hash(rigid_model, am_model) -> None:
    """A configuration without the flag has the digest of the files written before the flag
    existed: tests/design/data/paper_design.json's config_hash was written from the preset
    "paper" of that time, which paper-attached is under another name and description. So
    their hashes and banners stay; switched on, it is another model with another hash."""
    ref = json.loads((REPO / "tests" / "design" / "data" / "paper_design.json").read_text())["config_hash"]
    then = dataclasses.replace(
        rigid_model.config,
        name="paper",
        description="Aerobat in its guard: paper geometry, four anchored bands, Eq. 1 thruster layout",
    )
    assert then.digest() == ref
    assert dataclasses.replace(am_model.config, name=then.name, description=then.description).digest() != ref


def test_a_plate_accelerated_normal_to_itself_feels_its_apparent_mass() -> None:
    """A plate of chord c, width b plunging along its normal: F = -rho pi c^2 b / 4 * a
    (exact potential flow), independent of its speed (no force at constant velocity,
    d'Alembert); in its own plane it moves no air."""
    c, b = 0.05, 0.02
    h, dh, ddh = ca.SX.sym("h"), ca.SX.sym("dh"), ca.SX.sym("ddh")
    m_a = RHO * np.pi * c**2 * b / 4
    for axis, expected in ((2, m_a), (0, 0.0), (1, 0.0)):  # normal z; chord x and span y in-plane
        p = ca.DM([-0.5 * c, 0.0, 0.0]) + h * ca.DM(np.eye(3)[axis])
        F, _ = impulse_loads([p], [ca.DM.eye(3)], np.array([m_a]), np.array([0.0]), h, dh, ddh, ca.DM.zeros(3))
        f = ca.Function("f", [h, dh, ddh], [F])
        for dhv, ddhv in ((0.0, 3.0), (2.0, 3.0), (2.0, 0.0)):
            got = np.array(f(0.1, dhv, ddhv)).ravel()
            assert got == pytest.approx(-expected * ddhv * np.eye(3)[2], abs=1e-15), (axis, dhv, ddhv)


def test_the_model_feels_the_apparent_mass_of_its_planform(rigid_model, am_model) -> None:
    """Wings flat, guard translated along the strips' common normal n: n^T (D_on - D_off) n
    = sum_i rho pi c_i^2 b_i / 4; for the linear-chord segments this is the planform's
    exact (rho pi / 4) int c^2 dy = (rho pi / 4) L (c_0^2 + c_0 c_1 + c_1^2) / 3 minus the
    midpoint rule's error (rho pi / 4) L (c_1 - c_0)^2 / (12 n^2), both wings. Along the
    segments' chord and span (in-plane) it adds nothing."""
    q = _q_flat()
    R = np.array(am_model["body_poses"](q)[2 * 2])  # R_world_left_proximal
    dD = np.array(am_model.mass_matrix(q) - rigid_model.mass_matrix(q))[np.ix_(co.GUARD[:3], co.GUARD[:3])]
    w, a = am_model.config.wing, am_model.config.aero
    exact = 0.0
    for seg, n in ((w.proximal, a.strips_proximal), (w.distal, a.strips_distal)):
        c0, c1, L = seg.chord_root, seg.chord_tip, seg.span
        exact += 2 * RHO * np.pi / 4 * (L * (c0**2 + c0 * c1 + c1**2) / 3 - L * (c1 - c0) ** 2 / (12 * n**2))
    n_w, x_w, y_w = R[:, 2], R[:, 0], R[:, 1]
    assert float(n_w @ dD @ n_w) == pytest.approx(exact, rel=1e-12)
    assert abs(float(x_w @ dD @ x_w)) <= 1e-15 and abs(float(y_w @ dD @ y_w)) <= 1e-15
    assert exact > 0.03 * am_model.config.aerobat_mass  # the check can fail: a few percent of Aerobat


def test_the_flap_and_fold_axes_carry_the_strips_apparent_inertia(rigid_model, am_model) -> None:
    """Wings flat: D_on - D_off on flap = sum m_a d^2 (d the mid-chord point's distance from
    the flap axis, |station| - shoulder y), on fold the distal strips' sum m_a (d - L_prox)^2;
    the pitch term adds nothing there, the joint axes being parallel to the chord."""
    q = _q_flat()
    dD = np.array(am_model.mass_matrix(q) - rigid_model.mass_matrix(q))
    cfg = am_model.config
    i_flap, i_fold = co.INDEX["flap"], co.INDEX["fold"]
    strips = strip_layout(cfg)
    m_a = np.array([RHO * np.pi * s.chord**2 * s.width / 4 for s in strips])
    d = np.array([abs(s.station) - cfg.wing.shoulder[1] for s in strips])
    distal = np.array([s.body.endswith("distal") for s in strips])
    assert dD[i_flap, i_flap] == pytest.approx(float(m_a @ d**2), rel=1e-12)
    assert dD[i_fold, i_fold] == pytest.approx(
        float(m_a[distal] @ (d[distal] - cfg.wing.proximal.span) ** 2), rel=1e-12
    )


def test_plunge_term_equals_theodorsens_noncirculatory_lift(am_model) -> None:
    """Two derivations of the same force: Euler–Lagrange of T_a for a plunge h(t) (positive
    along -n, Theodorsen's 'down') of the whole wing, d/dt dT_a/ddh - dT_a/dh, against the
    2-D sections' non-circulatory lift pi rho (c/2)^2 d2h per unit span times the strip
    widths (symbolic/aero/section.py; the freestream does not enter it in plunge)."""
    cfg = am_model.config
    tree = build_tree(cfg)
    R = np.array(am_model["body_poses"](_q_flat())[2 * 2])
    direction = np.zeros(co.NQ)
    direction[co.GUARD[:3]] = -R[:, 2]
    h, dh, ddh = ca.SX.sym("h"), ca.SX.sym("dh"), ca.SX.sym("ddh")
    qs, dqs = ca.SX.sym("q", co.NQ), ca.SX.sym("dq", co.NQ)
    Ta_q = ca.Function("Ta", [qs, dqs], [added_mass_energy(tree, added_mass_bodies(cfg), qs, dqs)])
    Ta = Ta_q(ca.DM(direction) * h, ca.DM(direction) * dh)  # T_a(h, dh) along the plunge
    p = ca.gradient(Ta, dh)
    el = ca.Function("el", [h, dh, ddh], [ca.jtimes(p, ca.vertcat(h, dh), ca.vertcat(dh, ddh)) - ca.gradient(Ta, h)])
    h0, om = 0.01, 2 * np.pi * 20.0  # 1 cm at 20 Hz

    def motion(t: float) -> tuple[float, float, float, float, float, float]:
        return (h0 * np.sin(om * t), h0 * om * np.cos(om * t), -h0 * om**2 * np.sin(om * t), 0.0, 0.0, 0.0)

    t_end = 0.05
    lift = 0.0
    for s in strip_layout(cfg):
        res = Section(s.chord, speed=2.0, air_density=RHO).simulate(motion, t_end, n_out=11)
        lift = lift + s.width * res["lift_noncirculatory"]
    got = np.array([float(el(*motion(t)[:3])) for t in res["t"]])
    assert np.abs(got - lift).max() <= 1e-12 * np.abs(lift).max()
    assert np.abs(lift).max() > 1e-3  # N: the check can fail


@pytest.mark.parametrize("preset", ["paper", "paper-lumped"])
def test_recursive_route_equals_lagrangian_definition_with_added_mass(preset: str) -> None:
    """CRBA/RNEA with the added-mass bodies against D = hessian of T (with T_a) and H by
    Euler–Lagrange, to round-off (the same check as tests/symbolic/test_dynamics.py)."""
    model = derive(with_added_mass(load_config(preset)))
    tree = build_tree(model.config)
    q, dq = ca.SX.sym("q", co.NQ), ca.SX.sym("dq", co.NQ)
    definition = ca.Function("el", [q, dq], list(euler_lagrange(model.config, tree, q, dq)))
    rng = np.random.default_rng(3)
    for _ in range(10):
        qn, dqn = random_state(rng)
        D1, H1 = (np.array(x) for x in definition(qn, dqn))
        D2, H2 = np.array(model.mass_matrix(qn)), np.array(model.bias_forces(qn, dqn))
        assert np.abs(D1 - D2).max() <= 1e-12 * np.abs(D1).max()
        assert np.abs(H1 - H2).max() <= 1e-12 * np.abs(H1).max()
        # weightless: at rest the bias forces are gravity and the bands alone (to round-off;
        # the apparent mass's weight, were it counted, would be ~0.015 N)
        G = np.array(model["gravity_forces"](qn))
        assert np.abs(np.array(model.bias_forces(qn, 0 * dqn)) - G).max() <= 1e-13 * np.abs(G).max()


def test_D_stays_symmetric_positive_definite_and_T_its_quadratic_form(rigid_model, am_model) -> None:
    """At random states: D = D^T > 0, T = 1/2 dq^T D dq (T with T_a), and the added part
    D_on - D_off is positive semi-definite (T_a >= 0) and nonzero."""
    rng = np.random.default_rng(17)
    for _ in range(20):
        q, dq = random_state(rng)
        D = np.array(am_model.mass_matrix(q))
        assert np.allclose(D, D.T, rtol=0, atol=1e-15)
        assert np.linalg.eigvalsh(D)[0] > 0
        assert float(am_model["kinetic_energy"](q, dq)) == pytest.approx(0.5 * dq @ D @ dq, rel=1e-12)
        ev = np.linalg.eigvalsh(D - np.array(rigid_model.mass_matrix(q)))
        assert ev[0] >= -1e-14 * np.abs(D).max() and ev[-1] > 1e-6  # round-off of the difference


def _energy_drift(model: Model, wings_free: bool) -> tuple[float, float]:
    """(max |E - E_0| / max T, relative swing of T_a) over 1 s, weight held (test_energy.py's
    case (b)): DOP853 at rtol = atol = 1e-13; no thrust, aerodynamics or damping."""
    cfg = model.config
    q0 = np.zeros(co.NQ)
    q0[co.INDEX["body_z"]], q0[co.INDEX["body_roll"]] = -0.01, 0.1
    q0[co.INDEX["guard_pitch"]], q0[co.INDEX["flap"]], q0[co.INDEX["fold"]] = 0.05, 0.3, -0.2
    dq0 = np.random.default_rng(0).normal(0, 0.2, co.NQ)
    tau = np.zeros(co.NQ)
    tau[co.INDEX["guard_z"]] = cfg.total_mass * cfg.environment.gravity
    if wings_free:
        fd = model["forward_dynamics"]

        def ddq(q: np.ndarray, dq: np.ndarray) -> np.ndarray:
            return np.array(fd(q, dq, tau)).ravel()
    else:
        dq0[co.WINGS] = 0.0
        ff = model["free_dynamics_ext"]

        def ddq(q: np.ndarray, dq: np.ndarray) -> np.ndarray:
            out = np.zeros(co.NQ)
            out[co.FREE] = np.array(ff(q, dq, np.zeros(model.n_thrusters), np.zeros(2), tau)).ravel()
            return out

    sol = solve_ivp(
        lambda _t, x: np.concatenate([x[14:], ddq(x[:14], x[14:])]),
        (0, 1.0),
        np.concatenate([q0, dq0]),
        method="DOP853",
        rtol=1e-13,
        atol=1e-13,
        t_eval=np.linspace(0, 1.0, 101),
    )
    assert sol.success, sol.message
    tree = build_tree(cfg)
    qs, dqs = ca.SX.sym("q", co.NQ), ca.SX.sym("dq", co.NQ)
    Ta = ca.Function("Ta", [qs, dqs], [added_mass_energy(tree, added_mass_bodies(cfg), qs, dqs)])
    X = sol.y.T
    T = np.array([float(model["kinetic_energy"](x[:14], x[14:])) for x in X])
    V = np.array([float(model["potential_energy"](x[:14])) for x in X])
    E = T + V - tau @ sol.y[:14]
    ta = np.array([float(Ta(x[:14], x[14:])) for x in X])
    if not wings_free:
        assert np.abs(sol.y[14:][co.WINGS]).max() == 0.0  # locked
    return float(np.abs(E - E[0]).max() / T.max()), float((ta.max() - ta.min()) / T.max())


@pytest.mark.parametrize("wings_free", [True, False], ids=["wings-free", "wings-locked"])
def test_energy_is_conserved_with_the_added_mass(am_undamped, wings_free: bool) -> None:
    """T + V (T with T_a) is a first integral: drift below 1e-8 of max T (test_energy.py's
    bound); the apparent-mass energy itself swings by more than 1e-3 of max T, so it takes
    part in the exchange (the check can fail)."""
    drift, swing = _energy_drift(am_undamped, wings_free)
    assert drift <= 1e-8, f"relative energy drift {drift:.2e}"
    assert swing > 1e-3


def test_wing3d_flap_and_pitch_added_mass_loads() -> None:
    """Rectangular wing, still air. Flap phi about x at the root (both tips rise): strip
    at y has n.v_P = y dphi, so F_z = -2 sum m_a y (d2phi cos phi - dphi^2 sin phi) and
    F_x = F_y = 0 (the halves mirror). Pitch theta about the leading edge (wing3d's
    axis): the moment about y is +2 sum (m_a (c/2)^2 + I_a) d2theta = 2 sum 9 rho pi c^4 b /
    128 d2theta, Theodorsen's pi rho b^4 (1/8 + a^2) with a = -1 (the leading edge)."""
    wing = Planform.rectangular(half_span=0.15, chord=0.05, n_strips=6)
    m_a = RHO * np.pi * wing.chords**2 * wing.widths / 4
    t = np.linspace(0.0, 0.05, 7)
    A, om = 0.4, 2 * np.pi * 25.0

    def flap(tt: float) -> tuple[float, float, float]:
        return (A * np.sin(om * tt), A * om * np.cos(om * tt), -A * om**2 * np.sin(om * tt))

    out = added_mass_loads(wing, t, 0.0, 0.0, flap=flap)
    ph, dph, ddph = (np.array([flap(tt)[k] for tt in t]) for k in range(3))
    Fz = -2 * np.sum(m_a * wing.stations) * (ddph * np.cos(ph) - dph**2 * np.sin(ph))
    F = out["force_added_mass"]
    assert np.abs(F[:, 2] - Fz).max() <= 1e-12 * np.abs(Fz).max()
    assert np.abs(F[:, :2]).max() <= 1e-12 * np.abs(Fz).max()

    def pitch(tt: float) -> tuple[float, float, float]:
        return (0.0, 0.0, 40.0)  # rad/s^2, from rest at zero pitch

    out = added_mass_loads(wing, t[:1], 0.0, 0.0, pitch=pitch)
    expected = 2 * np.sum(9 * RHO * np.pi * wing.chords**4 * wing.widths / 128) * 40.0
    assert out["moment_added_mass"][0, 1] == pytest.approx(expected, rel=1e-12)


def test_simulate_wing_reports_the_added_mass_beside_the_circulatory_loads() -> None:
    """The circulatory force is the same with and without; a motion without its
    acceleration is refused with a message that says what is needed."""
    wing = Planform.rectangular(half_span=0.15, chord=0.05, n_strips=4)

    def flap(tt: float) -> tuple[float, float, float]:
        return (0.3 * np.sin(30 * tt), 9.0 * np.cos(30 * tt), -270.0 * np.sin(30 * tt))

    kw = dict(speed=3.0, incidence=np.radians(5), t_end=0.02)
    plain = simulate_wing(wing, flap=lambda tt: flap(tt)[:2], **kw)
    both = simulate_wing(wing, flap=flap, added_mass=True, **kw)
    assert np.array_equal(plain["force"], both["force"]) and "force_added_mass" not in plain
    assert both["force_added_mass"].shape == both["force"].shape
    assert np.abs(both["force_added_mass"]).max() > 1e-4  # N
    with pytest.raises(ValueError, match=r"flap\(0.0\) = .*angle, rate, acceleration"):
        simulate_wing(wing, flap=lambda tt: flap(tt)[:2], added_mass=True, **kw)


def _hover_diagonals(rigid_model: Model, am_model: Model, n: int = 100) -> tuple[np.ndarray, np.ndarray]:
    """diag D_u without and with the added mass over one gait cycle (n samples), guard and
    body at their nominal poses (q_f = 0), the wings on the gait."""
    off, on = [], []
    for t in np.arange(n) / (n * rigid_model.config.gait.frequency):
        q = np.zeros(co.NQ)
        q[co.WINGS] = np.array(rigid_model["gait"](t)[0]).ravel()
        off.append(np.diag(np.array(rigid_model["D_u"](q))))
        on.append(np.diag(np.array(am_model["D_u"](q))))
    return np.array(off), np.array(on)


def test_the_documented_size_of_the_effect_at_hover(rigid_model, am_model) -> None:
    """docs/model.md, "Added mass": the table of diag D_u with and without over the gait
    cycle is what the model gives (to the printed digits)."""
    off, on = _hover_diagonals(rigid_model, am_model)
    text = (REPO / "docs" / "model.md").read_text()
    section = text.split("## Added mass", 1)[1].split("\n## ", 1)[0]
    ratio = on / off
    for k, i in enumerate(co.BODY):
        name = co.NAMES[i]
        row = re.search(rf"^\| `{name}` \|(.*)\|\s*$", section, re.M)
        assert row is not None, f"no row for {name} in docs/model.md, 'Added mass'"
        cells = [c.strip() for c in row.group(1).split("|")]
        printed = [float(cells[0]), float(cells[1]), float(cells[2]), *map(float, cells[3].split("–"))]
        got = [off[:, k].mean(), on[:, k].mean(), ratio[:, k].mean(), ratio[:, k].min(), ratio[:, k].max()]
        for p, g in zip(printed, got, strict=True):
            assert p == pytest.approx(g, rel=6e-4), (name, p, g)
