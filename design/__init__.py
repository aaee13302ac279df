"""aerobat.design: stage 2, Model -> Bounds -> Design.

- :mod:`~aerobat.design.extended_state`: the guard's extended-state model g_1, g_2, g_3 (paper Eq. 16);
- :mod:`~aerobat.design.body`: Aerobat's dynamics in its bands with the guard's motion given;
- :mod:`~aerobat.design.trim`, :mod:`~aerobat.design.bounds`: the hover trim, |G| and the g_3 ranges;
- :mod:`~aerobat.design.linearize`: the linearisation about hover;
- :mod:`~aerobat.design.observer`, :mod:`~aerobat.design.lmi`, :mod:`~aerobat.design.certificate`:
  one observer channel, its LMI synthesis and the independent re-check of its certificates;
- :mod:`~aerobat.design.controller`: controller structure and gains;
- :mod:`~aerobat.design.spec`, :mod:`~aerobat.design.pipeline`: the design spec and the
  ``bounds`` and ``design`` stages;
- :mod:`~aerobat.design.artefacts`: their results, bounds.json and design.json, as typed objects checked when read;
- :mod:`~aerobat.design.law`: the law that runs on the flight controller (thrust, observe,
  allocation), as CasADi Functions.

Entry points and artefacts, importable from ``aerobat.design`` (``__all__``; each module
imported on first use): :func:`~aerobat.design.pipeline.run_bounds` (Model -> Bounds, with
the hang's stability), :func:`~aerobat.design.pipeline.run_design` (Bounds -> Design),
:func:`~aerobat.design.pipeline.design_table`,
:func:`~aerobat.design.compat.check_compatible` (does a design belong to a model); the spec
:class:`~aerobat.design.spec.DesignSpec`; the artefacts
:class:`~aerobat.design.artefacts.bounds.Bounds`,
:class:`~aerobat.design.artefacts.bounds.HangStability`,
:class:`~aerobat.design.artefacts.design.Design` and the
:class:`~aerobat.design.trim.HoverTrim` they carry; the extended-state model
(:class:`~aerobat.design.extended_state.ExtendedStateModel`,
:func:`~aerobat.design.extended_state.extended_state_model`); the onboard law
(:class:`~aerobat.design.law.OnboardLaw`, :func:`~aerobat.design.law.onboard_law`); what
the stages raise and warn (:class:`~aerobat.design.trim.TrimError`,
:class:`~aerobat.design.bounds.BoundsError`, :class:`~aerobat.design.observer.SynthesisError`,
:class:`~aerobat.design.compat.IncompatibleDesign`,
:class:`~aerobat.design.floquet.HangAnalysisWarning`).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from aerobat.lazy import lazy_exports

if TYPE_CHECKING:
    from aerobat.design.artefacts import Bounds, Design, HangStability
    from aerobat.design.bounds import BoundsError
    from aerobat.design.compat import IncompatibleDesign, check_compatible
    from aerobat.design.extended_state import ExtendedStateModel, extended_state_model
    from aerobat.design.floquet import HangAnalysisWarning
    from aerobat.design.law import OnboardLaw, onboard_law
    from aerobat.design.observer import SynthesisError
    from aerobat.design.pipeline import design_table, run_bounds, run_design
    from aerobat.design.spec import DesignSpec
    from aerobat.design.trim import HoverTrim, TrimError

#: exported name -> the module that defines it (imported on first use, :mod:`aerobat.lazy`)
_EXPORTS = {
    "run_bounds": "aerobat.design.pipeline",
    "run_design": "aerobat.design.pipeline",
    "design_table": "aerobat.design.pipeline",
    "check_compatible": "aerobat.design.compat",
    "IncompatibleDesign": "aerobat.design.compat",
    "DesignSpec": "aerobat.design.spec",
    "Bounds": "aerobat.design.artefacts",
    "Design": "aerobat.design.artefacts",
    "HangStability": "aerobat.design.artefacts",
    "HangAnalysisWarning": "aerobat.design.floquet",
    "HoverTrim": "aerobat.design.trim",
    "TrimError": "aerobat.design.trim",
    "BoundsError": "aerobat.design.bounds",
    "SynthesisError": "aerobat.design.observer",
    "ExtendedStateModel": "aerobat.design.extended_state",
    "extended_state_model": "aerobat.design.extended_state",
    "OnboardLaw": "aerobat.design.law",
    "onboard_law": "aerobat.design.law",
}

__all__ = [
    "Bounds",
    "BoundsError",
    "Design",
    "DesignSpec",
    "ExtendedStateModel",
    "HangAnalysisWarning",
    "HangStability",
    "HoverTrim",
    "IncompatibleDesign",
    "OnboardLaw",
    "SynthesisError",
    "TrimError",
    "check_compatible",
    "design_table",
    "extended_state_model",
    "onboard_law",
    "run_bounds",
    "run_design",
]

__getattr__, __dir__ = lazy_exports(globals(), _EXPORTS)
