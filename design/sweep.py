"""Monte Carlo robustness sweeps of the closed loop on Dask (``aerobat sweep``).

A sweep runs one closed-loop simulation per parameter draw, each on a Dask worker: by
default a :class:`distributed.LocalCluster` on this machine's cores (nothing to start by
hand), or an existing cluster given by its scheduler address. The workers receive the
saved model folder and design once, serialised (no shared file system needed, no
re-derivation); each builds its :class:`~aerobat.design.simulate.Simulator` once, from the
host's compile cache (:mod:`aerobat.jit`).

The uncertainty spec (TOML; shipped default ``aerobat/sweeps/default.toml``): the scenario
to run, the number of draws, a seed, and a distribution per uncertain parameter
(:data:`PARAMETERS`). Draw i uses the random stream ``numpy.random.default_rng([seed, i])``,
so a draw is the same whatever the number of workers, the order of completion or a resume.

Outputs, in the output folder:

- ``runs.csv``: one row per draw: index, parameters, status (``ok``; ``lost``: the plant
  left the model's validity, :class:`~aerobat.design.simulate.SimulationError`; ``error``:
  any other exception, with its message), the metrics, the wall time. Rows are appended
  as draws finish, so an interrupted sweep resumes from the folder without redoing them;
- ``sweep.json``: the spec and the hashes of the model and design (a resume with another
  spec, model or design is refused);
- ``summary.json``: the rate of draws that meet the hover requirement (5 mm and 1 deg
  RMS) with its Wilson 95 % interval, quantiles of the RMS and peak errors, the worst
  draws, the failures;
- ``histograms.png`` and ``influence.png`` (RMS position error against the three
  parameters with the largest rank correlation).

Masses, inertias and the bands are numbers in the derived model; when the spec draws
them, the workers build the plant of :mod:`aerobat.symbolic.perturbed` (the same model with
exact corrections, those numbers as inputs; compiled once per machine), not a derivation
per draw.
"""

from __future__ import annotations

import csv
import dataclasses
import hashlib
import io
import json
import math
import os
import sys
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from aerobat.config import parse_toml
from aerobat.design.scenario import AXES, Scenario, load_scenario
from aerobat.errors import AerobatError, ArtefactError, ConfigError
from aerobat.io import json_digest, write_json, write_text
from aerobat.symbolic.model import MODEL_JSON, model_folder

REQUIREMENT = {"rms_position_m": 5e-3, "rms_attitude_rad": math.radians(1.0)}  # issue 5's hover target

# name -> (unit, what it does). Each takes {uniform = [lo, hi]}, {normal = [mean, sd]} or a number.
PARAMETERS: dict[str, tuple[str, str]] = {
    "aero_scale": ("", "factor on the wings' aerodynamic force"),
    "gait_rate": ("", "gait frequency / the model's (5.5 Hz in the default preset)"),
    "thrust_scale": ("", "delivered / commanded thrust, drawn per thruster"),
    "mocap_noise_position": ("m", "motion-capture position noise half-width"),
    "mocap_latency": ("s", "motion-capture latency"),
    "mocap_loss_probability": ("", "probability that a motion-capture frame is lost"),
    "imu_noise_attitude": ("rad", "IMU attitude noise half-width"),
    "initial_offset_position": ("m", "initial guard position offset, drawn per axis"),
    "initial_offset_attitude": ("rad", "initial guard attitude offset, drawn per axis"),
    # physical parameters: the simulator's plant then takes them as inputs (aerobat.symbolic.perturbed)
    "guard_mass_scale": ("", "factor on the guard's mass"),
    "guard_inertia_scale": ("", "factor on the guard's inertia tensor"),
    "body_mass_scale": ("", "factor on the mass of Aerobat's core body"),
    "body_inertia_scale": ("", "factor on the inertia tensor of Aerobat's core body"),
    "band_stiffness_scale": ("", "factor on a band's stiffness, drawn per band"),
    "band_anchor_offset": ("m", "offset of a band's body anchor, drawn per band and axis (body frame)"),
}
PER_AXIS = {"initial_offset_position": 3, "initial_offset_attitude": 3}
PHYSICAL = (
    "guard_mass_scale",
    "guard_inertia_scale",
    "body_mass_scale",
    "body_inertia_scale",
    "band_stiffness_scale",
    "band_anchor_offset",
)
METRICS = (
    "rms_position_m",
    "rms_attitude_rad",
    "peak_position_m",
    "peak_attitude_rad",
    "fraction_at_upper_limit",
    "real_time_factor",
)


