"""Unsteady lifting line with Wagner lag states per strip (docs/aerodynamics.md).

Circulation over the whole span, stations s in [-l, l], theta = arccos(s / l):

    Gamma(theta) = sum_{n=1..N} a_n sin(n theta)                       [m^2/s]
    w(theta)     = sum_n n a_n sin(n theta) / (4 l sin theta)          [m/s]  (Prandtl)

one collocation point per strip (N strips, N coefficients). At strip i the effective
normal-wash is q_i = u_n,i - w_i, and the circulation follows Wagner's indicial response
to it (Duhamel's integral, Jones's two exponentials, in distance travelled):

    Gamma_i = pi c_i (Phi_0 q_i + psi_1 eps_1 z_1,i + psi_2 eps_2 z_2,i),   Phi_0 = 1 - psi_1 - psi_2
    dz_k,i/dt = (2 U_i / c_i) (q_i - eps_k z_k,i)

For a step of q at constant U this gives Gamma = pi c q Phi(2 U t / c); harmonically,
pi c q C_J(k); steadily, pi c q (thin-airfoil 2 pi lift slope, Gamma = pi c U alpha).
Because Phi_0 != 0 the circulation responds at once to the kinematics: the coefficients
a are *algebraic*, not states. Collocating Gamma_i = (S a)_i and w_i = (W a)_i,

    (S + Phi_0 diag(pi c) W) a = diag(pi c) (Phi_0 u_n + Psi z),

a constant matrix M (geometry only), inverted once numerically. The aerodynamic state is
xi = Z = [z_1,1, z_2,1, ..., z_1,N, z_2,N] (2N lag states); with a = M^-1 diag(pi c)(...),

    dxi/dt = Pi_1(U) xi + Pi_2(U) u_n,     Gamma = Pi_3 xi + Pi_4 u_n,

Pi_1, Pi_2 scaled by the strip speeds U_i (time-varying), Pi_3, Pi_4 constant.

A span coupling kappa in [0, 1] scales the downwash (``evaluate(..., coupling=kappa)``,
q_i = u_n,i - kappa w_i; the separated-flow model's fade, separated.py): the matrix is
then S (I + kappa K), K = Phi_0 S^-1 diag(pi c) W, and with K = V Lambda V^-1 diagonalised
once (real blocks for complex pairs; the eigenvalues have positive real parts, so
I + kappa K is regular for every kappa >= 0), a = V (I + kappa Lambda)^-1 V^-1 S^-1 diag(pi c)
(Phi_0 u_n + Psi z): one division per real eigenvalue or complex pair, for a kappa
that varies in time. kappa = 1 is the constant-matrix form above (tested to round-off).

Force per strip (unsteady Kutta–Joukowski, circulatory part): F_i = rho Gamma_i b_i
(e_span,i x v_eff,i), v_eff = v_rel - w_i n_i (includes the induced drag), b_i the strip
width. The non-circulatory (added-mass) force is not in this force law: it is the strips'
apparent mass in the kinetic energy (``[aero] added_mass``; docs/model.md, "Added mass").
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np
import scipy.linalg

from aerobat.symbolic.aero.wagner import JONES, WagnerCoefficients


@dataclass(frozen=True)
class LiftingLine:
    """stations s_i (signed, |s| < l) [m], chords c_i [m], half span l [m]; ``downwash``
    False gives independent 2-D strips (W = 0)."""

    stations: np.ndarray
    chords: np.ndarray
    half_span: float
    wagner: WagnerCoefficients = JONES
    downwash: bool = True
    _m: dict[str, np.ndarray] = field(default_factory=dict, init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        s = np.asarray(self.stations, float)
        c = np.asarray(self.chords, float)
        l = float(self.half_span)
        if s.ndim != 1 or s.shape != c.shape or s.size == 0:
            raise ValueError(f"stations {s.shape} and chords {c.shape} must be equal-length vectors")
        if not np.all(np.abs(s) < l):
            raise ValueError(f"stations must lie strictly inside (-l, l) = (-{l}, {l}) m; got {s.tolist()}")
        if not np.all(c > 0):
            raise ValueError(f"chords must be > 0 m; got {c.tolist()}")
        if len(set(np.round(s, 12))) != s.size:
            raise ValueError("stations must be distinct (one collocation point per strip)")
        N = s.size
        theta = np.arccos(s / l)
        n = np.arange(1, N + 1)
        S = np.sin(np.outer(theta, n))
        W = (n * S) / (4.0 * l * np.sin(theta))[:, None] if self.downwash else np.zeros((N, N))
        wg = self.wagner
        phi0 = 1.0 - wg.psi1 - wg.psi2
        pc = np.pi * c
        M = S + phi0 * pc[:, None] * W
        Minv = np.linalg.inv(M)
        A_u = Minv @ np.diag(pc * phi0)  # a = A_u u_n + A_z xi
        Psi = np.zeros((N, 2 * N))
        Psi[np.arange(N), 2 * np.arange(N)] = wg.psi1 * wg.eps1
        Psi[np.arange(N), 2 * np.arange(N) + 1] = wg.psi2 * wg.eps2
        A_z = Minv @ (pc[:, None] * Psi)
        self._m.update(theta=theta, S=S, W=W, A_u=A_u, A_z=A_z, cond=np.array(np.linalg.cond(M)))
        self._m.update(_modal(S, W, pc, phi0, Psi) if self.downwash else {"Psi": Psi})

    @property
    def n(self) -> int:
        return int(np.asarray(self.stations).size)

    @property
    def n_states(self) -> int:
        return 2 * self.n

    def matrix(self, name: str) -> np.ndarray:
        """theta, S, W (collocation), A_u, A_z (a = A_u u_n + A_z xi), cond (of M)."""
        return self._m[name]

    def steady_circulation(self, u_n: np.ndarray, coupling: float = 1.0) -> np.ndarray:
        """Gamma (N,) [m^2/s] at a steady normal-wash u_n (N,) [m/s]: the lag states at rest
        (z_k = q / eps_k), so Gamma_i = pi c_i q_i with q = u_n - coupling w (Prandtl's
        lifting line at coupling 1)."""
        S, W = self._m["S"], self._m["W"]
        pc = np.pi * np.asarray(self.chords, float)
        a = np.linalg.solve(S + coupling * pc[:, None] * W, pc * np.asarray(u_n, float))
        return np.asarray(S @ a)

    def state_space(
        self, U: np.ndarray, coupling: float = 1.0
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(Pi_1, Pi_2, Pi_3, Pi_4) at strip speeds U (N,) [m/s] and a constant span coupling
        (module docstring)."""
        U = np.asarray(U, float)
        S, A_u, A_z = (self._m[k] for k in ("S", "A_u", "A_z"))
        W = coupling * self._m["W"]
        if coupling != 1.0:
            wg = self.wagner
            pc = np.pi * np.asarray(self.chords, float)
            Minv = np.linalg.inv(S + (1.0 - wg.psi1 - wg.psi2) * pc[:, None] * W)
            A_u = Minv @ np.diag(pc * (1.0 - wg.psi1 - wg.psi2))
            A_z = Minv @ (pc[:, None] * self._m["Psi"])
        N = self.n
        Q_u = np.eye(N) - W @ A_u  # q = Q_u u_n + Q_z xi
        Q_z = -W @ A_z
        eps = np.tile([self.wagner.eps1, self.wagner.eps2], N)
        rate = np.repeat(2.0 * U / np.asarray(self.chords, float), 2)
        E = np.repeat(np.eye(N), 2, axis=0)  # each strip's q drives both of its lag states
        Pi1 = rate[:, None] * (E @ Q_z - np.diag(eps))
        Pi2 = rate[:, None] * (E @ Q_u)
        return Pi1, Pi2, S @ A_z, S @ A_u

    def evaluate(self, xi: Any, u_n: Any, U: Any, coupling: Any = None) -> dict[str, Any]:
        """dxi, Gamma, w (downwash, times the coupling), q (effective normal-wash), a — on
        CasADi or NumPy inputs. ``coupling``: None, the constant-matrix form (coupling 1), or
        a scalar kappa in [0, 1] (an expression: it may vary in time; module docstring)."""
        if coupling is None or not self.downwash:
            A_u, A_z = ca.DM(self._m["A_u"]), ca.DM(self._m["A_z"])
            a = A_u @ u_n + A_z @ xi
            w = ca.DM(self._m["W"]) @ a if self.downwash else ca.DM.zeros(self.n, 1) * a[0]
            Gamma = ca.DM(self._m["S"]) @ a
        else:
            y = _modal_solve(self._m, ca.DM(self._m["P_u"]) @ u_n + ca.DM(self._m["P_z"]) @ xi, coupling)
            a = ca.DM(self._m["V"]) @ y
            w = coupling * (ca.DM(self._m["WV"]) @ y)
            # the collocation itself, S a = diag(pi c) (Phi_0 q + Psi xi): Gamma strip by strip
            # from q instead of a second dense product
            wg = self.wagner
            pc = np.pi * np.asarray(self.chords, float)
            q = u_n - w
            Gamma = ca.vertcat(
                *[
                    float(pc[i])
                    * (
                        (1.0 - wg.psi1 - wg.psi2) * q[i]
                        + wg.psi1 * wg.eps1 * xi[2 * i]
                        + wg.psi2 * wg.eps2 * xi[2 * i + 1]
                    )
                    for i in range(self.n)
                ]
            )
        qeff = u_n - w
        rate = 2.0 * U / ca.DM(np.asarray(self.chords, float))
        wg = self.wagner
        dz = []
        for i in range(self.n):
            dz.append(rate[i] * (qeff[i] - wg.eps1 * xi[2 * i]))
            dz.append(rate[i] * (qeff[i] - wg.eps2 * xi[2 * i + 1]))
        return {"dxi": ca.vertcat(*dz), "Gamma": Gamma, "w": w, "q": qeff, "a": a}


