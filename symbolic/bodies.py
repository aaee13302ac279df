"""Rigid bodies of the model and their mass properties, from the configuration.

Six bodies: the guard, Aerobat's core body, and four wing segments. The right wing is
the mirror image of the left one in the body's x-z plane: its centre of mass has y
negated and its inertia tensor is ``M I M`` with ``M = diag(1, -1, 1)``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from aerobat.config import Config, RigidBodyConfig

MIRROR_Y = np.diag([1.0, -1.0, 1.0])

BODY_NAMES: tuple[str, ...] = (
    "guard",
    "body",
    "left_proximal",
    "left_distal",
    "right_proximal",
    "right_distal",
)


@dataclass(frozen=True)
class RigidBody:
    """Mass properties in the body's own frame.

    name: label; mass [kg]; com: centre of mass, body frame [m];
    inertia: 3x3 tensor about the centre of mass, body frame [kg m^2].
    """

    name: str
    mass: float
    com: np.ndarray
    inertia: np.ndarray

    @property
    def inertia_origin(self) -> np.ndarray:
        """Inertia tensor about the frame origin (parallel-axis theorem). [kg m^2]"""
        c = self.com
        return self.inertia + self.mass * (float(c @ c) * np.eye(3) - np.outer(c, c))


def _body(name: str, cfg: RigidBodyConfig, mirror: bool = False) -> RigidBody:
    com = np.asarray(cfg.com, dtype=float)
    inertia = np.asarray(cfg.inertia, dtype=float)
    if mirror:
        com = MIRROR_Y @ com
        inertia = MIRROR_Y @ inertia @ MIRROR_Y
    return RigidBody(name, float(cfg.mass), com, inertia)


def bodies_from_config(cfg: Config) -> dict[str, RigidBody]:
    """The six rigid bodies, keyed by the names in :data:`BODY_NAMES`."""
    w = cfg.wing
    return {
        "guard": _body("guard", cfg.guard),
        "body": _body("body", cfg.body),
        "left_proximal": _body("left_proximal", w.proximal),
        "left_distal": _body("left_distal", w.distal),
        "right_proximal": _body("right_proximal", w.proximal, mirror=True),
        "right_distal": _body("right_distal", w.distal, mirror=True),
    }
