"""A general 3-D wing with the same strip models: any planar planform, a prescribed flap
(and optional pitch) motion, in a freestream — for comparison with other wings and codes.

Wing frame: x forward (chord towards the leading edge), y to the left (span), z up. The
wing is symmetric about its root (x-z plane); the left half is described, the right is
its mirror image. Freestream speed U at incidence alpha: the air's velocity relative to
the unflapped wing is U (-cos alpha, 0, sin alpha) (air from ahead and below for
alpha > 0). Each half flaps by phi(t) about the x axis through its root at (0, +-y_root, 0)
(the right half by -phi, so both tips rise together) and may pitch by theta(t) about its
own span axis (nose up positive, about the quarter chord).

Example::

    import numpy as np
    from aerobat.symbolic.aero.wing3d import Planform, simulate_wing
    wing = Planform.rectangular(half_span=0.15, chord=0.05, n_strips=10)
    res = simulate_wing(wing, speed=3.0, incidence=np.radians(5), t_end=0.5,
                        flap=lambda t: (0.3 * np.sin(30 * t), 9.0 * np.cos(30 * t)))
    res["force"].mean(axis=0)  # N, wing frame

With ``added_mass=True`` the motions return (angle, rate, acceleration) and the result
also holds the strips' added-mass (non-circulatory) force and moment, from the air's
impulse (:func:`added_mass_loads`; docs/model.md, "Added mass").
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import casadi as ca
import numpy as np

from aerobat.symbolic.aero.added_mass import impulse_loads, plate_added_inertia, plate_added_mass
from aerobat.symbolic.aero.lifting_line import LiftingLine
from aerobat.symbolic.aero.models import QuasiSteadyBladeElement, StripForceModel, UnsteadyLiftingLine
from aerobat.symbolic.aero.separated import BROADSIDE_NORMAL_COEFFICIENT, SeparatedLiftingLine
from aerobat.symbolic.aero.strips import StripKinematics
from aerobat.symbolic.aero.wagner import JONES, WagnerCoefficients
from aerobat.symbolic.spatial import rot_axis

AngleRate = Callable[[float], tuple[float, float]]
"""t -> (angle [rad], rate [rad/s])"""
AngleRateAcceleration = Callable[[float], tuple[float, float, float]]
"""t -> (angle [rad], rate [rad/s], acceleration [rad/s^2])"""


@dataclass(frozen=True)
class Planform:
    """Left half of a symmetric wing: strip centres y_i (> y_root) [m], widths [m], chords
    [m], half span l (tip, measured from the centreline) [m], root station y_root [m]."""

    stations: np.ndarray
    widths: np.ndarray
    chords: np.ndarray
    half_span: float
    y_root: float = 0.0
    reference_area: float | None = None  # both halves; default: sum of strip areas

    @staticmethod
    def rectangular(half_span: float, chord: float, n_strips: int, spacing: str = "cosine") -> Planform:
        """A rectangular wing; strips uniform in theta = arccos(y/l) ("cosine", the classical
        collocation, well conditioned as n grows) or uniform in y ("uniform")."""
        if spacing == "cosine":
            edges = half_span * np.cos(np.linspace(0.5 * np.pi, 0.0, n_strips + 1))
        elif spacing == "uniform":
            edges = np.linspace(0.0, half_span, n_strips + 1)
        else:
            raise ValueError(f"spacing = {spacing!r}: must be 'cosine' or 'uniform'")
        centres = half_span * np.cos(0.5 * (np.arccos(edges[1:] / half_span) + np.arccos(edges[:-1] / half_span)))
        return Planform(centres, np.diff(edges), np.full(n_strips, chord), half_span, 0.0, 2 * half_span * chord)

    @staticmethod
    def elliptic(half_span: float, root_chord: float, n_strips: int) -> Planform:
        """Elliptic chord c = c_0 sqrt(1 - (y/l)^2), strips uniform in theta = arccos(y/l)."""
        th_edges = np.linspace(0.5 * np.pi, 0.0, n_strips + 1)
        th = 0.5 * (th_edges[1:] + th_edges[:-1])
        y = half_span * np.cos(th)
        widths = np.diff(half_span * np.cos(th_edges))
        return Planform(y, widths, root_chord * np.sin(th), half_span, 0.0, np.pi * root_chord * half_span / 2)

    @property
    def area(self) -> float:
        """Reference area, both halves. [m^2]"""
        if self.reference_area is not None:
            return float(self.reference_area)
        return float(2 * np.sum(self.widths * self.chords))

    def line(self, wagner: WagnerCoefficients = JONES, downwash: bool = True) -> LiftingLine:
        """The lifting line over both halves (left stations, then mirrored right)."""
        s = np.concatenate([self.stations, -self.stations])
        c = np.concatenate([self.chords, self.chords])
        return LiftingLine(s, c, self.half_span, wagner, downwash)


WING_MODELS = ("unsteady", "separated", "quasi_steady")


def steady_lift_coefficient(wing: Planform, incidence: float, model: str = "unsteady") -> float:
    """C_L of the steady lifting line (no time integration: xi at its fixed point).

    ``unsteady``: from the series' exact span integral L = rho U (pi l / 2) a_1 (small
    incidence). ``separated``: the normal force rho Gamma (|u_t| + K_v/(2 pi) |u_n|) per unit
    span (separated.py) times cos(alpha), its attached part by the same exact integral,
    the vortex part summed over the strips, at the span coupling cos^2(alpha) of a uniform
    incidence and with its broadside-loading factor."""
    if model not in ("unsteady", "separated"):
        raise ValueError(f"model = {model!r}: must be 'unsteady' or 'separated'")
    line = wing.line()
    N = line.n
    u_n = np.full(N, np.sin(incidence))  # unit speed
    # separated: the span coupling at a uniform incidence is cos^2(alpha) (separated.py)
    kappa = np.cos(incidence) ** 2 if model == "separated" else 1.0
    # steady state: z_k = q / eps_k, so Gamma = pi c q (Phi_0 + psi_1 + psi_2) = pi c q
    S, W = line.matrix("S"), line.matrix("W")
    pc = np.pi * np.concatenate([wing.chords, wing.chords])
    a = np.linalg.solve(S + kappa * pc[:, None] * W, pc * u_n)
    lift_per_rho = (np.pi * wing.half_span / 2) * a[0]
    if model == "separated":
        ca_, sa = abs(np.cos(incidence)), abs(np.sin(incidence))
        widths = np.concatenate([wing.widths, wing.widths])
        vortex = (BROADSIDE_NORMAL_COEFFICIENT / (2 * np.pi)) * sa * float(np.sum((S @ a) * widths))
        eta = SeparatedLiftingLine(line, widths, 1.0).broadside_loading
        lift_per_rho = (kappa + (1 - kappa) * eta) * (ca_ * lift_per_rho + vortex) * np.cos(incidence)
    return float(lift_per_rho / (0.5 * wing.area))


def simulate_wing(
    wing: Planform,
    speed: float,
    incidence: float,
    t_end: float,
    flap: AngleRate | AngleRateAcceleration | None = None,
    pitch: AngleRate | AngleRateAcceleration | None = None,
    model: str = "unsteady",
    air_density: float = 1.225,
    dt: float | None = None,
    wagner: WagnerCoefficients = JONES,
    added_mass: bool = False,
) -> dict[str, np.ndarray]:
    """Force and moment time series of the wing (wing frame, moment about the origin).

    Returns t [s], force (n x 3) [N], moment (n x 3) [N m], circulation (n x strips)
    [m^2/s]. Fixed-step RK4; dt default: half the fastest lag time constant
    c_min / (2 U eps_2) (RK4 is stable to 2.8 of it). With ``added_mass`` (``flap`` and
    ``pitch`` then return (angle, rate, acceleration)) also force_added_mass and
    moment_added_mass (n x 3) [N, N m] of :func:`added_mass_loads`, beside the
    circulatory force and moment (which do not include them).
    """
    if model not in WING_MODELS:
        raise ValueError(f"model = {model!r}: must be one of {', '.join(WING_MODELS)}")
    motions = (flap, pitch)  # as given (added_mass_loads needs their accelerations)
    flap = flap or (lambda t: (0.0, 0.0))
    pitch = pitch or (lambda t: (0.0, 0.0))
    n_half = len(wing.stations)
    N = 2 * n_half
    chords = np.concatenate([wing.chords, wing.chords])
    widths = np.concatenate([wing.widths, wing.widths])
    line = wing.line(wagner)
    strip_model: StripForceModel = {
        "unsteady": lambda: UnsteadyLiftingLine(line, widths, air_density),
        "separated": lambda: SeparatedLiftingLine(line, widths, air_density),
        "quasi_steady": lambda: QuasiSteadyBladeElement(chords, widths, air_density),
    }[model]()
    # symbolic strip kinematics from (phi, dphi, theta, dtheta)
    ph, dph, th, dth = (ca.SX.sym(n) for n in ("phi", "dphi", "theta", "dtheta"))
    v_air = ca.DM([-speed * np.cos(incidence), 0.0, speed * np.sin(incidence)])
    P, Rs, V = [], [], []
    for i in range(N):
        side = 1.0 if i < n_half else -1.0
        y = float(wing.stations[i % n_half])
        c = float(chords[i])
        R_flap = rot_axis(0, side * ph)
        R = R_flap @ rot_axis(1, -th)  # pitch nose-up about the span axis
        r_local = ca.DM([-0.25 * c, side * (y - wing.y_root), 0.0])  # quarter chord
        root = ca.DM([0.0, side * wing.y_root, 0.0])
        p = root + R @ r_local
        omega = ca.vertcat(side * dph, 0, 0) + R_flap @ ca.vertcat(0, -dth, 0)
        P.append(p)
        Rs.append(R)
        V.append(v_air - ca.cross(omega, p - root))
    kin = StripKinematics.from_frames(P, Rs, V)
    xi = ca.SX.sym("xi", strip_model.n_states)
    ev = strip_model.evaluate(kin, xi)
    F, M = ca.SX.zeros(3), ca.SX.zeros(3)
    for p, f in zip(P, ev.forces, strict=True):
        F, M = F + f, M + ca.cross(p, f)
    gam = ev.circulation if ev.circulation is not None else ca.SX.zeros(N)
    kin_in = [ph, dph, th, dth]
    rhs = ca.Function("rhs", [xi, *kin_in], [ev.dxi, F, M, gam])
    if dt is None:
        dt = float(0.5 * np.min(chords) / (2 * max(speed, 1e-3) * max(wagner.eps1, wagner.eps2)))
    n_steps = int(np.ceil(t_end / dt))
    dt = t_end / n_steps
    t = np.linspace(0.0, t_end, n_steps + 1)

    def kin_at(tt: float) -> list[float]:
        a, da = flap(tt)[:2]
        b, db = pitch(tt)[:2]
        return [a, da, b, db]

    state = np.zeros(strip_model.n_states)
    out_F, out_M, out_G = np.zeros((n_steps + 1, 3)), np.zeros((n_steps + 1, 3)), np.zeros((n_steps + 1, N))
    for k in range(n_steps + 1):
        tk = t[k]
        k0 = kin_at(tk)
        r0 = rhs(state, *k0)
        out_F[k], out_M[k], out_G[k] = (np.array(v).ravel() for v in r0[1:])
        if k == n_steps or strip_model.n_states == 0:
            continue
        km = kin_at(tk + 0.5 * dt)
        d1 = np.array(r0[0]).ravel()
        d2 = np.array(rhs(state + 0.5 * dt * d1, *km)[0]).ravel()
        d3 = np.array(rhs(state + 0.5 * dt * d2, *km)[0]).ravel()
        d4 = np.array(rhs(state + dt * d3, *kin_at(tk + dt))[0]).ravel()
        state = state + dt / 6 * (d1 + 2 * d2 + 2 * d3 + d4)
    out = {"t": t, "force": out_F, "moment": out_M, "circulation": out_G}
    if added_mass:
        out.update(added_mass_loads(wing, t, speed, incidence, *motions, air_density=air_density))
    return out


def added_mass_loads(
    wing: Planform,
    t: np.ndarray,
    speed: float,
    incidence: float,
    flap: AngleRate | AngleRateAcceleration | None = None,
    pitch: AngleRate | AngleRateAcceleration | None = None,
    air_density: float = 1.225,
) -> dict[str, np.ndarray]:
    """The strips' added-mass force and moment (wing frame, about the origin) at times t.

    The motion of :func:`simulate_wing` (flap phi about x at the root, pitch theta about
    the span axis, the freestream); each strip is a flat plate with the apparent mass
    rho pi c^2 b / 4 at its mid-chord point and rho pi c^4 b / 128 in pitch about it
    (:mod:`aerobat.symbolic.aero.added_mass`), its force and moment minus the rates of
    change of the air's impulse (:func:`impulse_loads`). They depend on the prescribed
    motion only (no state). ``flap`` and ``pitch`` (None: held at zero) return (angle,
    rate, acceleration). Returns force_added_mass and moment_added_mass (n x 3) [N, N m].
    """
    motion = [_with_acceleration(name, m) for name, m in (("flap", flap), ("pitch", pitch))]
    n_half = len(wing.stations)
    s, ds, dds = ca.SX.sym("s", 2), ca.SX.sym("ds", 2), ca.SX.sym("dds", 2)
    points, frames, masses, inertias = [], [], [], []
    for i in range(2 * n_half):
        side = 1.0 if i < n_half else -1.0
        k = i % n_half
        c, b = float(wing.chords[k]), float(wing.widths[k])
        R = rot_axis(0, side * s[0]) @ rot_axis(1, -s[1])  # as simulate_wing's strips
        root = ca.DM([0.0, side * wing.y_root, 0.0])
        points.append(root + R @ ca.DM([-0.5 * c, side * (float(wing.stations[k]) - wing.y_root), 0.0]))
        frames.append(R)
        masses.append(plate_added_mass(air_density, c, b))
        inertias.append(plate_added_inertia(air_density, c, b))
    v_air = ca.DM([-speed * np.cos(incidence), 0.0, speed * np.sin(incidence)])
    F, M = impulse_loads(points, frames, np.array(masses), np.array(inertias), s, ds, dds, v_air)
    fn = ca.Function("added_mass_loads", [s, ds, dds], [F, M])
    out_F, out_M = np.zeros((len(t), 3)), np.zeros((len(t), 3))
    for k, tk in enumerate(t):
        (a, da, dda), (b, db, ddb) = (m(float(tk)) for m in motion)
        Fk, Mk = fn([a, b], [da, db], [dda, ddb])
        out_F[k], out_M[k] = np.array(Fk).ravel(), np.array(Mk).ravel()
    return {"force_added_mass": out_F, "moment_added_mass": out_M}


def _with_acceleration(
    name: str, motion: AngleRate | AngleRateAcceleration | None
) -> Callable[[float], tuple[float, ...]]:
    """``motion``, checked to return (angle, rate, acceleration); None: held at zero."""
    if motion is None:
        return lambda t: (0.0, 0.0, 0.0)
    m = motion

    def checked(t: float) -> tuple[float, ...]:
        out = tuple(m(t))
        if len(out) != 3:
            raise ValueError(
                f"{name}({t!r}) = {out!r}: the added-mass loads need (angle, rate, acceleration), 3 numbers"
            )
        return out

    return checked
