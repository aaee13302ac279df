"""Closed-loop hover simulation of the full model (docs/design.md, "Observer and controller"
and "What the tests show").

Plant: the 14-DoF model with the unsteady aerodynamic states and the prescribed gait
(``plant_w(x, u, t, wind, p, forcing)``, not the design model; ``p`` a :class:`Perturbation`,
``forcing`` the scenario's external force on the guard), integrated by fixed-step RK4 with
``substeps`` steps per control period (default 4: 0.5 ms at T_s = 2 ms, 364 steps per gait
cycle; tests/verify/test_simulate.py halves the step and bounds the change), compiled with the
host's C compiler (:mod:`aerobat.jit`).

Loop, once per control period T_s (what the firmware does):

1. the sensors deliver y_k (motion-capture position, latest frame after its latency;
   IMU attitude) and a validity flag per channel (:mod:`aerobat.verify.scenario`);
2. with the design's swing damper on, the controller's damper adds its accelerations to
   ref_k's roll, pitch and yaw r'' from Aerobat's measured relative angles
   (:mod:`aerobat.design.law.swing`: the NumPy damper with the Python law, the generated
   ``aerobat_swing`` with the generated C); u_k = thrust(xhat_k, ref_k) (the onboard law,
   :mod:`aerobat.design.law`);
3. the plant runs T_s with u_k held;
4. xhat_{k+1} = observe(xhat_k, u_k, y_k, valid_k, T_s).

The controller is the onboard law evaluated through CasADi (``controller="python"``) or
any object with the same ``tick`` (the generated C through ctypes,
:mod:`aerobat.codegen.sil`); its ``damper`` (None: off) is the swing damper that flies
with it, so the reference the law gets comes from one code path whichever controller
flies. The reference as given to the law, after the damper, is the result's ``ref_law``.
The estimate starts at the first measurement with zero rates and the trim's disturbance
x_3* (the firmware's init does the same).

The true generalized disturbance x_3(t) along the trajectory (for the estimation figure
and the certificate check) comes from the guard rows of the full plant
(:func:`aerobat.design.extended_state.true_disturbance_along`).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Protocol

import casadi as ca
import numpy as np

from aerobat.design.artefacts import Design
from aerobat.design.compat import check_compatible
from aerobat.design.controller import Structure
from aerobat.design.extended_state import ExtendedStateModel, extended_state_model, true_disturbance_along
from aerobat.design.law import NG, NX, OnboardLaw, OnboardParameters, onboard_law
from aerobat.design.law.swing import MEASURED as SWING_MEASURED
from aerobat.design.law.swing import SwingDamper
from aerobat.design.trim import HoverTrim
from aerobat.errors import AerobatError
from aerobat.jit import FastCall, compile_functions
from aerobat.progress import ProgressBar
from aerobat.symbolic import coordinates as co
from aerobat.symbolic import state as st
from aerobat.symbolic.integrate import rk4_accumulate
from aerobat.symbolic.model import Model
from aerobat.symbolic.perturbed import free_dynamics_perturbed, nominal_for
from aerobat.symbolic.plant import plant_with_wind
from aerobat.symbolic.thrusters import lift_thrusters
from aerobat.verify.scenario import AXES, NO_FORCING, Scenario
from aerobat.verify.sensors import Sensors

G_IDX = st.GUARD_Q  # guard pose within the plant state


class SimulationError(AerobatError):
    """The simulation failed (non-finite state, bad inputs)."""


class Damper(Protocol):
    """A swing damper (:class:`aerobat.design.law.swing.SwingDamper`, the C's
    :class:`aerobat.codegen.sil.CSwing`): at rest after ``reset``; ``add_to`` adds its
    accelerations to a reference's r'' in place; ``gains`` [1/s], roll, pitch, yaw."""

    gains: np.ndarray

    def reset(self) -> None: ...

    def add_to(self, ref: np.ndarray, angles: np.ndarray, valid: bool = True) -> np.ndarray: ...


class Controller(Protocol):
    """One control period: thrust from the current estimate, then the observer update
    with that thrust (the onboard law's ``tick``). Returns (u, xhat_next, status). A
    controller may have a ``damper`` (:class:`Damper` or None), which :func:`run` calls
    before ``tick``."""

    def tick(
        self, xhat: np.ndarray, ref: np.ndarray, y: np.ndarray, valid: np.ndarray, dt: float
    ) -> tuple[np.ndarray, np.ndarray, int]: ...


