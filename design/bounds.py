"""Bounds for the observer design: ||G(t)|| = ||dx_3/dt|| during hovering and the ranges
of g_3 over a hover envelope, written to ``bounds.json`` with how each was obtained.

G(t). FREE_BODY (default): the guard is held at the hover trim (its coordinates fixed),
Aerobat moves in its bands under gravity, the bands' damping, the wings' inertia and the
unsteady aerodynamics; the generalized force it exerts on the guard's coordinates is,
from the guard rows of the 14-DoF equations,

    x_3 = [Q_aero + Q_damping - D ddq - H]_g + M_G ddq_g + h_G     (ddq_g = 0, dq_g = 0 here),

and G = dx_3/dt by central differences of the simulated x_3 (fixed-step RK4 at 400 steps
per gait cycle, after the start-up transient). This is repeated over the gait's frequency
range; per channel the peak and the 99th percentile are reported, and the design uses the
peak times a stated margin. The closed loop of the simulation (tests/verify/test_simulate.py)
checks that the flying guard's |G| stays inside this bound. HELD_BODY holds Aerobat too.

g_3. g_3(x_1) = M_G(x_1)^-1 depends on the guard's roll and pitch through the Euler-rate
map; it is sampled densely over |roll|, |pitch| <= the envelope, its diagonal ranges and
its largest off-diagonal ratios recorded, and widened by the stated inertia uncertainty.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum

import casadi as ca
import numpy as np

from aerobat.design.body import held_guard_dynamics as held_guard_dynamics
from aerobat.design.body import held_guard_run
from aerobat.design.extended_state import ExtendedStateModel
from aerobat.design.trim import HoverTrim
from aerobat.errors import AerobatError
from aerobat.symbolic import coordinates as co
from aerobat.symbolic.aero.flapping import held_gait
from aerobat.symbolic.model import Model


@dataclass(frozen=True)
class DisturbanceBound:
    """Per-channel peak and 99th percentile of |G| [N/s, N m/s], the norm's peak, and how."""

    frequencies: list[float]
    peak: list[float]
    p99: list[float]
    norm_peak: float
    method: str


@dataclass(frozen=True)
class G3Range:
    """g_3 over the envelope: nominal diagonal at the trim, per-channel r = g3_jj / g3_hat
    range, the largest |g3_jk| / g3_jj (k != j), and how."""

    nominal: list[float]
    r_min: list[float]
    r_max: list[float]
    coupling: list[float]
    method: str


def held_guard_disturbance(
    model: Model, trim: HoverTrim, frequency: float, cycles: int = 6, steps_per_cycle: int = 400
) -> tuple[np.ndarray, np.ndarray]:
    """(t, x_3(t)) with the guard held at the trim and Aerobat free in its bands."""
    t, x3, _ = held_guard_run(model, trim, frequency, cycles, steps_per_cycle)
    return t, x3


class BoundsError(AerobatError):
    """A bound could not be identified (e.g. the simulation diverged)."""


class DisturbanceMethod(Enum):
    """HELD_BODY: guard and Aerobat held at the trim, the wings flapping (x_3 from the
    guard rows of the holding force; always well defined). FREE_BODY: guard held, Aerobat
    free in its bands (what the paper's Results describe; diverges when the model is
    unstable)."""

    HELD_BODY = "held_body"
    FREE_BODY = "free_body"


def held_body_disturbance(model: Model, trim: HoverTrim, frequency: float) -> tuple[np.ndarray, np.ndarray]:
    """(t, x_3(t)) over one cycle of the periodic orbit, guard and Aerobat held at the trim:
    x_3 = h_G(x_1, 0) - hold_g(t), the guard rows of the holding force."""
    import dataclasses

    m = dataclasses.replace(model, gait=model.gait.with_frequency(frequency))
    # the saved gait Function has the model's frequency baked in: rebuild it for this one
    t_sym = ca.SX.sym("t")
    a, da, dda = m.gait.symbolic(t_sym)
    fns = dict(model.functions)
    fns["gait"] = ca.Function("gait", [t_sym], [a, da, dda], ["t"], ["a", "da", "dda"])
    m = dataclasses.replace(m, functions=fns)
    r = held_gait(m, cycles=1, steps_per_cycle=400, q_f=trim.q_f, periodic_start=True)
    return r.t, trim.guard_bias - r.hold[:, co.GUARD_IN_FREE]


