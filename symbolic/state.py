"""The one table of the plant state x = [q_f; dq_f; xi], with pack/unpack helpers.

As :mod:`aerobat.symbolic.coordinates` is for q, this module is for the plant's state
(:mod:`aerobat.symbolic.plant`): no other module computes a row of x by hand (``nf + k``).

====================  ===============================================  ===========
 rows                  block                                             unit
====================  ===============================================  ===========
 0 .. NF-1             ``q_f``: the free coordinates (guard, body),       m, rad
                       in the order of ``coordinates.FREE``
 NF .. 2 NF-1          ``dq_f``: their rates, same order                  m/s, rad/s
 2 NF .. 2 NF+n_aero   ``xi``: the aerodynamic lag states (two per        m/s
                       strip for the Wagner models, none otherwise)
====================  ===============================================  ===========

The rows of one coordinate: :func:`q_row` and :func:`dq_row` (by index into q);
the guard's and Aerobat's blocks: :data:`GUARD_Q`, :data:`GUARD_DQ`, :data:`BODY_Q`,
:data:`BODY_DQ` (lists of rows, in the order of ``coordinates.GUARD`` and ``BODY``).
:func:`pack` and :func:`unpack` take NumPy arrays and CasADi matrices alike.
"""

from __future__ import annotations

from typing import Any

import casadi as ca
import numpy as np

from aerobat.symbolic import coordinates as co

#: number of free coordinates (the rows of q_f and of dq_f)
NF: int = len(co.FREE)
#: the blocks of x as slices: positions, rates; the aerodynamic states start at XI_START
Q_F: slice = slice(0, NF)
DQ_F: slice = slice(NF, 2 * NF)
XI_START: int = 2 * NF


def q_row(i: int) -> int:
    """The row of x holding coordinate ``i`` (an index into q of a free coordinate)."""
    return co.FREE.index(i)


def dq_row(i: int) -> int:
    """The row of x holding the rate of coordinate ``i``."""
    return NF + co.FREE.index(i)


#: rows of the guard's pose and its rates (order of coordinates.GUARD) and of Aerobat's
#: pose in its bands and its rates (order of coordinates.BODY)
GUARD_Q: list[int] = [q_row(i) for i in co.GUARD]
GUARD_DQ: list[int] = [dq_row(i) for i in co.GUARD]
BODY_Q: list[int] = [q_row(i) for i in co.BODY]
BODY_DQ: list[int] = [dq_row(i) for i in co.BODY]


def size(n_aero: int) -> int:
    """The number of rows of x with ``n_aero`` aerodynamic states."""
    return XI_START + n_aero


def unpack(x: Any) -> tuple[Any, Any, Any]:
    """``(q_f, dq_f, xi)`` of a plant state (NumPy vector or CasADi column)."""
    if x.shape[0] < XI_START:
        raise ValueError(f"x has {x.shape[0]} rows: a plant state has at least 2 x {NF}")
    return x[Q_F], x[DQ_F], x[XI_START:]


def pack(q_f: Any, dq_f: Any, xi: Any = None) -> Any:
    """The plant state of its blocks (``xi`` None: none); CasADi symbols give a CasADi
    column, numbers a NumPy vector."""
    parts = [q_f, dq_f] + ([] if xi is None else [xi])
    if any(isinstance(p, ca.SX | ca.MX) for p in parts):
        return ca.vertcat(*parts)
    return np.concatenate([np.asarray(p, float).ravel() for p in parts])


def pack_free(guard_q: Any, guard_dq: Any, body_q: Any, body_dq: Any, xi: Any = None) -> Any:
    """The plant state of the guard's pose and rates, Aerobat's pose and rates in its bands
    and the aerodynamic states (symbolic when any part is: CasADi SX; else NumPy)."""
    symbolic = any(isinstance(p, ca.SX) for p in (guard_q, guard_dq, body_q, body_dq, xi))
    q_f: Any = ca.SX.zeros(NF) if symbolic else np.zeros(NF)
    dq_f: Any = ca.SX.zeros(NF) if symbolic else np.zeros(NF)
    for rows, part, target in ((GUARD_Q, guard_q, q_f), (BODY_Q, body_q, q_f)):
        for k, r in enumerate(rows):
            target[r] = part[k]
    for rows, part in ((GUARD_DQ, guard_dq), (BODY_DQ, body_dq)):
        for k, r in enumerate(rows):
            dq_f[r - NF] = part[k]
    return pack(q_f, dq_f, xi)


def table(n_aero: int) -> list[dict[str, Any]]:
    """Rows (index, name, meaning, frame, unit) of the plant state x with ``n_aero``
    aerodynamic states (model.json's ``plant_state``)."""
    rows: list[dict[str, Any]] = []
    for i in co.FREE:
        c = co.COORDINATES[i]
        rows.append({"name": c.name, "meaning": c.meaning, "frame": c.frame, "unit": c.unit})
    for i in co.FREE:
        c = co.COORDINATES[i]
        rows.append({"name": f"d_{c.name}", "meaning": f"rate of {c.name}", "frame": c.frame, "unit": f"{c.unit}/s"})
    for k in range(n_aero // 2):
        for j in (1, 2):
            rows.append(
                {
                    "name": f"z{j}_strip{k}",
                    "meaning": f"Wagner lag state {j} of strip {k} (filtered normal-wash)",
                    "frame": "strip",
                    "unit": "m/s",
                }
            )
    for idx, r in enumerate(rows):
        r["index"] = idx
    return rows