@dataclass
class PythonController:
    """The onboard law through its (compiled) CasADi ``tick``, with the Python (double) swing damper
    of the design (``damper``, None when its gains are 0)."""

    law: OnboardLaw
    compiled: dict[str, ca.Function] = field(default_factory=dict)
    damper: SwingDamper | None = None

    def __post_init__(self) -> None:
        self._tick = FastCall(self.compiled.get("aerobat_tick", self.law.tick))

    def tick(
        self, xhat: np.ndarray, ref: np.ndarray, y: np.ndarray, valid: np.ndarray, dt: float
    ) -> tuple[np.ndarray, np.ndarray, int]:
        u, xn, s = self._tick(xhat, ref, y, valid, dt)
        return u.copy(), xn.copy(), int(s[0])


@dataclass
class Simulator:
    """Everything a closed-loop run needs, built once (compiled plant step, law)."""

    model: Model
    design: Design
    es: ExtendedStateModel
    law: OnboardLaw
    trim: HoverTrim  # the design's
    step: ca.Function  # (x, u, t, wind, p, forcing) -> x after T_s
    x3_true: ca.Function  # (x, u, t, wind, p, forcing) -> x3
    compiled: dict[str, ca.Function]
    substeps: int
    Ts: float
    physical: bool = False

    @staticmethod
    def build(
        model: Model, design: Design, substeps: int = 4, compile: bool = True, physical: bool = False
    ) -> Simulator:
        """Build the simulator of ``model`` closed by the onboard law of ``design``.

        Parameters
        ----------
        model : Model
            The derived model (the plant and the model the law was designed on).
        design : Design
            The design made for ``model`` (design.json); its sample time T_s [s] is the
            control period.
        substeps : int
            RK4 steps per control period: the integration step is T_s / substeps [s].
        compile : bool
            Compile the plant step and the law with the host's C compiler, cached
            (:mod:`aerobat.jit`); False evaluates them in CasADi's virtual machine.
        physical : bool
            A plant that also takes the masses, inertias and bands as inputs
            (:class:`Perturbation`; its cost: benchmarks/README.md, "simulate.py"), for
            sweeps that draw them.

        Returns
        -------
        Simulator
            The compiled plant step, the onboard law, the trim and the extended-state
            model, ready for :meth:`run`.

        Raises
        ------
        IncompatibleDesign
            ``design`` was made for another model (:func:`aerobat.design.compat.check_compatible`).
        SimulationError
            ``substeps`` is not an integer >= 1.
        """
        check_compatible(model.config, design)
        if not (isinstance(substeps, int) and substeps >= 1):
            raise SimulationError(f"substeps = {substeps!r}: must be an integer >= 1")
        cfg = model.config
        es = extended_state_model(model)
        law = onboard_law(model, design, es)
        Ts = float(design.sample_time)
        tree = model.tree
        fdp = free_dynamics_perturbed(model.functions, cfg, tree) if physical else None
        pw = plant_with_wind(model["free_dynamics_ext"], model["gait"], cfg, tree, fdp, forcing=True)
        nx = pw.size_in(0)[0]
        h = Ts / substeps
        X, U, T, Wd = ca.MX.sym("x", nx), ca.MX.sym("u", len(cfg.thrusters)), ca.MX.sym("t"), ca.MX.sym("wind", 3)
        P = ca.MX.sym("p", pw.size_in(4)[0])
        Fo = ca.MX.sym("forcing", pw.size_in(5)[0])
        acc = rk4_accumulate(pw, h, substeps, "acc", time=2, kind="MX")  # pw(x, u, t, wind, p, forcing)
        xs, _ = acc(X, U, T, Wd, P, Fo)
        step = ca.Function(
            "sim_step", [X, U, T, Wd, P, Fo], [xs[:, -1]], ["x", "u", "t", "wind", "p", "forcing"], ["x_next"]
        )
        x3f = true_disturbance_along(model, es, pw, name="sim_x3")
        fns = [step, x3f, law.tick]
        lib = f"aerobat_sim_s{substeps}" + ("_physical" if physical else "")
        compiled = compile_functions(fns, lib) if compile else {f.name(): f for f in fns}
        return Simulator(
            model,
            design,
            es,
            law,
            design.trim,
            compiled["sim_step"],
            compiled["sim_x3"],
            compiled,
            substeps,
            Ts,
            physical,
        )

    def python_controller(self) -> PythonController:
        """The onboard law through CasADi, with the compiled ``tick`` of :meth:`build` and
        the design's swing damper in Python, in double (None when its gains are 0)."""
        damper = SwingDamper.from_parameters(self.law.params, self.model.config.gait.frequency)
        return PythonController(self.law, self.compiled, damper)

    def run(
        self,
        scenario: Scenario,
        controller: Controller | None = None,
        progress: bool = False,
        perturbation: Perturbation | None = None,
    ) -> SimResult:
        """Fly ``scenario`` in closed loop, one control period T_s at a time (module docstring).

        Parameters
        ----------
        scenario : Scenario
            What the run does (:mod:`aerobat.verify.scenario`): its duration [s], initial
            offset [m, rad], reference steps, measurement dropouts, gusts and sensors.
        controller : Controller or None
            The law in the loop: None for the onboard law through CasADi
            (:meth:`python_controller`), or e.g. the generated C through ctypes
            (:class:`aerobat.codegen.sil.CController`).
        progress : bool
            Draw a progress bar on stderr.
        perturbation : Perturbation or None
            How the plant differs from the model the law was designed on (a sweep's
            draw); None for the nominal plant.

        Returns
        -------
        SimResult
            The time series at the control instants, in SI units (angles in rad).

        Raises
        ------
        SimulationError
            The plant state became non-finite or left the model's chart (a pitch near
            90 deg: control was lost), or the scenario asks what the law cannot do (a
            roll or pitch step with the cascaded law).
        """
        return run(self, scenario, controller or self.python_controller(), progress, perturbation)