# the spec's top-level keys: (type, unit, valid, default, meaning) (docs/configuration.md is generated from these)
SPEC_KEYS: dict[str, tuple[str, str, str, str, str]] = {
    "scenario": ("str", "", "a shipped scenario or a TOML file", '"hover"', "the scenario each draw runs"),
    "duration": ("float", "s", "> the scenario's settle_time", "the scenario's", "simulated time per draw"),
    "samples": ("int", "", ">= 1", "32", "number of draws (`--samples` overrides; may grow on a resume)"),
    "seed": ("int", "", ">= 0", "0", "draw i uses numpy.random.default_rng([seed, i])"),
    "controller": (
        "str",
        "",
        '"python" or "c"',
        '"python"',
        "the onboard law through CasADi, or the generated single-precision C through ctypes (`--controller`)",
    ),
    "parameters": ("table", "", "keys below", "{}", "the distribution of each uncertain parameter"),
    "degradation.probability": ("float", "", "[0, 1]", "0", "probability that one thruster is degraded"),
    "degradation.scale": ("[float, float]", "", "0 <= lo <= hi", "[0.5, 0.8]", "its delivered/commanded range"),
}


class SweepError(AerobatError):
    """A sweep that cannot run as asked (bad output folder, mismatched resume)."""


@dataclass(frozen=True)
class Distribution:
    kind: str  # "uniform", "normal" or "fixed"
    a: float
    b: float = 0.0

    def draw(self, rng: np.random.Generator, n: int) -> np.ndarray:
        if self.kind == "uniform":
            return rng.uniform(self.a, self.b, n)
        if self.kind == "normal":
            return rng.normal(self.a, self.b, n)
        return np.full(n, self.a)


@dataclass(frozen=True)
class Degradation:
    """With ``probability``, one thruster (uniformly chosen) delivers only ``scale`` (drawn
    uniformly in the range) times its command, on top of ``thrust_scale``."""

    probability: float = 0.0
    scale: tuple[float, float] = (0.5, 0.8)


@dataclass(frozen=True)
class SweepSpec:
    scenario: str = "hover"
    duration: float | None = None  # [s] overrides the scenario's duration
    samples: int = 32
    seed: int = 0
    parameters: dict[str, Distribution] = field(default_factory=dict)
    degradation: Degradation = field(default_factory=Degradation)
    controller: str = "python"  # or "c": the generated C in the loop

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)

    @property
    def physical(self) -> bool:
        """Whether the draws change masses, inertias or bands (a bigger plant, compiled once)."""
        return any(k in self.parameters for k in PHYSICAL)

    def digest(self) -> str:
        d = self.to_dict()
        d.pop("samples")  # more samples extend the same sweep
        return json_digest(d)


def shipped_spec_path() -> Path:
    return Path(str(resources.files("aerobat.sweeps") / "default.toml"))


