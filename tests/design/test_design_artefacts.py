"""The design stage's artefacts (design/artefacts/): bounds.json and design.json as typed
objects, their unchanged JSON layout, and the refusal of bad or tampered files.

tests/design/data/paper_bounds.json and paper_design.json were written by `aerobat bounds`
and `aerobat design` of toolbox 0.1.0 before the artefacts were typed (the dicts of
design/pipeline.py then), for preset paper and the default DesignSpec: the layout that
schema_version 1 fixes. Keys added to schema_version 1 since
(:data:`aerobat.design.artefacts.spec.ADDED_FIELDS` in ``spec``; ``g_simplified`` in
bounds.json, ``law_g`` in design.json) are absent from them.
"""

from __future__ import annotations

import copy
import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from aerobat.cli import main
from aerobat.design.artefacts import Bounds, Design
from aerobat.design.artefacts.spec import ADDED_FIELDS, spec_to_json
from aerobat.design.spec import DesignSpec
from aerobat.errors import ArtefactError
from aerobat.io import json_digest, write_json
from aerobat.symbolic.model import save_model
from conftest import REPO

DATA = REPO / "tests" / "design" / "data"


def _reference(name: str) -> dict[str, Any]:
    return json.loads((DATA / name).read_text())


def _layout(x: Any) -> Any:
    """The JSON's shape: keys in order, list lengths, the type of every leaf."""
    if isinstance(x, dict):
        return [(k, _layout(v)) for k, v in x.items()]
    if isinstance(x, list):
        return [_layout(v) for v in x]
    return type(x).__name__


@pytest.mark.solver
def test_a_saved_design_and_bounds_load_back_equal(paper_bounds, paper_design, tmp_path: Path) -> None:
    """save, then load: the same JSON, the same hash, the same typed values."""
    for art, cls, name in ((paper_bounds, Bounds, "bounds.json"), (paper_design, Design, "design.json")):
        path = art.save(tmp_path / name)
        back = cls.load(path)
        assert back == art and hash(back) == hash(art)
        assert back.to_json() == art.to_json() == json.loads(path.read_text())
        assert json_digest(back.to_json()) == json_digest(art.to_json())
    d = Design.load(tmp_path / "design.json")
    assert d.digest() == paper_design.digest()
    assert np.array_equal(d.discrete_gains, paper_design.discrete_gains)
    assert np.array_equal(d.trim.q_f, paper_design.trim.q_f) and d.trim.method == paper_design.trim.method
    for a, b in zip(d.observer, paper_design.observer, strict=True):
        assert a.spec == b.spec
        assert np.array_equal(a.continuous.certificate.P, b.continuous.certificate.P)
        assert np.array_equal(a.continuous.poles, b.continuous.poles)
        assert a.discrete.certificate.recheck == b.discrete.certificate.recheck
    assert d.controller.structure is paper_design.controller.structure
    assert Bounds.load(tmp_path / "bounds.json").design_G_bar == paper_bounds.design_G_bar


def _with_added(
    ref: dict[str, Any], spec: dict[str, Any], extra: dict[str, Any], controller: dict[str, Any] | None = None
) -> dict[str, Any]:
    """``ref`` with the keys added to schema_version 1: ``spec`` 's added fields appended
    to its spec table, ``controller`` 's keys (the integral action) to its controller
    table, and the ``extra`` top-level keys appended."""
    out = copy.deepcopy(ref)
    out["spec"] |= {k: spec[k] for k in ADDED_FIELDS}
    if controller:
        out["controller"] |= controller
    return out | extra


def test_the_files_of_the_untyped_toolbox_read_back_unchanged(tmp_path: Path) -> None:
    """The reference files (module docstring) read and written back: the same dict but
    for the keys added since, which take the values such a file implies (the exact g,
    no check of the simplified one); an old design makes the law of the exact g."""
    implied = {k: list(v) if isinstance(v, tuple) else v for k, v in ADDED_FIELDS.items()}
    for cls, name in ((Bounds, "paper_bounds.json"), (Design, "paper_design.json")):
        ref = _reference(name)
        art = cls.from_json(ref)
        assert art.to_json() == _with_added(ref, implied, {})
        assert _layout(art.to_json()) == _layout(_with_added(ref, implied, {}))  # key order and types too
        art.save(tmp_path / name)
        assert cls.load(tmp_path / name) == art
    d = Design.from_json(_reference("paper_design.json"))
    assert d.spec.law_g == "exact" and d.law_g is None and d.g_uses == ("exact",) * 6
    assert Bounds.from_json(_reference("paper_bounds.json")).g_errors is None