@dataclass(frozen=True, kw_only=True)
class SimResult:
    """Time series at the control instants t_k (N rows), built by keyword. Units: SI,
    angles in rad; the thrusts' limits f_min, f_max [N]; the run's wall time [s], per part
    of the loop in ``timing`` [s]. Its metrics: :func:`aerobat.verify.results.metrics`."""

    scenario: Scenario
    t: np.ndarray  # (N,)
    x1: np.ndarray  # (N, 6) true guard pose
    x2: np.ndarray  # (N, 6) true guard rates
    ref: np.ndarray  # (N, 6) reference (roll, pitch: the trim tilt, for the metrics)
    y: np.ndarray  # (N, 6) measurement given to the observer
    valid: np.ndarray  # (N, 6)
    xhat: np.ndarray  # (N, NX) (aerobat.design.law.state: x1, x2, x3, xbar3)
    u: np.ndarray  # (N, n_u) thrusts held over [t_k, t_k + T_s)
    x3: np.ndarray  # (N, 6) true generalized disturbance
    gyro: np.ndarray  # (N, 3) IMU body rates
    body: np.ndarray  # (N, 6) Aerobat's pose relative to the mount
    status: np.ndarray  # (N,) status bits (observer | thrust)
    wall_seconds: float
    timing: dict[str, float]
    f_min: np.ndarray
    f_max: np.ndarray
    ref_law: np.ndarray  # (N, 18) r, r', r'' as given to the law's thrust (after the swing damper)
    lift: np.ndarray  # indices of the lift thrusters (aerobat.symbolic.thrusters.lift_thrusters)


def reference(scenario: Scenario, trim: HoverTrim, t: np.ndarray) -> np.ndarray:
    """r(t) (N, 6): the trim pose plus the scenario's steps (r' = r'' = 0 between steps)."""
    r = np.tile(trim.q_f[G_IDX], (len(t), 1))
    for s in scenario.reference_steps:
        r[t >= s.time, AXES.index(s.axis)] += s.value
    return r


PITCH_GUARD, PITCH_BODY = st.q_row(co.INDEX["guard_pitch"]), st.q_row(co.INDEX["body_pitch"])
PITCH_LIMIT = math.radians(80.0)  # a run stops before the ZYX chart's singularity at 90 deg