def _modal(S: np.ndarray, W: np.ndarray, pc: np.ndarray, phi0: float, Psi: np.ndarray) -> dict[str, np.ndarray]:
    """The real modal form of K = Phi_0 S^-1 diag(pi c) W (module docstring): V, the blocks
    of V^-1 K V (``blocks``: rows (first index, size 1 or 2), ``B``: the block-diagonal
    matrix), P_u, P_z (r = P_u u_n + P_z xi), SV = S V, WV = W V, and Psi."""
    K = phi0 * np.linalg.solve(S, pc[:, None] * W)
    lam, vec = np.linalg.eig(K)
    if np.min(lam.real) <= 0:
        raise ValueError(f"lifting line: a downwash eigenvalue has real part {np.min(lam.real):g} <= 0")
    B, V = scipy.linalg.cdf2rdf(lam, vec)
    Vinv = np.linalg.inv(V)
    to_r = Vinv @ np.linalg.solve(S, np.diag(pc))
    blocks, j = [], 0
    while j < len(lam):
        size = 2 if j + 1 < len(lam) and B[j, j + 1] != 0.0 else 1
        blocks.append((j, size))
        j += size
    return {
        "V": V,
        "B": B,
        "blocks": np.array(blocks),
        "P_u": phi0 * to_r,
        "P_z": to_r @ Psi,
        "SV": S @ V,
        "WV": W @ V,
        "Psi": Psi,
    }


def _modal_solve(m: dict[str, np.ndarray], r: Any, kappa: Any) -> Any:
    """y = (I + kappa B)^-1 r for the block-diagonal B of :func:`_modal`."""
    B = m["B"]
    parts = []
    for j, size in m["blocks"]:
        if size == 1:
            parts.append(r[j] / (1.0 + kappa * B[j, j]))
            continue
        a11, a22 = 1.0 + kappa * B[j, j], 1.0 + kappa * B[j + 1, j + 1]
        a12, a21 = kappa * B[j, j + 1], kappa * B[j + 1, j]
        inv_det = 1.0 / (a11 * a22 - a12 * a21)
        parts.append((a22 * r[j] - a12 * r[j + 1]) * inv_det)
        parts.append((a11 * r[j + 1] - a21 * r[j]) * inv_det)
    return ca.vertcat(*parts)
