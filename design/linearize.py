"""Linearisation about the hover trim, as python-control StateSpace objects.

- :func:`linearize_plant`: the mechanical plant [q_f; dq_f] at the trim, its Jacobians
  averaged over the gait cycle (the standard averaged model of a periodically forced
  system; see the function for what is left out). Outputs: the guard pose x_1.
- :func:`design_model`: the extended-state model of Eq. 16 linearised at the trim,
  states [x_1; x_2; x_3] (18), inputs [u; G], outputs x_1.
- :func:`structural_report`: controllability and observability by the PBH test.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import control
import numpy as np

from aerobat.design.extended_state import ExtendedStateModel
from aerobat.design.trim import HoverTrim
from aerobat.symbolic import coordinates as co
from aerobat.symbolic import state as st
from aerobat.symbolic.model import Model
from aerobat.symbolic.plant import full_coordinates

GUARD_OUTPUTS = [f"y_{co.NAMES[i]}" for i in co.GUARD]


def linearize_plant(model: Model, trim: HoverTrim, n_phases: int = 100) -> control.StateSpace:
    """Cycle-averaged linearisation of the mechanical plant at the trim (module docstring).

    States [q_f; dq_f] (24), inputs the thrusts, outputs the guard pose. The Jacobians of
    the free dynamics are averaged over the gait (wings moving, the aerodynamic force
    frozen at its cycle mean). The aerodynamic lag states are *not* averaged: their rates
    2U/c (up to ~10^3 1/s) are much faster than the gait, so the averaged 56-state
    Jacobian is not a valid model (it shows a spurious eigenvalue near +200 1/s while the
    periodic orbit is Floquet-stable: held_gait's transient converges). The aerodynamic
    damping and stiffness are left to the disturbance x_3 that the ESO estimates.
    """
    fd = model["free_dynamics_ext"]
    gait = model["gait"]
    nf, nu = st.NF, model.n_thrusters
    qf, dqf, u, t = ca.SX.sym("q_f", nf), ca.SX.sym("dq_f", nf), ca.SX.sym("u", nu), ca.SX.sym("t")
    g = gait(t)
    x = st.pack(qf, dqf)  # the plant state without the aerodynamic states
    q, dq = full_coordinates(x, g)
    ddq = fd(q, dq, u, g[2], ca.SX.zeros(co.NQ))
    f = st.pack(dqf, ddq)
    jac = ca.Function("plant_jacobians", [qf, dqf, u, t], [ca.jacobian(f, x), ca.jacobian(f, u)])
    ts = np.arange(n_phases) / (n_phases * model.gait.frequency)
    A_all, B_all = jac.map(n_phases)(
        np.tile(trim.q_f[:, None], n_phases), np.zeros((nf, n_phases)), np.tile(trim.u[:, None], n_phases), ts[None, :]
    )
    n = st.size(0)
    A = np.array(A_all).reshape(n, n_phases, n).mean(axis=1)
    B = np.array(B_all).reshape(n, n_phases, nu).mean(axis=1)
    C = np.zeros((len(co.GUARD), n))
    C[np.arange(len(co.GUARD)), st.GUARD_Q] = 1.0
    names = [r["name"] for r in st.table(0)]
    return control.ss(
        A,
        B,
        C,
        np.zeros((len(co.GUARD), nu)),
        states=names,
        inputs=[th.name for th in model.config.thrusters],
        outputs=GUARD_OUTPUTS,
        name="plant",
    )


def design_model(es: ExtendedStateModel, trim: HoverTrim, n_thrusters: int) -> control.StateSpace:
    """Eq. 16 linearised at the trim: d[x1;x2;x3] = A [x1;x2;x3] + B u + E G, y = x1."""
    ng = len(co.GUARD)
    x1 = trim.q_f[st.GUARD_Q]
    X1, X2, X3, U = ca.SX.sym("x1", ng), ca.SX.sym("x2", ng), ca.SX.sym("x3", ng), ca.SX.sym("u", n_thrusters)
    f = es.g1(X1, X2) + es.g2(X1) @ U + es.g3(X1) @ X3
    jac = ca.Function("design_jacobians", [X1, X2, X3, U], [ca.jacobian(f, ca.vertcat(X1, X2, X3)), ca.jacobian(f, U)])
    Jx, Ju = (np.array(v) for v in jac(x1, np.zeros(ng), trim.x3, trim.u))
    Z, I = np.zeros((ng, ng)), np.eye(ng)
    A = np.block([[Z, I, Z], [Jx], [Z, Z, Z]])
    B = np.hstack([np.vstack([np.zeros((ng, n_thrusters)), Ju, np.zeros((ng, n_thrusters))]), np.vstack([Z, Z, I])])
    C = np.hstack([I, Z, Z])
    g = [co.NAMES[i] for i in co.GUARD]
    states = [f"x1_{n}" for n in g] + [f"x2_{n}" for n in g] + [f"x3_{n}" for n in g]
    inputs = [f"u{k}" for k in range(n_thrusters)] + [f"G_{n}" for n in g]
    return control.ss(
        A,
        B,
        C,
        np.zeros((ng, n_thrusters + ng)),
        states=states,
        inputs=inputs,
        outputs=GUARD_OUTPUTS,
        name="extended_state",
    )


@dataclass(frozen=True)
class StructuralReport:
    """Uncontrollable / unobservable eigenvalues by the PBH test (empty: none)."""

    n_states: int
    uncontrollable: list[complex]
    unobservable: list[complex]

    def describe(self) -> str:
        c = "controllable" if not self.uncontrollable else f"{len(self.uncontrollable)} uncontrollable modes"
        o = "observable" if not self.unobservable else f"{len(self.unobservable)} unobservable modes"
        return f"{self.n_states} states: {c}, {o}"


def structural_report(sys: control.StateSpace, inputs: list[int] | None = None, rtol: float = 1e-9) -> StructuralReport:
    """PBH test at every eigenvalue: rank [A - lambda I, B] and rank [A - lambda I; C]."""
    A, B, C = np.asarray(sys.A), np.asarray(sys.B), np.asarray(sys.C)
    if inputs is not None:
        B = B[:, inputs]
    n = A.shape[0]
    unc, uno = [], []
    for lam in np.unique(np.round(np.linalg.eigvals(A), 9)):
        M = A - lam * np.eye(n)
        s_c = np.linalg.svd(np.hstack([M, B]), compute_uv=False)
        s_o = np.linalg.svd(np.vstack([M, C]), compute_uv=False)
        if s_c[-1] <= rtol * s_c[0]:
            unc.append(complex(lam))
        if s_o[-1] <= rtol * s_o[0]:
            uno.append(complex(lam))
    return StructuralReport(n, unc, uno)