@pytest.mark.solver
def test_the_default_design_writes_the_layout_of_schema_version_1(paper_bounds, paper_design) -> None:
    """The JSON of today's default design has the reference's keys (in order), list
    lengths and value types, and the keys added since at the end; the numbers that follow
    from the spec alone are the reference's (the LMI solutions' last digits depend on the
    machine, as for the golden C)."""
    default = spec_to_json(DesignSpec())
    for art, name, extra in (
        (paper_bounds, "paper_bounds.json", "g_simplified"),
        (paper_design, "paper_design.json", "law_g"),
    ):
        ref = _reference(name)
        got = art.to_json()
        integral = (
            {k: got["controller"][k] for k in ("Ki", "integral_band", "integral_limit")}
            if "controller" in got
            else None
        )
        assert _layout(got) == _layout(_with_added(ref, default, {extra: got[extra]}, integral)), name
        assert got["schema_version"] == ref["schema_version"] == 1
        # position_bandwidth's default moved from the reference's 4 to 3 rad/s (docs/design.md,
        # "Position loops"); every other field is the reference's or an added one's default
        then = _with_added(ref, default, {})["spec"]
        assert then["position_bandwidth"] == 4.0
        assert got["spec"] == {**then, "position_bandwidth": default["position_bandwidth"]} == default
        assert got["trim"]["method"] == ref["trim"]["method"]
    got, ref = paper_design.to_json(), _reference("paper_design.json")
    assert got["sample_time"] == ref["sample_time"] == DesignSpec().sample_time
    # Kp = w^2, Kd = sqrt(2) w (LQR on the double integrator, design/controller.py) of the
    # spec's bandwidths, 3 and 10 rad/s (the reference file's were 4 and 10); the thrust
    # vertices 1 -+ 0.3
    for k in ("structure", "method", "thrust_vertices"):
        assert got["controller"][k] == ref["controller"][k], k
    assert got["controller"]["Kp"] == pytest.approx([9.0] * 3 + [100.0] * 3, rel=1e-12)
    assert got["controller"]["Kd"] == pytest.approx([np.sqrt(2) * 3.0] * 3 + [np.sqrt(2) * 10.0] * 3, rel=1e-9)
    assert ref["controller"]["Kp"] == [16.0] * 3 + [100.0] * 3
    # the integral action on the positions, K_i = integral_rate K_p (0.2 x 9), none on the angles
    assert got["controller"]["Ki"] == pytest.approx([0.2 * 9.0] * 3 + [0.0] * 3)
    for g, r in zip(got["observer"], ref["observer"], strict=True):
        assert g["channel"] == r["channel"]
        assert g["discrete"]["Ts"] == r["discrete"]["Ts"]
        for k in ("decay", "radius", "bandwidth", "noise_bound", "noise_hinf"):
            assert g["spec"][k] == r["spec"][k], (g["channel"], k)


DELETE = object()


def _tampered(path: tuple[Any, ...], value: Any) -> dict[str, Any]:
    """The reference design with the field at ``path`` set to ``value`` (a function: of
    the old value; DELETE: removed)."""
    d = copy.deepcopy(_reference("paper_design.json"))
    node = d
    for k in path[:-1]:
        node = node[k]
    if value is DELETE:
        del node[path[-1]]
    else:
        node[path[-1]] = value(node[path[-1]]) if callable(value) else value
    return d


@pytest.fixture(scope="module")
def model_dir(paper_model, tmp_path_factory) -> Path:
    d = tmp_path_factory.mktemp("artefact-model")
    save_model(paper_model, d)
    return d


@pytest.mark.parametrize(
    "command", [["codegen"], ["simulate"], ["sweep", "--samples", "2"]], ids=["codegen", "simulate", "sweep"]
)
def test_nan_observer_gains_are_refused_and_nothing_is_written(
    command: list[str], model_dir: Path, tmp_path: Path, capsys
) -> None:
    """A NaN in a discrete gain (the firmware's observer): exit 1, the message names the
    file, the field and the value, and the output folder is not created."""
    bad = tmp_path / "design.json"
    write_json(bad, _tampered(("observer", 2, "discrete", "L", 1), float("nan")))
    out = tmp_path / "out"
    rc = main([command[0], "--model", str(model_dir), "--design", str(bad), *command[1:], "--out", str(out)])
    err = capsys.readouterr().err
    assert rc == 1
    assert f"{bad}: observer[2].discrete.L = [" in err and "nan" in err
    assert "must be a 3 array of finite numbers" in err
    assert not out.exists()


