"""Strip force models behind one interface: unsteady lifting line + Wagner, the same
with the separated-flow force law (separated.py), the quasi-steady blade-element model
of Dickinson et al. (1999), or none.

Each model takes the strip kinematics (:class:`StripKinematics`) and its own state xi and
returns d(xi)/dt and the world-frame force on every strip (applied at the strip's
reference point). Selected by ``[aero] model`` in the configuration
(:func:`aerobat.symbolic.aero.select.make_strip_model`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Protocol

import casadi as ca
import numpy as np

from aerobat.symbolic.aero.lifting_line import LiftingLine
from aerobat.symbolic.aero.strips import EPS_SPEED, StripKinematics


@dataclass(frozen=True)
class AeroEvaluation:
    """dxi: state derivative; forces: world force per strip [N]; circulation per strip
    [m^2/s] and induced downwash [m/s] where the model has them (else None)."""

    dxi: Any
    forces: list[Any]
    circulation: Any = None
    downwash: Any = None


@dataclass(frozen=True)
class Domain:
    """Where a strip force model holds, as data.

    The effective incidence |alpha| [deg] (the angle between the chord and the in-plane
    relative air velocity, folded into [0, 90]) must lie in [alpha_min_deg, alpha_max_deg],
    and the chord Reynolds number U c / nu in [reynolds_min, reynolds_max] (None: not
    limited by the model). ``source``: where the limits come from.
    """

    alpha_min_deg: float
    alpha_max_deg: float
    source: str
    reynolds_min: float | None = None
    reynolds_max: float | None = None

    def contains(self, alpha_deg: np.ndarray, reynolds: np.ndarray) -> np.ndarray:
        """Elementwise: is (|alpha| [deg], Re) inside the domain?"""
        a = np.abs(np.asarray(alpha_deg, float))
        re = np.asarray(reynolds, float)
        inside = (a >= self.alpha_min_deg) & (a <= self.alpha_max_deg)
        if self.reynolds_min is not None:
            inside &= re >= self.reynolds_min
        if self.reynolds_max is not None:
            inside &= re <= self.reynolds_max
        return inside


#: thin-airfoil theory (the lifting line's 2 pi lift slope, Wagner's function) assumes
#: attached flow; beyond about 15-20 deg the flow separates (stall): the lower end is taken.
ATTACHED_FLOW = Domain(
    0.0,
    15.0,
    "thin-airfoil theory assumes attached flow: beyond about 15-20 deg of incidence the flow separates (stall)",
)
#: Dickinson, Lehmann & Sane (Science 1999) fitted C_L, C_D over 0-90 deg on a revolving wing.
DICKINSON_FIT = Domain(
    0.0,
    90.0,
    "Dickinson, Lehmann & Sane (1999) fitted C_L, C_D over 0-90 deg on a revolving wing at Re ~ 1e2-1e4",
    reynolds_min=1e2,
    reynolds_max=1e4,
)
#: the separated-flow lifting line (separated.py): the attached lifting line's limit at small
#: incidence, a normal force from 2-D hovering-wing data at 90 deg (Re ~ 1e2; the same range
#: as Dickinson's revolving-wing data is taken)
SEPARATED_FLOW = Domain(
    0.0,
    90.0,
    "the lifting line at small incidence, Polhamus's normal force with K_v from hovering- and revolving-wing "
    "data (Wang, Birch & Dickinson 2004; Dickinson, Lehmann & Sane 1999) up to 90 deg at Re ~ 1e2-1e4",
    reynolds_min=1e2,
    reynolds_max=1e4,
)
#: no force, nothing that could fail to hold
NO_FORCE = Domain(0.0, 90.0, "no aerodynamic force: no incidence or Reynolds number is outside it")


class StripForceModel(Protocol):
    """What every strip force model provides: its number of states, its name (the
    configuration's ``[aero] model``), its domain of validity (:class:`Domain`, reported
    by :mod:`aerobat.symbolic.aero.diagnostics`) and ``evaluate(kin, xi) -> AeroEvaluation``."""

    @property
    def n_states(self) -> int: ...

    @property
    def name(self) -> str: ...

    @property
    def domain(self) -> Domain: ...

    def evaluate(self, kin: StripKinematics, xi: Any) -> AeroEvaluation: ...


@dataclass(frozen=True)
class UnsteadyLiftingLine:
    """Lifting line + Wagner (lifting_line.py); F_i = rho Gamma_i b_i (e_span x v_eff)."""

    line: LiftingLine
    widths: np.ndarray
    air_density: float
    name: str = "unsteady"
    domain: Domain = ATTACHED_FLOW

    @property
    def n_states(self) -> int:
        return self.line.n_states

    def strip_force(self, kin: StripKinematics, line_out: dict[str, Any], i: int) -> Any:
        """World force on strip i [N] from the lifting line's outputs ``line_out``
        (``Gamma``, ``w``): the circulatory Kutta-Joukowski force."""
        v_eff = kin.v_rel[i] - line_out["w"][i] * kin.z[i]
        return self.air_density * line_out["Gamma"][i] * float(self.widths[i]) * ca.cross(kin.y[i], v_eff)

    def evaluate(self, kin: StripKinematics, xi: Any) -> AeroEvaluation:
        out = self.line.evaluate(xi, kin.u_n, kin.U)
        forces = [self.strip_force(kin, out, i) for i in range(self.line.n)]
        return AeroEvaluation(out["dxi"], forces, out["Gamma"], out["w"])


def dickinson_coefficients(alpha_deg: Any) -> tuple[Any, Any]:
    """Translational C_L, C_D of Dickinson, Lehmann & Sane (Science 1999), alpha in degrees:
    C_L = 0.225 + 1.58 sin(2.13 alpha - 7.2 deg), C_D = 1.92 - 1.55 cos(2.04 alpha - 9.82 deg)."""
    d = np.pi / 180.0
    return (
        0.225 + 1.58 * ca.sin((2.13 * alpha_deg - 7.2) * d),
        1.92 - 1.55 * ca.cos((2.04 * alpha_deg - 9.82) * d),
    )


@dataclass(frozen=True)
class QuasiSteadyBladeElement:
    """Quasi-steady blade elements, no state. alpha = atan2(|u_n|, |u_t|) in [0, 90] deg;
    drag along the relative air velocity, lift perpendicular to it in the chord-normal
    plane, on the side the air comes from: e_L = -sign(u_t) (e_span x v_hat)."""

    chords: np.ndarray
    widths: np.ndarray
    air_density: float
    name: str = "quasi_steady"
    n_states: int = 0
    domain: Domain = DICKINSON_FIT

    def evaluate(self, kin: StripKinematics, xi: Any) -> AeroEvaluation:
        forces = []
        for i in range(len(self.chords)):
            ut, un, U = kin.u_t[i], kin.u_n[i], kin.U[i]
            alpha = ca.atan2(ca.fabs(un), ca.fabs(ut) + EPS_SPEED) * (180.0 / np.pi)
            CL, CD = dickinson_coefficients(alpha)
            # in-plane relative velocity (spanwise flow ignored, as in strip theory)
            v_pl = ut * kin.x[i] + un * kin.z[i]
            qS = 0.5 * self.air_density * float(self.chords[i] * self.widths[i])
            lift_dir_times_U = -ca.sign(ut) * ca.cross(kin.y[i], v_pl)  # |.| = U
            forces.append(qS * U * (CL * lift_dir_times_U + CD * v_pl))
        return AeroEvaluation(ca.SX.zeros(0, 1), forces)


@dataclass(frozen=True)
class NoAero:
    """No aerodynamics (``[aero] model = "none"``): zero force on each of the ``n`` strips, no state."""

    n: int
    name: str = "none"
    n_states: int = 0
    domain: Domain = NO_FORCE

    def evaluate(self, kin: StripKinematics, xi: Any) -> AeroEvaluation:
        return AeroEvaluation(ca.SX.zeros(0, 1), [ca.SX.zeros(3) for _ in range(self.n)])
