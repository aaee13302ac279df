"""Does a design belong to a model? The one check that every consumer of a design runs
(code generation, simulation, the sweep, the flight-log replay and identification).

A design (design.json) is made for one model: its observer and controller are synthesised
from that model's bounds, its trim holds that model's guard, and its law evaluates that
model's g_1, g_2, g_3. Checked, each naming both files and what would be valid:

- the configuration's hash (every parameter of the model, thrusters and their limits
  included: :meth:`aerobat.config.Config.digest`);
- the coordinate layout: one observer channel per guard coordinate, in the coordinate
  table's order (:data:`aerobat.symbolic.coordinates.GUARD`);
- the thrusters: the trim's thrusts, one per thruster of the model, within its limits;
- the sample time: the design's, the one its spec asked for, in (0, 0.1) s.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from aerobat.config import Config
from aerobat.errors import ArtefactError
from aerobat.symbolic import coordinates as co

if TYPE_CHECKING:
    from aerobat.design.artefacts.design import Design


class IncompatibleDesign(ArtefactError):
    """The design was made for another model (or its layout is not this toolbox's)."""


def check_compatible(
    config: Config, design: Design, design_name: str = "design.json", model_name: str = "the model"
) -> None:
    """Raise :class:`IncompatibleDesign` unless ``design`` was made for the model of ``config``
    (module docstring); ``design_name``, ``model_name``: how the message names the two."""
    digest = config.digest()
    if design.config_hash != digest:
        raise IncompatibleDesign(
            f"{design_name} was made for config {design.config_hash!r}, {model_name} is {digest!r} "
            f"({config.name!r}): re-run `aerobat bounds` and `aerobat design` on this model"
        )
    channels = [c.channel for c in design.observer]
    guard = [co.NAMES[i] for i in co.GUARD]
    if channels != guard:
        raise IncompatibleDesign(f"{design_name}: observer channels {channels}, the model's guard coordinates {guard}")
    u = np.asarray(design.trim.u, float)
    lo = np.array([t.f_min for t in config.thrusters])
    hi = np.array([t.f_max for t in config.thrusters])
    if u.shape != lo.shape:
        raise IncompatibleDesign(
            f"{design_name}: its trim has {u.size} thrusts, {model_name} has {lo.size} thrusters "
            f"({', '.join(t.name for t in config.thrusters)})"
        )
    tol = 1e-9 * max(1.0, float(np.max(np.abs(hi))))
    out = np.flatnonzero((u < lo - tol) | (u > hi + tol))
    if out.size:
        i = int(out[0])
        raise IncompatibleDesign(
            f"{design_name}: its trim thrust {config.thrusters[i].name} = {u[i]:.6g} N lies outside "
            f"{model_name}'s limits [{lo[i]:g}, {hi[i]:g}] N"
        )
    if not (0.0 < design.sample_time < 0.1) or design.sample_time != design.spec.sample_time:
        raise IncompatibleDesign(
            f"{design_name}: sample_time = {design.sample_time!r} s, its spec's {design.spec.sample_time!r} s: "
            "they must agree, in (0, 0.1) s"
        )
