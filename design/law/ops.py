"""Elementwise CasADi operations the onboard law shares (angle wrapping, finiteness, sine
and cosine on the clamped angles), and its functions' one CSE pass over all outputs."""

from __future__ import annotations

import itertools
from typing import Any

import casadi as ca
import numpy as np


def shared_function(
    name: str, inputs: list[Any], outputs: list[Any], names_in: list[str], names_out: list[str]
) -> ca.Function:
    """The Function ``name`` of ``outputs`` with one CSE pass over all of them (their
    common subexpressions computed once), each output a dense column of its own size."""
    sizes = [int(o.numel()) for o in outputs]
    joined = ca.cse(ca.vertcat(*outputs))
    cuts = np.cumsum([0, *sizes])
    parts = [joined[int(a) : int(b)] for a, b in itertools.pairwise(cuts)]
    return ca.Function(name, inputs, parts, names_in, names_out)


def wrap(a: Any) -> Any:
    """The angle a [rad] wrapped to [-pi, pi): a - 2 pi floor(a / (2 pi) + 1/2). One floor,
    a cost that does not depend on a (atan2(sin a, cos a) takes the library's slow range
    reduction for a large a); NaN and +-Inf give NaN."""
    return a - 2 * np.pi * ca.floor(a * (1 / (2 * np.pi)) + 0.5)


def is_finite(v: Any) -> Any:
    """1 where v is a finite number: NaN fails v == v, +-Inf fails |v| < 1e30."""
    return ca.logic_and(v == v, ca.fabs(v) < 1e30)


#: sin t = t (a_0 + a_1 t^2 + ... + a_4 t^8), cos t = b_0 + b_1 t^2 + ... + b_5 t^10 on
#: |t| <= pi/2 (least squares on 4,000 Chebyshev nodes of that interval)
SIN_HALF = (
    0.9999999765137553,
    -0.16666647593489645,
    0.008332899222833277,
    -0.0001980086530715553,
    2.590430030487998e-06,
)
COS_HALF = (
    0.9999999997799067,
    -0.49999999356956326,
    0.041666636208928916,
    -0.0013888360842555804,
    2.4760135517307666e-05,
    -2.605107637520931e-07,
)
#: the largest error of :func:`sin_cos` on |a| <= pi (double; tests/design/test_law.py)
SIN_COS_ERROR = 1.4e-8


def _horner(z: Any, coefficients: tuple[float, ...]) -> Any:
    out = coefficients[-1]
    for c in coefficients[-2::-1]:
        out = c + z * out
    return out


def sin_cos(a: Any) -> tuple[Any, Any]:
    """(sin a, cos a) for |a| <= pi (the estimate's angles are clamped there) from
    polynomials of the half angle t = a / 2: sin a = 2 sin t cos t, cos a = 1 - 2 sin^2 t;
    error at most :data:`SIN_COS_ERROR` (1.4e-8, below half an ulp of 1 in single
    precision), growing fast beyond pi. About 26 float operations for both, against
    about 97 instructions for picolibc's sinf and cosf on the Cortex-M4F."""
    t = 0.5 * a
    z = t * t
    s = t * _horner(z, SIN_HALF)
    c = _horner(z, COS_HALF)
    return 2 * (s * c), 1 - 2 * (s * s)


#: the error target of :func:`odd_polynomial` [rad]: below half an ulp of the angles it
#: gives (|angle| < 1.2 rad, ulp 1.2e-7), like :data:`SIN_COS_ERROR`
ODD_POLYNOMIAL_ERROR = 1e-8
#: the most terms :func:`odd_polynomial` uses; beyond, the caller keeps the library function
ODD_POLYNOMIAL_TERMS = 8


def odd_polynomial(f: Any, x_max: float, error: float = ODD_POLYNOMIAL_ERROR) -> tuple[float, ...] | None:
    """Coefficients (a_0, a_1, ...) with the odd function ``f`` (NumPy, double) equal to
    x (a_0 + a_1 x^2 + ...) within ``error`` on |x| <= ``x_max``: the fewest terms (at most
    :data:`ODD_POLYNOMIAL_TERMS`) whose least-squares fit on 4,000 Chebyshev nodes of
    [0, x_max] is within ``error`` on 20,001 points of it; None when no such polynomial
    exists (f too curved there: the caller keeps the library function). The fit is in
    u = x / x_max, then scaled, so that the powers stay of order one."""
    if not (np.isfinite(x_max) and x_max > 0):
        raise ValueError(f"x_max = {x_max!r}: must be finite and > 0")
    u = 0.5 + 0.5 * np.cos(np.pi * (np.arange(4000) + 0.5) / 4000)
    check = np.linspace(0.0, 1.0, 20001)
    for n in range(1, ODD_POLYNOMIAL_TERMS + 1):
        basis = np.stack([u ** (2 * k + 1) for k in range(n)], axis=1)
        b = np.linalg.lstsq(basis, f(x_max * u), rcond=None)[0]
        got = sum(bk * check ** (2 * k + 1) for k, bk in enumerate(b))
        if np.max(np.abs(got - f(x_max * check))) <= error:
            return tuple(float(bk / x_max ** (2 * k + 1)) for k, bk in enumerate(b))
    return None


def odd(x: Any, coefficients: tuple[float, ...]) -> Any:
    """x (a_0 + a_1 x^2 + ...) by Horner's rule in x^2 (:func:`odd_polynomial`'s form)."""
    return x * _horner(x * x, coefficients)
