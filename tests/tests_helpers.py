"""Helpers shared by the tests."""

from __future__ import annotations

import re
from typing import Any

# names that mean double precision in an object's symbols: libm without the f suffix, and the
# soft-float / ARM EABI double helpers (__adddf3, __aeabi_dadd, __aeabi_f2d, ...)
DOUBLE_MATH = {
    "sin", "cos", "tan", "asin", "acos", "atan", "atan2", "sqrt", "exp", "log", "pow",
    "fabs", "fmin", "fmax", "floor", "ceil", "fmod", "sinh", "cosh", "tanh",
}  # fmt: skip
DOUBLE_HELPER = re.compile(
    r"^(__(add|sub|mul|div|neg|cmp|eq|ne|lt|le|gt|ge|un)df[23]|__extendsfdf2|__truncdfsf2"
    r"|__aeabi_(d[a-z0-9]*|f2d|[lu]*l2d|i2d|ui2d)|__fix\w*df\w*|__float\w*df)$"
)


def double_symbols(names: list[str]) -> list[str]:
    return sorted(n for n in names if n in DOUBLE_MATH or DOUBLE_HELPER.match(n))


def with_swing_damper(design: Any, roll: float, pitch: float, yaw: float) -> Any:
    """``design`` with the swing damper's gains K_roll, K_pitch, K_yaw [1/s] in its spec."""
    import dataclasses

    spec = dataclasses.replace(design.spec, swing_damping_roll=roll, swing_damping_pitch=pitch, swing_damping_yaw=yaw)
    return dataclasses.replace(design, spec=spec)
