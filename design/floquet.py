"""Is Aerobat's hang in its bands stable? Floquet multipliers of its periodic orbit with the
guard held at the trim.

With the guard held (:func:`aerobat.design.body.held_guard_dynamics`), Aerobat in its
bands and the wings' lag states form a time-periodic system s' = f(s, t), period T = 1/f_gait.
Its periodic orbit s*(t) is a fixed point of the one-cycle map P (s(0) -> s(T)); the
eigenvalues mu of the monodromy matrix dP/ds at s* are its Floquet multipliers (Floquet
theory; e.g. Nayfeh & Mook, *Nonlinear Oscillations*, Wiley 1979, ch. 5). A perturbation
along a mode grows by |mu| per gait cycle: the orbit is asymptotically stable when every
|mu| < 1. The guard's controller holds the guard still (it rejects the bands' force as a
disturbance), so a multiplier above 1 here is a swing of Aerobat that the closed loop does
not damp either.

P and dP/ds are one RK4 integration over a cycle (``steps_per_cycle`` steps) and its
forward-mode derivative (CasADi). The orbit is found by Newton's method on P(s) - s = 0 from
the trim's body state (``trim.dq_u``, ``trim.xi0``: already near the orbit when the trim was
refined, :func:`aerobat.design.trim.refine_free_body`).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from typing import TYPE_CHECKING

import casadi as ca
import numpy as np

from aerobat.symbolic import coordinates as co
from aerobat.symbolic.integrate import rk4_accumulate

if TYPE_CHECKING:
    from aerobat.design.artefacts.bounds import HangStability
    from aerobat.design.trim import HoverTrim
    from aerobat.symbolic.model import Model


class HangAnalysisWarning(UserWarning):
    """The hang's stability could not be analysed (the cycle map is not finite from the
    trim); the bounds stand without it."""


#: the body coordinates that name a mode: its largest entry, positions per 1 cm, angles per 0.1 rad
MODE_NAMES = tuple(co.COORDINATES[i].name for i in co.BODY)
MODE_SCALE = np.array([0.01 if co.COORDINATES[i].unit == "m" else 0.1 for i in co.BODY])


@dataclass(frozen=True)
class FloquetResult:
    """Floquet multipliers (complex, largest modulus first), the body coordinate that
    dominates each mode, the gait frequency [Hz], the orbit's state at phase 0 s* = (q_u,
    dq_u, xi), its residual |P(s*) - s*| and the Newton steps taken."""

    multipliers: np.ndarray
    modes: tuple[str, ...]
    frequency: float
    orbit: np.ndarray
    orbit_residual: float
    newton_steps: int
    steps_per_cycle: int = 400

    @property
    def spectral_radius(self) -> float:
        """max |mu|: the growth per gait cycle of the least damped mode."""
        return float(np.abs(self.multipliers[0]))

    @property
    def stable(self) -> bool:
        return self.spectral_radius < 1.0

    @property
    def doubling_cycles(self) -> float | None:
        """Gait cycles for the least damped mode to double (None when it decays, inf when neutral)."""
        return self.record().doubling_cycles

    def record(self, keep: int = 4) -> HangStability:
        """The result as bounds.json records it (:class:`~aerobat.design.artefacts.bounds.HangStability`):
        the ``keep`` largest multipliers and the least damped mode."""
        from aerobat.design.artefacts.bounds import HangStability

        mu = self.multipliers[:keep]
        return HangStability(
            multipliers=tuple((float(m.real), float(m.imag)) for m in mu),
            mode=self.modes[0],
            frequency=self.frequency,
            orbit_residual=self.orbit_residual,
            method=(
                f"Floquet multipliers of the one-cycle map, guard held at the trim (RK4, {self.steps_per_cycle} "
                f"steps per cycle; periodic orbit by Newton, {self.newton_steps} steps)"
            ),
        )

    def summary(self) -> str:
        """One line: stable or not, the least damped mode and, when it grows, how fast (the
        recorded one's, :meth:`HangStability.report <aerobat.design.artefacts.bounds.HangStability.report>`)."""
        return self.record().report()


def one_cycle_map(
    model: Model, trim: HoverTrim, frequency: float, steps_per_cycle: int = 400
) -> tuple[ca.Function, np.ndarray]:
    """``(P, s_0)``: P(s) -> (s(T), dP/ds) over one gait cycle from phase 0, and the trim's body state."""
    from aerobat.design.body import held_guard_dynamics

    f, s0 = held_guard_dynamics(model, trim, frequency)
    h = 1.0 / (frequency * steps_per_cycle)
    run = rk4_accumulate(f, h, steps_per_cycle, "cycle", "step")
    s = ca.MX.sym("s", s0.size)
    end = run(s, 0.0)[0][:, -1]
    return ca.Function("one_cycle", [s], [end, ca.jacobian(end, s)]), s0


def mode_name(vector: np.ndarray) -> str:
    """The body coordinate with the largest scaled entry (:data:`MODE_SCALE`) of a mode."""
    nb = len(co.BODY)
    return MODE_NAMES[int(np.argmax(np.abs(vector[:nb]) / MODE_SCALE))]


def held_guard_floquet(
    model: Model,
    trim: HoverTrim,
    frequency: float | None = None,
    steps_per_cycle: int = 400,
    newton: int = 3,
    tol: float = 1e-9,
) -> FloquetResult:
    """Floquet multipliers of Aerobat's periodic orbit in its bands, guard held at ``trim``
    (module docstring); ``frequency`` defaults to the model's gait frequency."""
    freq = float(frequency if frequency is not None else model.gait.frequency)
    P, s = one_cycle_map(model, trim, freq, steps_per_cycle)
    s = np.asarray(s, float).copy()
    eye = np.eye(s.size)
    steps = 0
    for steps in range(newton + 1):
        end, J = P(s)
        r = np.asarray(end).ravel() - s
        J = np.asarray(J)
        if not (np.all(np.isfinite(r)) and np.all(np.isfinite(J))):
            raise FloatingPointError("the held-guard cycle map is not finite from the trim")
        if np.linalg.norm(r) < tol or steps == newton:
            break
        s = s - np.linalg.solve(J - eye, r)
    mu, V = np.linalg.eig(J)
    order = np.argsort(-np.abs(mu))
    return FloquetResult(
        multipliers=mu[order],
        modes=tuple(mode_name(V[:, k]) for k in order),
        frequency=freq,
        orbit=s,
        orbit_residual=float(np.linalg.norm(r)),
        newton_steps=steps,
        steps_per_cycle=steps_per_cycle,
    )


def hang_stability(model: Model, trim: HoverTrim) -> HangStability | None:
    """What bounds.json records of the hang's stability (:meth:`FloquetResult.record`), at
    the model's gait frequency; None for a held body (``trim.method`` ``"held_body"``: no
    hang to analyse) and, with a :class:`HangAnalysisWarning`, when the analysis fails."""
    from aerobat.design.trim import HELD_BODY

    if trim.method == HELD_BODY:
        return None
    try:
        return held_guard_floquet(model, trim).record()
    except FloatingPointError as exc:
        warnings.warn(f"the hang's stability was not analysed: {exc}", HangAnalysisWarning, stacklevel=2)
        return None
