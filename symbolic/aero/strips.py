"""Blade elements (strips) on Aerobat's wings and their kinematics from the model's FK.

Each wing segment carries ``n`` strips of equal width along its span. A strip has its
signed arc-length station ``s`` on the lifting line (from the body's centreline, y > 0 on
the left wing), its width and chord (linear between root and tip chords), and its
reference point at mid-chord, ``(-c/2, +-y, 0)`` in the segment frame (leading edge on
the joint axis). Mid-chord rather than the quarter/three-quarter chord points: the
flap and fold axes are parallel to the chord, so the gait moves every chord point alike.

Strip frame = segment frame: x along the chord (towards the leading edge), y along the
span (towards the left tip on both wings, so one direction for the whole lifting line),
z the normal. The air's velocity relative to the strip, v_rel = wind - v_point, resolved
in it: u_t = v_rel.x (chordwise), u_n = v_rel.z (normal-wash, > 0 from below), and the
in-plane speed U = sqrt(u_t^2 + u_n^2 + eps^2), eps = 1e-6 m/s so that U stays
differentiable at rest. No expression divides by U.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from aerobat.config import Config
from aerobat.symbolic.kinematics import KinematicTree, forward_kinematics

EPS_SPEED = 1e-6  # m/s


@dataclass(frozen=True)
class Strip:
    """One blade element: segment body name, station s [m] (signed arc length on the
    lifting line), width [m], chord [m], reference point in the segment frame [m]."""

    body: str
    station: float
    width: float
    chord: float
    r_ref: tuple[float, float, float]


def strip_layout(cfg: Config) -> list[Strip]:
    """The strips of both wings, left wing first (root to tip), then right (root to tip)."""
    w, a = cfg.wing, cfg.aero
    strips: list[Strip] = []
    for side, sign in (("left", 1.0), ("right", -1.0)):
        offset = w.shoulder[1]
        for name, seg, n in (("proximal", w.proximal, a.strips_proximal), ("distal", w.distal, a.strips_distal)):
            for k in range(n):
                y = (k + 0.5) * seg.span / n
                chord = seg.chord_root + (seg.chord_tip - seg.chord_root) * (k + 0.5) / n
                strips.append(
                    Strip(f"{side}_{name}", sign * (offset + y), seg.span / n, chord, (-0.5 * chord, sign * y, 0.0))
                )
            offset += seg.span
    return strips


def half_span(cfg: Config) -> float:
    """l: arc length from the centreline to the wing tip. [m]"""
    w = cfg.wing
    return float(w.shoulder[1] + w.proximal.span + w.distal.span)


@dataclass(frozen=True)
class StripKinematics:
    """Per-strip symbolic quantities (lists over strips, each a CasADi expression).

    p: reference point, world [m]; x, y, z: strip axes in the world; v_rel: air velocity
    relative to the strip, world [m/s]; u_t, u_n: its chordwise and normal components
    [m/s]; U: in-plane speed [m/s].
    """

    p: list[Any]
    x: list[Any]
    y: list[Any]
    z: list[Any]
    v_rel: list[Any]
    u_t: Any
    u_n: Any
    U: Any

    @staticmethod
    def from_frames(P: list[Any], R: list[Any], v_rel: list[Any]) -> StripKinematics:
        """From each strip's point, world rotation (columns x, y, z) and relative air velocity."""
        X, Y, Z = [r[:, 0] for r in R], [r[:, 1] for r in R], [r[:, 2] for r in R]
        ut = [ca.dot(v, x) for v, x in zip(v_rel, X, strict=True)]
        un = [ca.dot(v, z) for v, z in zip(v_rel, Z, strict=True)]
        U = [ca.sqrt(t**2 + n**2 + EPS_SPEED**2) for t, n in zip(ut, un, strict=True)]
        return StripKinematics(P, X, Y, Z, v_rel, ca.vertcat(*ut), ca.vertcat(*un), ca.vertcat(*U))


def strip_kinematics(
    tree: KinematicTree, strips: list[Strip], q: Any, dq: Any, wind: Any = (0.0, 0.0, 0.0)
) -> StripKinematics:
    """Strip kinematics at (q, dq) from the forward kinematics."""
    poses = forward_kinematics(tree, q)
    wind_w = ca.DM(np.asarray(wind, float)) if not isinstance(wind, ca.SX) else wind
    P = [poses[tree.link_of(s.body)].p + poses[tree.link_of(s.body)].R @ ca.DM(s.r_ref) for s in strips]
    # one forward sweep for all strip points (not one per strip)
    V_all = ca.jtimes(ca.vertcat(*P), q, dq)
    R = [poses[tree.link_of(s.body)].R for s in strips]
    v_rel = [wind_w - V_all[3 * i : 3 * i + 3] for i in range(len(strips))]
    return StripKinematics.from_frames(P, R, v_rel)