def _distribution(name: str, v: Any, errors: list[str]) -> Distribution | None:
    if isinstance(v, bool) or not isinstance(v, int | float | dict):
        errors.append(f"parameters.{name} = {v!r}: must be a number, {{uniform = [lo, hi]}} or {{normal = [mean, sd]}}")
        return None
    if not isinstance(v, dict):
        return Distribution("fixed", float(v))
    if len(v) != 1 or next(iter(v)) not in ("uniform", "normal"):
        errors.append(f"parameters.{name} = {v!r}: one key, 'uniform' or 'normal'")
        return None
    kind, ab = next(iter(v.items()))
    if not (isinstance(ab, list) and len(ab) == 2 and all(isinstance(x, int | float) for x in ab)):
        errors.append(f"parameters.{name}.{kind} = {ab!r}: must be two numbers")
        return None
    a, b = float(ab[0]), float(ab[1])
    if kind == "uniform" and not a <= b:
        errors.append(f"parameters.{name}.uniform = {ab!r}: needs lo <= hi")
    if kind == "normal" and not b >= 0:
        errors.append(f"parameters.{name}.normal = {ab!r}: needs sd >= 0")
    return Distribution(kind, a, b)


def spec_from_dict(raw: dict[str, Any], where: str = "sweep spec") -> SweepSpec:
    errors: list[str] = []
    known = {k.split(".")[0] for k in SPEC_KEYS}
    for k in raw:
        if k not in known:
            errors.append(f"{k}: unknown key (valid: {', '.join(sorted(known))})")
    params: dict[str, Distribution] = {}
    for name, v in (raw.get("parameters") or {}).items():
        if name not in PARAMETERS:
            errors.append(f"parameters.{name}: unknown parameter; valid: {', '.join(PARAMETERS)}")
            continue
        d = _distribution(name, v, errors)
        if d is not None:
            params[name] = d
    samples, seed = raw.get("samples", 32), raw.get("seed", 0)
    if isinstance(samples, bool) or not isinstance(samples, int) or samples < 1:
        errors.append(f"samples = {samples!r}: must be an integer >= 1")
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        errors.append(f"seed = {seed!r}: must be an integer >= 0")
    duration = raw.get("duration")
    if duration is not None and (isinstance(duration, bool) or not isinstance(duration, int | float) or duration <= 0):
        errors.append(f"duration = {duration!r}: must be a number > 0 [s]")
    dg = raw.get("degradation") or {}
    p, sc = dg.get("probability", 0.0), dg.get("scale", [0.5, 0.8])
    if not (isinstance(p, int | float) and 0 <= p <= 1):
        errors.append(f"degradation.probability = {p!r}: must be in [0, 1]")
    if not (
        isinstance(sc, list) and len(sc) == 2 and all(isinstance(x, int | float) for x in sc) and 0 <= sc[0] <= sc[1]
    ):
        errors.append(f"degradation.scale = {sc!r}: must be [lo, hi] with 0 <= lo <= hi")
    controller = raw.get("controller", "python")
    if controller not in ("python", "c"):
        errors.append(f"controller = {controller!r}: must be 'python' or 'c'")
    scenario = raw.get("scenario", "hover")
    if not isinstance(scenario, str):
        errors.append(f"scenario = {scenario!r}: must be a shipped scenario's name or a TOML file")
    if errors:
        raise ConfigError([f"{where}: {e}" for e in errors])
    return SweepSpec(
        scenario,
        None if duration is None else float(duration),
        int(samples),
        int(seed),
        params,
        Degradation(float(p), (float(sc[0]), float(sc[1]))),
        str(controller),
    )


def load_spec(path: str | Path | None = None) -> SweepSpec:
    """The spec in ``path`` (default: the shipped ``default.toml``)."""
    p = Path(path) if path is not None else shipped_spec_path()
    if not p.is_file():
        raise ConfigError([f"--spec {p}: no such file"])
    return spec_from_dict(parse_toml(p.read_text(), str(p)), str(p))