@pytest.mark.parametrize(
    ("path", "value", "message"),
    [
        (  # a tighter bound than P certifies, still above the simulated worst case
            ("observer", 0, "continuous", "certificate", "bound_e3"),
            lambda v: 0.99 * v,
            "observer[0].continuous.certificate.bound_e3 = ",
        ),
        (
            ("observer", 4, "continuous", "certificate", "recheck", "simulated_peak_e3"),
            1e3,
            "observer[4].continuous.certificate.recheck.simulated_peak_e3 = 1000.0: must not exceed",
        ),
        (  # gains changed after the design: not the poles the design found
            ("observer", 1, "continuous", "L", 0),
            lambda v: 1.01 * v,
            "observer[1].continuous.poles = ",
        ),
        (  # the firmware's gains changed: a stable observer still, but not the certified one
            ("observer", 3, "discrete", "L", 2),
            lambda v: 1.01 * v,
            "observer[3].discrete.certificate.recheck.max_abs_eig = ",
        ),
        (
            ("observer", 5, "discrete", "certificate", "P"),
            lambda P: (2 * np.array(P)).tolist(),
            "observer[5].discrete.certificate.bounds = ",
        ),
        (
            ("observer", 0, "discrete", "certificate", "P"),
            lambda P: [[P[0][0], -P[0][1], P[0][2]], P[1], P[2]],
            "observer[0].discrete.certificate.P = ",
        ),
    ],
    ids=["continuous-bound", "stored-recheck", "continuous-gain", "discrete-gain", "discrete-P", "asymmetric-P"],
)
def test_a_tampered_certificate_is_refused(path: tuple[Any, ...], value: Any, message: str) -> None:
    with pytest.raises(ArtefactError) as e:
        Design.from_json(_tampered(path, value), "build/design.json")
    assert str(e.value).startswith("build/design.json: ") and message in str(e.value)


def test_the_discrete_recheck_runs_on_load() -> None:
    """A discrete certificate whose exact worst case exceeds its bound (bound and P
    shrunk together, the stored re-check adjusted to match): only the re-check finds it."""
    d = _tampered(("observer", 2, "discrete", "certificate", "P"), lambda P: (np.array(P) / 0.8**2).tolist())
    cert = d["observer"][2]["discrete"]["certificate"]
    cert["bounds"] = [0.8 * b for b in cert["bounds"]]
    cert["bound_e3"] = cert["bounds"][2]
    assert cert["recheck"]["exact_worst_e3"] > cert["bound_e3"]  # what the re-check will find again
    cert["recheck"]["exact_worst_e3"] = cert["recheck"]["simulated_peak_e3"] = 0.5 * cert["bound_e3"]
    with pytest.raises(ArtefactError, match=r"observer\[2\]\.discrete\.certificate .* fails its re-check"):
        Design.from_json(d)


@pytest.mark.parametrize(
    ("path", "value", "message"),
    [
        (("schema_version",), 2, "schema_version = 2: this toolbox reads design files of schema_version 1"),
        (("controller", "Kd"), DELETE, "controller.Kd: missing (expected a 6 array of finite numbers)"),
        (("trim", "colour"), "red", "trim.colour: unknown field"),
        (("observer", 3, "discrete", "Ts"), 0.001, "observer[3].discrete.Ts = 0.001: must equal sample_time = 0.002"),
        (("observer", 1, "channel"), "guard_q", "observer[1].channel = 'guard_q': must be 'guard_y'"),
        (("spec", "sample_time"), -1.0, "spec.sample_time = -1.0: must be in (0, 0.1) s"),
        (("controller", "structure"), "magic", "controller.structure = 'magic': must be one of full, cascaded"),
        (("controller", "Kp", 0), float("inf"), "controller.Kp = [inf, "),
    ],
    ids=["schema", "missing", "unknown", "sample-time", "channel", "spec", "structure", "infinite"],
)
def test_bad_fields_are_refused_by_name_and_value(path: tuple[Any, ...], value: Any, message: str) -> None:
    with pytest.raises(ArtefactError) as e:
        Design.from_json(_tampered(path, value), "design.json")
    assert message in str(e.value)


