"""The one table of the 14 generalized coordinates, with pack/unpack helpers.

No other module hard-codes an index into q: they ask this table (``INDEX``,
``index_set``, ``pack``, ``unpack``).

====  ============  =============================================================  ======
 i     name          meaning, frame                                                 unit
====  ============  =============================================================  ======
 0     guard_x       guard position p_G, world frame (z up)                         m
 1     guard_y                                                                      m
 2     guard_z                                                                      m
 3     guard_roll    ZYX Euler angles eta_G of the guard:                           rad
 4     guard_pitch   R_world_guard = Rz(yaw) Ry(pitch) Rx(roll)                     rad
 5     guard_yaw                                                                    rad
 6     body_x        Aerobat body origin p_A relative to the mount point, guard     m
 7     body_y        frame (the paper's unactuated q_u starts here)                 m
 8     body_z                                                                       m
 9     body_roll     ZYX Euler angles eta_A of the body relative to the mount       rad
 10    body_pitch    frame: R_guard_body = R_guard_mount Rz Ry Rx                   rad
 11    body_yaw                                                                     rad
 12    flap          wing flap angle theta (both wings, mirror-symmetric)           rad
 13    fold          wing fold angle phi, distal relative to proximal               rad
====  ============  =============================================================  ======
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, TypeVar

import numpy as np


@dataclass(frozen=True)
class Coordinate:
    """One generalized coordinate: ``name``, ``meaning``, ``frame``, ``unit``, ``block``."""

    name: str
    meaning: str
    frame: str
    unit: str
    block: str  # "guard", "body" or "wings"


COORDINATES: tuple[Coordinate, ...] = (
    Coordinate("guard_x", "guard position x", "world", "m", "guard"),
    Coordinate("guard_y", "guard position y", "world", "m", "guard"),
    Coordinate("guard_z", "guard position z (up)", "world", "m", "guard"),
    Coordinate("guard_roll", "guard roll (ZYX Euler)", "world->guard", "rad", "guard"),
    Coordinate("guard_pitch", "guard pitch (ZYX Euler)", "world->guard", "rad", "guard"),
    Coordinate("guard_yaw", "guard yaw (ZYX Euler)", "world->guard", "rad", "guard"),
    Coordinate("body_x", "Aerobat position x relative to the mount point", "guard", "m", "body"),
    Coordinate("body_y", "Aerobat position y relative to the mount point", "guard", "m", "body"),
    Coordinate("body_z", "Aerobat position z relative to the mount point", "guard", "m", "body"),
    Coordinate("body_roll", "Aerobat roll relative to the mount (ZYX Euler)", "mount->body", "rad", "body"),
    Coordinate("body_pitch", "Aerobat pitch relative to the mount (ZYX Euler)", "mount->body", "rad", "body"),
    Coordinate("body_yaw", "Aerobat yaw relative to the mount (ZYX Euler)", "mount->body", "rad", "body"),
    Coordinate("flap", "wing flap angle theta about the body roll axis", "body", "rad", "wings"),
    Coordinate("fold", "wing fold angle phi, distal relative to proximal", "proximal", "rad", "wings"),
)

NQ: int = len(COORDINATES)
NAMES: tuple[str, ...] = tuple(c.name for c in COORDINATES)
INDEX: dict[str, int] = {c.name: i for i, c in enumerate(COORDINATES)}

BLOCKS: tuple[str, ...] = ("guard", "body", "wings")


def index_set(block: str) -> list[int]:
    """Indices of a block: ``"guard"`` (6), ``"body"`` (6, q_u), ``"wings"`` (2, a),
    or ``"free"`` (guard and body: the 12 coordinates not prescribed by the gait)."""
    if block == "free":
        return index_set("guard") + index_set("body")
    if block not in BLOCKS:
        raise ValueError(f"block = {block!r}: must be one of {', '.join((*BLOCKS, 'free'))}")
    return [i for i, c in enumerate(COORDINATES) if c.block == block]


GUARD: list[int] = index_set("guard")
BODY: list[int] = index_set("body")
WINGS: list[int] = index_set("wings")
FREE: list[int] = index_set("free")

T = TypeVar("T")


def unpack(q: Any) -> dict[str, Any]:
    """Split a 14-vector (NumPy array or CasADi matrix) into named entries."""
    if q.shape[0] != NQ:
        raise ValueError(f"q has {q.shape[0]} rows: must have {NQ} (coordinates {', '.join(NAMES)})")
    return {name: q[i] for i, name in enumerate(NAMES)}


def pack(**values: float) -> np.ndarray:
    """Assemble a numeric 14-vector from named entries (missing entries are zero)."""
    unknown = set(values) - set(NAMES)
    if unknown:
        raise ValueError(f"unknown coordinate(s) {sorted(unknown)}: valid names are {', '.join(NAMES)}")
    q = np.zeros(NQ)
    for name, value in values.items():
        q[INDEX[name]] = value
    return q


def table() -> list[dict[str, Any]]:
    """The coordinate table as plain rows (for model.json and the CLI)."""
    return [
        {"index": i, "name": c.name, "meaning": c.meaning, "frame": c.frame, "unit": c.unit, "block": c.block}
        for i, c in enumerate(COORDINATES)
    ]