def columns_of(name: str, n_thrusters: int, n_bands: int) -> list[str]:
    """The ``runs.csv`` columns of parameter ``name``: one per thruster, axis, band or band
    axis where it is drawn per item (``thrust_scale`` also records the degraded thruster)."""
    if name == "thrust_scale":
        return [f"thrust_scale_{i + 1}" for i in range(n_thrusters)] + ["degraded_thruster"]
    if name in PER_AXIS:
        return [f"initial_offset_{a}" for a in (AXES[:3] if name == "initial_offset_position" else AXES[3:])]
    if name == "band_stiffness_scale":
        return [f"band{j + 1}_stiffness_scale" for j in range(n_bands)]
    if name == "band_anchor_offset":
        return [f"band{j + 1}_anchor_{c}" for j in range(n_bands) for c in "xyz"]
    return [name]


def draw(spec: SweepSpec, index: int, n_thrusters: int, n_bands: int = 4) -> dict[str, float]:
    """The parameters of draw ``index`` (flat, named by :func:`columns_of`)."""
    rng = np.random.default_rng([spec.seed, index])
    out: dict[str, float] = {}
    for name in PARAMETERS:  # a fixed order: the stream does not depend on the spec's key order
        d = spec.parameters.get(name)
        cols = columns_of(name, n_thrusters, n_bands)
        if name == "thrust_scale":
            v = d.draw(rng, n_thrusters) if d else np.ones(n_thrusters)
            dead = rng.uniform() < spec.degradation.probability
            which, s = int(rng.integers(n_thrusters)), rng.uniform(*spec.degradation.scale)
            if dead:
                v[which] *= s
            out.update(zip(cols, [*map(float, v), float(which + 1) if dead else 0.0], strict=True))
        elif name in PER_AXIS:
            v = d.draw(rng, len(cols)) if d else np.zeros(len(cols))
            out.update(zip(cols, map(float, v), strict=True))
        elif d is not None:
            out.update(zip(cols, map(float, d.draw(rng, len(cols))), strict=True))
    return out


def perturbation_of(params: dict[str, float], n_thrusters: int, n_bands: int) -> Any:
    """The simulator's :class:`~aerobat.design.simulate.Perturbation` of a draw."""
    from aerobat.design.simulate import Perturbation

    ks = [params.get(f"band{j + 1}_stiffness_scale", 1.0) for j in range(n_bands)]
    off = [tuple(params.get(f"band{j + 1}_anchor_{c}", 0.0) for c in "xyz") for j in range(n_bands)]
    return Perturbation(
        aero_scale=params.get("aero_scale", 1.0),
        gait_rate=params.get("gait_rate", 1.0),
        thrust_scale=tuple(params.get(f"thrust_scale_{i + 1}", 1.0) for i in range(n_thrusters)),
        guard_mass_scale=params.get("guard_mass_scale", 1.0),
        guard_inertia_scale=params.get("guard_inertia_scale", 1.0),
        body_mass_scale=params.get("body_mass_scale", 1.0),
        body_inertia_scale=params.get("body_inertia_scale", 1.0),
        band_stiffness_scale=tuple(ks),
        band_anchor_offset=tuple(off),
    )


def scenario_for(spec: SweepSpec, base: Scenario, params: dict[str, float], index: int) -> Scenario:
    sensors = base.sensors
    changes = {
        k: params[k]
        for k in ("mocap_noise_position", "mocap_latency", "mocap_loss_probability", "imu_noise_attitude")
        if k in params
    }
    sensors = dataclasses.replace(sensors, seed=spec.seed * 1_000_003 + index, **changes)
    offset = tuple(float(base.initial_offset[j]) + params.get(f"initial_offset_{a}", 0.0) for j, a in enumerate(AXES))
    return dataclasses.replace(
        base,
        name=f"{base.name}-draw{index}",
        duration=spec.duration or base.duration,
        initial_offset=offset,
        sensors=sensors,
    )


# --- the worker side -------------------------------------------------------------------


