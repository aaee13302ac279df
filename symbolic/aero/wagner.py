"""Wagner's indicial lift function, its two-lag-state realisation, and Theodorsen's C(k).

Wagner: Phi(s) = 1 - psi_1 exp(-eps_1 s) - psi_2 exp(-eps_2 s), s = 2 U t / c the distance
travelled in semichords (R. T. Jones 1938/1940: psi_1 = 0.165, eps_1 = 0.0455,
psi_2 = 0.335, eps_2 = 0.3). The paper's Section III-A drops the leading 1 and divides by
c twice, and its E_i grows with time; the time-invariant realisation used here is

    dz_k/dt = -(2 U eps_k / c) z_k + alpha_qs,                       k = 1, 2
    alpha_eff = (1 - psi_1 - psi_2) alpha_qs + sum_k psi_k eps_k (2 U / c) z_k

whose response to a unit step of alpha_qs is exactly Phi(s) (z_k(0) = 0), and whose
frequency response at reduced frequency k = omega c / (2 U) is Jones's approximation of
Theodorsen's function, C_J(k) = 1 - psi_1 - psi_2 + sum_k psi_k eps_k / (eps_k + i k).

Exact references: C(k) = H1(k) / (H1(k) + i H0(k)) with Hankel functions of the second
kind (Theodorsen 1935), and the exact Wagner function by inverting it,
Phi(s) = (2/pi) int_0^inf F(k)/k sin(k s) dk with F = Re C (:func:`wagner_exact`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy import integrate, special


@dataclass(frozen=True)
class WagnerCoefficients:
    """Two-exponential approximation of Wagner's function (dimensionless)."""

    psi1: float = 0.165
    eps1: float = 0.0455
    psi2: float = 0.335
    eps2: float = 0.3

    def phi(self, s: np.ndarray | float) -> np.ndarray:
        """Phi(s), s in semichords."""
        s = np.asarray(s, dtype=float)
        return 1.0 - self.psi1 * np.exp(-self.eps1 * s) - self.psi2 * np.exp(-self.eps2 * s)

    def theodorsen(self, k: np.ndarray | float) -> np.ndarray:
        """C_J(k), the frequency response of the lag states at reduced frequency k."""
        k = np.asarray(k, dtype=float)
        return (
            1.0
            - self.psi1
            - self.psi2
            + self.psi1 * self.eps1 / (self.eps1 + 1j * k)
            + self.psi2 * self.eps2 / (self.eps2 + 1j * k)
        )

    def state_space(self, speed: float, chord: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(A, B, C, D) of alpha_qs -> alpha_eff (module docstring); speed > 0 [m/s], chord [m]."""
        if not speed > 0 or not chord > 0:
            raise ValueError(f"speed = {speed!r} m/s and chord = {chord!r} m: both must be > 0")
        r = 2.0 * speed / chord  # 1/s per semichord travelled
        A = np.diag([-r * self.eps1, -r * self.eps2])
        B = np.ones((2, 1))
        C = np.array([[self.psi1 * self.eps1 * r, self.psi2 * self.eps2 * r]])
        D = np.array([[1.0 - self.psi1 - self.psi2]])
        return A, B, C, D


JONES = WagnerCoefficients()


def theodorsen_exact(k: np.ndarray | float) -> np.ndarray:
    """Theodorsen's C(k) = H1^(2)(k) / (H1^(2)(k) + i H0^(2)(k)), k > 0."""
    k = np.asarray(k, dtype=float)
    h1, h0 = special.hankel2(1, k), special.hankel2(0, k)
    return h1 / (h1 + 1j * h0)


def wagner_from_theodorsen(F: Callable[[float], float], s: float) -> float:
    """Indicial response Phi(s) whose frequency response has real part F(k):
    Phi(s) = (2/pi) int_0^inf F(k)/k sin(k s) dk (Bisplinghoff, Ashley & Halfman 1955).

    Requires F(k) -> 1/2 as k -> inf (true of C(k) and of Jones's C_J): the 1/2 is taken out
    analytically ((2/pi) int_0^inf sin(k s)/k dk = 1), the rest decays like 1/k^2 and is
    integrated by QUADPACK, with its Fourier-sine weight (QAWF) beyond k = 50.
    """
    if s <= 0:
        return 0.5 if s == 0 else 0.0

    def f(k: float) -> float:
        return (F(k) - 0.5) / k

    head, _ = integrate.quad(lambda k: f(k) * np.sin(k * s), 0.0, 50.0, limit=2000)
    tail, _ = integrate.quad(f, 50.0, np.inf, weight="sin", wvar=s, limlst=200)
    return 0.5 + (2.0 / np.pi) * (head + tail)


def wagner_exact(s: float) -> float:
    """Wagner's function at s >= 0 semichords, by inverting Theodorsen's exact C(k)."""
    return wagner_from_theodorsen(lambda k: float(np.real(theodorsen_exact(k))), s)
