"""One compatibility check of a design with a model (aerobat.design.compat), called by every
consumer: code generation, simulation, the sweep, the flight-log replay and identification."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest

from aerobat.cli import main
from aerobat.design.compat import IncompatibleDesign, check_compatible

pytestmark = pytest.mark.solver


@pytest.fixture(scope="module")
def foreign(paper_design):
    """The default design as if made for another configuration (its hash changed only)."""
    return dataclasses.replace(paper_design, config_hash="0" * 64)


def test_the_default_design_belongs_to_its_model(paper_model, paper_design) -> None:
    check_compatible(paper_model.config, paper_design)


def test_every_consumer_refuses_a_design_of_another_model(paper_model, foreign, tmp_path: Path) -> None:
    from aerobat.codegen.esp_idf import build_component
    from aerobat.symbolic.model import save_model
    from aerobat.verify.simulate import Simulator
    from aerobat.verify.sweep.worker import bundle

    msg = r"was made for config '0{64}', the model is '[0-9a-f]{64}' \('paper'\)"
    with pytest.raises(IncompatibleDesign, match=msg):
        build_component(paper_model, foreign)
    with pytest.raises(IncompatibleDesign, match=msg):
        Simulator.build(paper_model, foreign)
    save_model(paper_model, tmp_path)
    with pytest.raises(IncompatibleDesign, match="the model in"):
        bundle(tmp_path, foreign)


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (lambda d: {"observer": d.observer[::-1]}, "observer channels"),
        (lambda d: {"trim": dataclasses.replace(d.trim, u=d.trim.u[:5])}, "its trim has 5 thrusts, the model has 6"),
        (lambda d: {"trim": dataclasses.replace(d.trim, u=d.trim.u + np.eye(6)[0])}, "f1 = 1.2"),
        (lambda d: {"sample_time": 2 * d.sample_time}, "sample_time = 0.004 s, its spec's 0.002 s"),
    ],
)
def test_a_mismatched_layout_trim_or_sample_time_is_refused(paper_model, paper_design, change, message) -> None:
    bad = dataclasses.replace(paper_design, **change(paper_design))
    with pytest.raises(IncompatibleDesign, match=message):
        check_compatible(paper_model.config, bad)


def test_codegen_refuses_the_pair_and_writes_nothing(paper_model, paper_design, tmp_path: Path, capsys) -> None:
    """``aerobat codegen --model A --design B`` with B made for another model: exit 1, the
    message naming both, no firmware folder."""
    from aerobat.symbolic.model import save_model

    save_model(paper_model, tmp_path)
    data = paper_design.to_json()
    data["config_hash"] = "f" * 64
    (tmp_path / "other.json").write_text(json.dumps(data))
    out = tmp_path / "fw"
    args = ["codegen", "--model", str(tmp_path), "--design", str(tmp_path / "other.json"), "--out", str(out)]
    assert main([*args, "--no-measure"]) == 1
    assert "was made for config 'fff" in capsys.readouterr().err
    assert not out.exists()