def bundle(model_dir: Path, design: dict[str, Any]) -> dict[str, Any]:
    """What the workers receive: the model folder's files as bytes, and the design."""
    d = model_folder(model_dir)
    if not (d / MODEL_JSON).is_file():
        raise ArtefactError(f"--model {model_dir}: not a model folder (no {MODEL_JSON}); run `aerobat derive` first")
    files = {p.name: p.read_bytes() for p in sorted(d.iterdir()) if p.is_file()}
    h = hashlib.sha256()
    for k, v in files.items():
        h.update(k.encode())
        h.update(v)
    return {"files": files, "model_hash": h.hexdigest()[:16], "design": design, "design_hash": json_digest(design)}


_SIMULATORS: dict[str, Any] = {}  # per worker process: model hash + design hash + physical -> Simulator
_C_CONTROLLERS: dict[str, Any] = {}  # per worker process: model hash + design hash -> CController


def _simulator(b: dict[str, Any], physical: bool) -> Any:
    from aerobat.design.simulate import Simulator
    from aerobat.symbolic.model import load_model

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
    from aerobat.design.results import metrics, tracking_error
    from aerobat.design.simulate import SimulationError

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
            rms_position_m=m["rms_position_m"],
            rms_attitude_rad=m["rms_attitude_rad"],
            peak_position_m=float(np.linalg.norm(err[:, :3], axis=1).max()),
            peak_attitude_rad=float(np.linalg.norm(err[:, 3:], axis=1).max()),
            fraction_at_upper_limit=m["thrust"]["fraction_any_at_upper_limit"],
            real_time_factor=m["real_time_factor"],
        )
    except SimulationError as ex:
        row.update(status="lost", error=str(ex))
    except Exception as ex:  # recorded with its parameters, never dropped
        row.update(status="error", error=f"{type(ex).__name__}: {ex}")
    row["wall_seconds"] = time.perf_counter() - t0
    return row


# --- the client side -------------------------------------------------------------------


def _columns(n_thrusters: int, n_bands: int) -> list[str]:
    params = [c for name in PARAMETERS for c in columns_of(name, n_thrusters, n_bands)]
    return ["index", "status", "error", *params, *METRICS, "wall_seconds"]


def read_runs(path: Path) -> list[dict[str, Any]]:
    """The complete rows of ``runs.csv`` (a line cut by an interruption is dropped)."""
    if not path.is_file():
        return []
    text = path.read_text()
    if text and not text.endswith("\n"):
        text = text[: text.rfind("\n") + 1]
    rows = []
    for r in csv.DictReader(io.StringIO(text)):
        if r.get("wall_seconds") in (None, ""):
            continue
        rows.append({k: _num(v) for k, v in r.items()})
    return rows


def _num(v: str) -> Any:
    try:
        return int(v)
    except ValueError:
        pass
    try:
        return float(v)
    except ValueError:
        return v


@dataclass
class SweepResult:
    rows: list[dict[str, Any]]
    computed: int  # draws run by this call (the others were in the folder already)
    summary: dict[str, Any]
    wall_seconds: float
    workers: int


