"""Separated-flow strip force: the lifting line + Wagner with the leading-edge suction
lost, a normal force carried by the leading-edge vortex, and a span coupling that fades as
the flow separates (docs/aerodynamics.md, "Separated flow at high incidence" and "Span
coupling at high incidence").

The circulation and its lag states are the unsteady lifting line's
(:mod:`aerobat.symbolic.aero.lifting_line`: Gamma_i, xi' = Pi_1(U) xi + Pi_2(U) u_n) with
its downwash scaled by the span coupling kappa below. The attached Kutta–Joukowski force
rho Gamma b (e_span x v_eff) has a normal part rho Gamma b |u_t| and a chordwise part
rho Gamma b q, the leading-edge suction. On a sharp plate at the low Reynolds numbers of
flapping flight the suction is lost and the force stays normal to the plate (Dickinson,
Lehmann & Sane, Science 284, 1999: C_L / C_D = cot(alpha) for their revolving wing);
Polhamus's suction analogy (NASA TN D-3767, 1966) puts a leading-edge-vortex normal force
in its place, C_N = K_p sin(alpha) cos(alpha) + K_v sin^2(alpha). Written per strip with the
lifting line supplying K_p (2 pi and the downwash, through Gamma) and Wagner's lag acting on
the whole static characteristic (Taha, Hajj & Beran, Aerospace Science and Technology 34,
2014):

    F_i = (kappa + (1 - kappa) eta) rho b_i Gamma_i (|u_t,i| + (K_v / 2 pi) |u_n,i|) n_i

with |x| = sqrt(x^2 + eps^2) (smooth, eps = EPS_SPEED). With alpha = atan2(|u_n|, |u_t|)
the bracket is U (cos(alpha) + (K_v / 2 pi) sin(alpha)), multiplied out so that nothing
divides by U: a strip at rest (Gamma = 0, u = 0) carries no force. The sign comes from
Gamma (that of the lagged normal-wash) alone, so the force pushes the plate along the
normal-wash for either sign of u_n and for forward or reversed flow (u_t of either sign).

Span coupling. Prandtl's downwash is that of a planar trailing-vortex sheet shed from the
trailing edge of a wing in attached flow. At broadside incidence the flow separates from
both edges and that sheet is not there; the finite span's effect on a broadside plate is
its aspect-ratio dependence of C_D (Hoerner, Fluid-Dynamic Drag, 1965), and flapping
counter-torque is predicted and measured with independent blade elements carrying 3-D
coefficients (Hedrick, Cheng & Deng, Science 324, 2009; Cheng & Deng, IEEE T-RO 27, 2011).
So the coupling follows the share of the attached flow, the dynamic-pressure-weighted
cos^2(alpha) over the wing (the potential part of Polhamus's normal force carries
cos^2(alpha) relative to the vortex part's sin^2(alpha) in his lift, C_L = K_p sin(alpha)
cos^2(alpha) + K_v cos(alpha) sin^2(alpha)):

    kappa = sum_i c_i b_i u_t,i^2 / sum_i c_i b_i U_i^2        (1 attached, 0 broadside)

and the strips' own circulation carries the 3-D broadside coefficient of the planar wing,
eta K_v, eta = sum_i b_i Gamma_i / sum_i b_i pi c_i of the same lifting line's steady
loading under a uniform normal-wash (:attr:`SeparatedLiftingLine.broadside_loading`). Both
limits are the coupled lifting line's: at small incidence kappa -> 1 (the lift slope
2 pi / (1 + 2 / AR) of an elliptic wing), and a planar plate broadside to a steady stream
carries the same total normal force (kappa = 0, eta K_v; the AR-3 plate's C_D = 1.39). In
between, on a flapping, folded, broadside wing, the strips no longer exchange circulation
through a straight line's downwash (docs/aerodynamics.md, "Span coupling at high incidence":
it reversed the circulation against its own normal-wash on a quarter of the strip samples
and took the wings' damping of body roll to below zero). For a steady 2-D section
Gamma = pi c u_n and eta = 1, so C_N(90 deg) = K_v exactly.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from aerobat.symbolic.aero.models import SEPARATED_FLOW, AeroEvaluation, Domain, UnsteadyLiftingLine
from aerobat.symbolic.aero.strips import EPS_SPEED, StripKinematics

BROADSIDE_NORMAL_COEFFICIENT = 2.4
"""K_v: a 2-D flapping plate's normal-force coefficient at 90 deg, C_D(90 deg) = 1.4 + 1.0 of
the fit C_D = 1.4 - cos(2 alpha) to 2-D computations of a hovering wing (Wang, Birch &
Dickinson, J. Exp. Biol. 207, 2004; restated as the force model of Berman & Wang, J. Fluid
Mech. 582, 2007); a 2-D plate translating steadily has 1.98 (Hoerner,
Fluid-Dynamic Drag, 1965). docs/aerodynamics.md, "Separated flow at high incidence"."""


def smooth_abs(x: Any) -> Any:
    """sqrt(x^2 + eps^2), eps = EPS_SPEED: |x| to 1e-6 m/s, differentiable at 0."""
    return ca.sqrt(x**2 + EPS_SPEED**2)


def normal_force_factor(u_t: Any, u_n: Any, normal_coefficient: float) -> Any:
    """|u_t| + (K_v / 2 pi) |u_n| [m/s]: the speed that multiplies rho Gamma b in the normal force."""
    return smooth_abs(u_t) + (normal_coefficient / (2.0 * np.pi)) * smooth_abs(u_n)


@dataclass(frozen=True)
class SeparatedLiftingLine(UnsteadyLiftingLine):
    """Lifting line + Wagner (lifting_line.py, as :class:`UnsteadyLiftingLine`) with the
    separated force law and the fading span coupling (module docstring):
    F_i = (kappa + (1 - kappa) eta) rho Gamma_i b_i (|u_t| + K_v/(2 pi) |u_n|) n_i, normal to
    the strip.

    normal_coefficient: K_v, the 2-D section's normal-force coefficient at 90 deg;
    fading: the span coupling kappa follows the attached share of the flow (default);
    False keeps Prandtl's coupling at every incidence (kappa = 1, the model before the fade,
    for comparison)."""

    name: str = "separated"
    domain: Domain = SEPARATED_FLOW
    normal_coefficient: float = BROADSIDE_NORMAL_COEFFICIENT
    fading: bool = True

    @property
    def broadside_loading(self) -> float:
        """eta: the lifting line's steady loading of the planar wing under a uniform
        normal-wash over the independent strips', sum_i b_i Gamma_i / sum_i b_i pi c_i."""
        b, c = np.asarray(self.widths, float), np.asarray(self.line.chords, float)
        gamma = self.line.steady_circulation(np.ones(self.line.n))
        return float(np.sum(b * gamma) / np.sum(b * np.pi * c))

    def span_coupling(self, kin: StripKinematics) -> Any:
        """kappa = sum_i c_i b_i u_t,i^2 / sum_i c_i b_i U_i^2: the dynamic-pressure-weighted
        cos^2(alpha) over the wing, in [0, 1) (U includes eps^2, so a wing at rest gives 0)."""
        w = np.asarray(self.line.chords, float) * np.asarray(self.widths, float)
        num = sum(float(w[i]) * kin.u_t[i] ** 2 for i in range(self.line.n))
        den = sum(float(w[i]) * kin.U[i] ** 2 for i in range(self.line.n))
        return num / den

    def strip_force(self, kin: StripKinematics, line_out: dict[str, Any], i: int) -> Any:
        """World force on strip i [N] at the span coupling kappa = 1: along its normal, with
        the leading-edge suction lost."""
        speed = normal_force_factor(kin.u_t[i], kin.u_n[i], self.normal_coefficient)
        return self.air_density * line_out["Gamma"][i] * float(self.widths[i]) * speed * kin.z[i]

    def evaluate(self, kin: StripKinematics, xi: Any) -> AeroEvaluation:
        if not self.fading or not self.line.downwash:
            return super().evaluate(kin, xi)
        kappa = self.span_coupling(kin)
        out = self.line.evaluate(xi, kin.u_n, kin.U, coupling=kappa)
        scale = kappa + (1.0 - kappa) * self.broadside_loading
        forces = [scale * self.strip_force(kin, out, i) for i in range(self.line.n)]
        return AeroEvaluation(out["dxi"], forces, out["Gamma"], out["w"])
