"""The strip force models state their domain; the gait's incidence is reported against it
(symbolic/aero/diagnostics.py), in the model summary, model.json and `aerobat derive`."""

from __future__ import annotations

import json
import warnings
from pathlib import Path

import numpy as np
import pytest

from aerobat.cli import main
from aerobat.config import Config, load_config
from aerobat.symbolic.aero.diagnostics import THRESHOLD, DomainWarning, domain_report
from aerobat.symbolic.aero.models import ATTACHED_FLOW, DICKINSON_FIT, Domain
from aerobat.symbolic.aero.select import make_strip_model
from aerobat.symbolic.aero.strips import strip_layout
from aerobat.symbolic.model import Model, derive, save_model
from aerobat.symbolic.summary import model_summary


def _with_aero(cfg: Config, name: str) -> Config:
    return cfg.with_aero(model=name)


@pytest.fixture(scope="module")
def attached_model() -> Model:
    """The paper's attached-flow model (preset paper-attached): used outside its domain."""
    return derive(load_config("paper-attached"))


@pytest.fixture(scope="module")
def quasi_steady_model(paper_config: Config) -> Model:
    return derive(_with_aero(paper_config, "quasi_steady"))


@pytest.mark.parametrize("name", ["unsteady", "quasi_steady", "none"])
def test_every_strip_model_states_its_domain(paper_config: Config, name: str) -> None:
    cfg = _with_aero(paper_config, name)
    d = make_strip_model(cfg, strip_layout(cfg)).domain
    assert isinstance(d, Domain) and 0.0 <= d.alpha_min_deg < d.alpha_max_deg <= 90.0 and d.source


def test_domain_bounds() -> None:
    # attached flow: 15 deg, the lower end of the 15-20 deg stall onset (models.py)
    inside = ATTACHED_FLOW.contains(np.array([0.0, 15.0, -15.0, 15.1, 90.0]), np.full(5, 1e4))
    assert inside.tolist() == [True, True, True, False, False]
    # Dickinson's fit: 0-90 deg at Re 1e2-1e4
    re = np.array([50.0, 1e2, 5e3, 1e4, 2e4])
    assert DICKINSON_FIT.contains(np.full(5, 45.0), re).tolist() == [False, True, True, True, False]


def test_unsteady_at_the_default_gait_warns_with_the_numbers(attached_model: Model) -> None:
    with pytest.warns(UserWarning, match=r"outside its domain .*0-15 deg.* 100% of the gait cycle") as rec:
        r = domain_report(attached_model)
    assert all(issubclass(w.category, DomainWarning) for w in rec)
    # the flap and fold axes are parallel to the chord (strips.py): with the body held every
    # chord point moves normal to the chord, u_t = 0, so |alpha| = 90 deg all cycle long
    assert np.allclose(r.alpha_median_deg, 90.0, atol=1e-3) and np.allclose(r.alpha_max_deg, 90.0, atol=1e-3)
    assert r.outside == pytest.approx(1.0) and r.warns
    assert len(r.bodies) == 16 and [s[0] for s in r.segments] == [
        "left_proximal",
        "left_distal",
        "right_proximal",
        "right_distal",
    ]


def test_quasi_steady_is_inside_and_the_weighting_discounts_stroke_reversal(quasi_steady_model: Model) -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("error", DomainWarning)
        r = domain_report(quasi_steady_model)
    assert not r.warns and r.outside < THRESHOLD
    # near stroke reversal the strips' Re drops below Dickinson's 1e2 (plain time fraction
    # > 0) while the dynamic pressure is small there (its weighted fraction is less)
    root = 0
    assert r.reynolds_min[root] < 1e2 < r.reynolds_max[root]
    assert r.outside_time[root] > 0 and r.outside_weighted[root] < r.outside_time[root]


def test_no_aero_is_never_outside(paper_config: Config) -> None:
    r = domain_report(derive(_with_aero(paper_config, "none")))
    assert r.outside == 0.0 and not r.warns


def test_summary_and_model_json_carry_the_domain(paper_model: Model, attached_model: Model, tmp_path: Path) -> None:
    text = model_summary(attached_model)
    assert "aero domain (unsteady: |alpha| 0-15 deg)" in text and "left_distal" in text
    meta = json.loads((save_model(attached_model, tmp_path / "attached") / "model.json").read_text())
    d = meta["domain"]
    assert d["model"] == "unsteady" and d["warns"] is True and d["domain"]["alpha_max_deg"] == 15.0
    assert len(d["strips"]) == 16 and d["strips"][0]["outside_weighted"] == pytest.approx(1.0)
    # the default preset's separated-flow model: inside its 0-90 deg (the stroke reversals'
    # low Reynolds numbers alone are outside, weighted far below the threshold)
    assert "aero domain (separated: |alpha| 0-90 deg" in model_summary(paper_model)
    d = json.loads((save_model(paper_model, tmp_path / "paper") / "model.json").read_text())["domain"]
    assert d["model"] == "separated" and d["warns"] is False and d["domain"]["alpha_max_deg"] == 90.0


@pytest.mark.parametrize("quiet", [False, True])
def test_derive_warns_on_stderr(tmp_path: Path, capsys: pytest.CaptureFixture[str], quiet: bool) -> None:
    args = ["derive", "--preset", "paper-attached", "--out", str(tmp_path)] + (["--quiet"] if quiet else [])
    assert main(args) == 0
    cap = capsys.readouterr()
    warning = [line for line in cap.err.splitlines() if line.startswith("warning:")]
    assert len(warning) == 1 and "'unsteady' is used outside its domain" in warning[0] and "100%" in warning[0]
    assert ("aero domain" in cap.out) is not quiet


def test_the_separated_model_holds_over_the_gait(paper_config) -> None:
    """The separated-flow lifting line states 0-90 deg (symbolic/aero/models.py
    SEPARATED_FLOW): at the gait's 90 deg incidence it is inside its domain (only the
    stroke reversals' low Reynolds numbers are outside, weighted by dynamic pressure far
    below the 10 % threshold), so it does not warn."""
    import warnings

    from aerobat.symbolic.aero.diagnostics import THRESHOLD, domain_report
    from aerobat.symbolic.model import derive

    cfg = paper_config.with_aero(model="separated")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        rep = domain_report(derive(cfg), warn=True)
    assert rep.outside < THRESHOLD and not rep.warns, rep.outside