def run_sweep(
    model_dir: Path,
    design: dict[str, Any],
    spec: SweepSpec,
    out: Path,
    scheduler: str | None = None,
    workers: int | None = None,
    progress: bool = True,
    stop_after: int | None = None,
    on_row: Callable[[dict[str, Any]], None] | None = None,
) -> SweepResult:
    """Run (or resume) the sweep into ``out``; see the module docstring. ``stop_after``
    stops after that many new draws (an interruption, for the tests)."""
    from distributed import Client, LocalCluster, as_completed

    base = load_scenario(spec.scenario)
    duration = spec.duration or base.duration
    if not duration > base.settle_time:
        raise ConfigError(
            [f"duration = {duration!r}: must exceed the scenario {base.name!r}'s settle_time {base.settle_time} s"]
        )
    b = bundle(model_dir, design)
    out = Path(out)
    meta = {
        "spec": spec.to_dict(),
        "spec_hash": spec.digest(),
        "model_hash": b["model_hash"],
        "design_hash": b["design_hash"],
    }
    meta_path = out / "sweep.json"
    if meta_path.is_file():
        old = json.loads(meta_path.read_text())
        for k in ("spec_hash", "model_hash", "design_hash"):
            if old.get(k) != meta[k]:
                raise SweepError(
                    f"{out}: holds a sweep with another {k.split('_')[0]} ({old.get(k)} != {meta[k]}): "
                    "use another --out, or delete the folder to start over"
                )
    runs = out / "runs.csv"
    finished = read_runs(runs)
    done = {int(r["index"]) for r in finished}
    nu = len(design["trim"]["u"])
    nb = len(json.loads(b["files"][MODEL_JSON])["parameters"]["bands"])
    cols = _columns(nu, nb)
    todo = [i for i in range(spec.samples) if i not in done]
    if stop_after is not None:
        todo = todo[:stop_after]
    t0 = time.perf_counter()
    n_workers = 0
    if todo:
        cluster = None
        if scheduler is None:
            n = workers or os.cpu_count() or 1
            # ":0": the dashboard on a free port (the default 8787 may be taken)
            cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=":0")
            client = Client(cluster)
        else:
            try:
                client = Client(scheduler, timeout="10s")
            except OSError as e:
                raise SweepError(f"--scheduler {scheduler}: cannot reach the Dask scheduler ({e})") from None
        try:
            n_workers = len(client.scheduler_info()["workers"])
            if n_workers == 0:
                raise SweepError(
                    f"--scheduler {scheduler}: the cluster has no workers; start some (dask worker ADDRESS)"
                )
            # the cluster is up: from here on the folder is written (nothing before, on a failure)
            out.mkdir(parents=True, exist_ok=True)
            write_json(meta_path, meta)
            _rewrite_complete(runs, cols, finished)
            if progress:
                print(f"Dask: {n_workers} workers, dashboard {client.dashboard_link}", file=sys.stderr)
            fb = client.scatter(b, broadcast=True)
            key = f"draw-{meta['spec_hash']}"
            futures = [client.submit(run_draw, fb, spec, i, pure=False, key=f"{key}-{i}") for i in todo]
            bar = _Bar(len(todo)) if progress else None
            with runs.open("a", newline="") as f:
                w = csv.DictWriter(f, fieldnames=cols, extrasaction="ignore")
                for fut in as_completed(futures):
                    try:
                        row = fut.result()
                    except Exception as ex:  # the worker itself failed (killed, lost): recorded, not fatal
                        i = int(str(fut.key).rsplit("-", 1)[1])
                        row = {
                            "index": i,
                            "status": "error",
                            "error": f"{type(ex).__name__}: {ex}",
                            "wall_seconds": 0.0,
                        }
                        row.update(draw(spec, i, nu, nb))
                    w.writerow(row)
                    f.flush()
                    if on_row:
                        on_row(row)
                    if bar:
                        bar.update(row)
            if bar:
                bar.close()
        finally:
            client.close()
            if cluster is not None:
                cluster.close()
    wall = time.perf_counter() - t0
    if not runs.is_file():
        raise SweepError(f"{out}: no finished draws to summarise (samples = {spec.samples})")
    rows = sorted(read_runs(runs), key=lambda r: r["index"])
    summary = summarize(rows, spec)
    summary["throughput_draws_per_minute"] = 60 * len(todo) / wall if todo and wall > 0 else None
    summary["workers"] = n_workers
    write_json(out / "summary.json", summary)
    figures(rows, out)
    return SweepResult(rows, len(todo), summary, wall, n_workers)


def _rewrite_complete(runs: Path, cols: list[str], rows: list[dict[str, Any]]) -> None:
    """Keep only the complete rows (``read_runs``) and the header before appending to the file."""
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=cols, extrasaction="ignore")
    w.writeheader()
    for r in rows:
        w.writerow(r)
    write_text(runs, buf.getvalue())


