"""The worker side of a sweep: what a worker receives (:func:`bundle`), the simulator and
compiled controller it builds once per process, and one draw's row of ``runs.csv``
(:func:`run_draw`)."""

from __future__ import annotations

import hashlib
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

from aerobat.design.artefacts import Design
from aerobat.design.compat import check_compatible
from aerobat.errors import ArtefactError
from aerobat.symbolic import coordinates as co
from aerobat.symbolic.model import MODEL_JSON, model_config, model_folder
from aerobat.verify.scenario import load_scenario
from aerobat.verify.sweep.draws import draw, perturbation_of, scenario_for
from aerobat.verify.sweep.spec import SweepSpec

# the metric columns of a row of runs.csv
METRICS = (
    "rms_position_m",
    "rms_attitude_rad",
    "peak_position_m",
    "peak_attitude_rad",
    "fraction_at_upper_limit",
    "real_time_factor",
)


def bundle(model_dir: Path, design: Design) -> dict[str, Any]:
    """What the workers receive: the model folder's files as bytes, and the design."""
    d = model_folder(model_dir)
    if not (d / MODEL_JSON).is_file():
        raise ArtefactError(f"--model {model_dir}: not a model folder (no {MODEL_JSON}); run `aerobat derive` first")
    files = {p.name: p.read_bytes() for p in sorted(d.iterdir()) if p.is_file()}
    check_compatible(model_config(d), design, "the design", f"the model in {model_dir}")
    h = hashlib.sha256()
    for k, v in files.items():
        h.update(k.encode())
        h.update(v)
    return {"files": files, "model_hash": h.hexdigest()[:16], "design": design, "design_hash": design.digest()}


_SIMULATORS: dict[str, Any] = {}  # per worker process: model hash + design hash + physical -> Simulator
_C_CONTROLLERS: dict[str, Any] = {}  # per worker process: model hash + design hash -> CController


def _simulator(b: dict[str, Any], physical: bool) -> Any:
    from aerobat.symbolic.model import load_model
    from aerobat.verify.simulate import Simulator

    key = b["model_hash"] + b["design_hash"] + str(physical)
    if key not in _SIMULATORS:
        with tempfile.TemporaryDirectory(prefix="aerobat-model-") as tmp:
            for name, data in b["files"].items():
                (Path(tmp) / name).write_bytes(data)
            model = load_model(tmp)
        _SIMULATORS[key] = Simulator.build(model, b["design"], physical=physical)
    return _SIMULATORS[key]


def _c_controller(b: dict[str, Any], sim: Any) -> Any:
    """The generated C of the simulator's onboard law, compiled for this host (once per
    worker), reset to a fresh state for each draw."""
    from aerobat.codegen.sil import CController

    key = b["model_hash"] + b["design_hash"]
    if key not in _C_CONTROLLERS:
        _C_CONTROLLERS[key] = CController.from_law(sim.model, b["design"], sim.law)
    ctrl = _C_CONTROLLERS[key]
    ctrl.reset()
    return ctrl


def run_draw(b: dict[str, Any], spec: SweepSpec, index: int) -> dict[str, Any]:
    """One draw, on a worker: its row of ``runs.csv``. Never raises for a failed draw."""
    from aerobat.verify.results import metrics, tracking_error
    from aerobat.verify.simulate import SimulationError

    t0 = time.perf_counter()
    row: dict[str, Any] = {"index": index}
    try:
        sim = _simulator(b, spec.physical)
        nu, nb = len(sim.model.config.thrusters), len(sim.model.config.bands)
        params = draw(spec, index, nu, nb)
        row.update(params)
        sc = scenario_for(spec, load_scenario(spec.scenario), params, index)
        pert = perturbation_of(params, nu, nb)
        ctrl = _c_controller(b, sim) if spec.controller == "c" else None
        r = sim.run(sc, ctrl, perturbation=pert)
        m = metrics(r, sim.design)
        err = tracking_error(r)[r.t >= sc.settle_time]
        row.update(
            status="ok",
            error="",
            rms_position_m=m.rms_position_m,
            rms_attitude_rad=m.rms_attitude_rad,
            peak_position_m=float(np.linalg.norm(err[:, co.GUARD_POSITION], axis=1).max()),
            peak_attitude_rad=float(np.linalg.norm(err[:, co.GUARD_ATTITUDE], axis=1).max()),
            fraction_at_upper_limit=m.thrust.fraction_any_at_upper_limit,
            real_time_factor=m.real_time_factor,
        )
    except SimulationError as ex:
        row.update(status="lost", error=str(ex))
    except Exception as ex:  # recorded with its parameters, never dropped
        row.update(status="error", error=f"{type(ex).__name__}: {ex}")
    row["wall_seconds"] = time.perf_counter() - t0
    return row


# --- the client side -------------------------------------------------------------------