@dataclass(frozen=True)
class Perturbation:
    """How the simulated plant differs from the model the law was designed on (the Monte
    Carlo draws of :mod:`aerobat.verify.sweep`); the controller does not know. Nominal: all
    scales 1, offsets 0.

    - ``aero_scale``: factor on the wings' aerodynamic force; ``gait_rate``: the gait's
      frequency over the model's; ``thrust_scale``: per thruster, delivered / commanded
      thrust (0 = a dead thruster; None = all 1);
    - physical (need ``Simulator.build(..., physical=True)``,
      :mod:`aerobat.symbolic.perturbed`): scales of the guard's and Aerobat's core body's
      mass and inertia, a stiffness scale per band, and per band an offset of its body
      anchor (body frame) [m]."""

    aero_scale: float = 1.0
    gait_rate: float = 1.0
    thrust_scale: tuple[float, ...] | None = None
    guard_mass_scale: float = 1.0
    guard_inertia_scale: float = 1.0
    body_mass_scale: float = 1.0
    body_inertia_scale: float = 1.0
    band_stiffness_scale: tuple[float, ...] | None = None
    band_anchor_offset: tuple[tuple[float, float, float], ...] | None = None

    def physical_vector(self, n_bands: int) -> np.ndarray:
        ks = np.ones(n_bands) if self.band_stiffness_scale is None else np.asarray(self.band_stiffness_scale, float)
        off = np.zeros((n_bands, 3)) if self.band_anchor_offset is None else np.asarray(self.band_anchor_offset, float)
        if ks.shape != (n_bands,) or off.shape != (n_bands, 3):
            raise SimulationError(
                f"band_stiffness_scale has {ks.size} entries and band_anchor_offset shape {off.shape}: the model has "
                f"{n_bands} bands (expected {n_bands} and ({n_bands}, 3))"
            )
        scales = [self.guard_mass_scale, self.guard_inertia_scale, self.body_mass_scale, self.body_inertia_scale]
        return np.concatenate([scales, ks, off.ravel()])

    def vector(self, n_thrusters: int, n_bands: int, physical: bool) -> np.ndarray:
        """``p`` of the simulator's plant (:func:`aerobat.symbolic.plant.plant_with_wind`)."""
        ts = np.ones(n_thrusters) if self.thrust_scale is None else np.asarray(self.thrust_scale, float)
        if ts.shape != (n_thrusters,):
            raise SimulationError(f"thrust_scale has {ts.size} entries: the model has {n_thrusters} thrusters")
        ph = self.physical_vector(n_bands)
        base = np.concatenate([[self.aero_scale, self.gait_rate], ts])
        if physical:
            return np.concatenate([base, ph])
        if not np.array_equal(ph, nominal_for(n_bands)):
            raise SimulationError(
                "this perturbation changes masses, inertias or bands: build the simulator with "
                "Simulator.build(..., physical=True)"
            )
        return base