def wilson(k: int, n: int, z: float = 1.959964) -> tuple[float, float]:
    """Wilson score interval of a binomial proportion k/n (95 % by default)."""
    if n == 0:
        return (0.0, 1.0)
    p = k / n
    den = 1 + z**2 / n
    c = (p + z**2 / (2 * n)) / den
    h = z * math.sqrt(p * (1 - p) / n + z**2 / (4 * n**2)) / den
    return (max(0.0, c - h), min(1.0, c + h))


def meets(row: dict[str, Any]) -> bool:
    return row.get("status") == "ok" and all(float(row[k]) <= v for k, v in REQUIREMENT.items())


def summarize(rows: list[dict[str, Any]], spec: SweepSpec) -> dict[str, Any]:
    n = len(rows)
    ok = [r for r in rows if r["status"] == "ok"]
    k = sum(meets(r) for r in rows)
    lo, hi = wilson(k, n)
    q = {}
    for m in METRICS[:4]:
        v = np.array([float(r[m]) for r in ok])
        q[m] = (
            {f"q{p}": float(np.quantile(v, p / 100)) for p in (5, 50, 95)} | {"max": float(v.max())} if v.size else {}
        )
    worst = sorted(ok, key=lambda r: -float(r["rms_position_m"]))[:5]
    return {
        "scenario": spec.scenario,
        "controller": spec.controller,
        "samples": n,
        "requirement": {"rms_position_m": REQUIREMENT["rms_position_m"], "rms_attitude_deg": 1.0},
        "success": {"meets_requirement": k, "rate": k / n if n else None, "wilson95": [lo, hi]},
        "completed": len(ok),
        "lost": sum(r["status"] == "lost" for r in rows),
        "errors": sum(r["status"] == "error" for r in rows),
        "quantiles": q,
        "influence_on_rms_position": [
            {"parameter": c, "spearman_rho": rho, "p_value": pv} for c, rho, pv in influence(rows)[:5]
        ],
        "worst_draws": [{kk: r[kk] for kk in r if kk != "error"} for r in worst],
        "failures": [
            {"index": r["index"], "status": r["status"], "error": r["error"]} for r in rows if r["status"] != "ok"
        ],
    }


def influence(rows: list[dict[str, Any]], metric: str = "rms_position_m") -> list[tuple[str, float, float]]:
    """(parameter, Spearman rank correlation with ``metric``, its two-sided p-value) over the
    ok draws, by decreasing |rho|. With a few tens of draws and tens of parameters, some
    |rho| ~ 0.4 arise by chance: read them with their p-values (and the number of
    parameters tested)."""
    from scipy.stats import spearmanr

    ok = [r for r in rows if r["status"] == "ok"]
    if len(ok) < 3:
        return []
    y = np.array([float(r[metric]) for r in ok])
    out = []
    for c in ok[0]:
        if c in (*METRICS, "index", "status", "error", "wall_seconds", "degraded_thruster"):
            continue
        if not all(isinstance(r.get(c), int | float) for r in ok):  # a parameter the spec does not draw
            continue
        x = np.array([float(r[c]) for r in ok])
        if np.ptp(x) == 0 or np.ptp(y) == 0:
            continue
        res = spearmanr(x, y)
        rho, pv = float(res.statistic), float(res.pvalue)
        if math.isfinite(rho):
            out.append((c, rho, pv))
    return sorted(out, key=lambda t: -abs(t[1]))


