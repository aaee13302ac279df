"""The swing damper in the component (docs/codegen.md, "The swing damper, a module of its
own"): its parameters as manifest.json holds them, the placeholders of the templates
aerobat_swing.h.in and .c.in, and its second-order sections written out as straight-line
C with the coefficients as float literals (no loop, no call)."""

from __future__ import annotations

from typing import Any

import numpy as np

from aerobat.codegen.casadi_c import float_literal, float_literals
from aerobat.design.law import NG
from aerobat.design.law import swing as sw
from aerobat.design.law.parameters import OnboardParameters


def swing_parameters(params: OnboardParameters, gait_frequency: float) -> dict[str, Any]:
    """The swing damper as the component holds it (manifest.json's ``swing``): whether it
    is on, its gains [1/s], the rate filter's bandwidth [rad/s], the gait frequency [Hz],
    the harmonics notched and the sections' (b, a) in double
    (:func:`aerobat.design.law.swing.filter_coefficients`, the Python damper's own), from
    the onboard law's parameters (a design's, :meth:`~aerobat.design.law.parameters.OnboardParameters.from_design`)."""
    gains = dict(zip(sw.GAIN_FIELDS, (float(g) for g in params.swing_gains), strict=True))
    bandwidth = float(params.swing_rate_bandwidth)
    f = sw.filter_coefficients(bandwidth, float(params.Ts), float(gait_frequency))
    return {
        "on": any(v > 0 for v in gains.values()),
        "gains_per_s": gains,
        "bandwidth_rad_s": bandwidth,
        "gait_frequency_hz": float(gait_frequency),
        "notch_harmonics": list(sw.NOTCH_HARMONICS),
        "rate": {"b": f.rate[0].tolist(), "a": f.rate[1].tolist()},
        "notches": [{"b": b.tolist(), "a": a.tolist()} for b, a in f.notches],
        "ddref_indices": [2 * NG + c for c in sw.CHANNELS],
    }


def swing_values(swing: dict[str, Any]) -> dict[str, str]:
    """The placeholders of aerobat_swing.h.in and .c.in: the coefficients as float literals."""
    gains = list(swing["gains_per_s"].values())
    roll, pitch, yaw = swing["ddref_indices"]
    return {
        "SWING_ON": "1" if swing["on"] else "0",
        "SWING_NOTCHES": str(len(swing["notches"])),
        "SWING_GAIN_ROLL": float_literal(gains[0]),
        "SWING_GAIN_PITCH": float_literal(gains[1]),
        "SWING_GAIN_YAW": float_literal(gains[2]),
        "SWING_BANDWIDTH": float_literal(swing["bandwidth_rad_s"]),
        "SWING_GAIT_HZ": float_literal(swing["gait_frequency_hz"]),
        "SWING_DDREF_ROLL": str(roll),
        "SWING_DDREF_PITCH": str(pitch),
        "SWING_DDREF_YAW": str(yaw),
        "SWING_RATE_B": float_literals(swing["rate"]["b"]),
        "SWING_RATE_A": float_literals(swing["rate"]["a"][1:]),
        "SWING_NOTCH_B": ", ".join("{" + float_literals(n["b"]) + "}" for n in swing["notches"]),
        "SWING_NOTCH_A": ", ".join("{" + float_literals(n["a"][1:]) + "}" for n in swing["notches"]),
        "SWING_ANGLE_MAX": float_literal(sw.ANGLE_MAX),
        "SWING_SECTIONS": swing_sections(swing),
    }


def _product(c: float, var: str, first: bool) -> str:
    """The term c * var of a sum as C with c a float literal: the first one as it is, a
    later one with its sign folded into the operator (x - (-c) y and x + c y are the same
    float: negation is exact); None for c = 0 (float32), a term dropped."""
    lit = float_literal(abs(c)) if not first else float_literal(c)
    if first:
        return f"{lit} * {var}"
    return f" {'-' if c < 0 else '+'} {lit} * {var}"


def _section(b: list[float], a: list[float], z: str, x: str, y: str) -> list[str]:
    """One second-order section (transposed direct form II, a[0] = 1) as straight-line C
    with its coefficients as literals: the same operations in the same order as the loop
    over the coefficient arrays (y = b0 x + z0; z0 = b1 x - a1 y + z1; z1 = b2 x - a2 y),
    a b1 that is 0 in single precision dropped (0 x - a1 y + z1 = -a1 y + z1 exactly for a
    finite x: the state check below catches the rest)."""
    b32, a32 = [float(np.float32(v)) for v in b], [float(np.float32(v)) for v in a]
    if b32[1] == 0:
        z0 = f"{z}[1]{_product(-a[1], y, False)}"
    elif b32[1] == a32[1]:  # a notch's b1 = a1: b1 (x - y), one product fewer (and no cancellation)
        z0 = f"{float_literal(b[1])} * ({x} - {y}) + {z}[1]"
    else:
        z0 = f"{_product(b[1], x, True)}{_product(-a[1], y, False)} + {z}[1]"
    return [
        f"    const float {y} = {_product(b[0], x, True)} + {z}[0];",
        f"    {z}[0] = {z0};",
        f"    {z}[1] = {_product(b[2], x, True)}{_product(-a[2], y, False)};",
    ]


def swing_sections(swing: dict[str, Any]) -> str:
    """The period's filters of aerobat_swing.c as straight-line C (no loop, no call, the
    coefficients as literals): the pitch notches in their order, p0 = the pitch angle,
    p_k the k-th notch's output, then the rate filter on roll, the notched pitch and yaw."""
    lines = ["    const float p0 = x[1];"]
    for k, n in enumerate(swing["notches"]):
        lines += _section(n["b"], n["a"], f"w->notch_z[{k}]", f"p{k}", f"p{k + 1}")
    rb, ra = swing["rate"]["b"], swing["rate"]["a"]
    for k, x in enumerate(("x[0]", f"p{len(swing['notches'])}", "x[2]")):
        lines += _section(rb, ra, f"w->rate_z[{k}]", x, f"v{k}")
    return "\n".join(lines)
