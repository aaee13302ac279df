"""Fixed-step RK4 over a CasADi Function, one step or ``steps`` of them in one ``mapaccum``.

The right-hand side is a Function ``rhs(x, ..., t, ...) -> (dx/dt, *extra)``: the state x
is its first input, the time its input ``time`` (default 1), every other input a
parameter held over the step. One step of size h is the classical RK4

    k1 = f(x, t),  k2 = f(x + h/2 k1, t + h/2),  k3 = f(x + h/2 k2, t + h/2),
    k4 = f(x + h k3, t + h),  x_next = x + h/6 (k1 + 2 k2 + 2 k3 + k4),

returned as ``(x_next, t + h, *extra)`` with the further outputs of ``rhs`` evaluated at the
step's start (x, t). The step is built on symbols of ``kind``, by default that of ``rhs``:
on SX symbols an SX right-hand side is inlined into one expression (fast in CasADi's
virtual machine); on MX symbols each of the four evaluations stays one call node (the
compiled simulation plant: the generated C calls the right-hand side four times instead of
repeating its code).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import casadi as ca
import numpy as np


def rk4_step(rhs: ca.Function, h: float, name: str = "rk4", time: int = 1, kind: str | None = None) -> ca.Function:
    """One RK4 step of size ``h`` [s] of ``rhs`` (module docstring): a Function with the
    inputs of ``rhs`` and the outputs ``(x_next, t + h, *extra)``; ``kind``: ``"SX"`` or
    ``"MX"`` symbols (None: those of ``rhs``)."""
    if not 0 < time < rhs.n_in():
        raise ValueError(
            f"time = {time}: must index one of the inputs 1..{rhs.n_in() - 1} of {rhs.name()!r} (input 0 is the state)"
        )
    if rhs.size_out(0) != rhs.size_in(0):
        raise ValueError(
            f"{rhs.name()!r}: its first output has shape {rhs.size_out(0)}, its state input {rhs.size_in(0)}: "
            "the first output must be dx/dt"
        )
    kind = kind or ("SX" if rhs.is_a("SXFunction") else "MX")
    if kind not in ("SX", "MX"):
        raise ValueError(f"kind = {kind!r}: must be 'SX', 'MX' or None (the kind of the right-hand side)")
    sym = ca.SX.sym if kind == "SX" else ca.MX.sym
    args: list[Any] = [sym(rhs.name_in(i), rhs.sparsity_in(i)) for i in range(rhs.n_in())]
    x, t = args[0], args[time]

    def at(xs: Any, ts: Any) -> list[Any]:
        a = list(args)
        a[0], a[time] = xs, ts
        return rhs.call(a)

    k1, *extra = at(x, t)
    k2 = at(x + h / 2 * k1, t + h / 2)[0]
    k3 = at(x + h / 2 * k2, t + h / 2)[0]
    k4 = at(x + h * k3, t + h)[0]
    return ca.Function(name, args, [x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4), t + h, *extra])


def rk4_accumulate(
    rhs: ca.Function, h: float, steps: int, name: str, step_name: str = "rk4", time: int = 1, kind: str | None = None
) -> ca.Function:
    """``steps`` RK4 steps of :func:`rk4_step` in one ``mapaccum`` named ``name``: from
    (x_0, t_0, parameters) to ``(X, T, *extra)``, the states and times after each step as the
    columns of X (nx x steps) and T (1 x steps), the extra outputs at each step's start."""
    if not (isinstance(steps, int) and steps >= 1):
        raise ValueError(f"steps = {steps!r}: must be an integer >= 1")
    return rk4_step(rhs, h, step_name, time, kind).mapaccum(name, steps, [0, time], [0, 1])


def affine_fixed_point(end_of: Callable[[np.ndarray], np.ndarray], n: int) -> np.ndarray:
    """The fixed point z* = Phi z* + b of an affine map on R^n (one cycle of the aerodynamic
    lag states with the kinematics prescribed: RK4 keeps it affine), from one batched call
    ``end_of(Z)`` on the n + 1 columns Z = [0, e_1, ..., e_n]: b = end_of(0),
    Phi e_j = end_of(e_j) - b; n = 0 gives the empty vector."""
    if n == 0:
        return np.zeros(0)
    ends = np.asarray(end_of(np.hstack([np.zeros((n, 1)), np.eye(n)])), float)
    b = ends[:, 0]
    Phi = ends[:, 1:] - b[:, None]
    return np.asarray(np.linalg.solve(np.eye(n) - Phi, b))