def figures(rows: list[dict[str, Any]], out: Path) -> None:
    # Figure, not pyplot: no global backend switch (a notebook keeps its inline plots)
    from matplotlib.figure import Figure

    ok = [r for r in rows if r["status"] == "ok"]
    fig = Figure(figsize=(9, 3.4))
    ax = fig.subplots(1, 2)
    for a, (m, scale, unit, lim) in zip(
        ax,
        [("rms_position_m", 1e3, "mm", 5.0), ("rms_attitude_rad", 180 / math.pi, "deg", 1.0)],
        strict=True,
    ):
        v = np.array([float(r[m]) for r in ok]) * scale
        a.hist(v, bins=max(5, min(30, len(v) // 2 or 1)), color="tab:blue", alpha=0.8)
        a.axvline(lim, color="tab:red", ls="--", label="requirement")
        a.set_xlabel(f"{m.replace('_m', '').replace('_rad', '')} [{unit}]")
        a.set_ylabel("draws")
        a.legend()
    lost = len(rows) - len(ok)
    fig.suptitle(f"{len(rows)} draws, {lost} lost or failed")
    fig.tight_layout()
    fig.savefig(out / "histograms.png.tmp.png", dpi=110)
    os.replace(out / "histograms.png.tmp.png", out / "histograms.png")
    ranked = influence(rows)
    top = ranked[:3]
    fig = Figure(figsize=(4 * max(1, len(top)), 3.4))
    ax = fig.subplots(1, max(1, len(top)), squeeze=False)
    for a, (c, rho, pv) in zip(ax[0], top, strict=False):
        a.scatter([float(r[c]) for r in ok], [1e3 * float(r["rms_position_m"]) for r in ok], s=12)
        a.set_xlabel(c)
        a.set_ylabel("RMS position error [mm]")
        a.set_title(f"Spearman rho = {rho:+.2f} (p = {pv:.2g})", fontsize=10)
    if not top:
        ax[0][0].text(0.5, 0.5, "too few completed draws", ha="center", va="center")
    else:
        fig.suptitle(f"{len(ok)} draws, {len(ranked)} parameters ranked: the three largest |rho|", fontsize=10)
    fig.tight_layout()
    fig.savefig(out / "influence.png.tmp.png", dpi=110)
    os.replace(out / "influence.png.tmp.png", out / "influence.png")


class _Bar:
    """A rich progress bar over draws, with the running count of failures."""

    def __init__(self, n: int) -> None:
        from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn

        self.p = Progress(
            TextColumn("sweep"),
            BarColumn(),
            MofNCompleteColumn(),
            TextColumn("{task.fields[bad]} failed"),
            TimeRemainingColumn(),
        )
        self.p.start()
        self.task = self.p.add_task("sweep", total=n, bad=0)
        self.bad = 0

    def update(self, row: dict[str, Any]) -> None:
        self.bad += row["status"] != "ok"
        self.p.update(self.task, advance=1, bad=self.bad)

    def close(self) -> None:
        self.p.stop()


def format_summary(s: dict[str, Any]) -> str:
    sr = s["success"]
    lo, hi = (100 * v for v in sr["wilson95"])
    lines = [
        f"sweep of {s['samples']} draws ({s['scenario']}, {s.get('controller', 'python')} controller): "
        f"{sr['meets_requirement']} meet the hover requirement "
        f"(5 mm, 1 deg RMS): {100 * (sr['rate'] or 0):.0f} % [95 % CI {lo:.0f}-{hi:.0f} %]; "
        f"{s['lost']} lost control, {s['errors']} errors",
    ]
    q = s["quantiles"]
    if q.get("rms_position_m"):
        p, a = q["rms_position_m"], q["rms_attitude_rad"]
        lines.append(
            f"  RMS position [mm]: median {1e3 * p['q50']:.2f}, 95th pct {1e3 * p['q95']:.2f}, "
            f"max {1e3 * p['max']:.2f}; "
            f"RMS attitude [deg]: median {math.degrees(a['q50']):.2f}, 95th pct {math.degrees(a['q95']):.2f}"
        )
    if s.get("throughput_draws_per_minute"):
        lines.append(f"  throughput {s['throughput_draws_per_minute']:.1f} draws/min on {s['workers']} workers")
    return "\n".join(lines)
