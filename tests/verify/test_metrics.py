"""The typed metrics of a run (aerobat.verify.metrics): metrics.json keeps its keys, in
their order, and ``m["key"]`` reads them as the file's dict."""

from __future__ import annotations

import json
from types import SimpleNamespace

import numpy as np

from aerobat.verify.metrics import Metrics
from aerobat.verify.results import metrics
from aerobat.verify.scenario import load_scenario
from aerobat.verify.simulate import SimResult

KEYS = [
    "scenario",
    "duration",
    "settle_time",
    "settling_band",
    "tracking",
    "rms_position_m",
    "rms_attitude_rad",
    "thrust",
    "estimation",
    "estimation_within_bound",
    "measurement_rejected_fraction",
    "real_time_factor",
    "timing_seconds",
]


def _run() -> SimResult:
    sc = load_scenario("hover")
    n, nu = 200, 6
    t = np.arange(n) * sc.duration / n
    rng = np.random.default_rng(0)
    z = np.zeros((n, 6))
    xhat = np.zeros((n, 30))
    return SimResult(
        scenario=sc,
        t=t,
        x1=rng.normal(0, 1e-3, (n, 6)),
        x2=z,
        ref=z,
        y=z,
        valid=np.ones((n, 6)),
        xhat=xhat,
        u=np.full((n, nu), 0.5),
        x3=rng.normal(0, 1e-3, (n, 6)),
        gyro=np.zeros((n, 3)),
        body=z,
        status=np.zeros(n, dtype=np.int64),
        wall_seconds=1.0,
        timing={"plant": 0.5},
        f_min=np.zeros(nu),
        f_max=np.ones(nu),
        ref_law=np.zeros((n, 18)),
        lift=np.arange(4),  # the paper's layout: f1..f4 lift
    )


def test_metrics_json_keeps_its_keys_and_reads_as_a_dict() -> None:
    design = SimpleNamespace(
        observer=[SimpleNamespace(discrete=SimpleNamespace(certificate=SimpleNamespace(bound_e3=1.0)))] * 6
    )
    m = metrics(_run(), design)  # type: ignore[arg-type]
    assert isinstance(m, Metrics)
    data = json.loads(json.dumps(m.to_json()))
    assert list(data) == KEYS
    assert list(data["tracking"]["x"]) == ["unit", "rms", "peak", "mean", "settling_time"]
    assert list(data["thrust"]) == [
        "fraction_any_at_upper_limit",
        "fraction_lift_at_zero",
        "largest_excursion_outside_limits",
    ]
    assert list(data["estimation"]["yaw"]) == [
        "peak_settled",
        "peak_after_1s",
        "certified_bound",
        "within_bound",
        "unit",
    ]
    assert m["tracking"]["x"]["rms"] == m.tracking["x"].rms and m["rms_position_m"] == m.rms_position_m
    assert m.estimation_within_bound and m["estimation"]["pitch"]["unit"] == "N m"
    named = m.with_figures(["tracking.png"])
    assert named.to_json()["figures"] == ["tracking.png"] and list(named.to_json())[:-1] == KEYS
