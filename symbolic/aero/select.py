"""The strip force model a configuration selects (``[aero] model``), and its broadside
normal-force coefficient on the configured wing."""

from __future__ import annotations

import numpy as np

from aerobat.config import Config
from aerobat.symbolic.aero.lifting_line import LiftingLine
from aerobat.symbolic.aero.models import (
    NoAero,
    QuasiSteadyBladeElement,
    StripForceModel,
    UnsteadyLiftingLine,
    dickinson_coefficients,
)
from aerobat.symbolic.aero.separated import SeparatedLiftingLine
from aerobat.symbolic.aero.strips import Strip, half_span
from aerobat.symbolic.aero.wagner import WagnerCoefficients


def broadside_coefficient(model: StripForceModel) -> float:
    """The strip model's own normal-force coefficient C_N of the whole wing broadside to a
    steady uniform stream (alpha = 90 deg on every strip): the normal force over
    1/2 rho u^2 sum_i c_i b_i. ``separated``: eta K_v, the lifting line's steady broadside
    loading (its downwash included) times the section's K_v; ``quasi_steady``: Dickinson's
    C_D(90 deg) (C_L(90 deg) = 0.10 is left out); ``unsteady`` and ``none``: 0 (no force
    normal to the plate at 90 deg)."""
    if isinstance(model, SeparatedLiftingLine):
        # normal force per rho at u_n = 1 m/s: eta sum_i b_i pi c_i K_v / (2 pi) = eta K_v sum_i c_i b_i / 2
        return model.broadside_loading * model.normal_coefficient
    if isinstance(model, QuasiSteadyBladeElement):
        return float(dickinson_coefficients(90.0)[1])
    return 0.0


def wagner_of(cfg: Config) -> WagnerCoefficients:
    """The two-lag Wagner coefficients of the configuration's ``[aero]`` table."""
    a = cfg.aero
    return WagnerCoefficients(a.wagner_psi1, a.wagner_eps1, a.wagner_psi2, a.wagner_eps2)


def make_strip_model(cfg: Config, strips: list[Strip]) -> StripForceModel:
    """The strip force model selected by ``cfg.aero.model``."""
    rho = cfg.environment.air_density
    chords = np.array([s.chord for s in strips])
    widths = np.array([s.width for s in strips])
    if cfg.aero.model == "unsteady":
        line = LiftingLine(np.array([s.station for s in strips]), chords, half_span(cfg), wagner_of(cfg))
        return UnsteadyLiftingLine(line, widths, rho)
    if cfg.aero.model == "separated":
        line = LiftingLine(np.array([s.station for s in strips]), chords, half_span(cfg), wagner_of(cfg))
        return SeparatedLiftingLine(line, widths, rho, fading=cfg.aero.span_coupling == "fading")
    if cfg.aero.model == "quasi_steady":
        return QuasiSteadyBladeElement(chords, widths, rho)
    return NoAero(len(strips))
