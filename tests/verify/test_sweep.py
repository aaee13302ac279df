"""Monte Carlo sweeps on Dask (verify/sweep/, ``aerobat sweep``): a real LocalCluster."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from aerobat.cli import main
from aerobat.errors import ConfigError
from aerobat.symbolic.model import save_model
from aerobat.verify.sweep import SweepError, SweepSpec, load_spec, read_runs, run_sweep, spec_from_dict
from aerobat.verify.sweep.draws import draw
from aerobat.verify.sweep.report import wilson
from aerobat.verify.sweep.spec import Distribution
from conftest import REPO


@pytest.fixture(scope="module")
def saved(paper_model, paper_design, tmp_path_factory):
    d = tmp_path_factory.mktemp("sweep-model")
    save_model(paper_model, d)
    paper_design.save(d / "design.json")
    return d, paper_design


def _small(samples: int, **params) -> SweepSpec:
    p = {"aero_scale": Distribution("uniform", 0.9, 1.1), "mocap_latency": Distribution("uniform", 0.003, 0.006)}
    p.update(params)
    return SweepSpec(scenario="hover", duration=3.5, samples=samples, seed=7, parameters=p)


def test_shipped_spec_loads_and_bad_specs_name_the_offending_value(tmp_path) -> None:
    spec = load_spec()
    assert spec.samples >= 1 and "aero_scale" in spec.parameters
    with pytest.raises(ConfigError) as e:
        spec_from_dict(
            {
                "samples": 0,
                "parameters": {"wing_mass": {"uniform": [0.06, 0.08]}, "aero_scale": {"uniform": [1.2, 0.8]}},
                "degradation": {"probability": 2.0},
                "colour": "red",
            }
        )
    msg = str(e.value)
    assert "samples = 0" in msg and "wing_mass: unknown parameter" in msg and "lo <= hi" in msg
    assert "degradation.probability = 2.0" in msg and "colour: unknown key" in msg
    f = tmp_path / "bad.toml"
    f.write_text("samples = [")
    with pytest.raises(ConfigError, match="not valid TOML"):
        load_spec(f)


def test_draws_are_reproducible_and_independent_of_order() -> None:
    spec = load_spec()
    a = [draw(spec, i, 6) for i in range(10)]
    b = [draw(spec, i, 6) for i in reversed(range(10))][::-1]
    assert a == b
    assert a[0] != a[1]
    other = draw(dataclasses.replace(spec, seed=spec.seed + 1), 0, 6)
    assert other != a[0]
    # the spec's ranges hold; 'degradation' scales exactly one thruster by 0.7-0.9 on top
    lat = np.array([d["mocap_latency"] for d in a])
    assert np.all((lat >= 0.002) & (lat <= 0.010))


def test_wilson_interval_matches_the_closed_form() -> None:
    """Wilson (1927) score interval, 95 %: 0/10 -> [0, 0.2775], 5/10 -> [0.2366, 0.7634]
    (Brown, Cai and DasGupta 2001, Table values)."""
    lo, hi = wilson(0, 10)
    assert lo == 0.0 and hi == pytest.approx(0.2775, abs=1e-4)
    lo, hi = wilson(5, 10)
    assert lo == pytest.approx(0.2366, abs=1e-4) and hi == pytest.approx(0.7634, abs=1e-4)


@pytest.mark.solver
@pytest.mark.closed_loop
@pytest.mark.dask
def test_local_cluster_sweep_resumes_and_is_reproducible(saved, tmp_path) -> None:
    """A real LocalCluster (2 workers). Interrupted after 2 of 3 draws, the sweep resumes
    and runs only the third; the rows equal a fresh 1-worker run of the same spec (the
    draws and the noise are seeded per draw, the workers load the same model)."""
    d, design = saved
    spec = _small(3)
    out = tmp_path / "a"
    first = run_sweep(d, design, spec, out, workers=2, progress=False, stop_after=2)
    assert first.computed == 2 and len(read_runs(out / "runs.csv")) == 2
    with (out / "runs.csv").open("a") as f:  # an interruption in the middle of writing a row
        f.write("2,ok,,0.9")
    second = run_sweep(d, design, spec, out, workers=2, progress=False)
    assert second.computed == 1 and [r["index"] for r in second.rows] == [0, 1, 2]
    assert all(r["status"] == "ok" for r in second.rows), [r["error"] for r in second.rows]
    fresh = run_sweep(d, design, spec, tmp_path / "b", workers=1, progress=False)
    for r1, r2 in zip(second.rows, fresh.rows, strict=True):
        for k in ("aero_scale", "mocap_latency", "rms_position_m", "rms_attitude_rad", "peak_position_m"):
            assert r1[k] == pytest.approx(r2[k], rel=1e-9, abs=1e-15), k
    s = json.loads((out / "summary.json").read_text())
    assert s["samples"] == 3 and 0 <= s["success"]["wilson95"][0] <= s["success"]["wilson95"][1] <= 1
    assert (out / "histograms.png").stat().st_size > 10_000 and (out / "influence.png").stat().st_size > 5_000
    # another spec on the same folder is refused, not mixed in
    with pytest.raises(SweepError, match="another spec"):
        run_sweep(d, design, dataclasses.replace(spec, seed=8), out, workers=1, progress=False)


@pytest.mark.solver
@pytest.mark.closed_loop
@pytest.mark.dask
def test_a_lost_draw_is_recorded_with_its_parameters_and_the_cli_runs(saved, tmp_path, capsys) -> None:
    """Initial attitude offsets of 83 deg: every draw leaves the model's chart at once; each is
    a row with status 'lost', its parameters and the error, counted in the summary. The spec
    draws a band stiffness, so the workers fly the physical plant (symbolic/perturbed.py)."""
    d, _ = saved
    spec = tmp_path / "lost.toml"
    spec.write_text(
        'scenario = "hover"\nduration = 3.5\nsamples = 2\nseed = 1\n'
        "[parameters]\ninitial_offset_attitude = 1.45\naero_scale = { uniform = [0.9, 1.1] }\n"
        "band_stiffness_scale = { uniform = [0.8, 1.2] }\n"
    )
    out = tmp_path / "lost"
    rc = main(["sweep", "--model", str(d), "--design", str(d / "design.json"), "--spec", str(spec), "--out", str(out)])
    assert rc == 0
    rows = read_runs(out / "runs.csv")
    assert [r["status"] for r in rows] == ["lost", "lost"]
    assert all(
        "ZYX" in r["error"] and r["initial_offset_pitch"] == 1.45 and 0.9 <= r["aero_scale"] <= 1.1 for r in rows
    )
    s = json.loads((out / "summary.json").read_text())
    assert s["lost"] == 2 and s["success"]["meets_requirement"] == 0 and len(s["failures"]) == 2
    assert "2 lost control" in capsys.readouterr().out
    assert (
        main(["sweep", "--model", str(d), "--design", str(d / "design.json"), "--samples", "0", "--out", str(out)]) == 2
    )


def test_every_spec_key_is_in_the_configuration_reference() -> None:
    """docs/configuration.md (generated, drift-checked by tests/core/test_reference.py) lists
    every key the sweep spec accepts."""

    from aerobat.verify.sweep.spec import PARAMETERS, SPEC_KEYS

    text = (REPO / "docs" / "configuration.md").read_text()
    for k in SPEC_KEYS:
        assert f"`{k}`" in text, k
    for k in PARAMETERS:
        assert f"`parameters.{k}`" in text, k


@pytest.mark.solver
@pytest.mark.closed_loop
@pytest.mark.dask
def test_an_existing_cluster_by_its_address_and_an_unreachable_one_writes_nothing(saved, tmp_path) -> None:
    """--scheduler: the same sweep on a cluster started elsewhere (here a LocalCluster started
    by the test, reached only through its tcp:// address); an address nobody listens on is a
    SweepError, and the output folder is not created."""
    from distributed import LocalCluster

    d, design = saved
    spec = _small(2)
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=True, dashboard_address=":0") as cluster:
        r = run_sweep(d, design, spec, tmp_path / "remote", scheduler=cluster.scheduler_address, progress=False)
    assert r.workers == 1 and [row["status"] for row in r.rows] == ["ok", "ok"]
    with pytest.raises(SweepError, match="cannot reach the Dask scheduler"):
        run_sweep(d, design, spec, tmp_path / "nowhere", scheduler="tcp://127.0.0.1:9", progress=False)
    assert not (tmp_path / "nowhere").exists()


@pytest.mark.solver
@pytest.mark.closed_loop
@pytest.mark.dask
def test_the_generated_c_flies_the_draws(saved, tmp_path) -> None:
    """controller = "c": each worker generates and compiles the C component of the law once
    and flies every draw with it through ctypes (reset between draws). The same draws
    with the Python law: equal parameters, RMS errors within 15 % (the SIL tolerance of
    tests/codegen/test_codegen.py's hover comparison; float32 against float64)."""
    d, design = saved
    spec = _small(2)
    py = run_sweep(d, design, spec, tmp_path / "py", workers=1, progress=False)
    c = run_sweep(d, design, dataclasses.replace(spec, controller="c"), tmp_path / "c", workers=1, progress=False)
    assert [r["status"] for r in c.rows] == ["ok", "ok"], [r["error"] for r in c.rows]
    for a, b in zip(py.rows, c.rows, strict=True):
        assert a["aero_scale"] == b["aero_scale"]
        for k in ("rms_position_m", "rms_attitude_rad"):
            assert b[k] == pytest.approx(a[k], rel=0.15), k


def test_influence_ranks_a_monotone_parameter_first() -> None:
    """Spearman's rho of a strictly monotone relation is exactly 1 (closed form: the ranks
    coincide); a parameter held fixed is not ranked; lost draws are left out."""
    from aerobat.verify.sweep.report import influence

    rng = np.random.default_rng(0)
    rows = [
        {
            "index": i,
            "status": "ok",
            "error": "",
            "aero_scale": 0.8 + 0.02 * i,
            "gait_rate": 1.0,
            "mocap_latency": float(rng.uniform(0.002, 0.01)),
            "rms_position_m": 1e-3 * (1 + i) ** 2,
        }
        for i in range(20)
    ] + [{"index": 20, "status": "lost", "error": "x", "aero_scale": "", "rms_position_m": ""}]
    ranked = influence(rows)
    assert ranked[0][0] == "aero_scale" and ranked[0][1] == pytest.approx(1.0) and ranked[0][2] < 1e-6
    assert "gait_rate" not in [r[0] for r in ranked] and len(ranked) == 2


def test_a_spec_built_in_python_is_held_to_the_files_rules() -> None:
    """SweepSpec(...) runs the same schema as a spec file (verify/sweep/spec.py): a valid
    one with its optional duration left out is accepted, samples = 0 and a duration not
    past the hover scenario's 3 s settle_time (aerobat/scenarios/hover.toml) are refused."""
    assert SweepSpec().duration is None
    with pytest.raises(ConfigError, match=r"samples = 0: must be an integer >= 1"):
        SweepSpec(samples=0)
    with pytest.raises(ConfigError, match=r"duration = 1.0: must exceed the scenario 'hover''s settle_time 3.0 s"):
        SweepSpec(duration=1.0)