def run(
    sim: Simulator,
    scenario: Scenario,
    controller: Controller,
    progress: bool = False,
    perturbation: Perturbation | None = None,
) -> SimResult:
    """One closed-loop run (module docstring)."""
    tilted = [st.axis for st in scenario.reference_steps if st.axis in ("roll", "pitch")]
    if tilted and sim.law.params.structure is Structure.CASCADED:
        raise SimulationError(
            f"scenario {scenario.name!r}: reference steps in {', '.join(sorted(set(tilted)))}: the cascaded law "
            "(rank-5 thruster layout) chooses roll and pitch itself to make the horizontal force; step x, y, z or yaw"
        )
    Ts = sim.Ts
    n = round(scenario.duration / Ts)
    cfg = sim.model.config
    trim = sim.trim
    dq0 = np.zeros(st.NF)
    dq0[st.BODY_Q] = trim.dq_u
    x = st.pack(trim.q_f, dq0, trim.xi0)  # on the free body's periodic orbit (phase 0)
    x[G_IDX] += np.asarray(scenario.initial_offset)
    tt = np.arange(n) * Ts
    ref = reference(scenario, trim, tt)
    nu = len(cfg.thrusters)
    X = np.empty((n, x.size))
    Y, V, XH, U = np.empty((n, NG)), np.empty((n, NG)), np.empty((n, NX)), np.empty((n, nu))
    GY, ST = np.empty((n, 3)), np.zeros(n, dtype=np.int64)
    WIND = np.tile(np.asarray(cfg.aero.wind, float), (n, 1))
    if scenario.gust:
        WIND[tt >= scenario.gust.time] = scenario.gust.wind
    # r, r' = 0, r'' = 0 (steps); the swing damper adds to r'' in place: the reference the law got
    R18 = np.hstack([ref, np.zeros((n, 2 * NG))])
    sensors = Sensors(scenario, Ts, n)
    X1, X2 = np.empty((n, NG)), np.empty((n, NG))
    g2 = np.array(st.GUARD_DQ)
    xhat: np.ndarray | None = None
    timing = {"sensors": 0.0, "controller": 0.0, "plant": 0.0}
    bar = ProgressBar(n, f"simulate {scenario.name}", transient=True) if progress else None
    t_wall = time.perf_counter()
    step = FastCall(sim.step)
    p = (perturbation or Perturbation()).vector(len(cfg.thrusters), len(cfg.bands), sim.physical)
    forcing = np.asarray(scenario.forcing.vector() if scenario.forcing else NO_FORCING, float)
    damper = _damper_of(controller, sim.law.params)  # None: the law without it (every gain 0)
    swing_cols = [st.q_row(co.INDEX[name]) for name in SWING_MEASURED]
    SW = np.zeros((n, len(swing_cols)))  # Aerobat's true relative roll, pitch, yaw (its markers)
    for k in range(n):
        t = k * Ts
        X[k] = x
        X1[k], X2[k] = x[G_IDX], x[g2]
        c0 = time.perf_counter()
        y, valid = Y[k], V[k]
        sensors.measure(k, X1, X2, y, valid, GY[k])
        c1 = time.perf_counter()
        if xhat is None:
            xhat = sim.law.initial_estimate(y, trim.x3)
        XH[k] = xhat
        ref_k = R18[k]
        if damper is not None:  # Aerobat's swing damped through the guard's motion (design/law/swing.py)
            SW[k] = x[swing_cols]
            damper.add_to(ref_k, sensors.body_angles(k, SW[: k + 1]), bool(sensors.position_valid[k]))
        u, xhat, ST[k] = controller.tick(xhat, ref_k, y, valid, Ts)
        U[k] = u
        c2 = time.perf_counter()
        x = step(x, u, t, WIND[k], p, forcing)[0].copy()
        c3 = time.perf_counter()
        timing["sensors"] += c1 - c0
        timing["controller"] += c2 - c1
        timing["plant"] += c3 - c2
        if not math.isfinite(x.sum()):  # a NaN or Inf anywhere reaches the sum
            raise SimulationError(f"scenario {scenario.name!r}: the plant state became non-finite at t = {t:.4f} s")
        if abs(x[PITCH_GUARD]) > PITCH_LIMIT or abs(x[PITCH_BODY]) > PITCH_LIMIT:
            which = "guard" if abs(x[PITCH_GUARD]) > PITCH_LIMIT else "Aerobat (relative to its mount)"
            raise SimulationError(
                f"scenario {scenario.name!r}: the pitch of {which} reached "
                f"{math.degrees(max(abs(x[PITCH_GUARD]), abs(x[PITCH_BODY]))):.0f} deg at t = {t:.4f} s, near the "
                "ZYX Euler singularity at 90 deg: the run has left the model's chart (it has lost control)"
            )
        if bar is not None and k % 250 == 0:
            bar.advance(min(250, n - k))
    if bar is not None:
        bar.close()
    wall = time.perf_counter() - t_wall
    x3m = sim.x3_true.map(n)
    x3 = np.array(x3m(X.T, U.T, tt[None, :], WIND.T, np.tile(p[:, None], (1, n)), np.tile(forcing[:, None], (1, n)))).T
    return SimResult(
        scenario=scenario,
        t=tt,
        x1=X1,
        x2=X2,
        ref=ref.copy(),
        y=Y,
        valid=V,
        xhat=XH,
        u=U,
        x3=x3,
        gyro=GY,
        body=X[:, st.BODY_Q],
        status=ST,
        wall_seconds=wall,
        timing=timing,
        f_min=np.array([t.f_min for t in cfg.thrusters]),
        f_max=np.array([t.f_max for t in cfg.thrusters]),
        ref_law=R18,
        lift=lift_thrusters(cfg),
    )


def _damper_of(controller: Controller, params: OnboardParameters) -> Damper | None:
    """The controller's swing damper, at rest, checked against the design's gains (the
    law's ``params``, :meth:`~aerobat.design.law.parameters.OnboardParameters.from_design`):
    a controller without one flies a design with the damper on only if it says so
    (``damper`` None) and its gains are 0."""
    damper: Damper | None = getattr(controller, "damper", None)
    want = np.array(params.swing_gains, float)
    have = np.zeros(3) if damper is None else np.asarray(damper.gains, float)
    if not np.allclose(have, want, rtol=1e-6, atol=0.0):
        raise SimulationError(
            f"the controller's swing damper has gains {have.tolist()} 1/s, the design's spec {want.tolist()} "
            "(swing_damping_roll, _pitch, _yaw): fly the design with its own controller (a component generated "
            "from this design)"
        )
    if damper is not None:
        damper.reset()
    return damper
