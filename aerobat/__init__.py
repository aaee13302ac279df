"""aerobat: derive, design, export and verify the hovering control of Aerobat in its guard.

Stages (each a sub-package, each output saved and loadable):

- :mod:`aerobat.symbolic` — the 14-DoF reduced-order model in CasADi;
- :mod:`aerobat.design` — extended-state model, bounds, LMI observer/controller;
- :mod:`aerobat.codegen` — single-precision C for the ESP32;
- :mod:`aerobat.verify` — closed-loop simulation, scenarios, Monte Carlo sweeps and flight logs.
"""

from __future__ import annotations

__version__ = "0.1.0"

__all__ = ["__version__"]
