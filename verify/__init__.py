"""aerobat.verify: stage 4, a design checked in closed loop.

- :mod:`~aerobat.verify.scenario`: what a run does (offsets, steps, dropouts, gusts, sensors);
- :mod:`~aerobat.verify.sensors`: motion capture and IMU on the simulated truth;
- :mod:`~aerobat.verify.simulate`: the full 14-DoF plant with the onboard law (Python or the
  generated C) in the loop;
- :mod:`~aerobat.verify.results`: metrics, time series and figures of a run;
- :mod:`~aerobat.verify.metrics`: the metrics as typed objects (metrics.json);
- :mod:`~aerobat.verify.target`: the hover accuracy target;
- :mod:`~aerobat.verify.sweep`: Monte Carlo over uncertain parameters on Dask.

Entry points, importable from ``aerobat.verify`` (``__all__``; each module imported on
first use): :class:`~aerobat.verify.simulate.Simulator` (``Simulator.build(model,
design).run(scenario)`` -> :class:`~aerobat.verify.simulate.SimResult`, or
:class:`~aerobat.verify.simulate.SimulationError`), the scenarios
(:class:`~aerobat.verify.scenario.Scenario`, :func:`~aerobat.verify.scenario.load_scenario`),
:func:`~aerobat.verify.results.metrics` and :func:`~aerobat.verify.results.write_results`
(:class:`~aerobat.verify.metrics.Metrics`: metrics.json; time series, figures), the
sweep runner :func:`~aerobat.verify.sweep.runner.run_sweep` with its spec
(:class:`~aerobat.verify.sweep.spec.SweepSpec`, :func:`~aerobat.verify.sweep.spec.load_spec`)
and result (:class:`~aerobat.verify.sweep.runner.SweepResult`).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from aerobat.lazy import lazy_exports

if TYPE_CHECKING:
    from aerobat.verify.metrics import Metrics
    from aerobat.verify.results import write_results
    from aerobat.verify.scenario import Scenario, load_scenario
    from aerobat.verify.simulate import SimResult, SimulationError, Simulator
    from aerobat.verify.sweep import SweepResult, SweepSpec, load_spec, run_sweep

#: exported name -> the module that defines it (imported on first use, :mod:`aerobat.lazy`)
_EXPORTS = {
    "SimResult": "aerobat.verify.simulate",
    "SimulationError": "aerobat.verify.simulate",
    "Simulator": "aerobat.verify.simulate",
    "Scenario": "aerobat.verify.scenario",
    "load_scenario": "aerobat.verify.scenario",
    "Metrics": "aerobat.verify.metrics",
    "write_results": "aerobat.verify.results",
    "SweepResult": "aerobat.verify.sweep",
    "SweepSpec": "aerobat.verify.sweep",
    "load_spec": "aerobat.verify.sweep",
    "run_sweep": "aerobat.verify.sweep",
}

__all__ = [
    "Metrics",
    "Scenario",
    "SimResult",
    "SimulationError",
    "Simulator",
    "SweepResult",
    "SweepSpec",
    "load_scenario",
    "load_spec",
    "run_sweep",
    "write_results",
]

__getattr__, __dir__ = lazy_exports(globals(), _EXPORTS)