def disturbance_bound(
    model: Model,
    trim: HoverTrim,
    frequencies: list[float] | None = None,
    method: DisturbanceMethod = DisturbanceMethod.FREE_BODY,
    cycles: int = 6,
    settle_cycles: int = 2,
) -> DisturbanceBound:
    """|G| per channel over the gait's frequency range (module docstring)."""
    f0 = model.gait.frequency
    freqs = frequencies or [0.9 * f0, f0, 1.1 * f0]
    peaks, p99s, norms = [], [], []
    for f in freqs:
        if method is DisturbanceMethod.HELD_BODY:
            t, x3 = held_body_disturbance(model, trim, f)
            # periodic: difference across the cycle boundary too
            x3p = np.vstack([x3[-1:], x3, x3[:1]])
            G = (x3p[2:] - x3p[:-2]) / (2 * (t[1] - t[0]))
        else:
            t, x3 = held_guard_disturbance(model, trim, f, cycles=cycles)
            if not np.all(np.isfinite(x3)):
                k = int(np.argmax(~np.isfinite(x3).all(axis=1)))
                raise BoundsError(
                    f"free-body identification diverged at t = {t[k]:.3f} s ({f:g} Hz): Aerobat's motion in its "
                    "bands is unstable in this model (try method held_body, the quasi_steady aerodynamics, or "
                    "band damping)"
                )
            keep = t >= settle_cycles / f
            G = np.gradient(x3, t, axis=0)[keep]
        peaks.append(np.abs(G).max(axis=0))
        p99s.append(np.percentile(np.abs(G), 99, axis=0))
        norms.append(float(np.linalg.norm(G, axis=1).max()))
    return DisturbanceBound(
        [float(f) for f in freqs],
        np.max(peaks, axis=0).tolist(),
        np.max(p99s, axis=0).tolist(),
        float(max(norms)),
        (
            "guard and Aerobat held at the hover trim, periodic orbit, 400 steps per cycle"
            if method is DisturbanceMethod.HELD_BODY
            else f"guard held at the hover trim, Aerobat free in its bands, RK4 at 400 steps per cycle over "
            f"{cycles} cycles per frequency (first {settle_cycles} discarded)"
        )
        + f"; G by central differences of x_3; frequencies {[round(f, 3) for f in freqs]} Hz",
    )


def g3_range(
    es: ExtendedStateModel, trim: HoverTrim, tilt: float = 0.3, inertia_uncertainty: float = 0.1, n: int = 41
) -> G3Range:
    """Ranges of g_3 over |roll|, |pitch| <= tilt [rad] (module docstring)."""
    x1_trim = trim.q_f[co.GUARD_IN_FREE]
    nominal = np.diag(np.array(es.g3(x1_trim)))
    grid = np.linspace(-tilt, tilt, n)
    R = np.array(np.meshgrid(grid, grid)).reshape(2, -1)
    X1 = np.zeros((co.NG, R.shape[1]))
    X1[co.GUARD_ROLL], X1[co.GUARD_PITCH], X1[co.GUARD_YAW] = R[0], R[1], x1_trim[co.GUARD_YAW]
    G3 = np.array(es.g3.map(R.shape[1])(X1)).reshape(co.NG, R.shape[1], co.NG)  # [i, sample, j]
    diag = np.stack([G3[j, :, j] for j in range(co.NG)])
    r_min = diag.min(axis=1) / nominal / (1 + inertia_uncertainty)
    r_max = diag.max(axis=1) / nominal * (1 + inertia_uncertainty)
    coupling = [float(np.max(np.abs(np.delete(G3[j], j, axis=1)).max(axis=1) / diag[j])) for j in range(co.NG)]
    return G3Range(
        nominal.tolist(),
        np.minimum(r_min, 1.0).tolist(),
        np.maximum(r_max, 1.0).tolist(),
        coupling,
        f"dense sampling, {n} x {n} grid of |roll|, |pitch| <= {tilt} rad at the trim yaw, widened by "
        f"+-{inertia_uncertainty:.0%} mass/inertia uncertainty",
    )