def test_load_refuses_a_wrong_schema_version_and_bad_bounds(tmp_path: Path, capsys) -> None:
    d = _tampered(("schema_version",), 2)
    write_json(tmp_path / "design.json", d)
    with pytest.raises(ArtefactError, match=r"design.json: schema_version = 2: this toolbox reads design files"):
        Design.load(tmp_path / "design.json")
    b = _reference("paper_bounds.json")
    b["G"]["peak"][1] = float("nan")
    write_json(tmp_path / "bounds.json", b)
    with pytest.raises(ArtefactError, match=r"bounds.json: G.peak = \[.*nan.*\]: must be a list of 6 finite numbers"):
        Bounds.load(tmp_path / "bounds.json")
    b = _reference("paper_bounds.json")
    b["G"]["design_G_bar"][0] *= 2
    write_json(tmp_path / "bounds.json", b)
    with pytest.raises(ArtefactError, match=r"G.design_G_bar = .*: must be G.margin x G.peak"):
        Bounds.load(tmp_path / "bounds.json")
    out = tmp_path / "out"
    assert main(["design", "--bounds", str(tmp_path / "bounds.json"), "--out", str(out)]) == 1
    assert "G.design_G_bar" in capsys.readouterr().err and not out.exists()


@pytest.mark.parametrize(
    ("key", "change", "message"),
    [
        ("extra_rate", lambda v: [*v[:3], 10.0, *v[4:]], "law_g.verdict = "),
        ("uses", lambda v: ["simplified"] * 3 + ["exact"] * 3, "law_g.uses = "),
        ("law", lambda v: "exact", "law_g.law = 'exact': must be the spec's law_g = 'simplified'"),
        ("G_bar_from_bounds", lambda v: [2 * g for g in v], "the design may widen the bounds' G, never narrow it"),
    ],
    ids=["rate-past-its-margin", "uses", "law", "narrowed-G"],
)
@pytest.mark.solver
def test_a_tampered_g_check_is_refused(paper_design, key: str, change: Any, message: str) -> None:
    """design.json's law_g is re-computed on load: a verdict that does not follow from the
    numbers (a measured rate made larger than the margin) or a choice of g that does not
    follow from the verdicts is refused by name."""
    d = paper_design.to_json()
    d["law_g"][key] = change(d["law_g"][key])
    with pytest.raises(ArtefactError) as e:
        Design.from_json(d, "design.json")
    assert message in str(e.value)


def test_a_design_from_bounds_without_the_simplified_g_asks_for_new_bounds(tmp_path: Path, capsys) -> None:
    """The reference bounds.json predates the check of the simplified g: `aerobat design`
    with the default spec (law_g = "simplified") exits 1 saying to re-run `aerobat bounds`,
    and writes nothing."""
    write_json(tmp_path / "bounds.json", _reference("paper_bounds.json"))
    out = tmp_path / "out"
    assert main(["design", "--bounds", str(tmp_path / "bounds.json"), "--out", str(out)]) == 1
    err = capsys.readouterr().err
    assert "no g_simplified" in err and "re-run `aerobat bounds`" in err and not out.exists()


@pytest.mark.solver
def test_a_file_without_the_later_spec_fields_reads_them_as_today_s_defaults_and_says_so(paper_design) -> None:
    """The onboard law's limits joined the spec later: a design.json without them reads
    them as the defaults (the values its law had), with a warning naming them; the shipped
    example design has them."""
    import warnings

    from aerobat.design.artefacts.spec import FilledInWarning

    data = json.loads(json.dumps(paper_design.to_json()))
    later = ("position_range", "innovation_limit_attitude", "filtered_compensation", "soft_force_weight")
    for k in later:
        del data["spec"][k]
    with pytest.warns(FilledInWarning, match="written before 4 fields of its spec table") as rec:
        d = Design.from_json(data)
    assert all(k in str(rec[0].message) for k in later)
    assert d == paper_design and d.spec == DesignSpec(**{**vars(paper_design.spec)})
    with warnings.catch_warnings():
        warnings.simplefilter("error", FilledInWarning)
        Design.load(REPO / "aerobat" / "data" / "example_logs" / "hover_design.json")


@pytest.mark.solver
def test_the_controller_s_integral_band_is_the_spec_s(paper_design) -> None:
    """design.json repeats the integral's band and clamp beside Ki; the spec is their source."""
    data = json.loads(json.dumps(paper_design.to_json()))
    assert data["controller"]["integral_band"] == data["spec"]["integral_band"]
    data["controller"]["integral_band"] = 0.03
    with pytest.raises(ArtefactError, match=r"controller.integral_band = 0.03: must be the spec's integral_band"):
        Design.from_json(data)
