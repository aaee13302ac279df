"""The `aerobat` command line."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from aerobat.cli import main


def test_help_and_version() -> None:
    out = subprocess.run([sys.executable, "-m", "aerobat", "--help"], capture_output=True, text=True, check=True)
    assert "derive" in out.stdout and "demo" in out.stdout and "presets" in out.stdout
    out = subprocess.run([sys.executable, "-m", "aerobat", "derive", "--help"], capture_output=True, text=True)
    assert out.returncode == 0 and "--out" in out.stdout
    out = subprocess.run([sys.executable, "-m", "aerobat", "--version"], capture_output=True, text=True)
    assert out.stdout.startswith("aerobat ")


def test_presets_list_and_show(capsys) -> None:
    assert main(["presets"]) == 0
    assert "paper-lumped" in capsys.readouterr().out
    assert main(["presets", "show", "paper"]) == 0
    assert "[[thrusters]]" in capsys.readouterr().out
    assert main(["presets", "show"]) == 2


def test_derive_writes_model_and_prints_summary(tmp_path: Path, capsys) -> None:
    assert main(["derive", "--preset", "paper-lumped", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert (tmp_path / "model" / "model.json").is_file()
    assert "rank 5" in out and "110.8 g" in out and "guard_roll" in out


@pytest.fixture(scope="module")
def demo_build(tmp_path_factory) -> tuple[Path, str]:
    import contextlib
    import io

    out = tmp_path_factory.mktemp("demo") / "build"
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        assert main(["demo", "--out", str(out)]) == 0
    return out, buf.getvalue()


@pytest.mark.solver
@pytest.mark.closed_loop
def test_demo_runs_the_pipeline(demo_build) -> None:
    build, out = demo_build
    assert "hover: weight 1.086 N" in out
    assert "cycle-mean force on Aerobat" in out and "of Aerobat's weight" in out
    assert (build / "model" / "free_dynamics.casadi").is_file()
    assert "certified e3" in out and "guard_yaw" in out
    assert (build / "firmware" / "include" / "aerobat_guard.h").is_file()
    assert (build / "results" / "hover" / "tracking.png").is_file()
    assert "== simulate hover" in out and "== simulate recover" in out


@pytest.mark.solver
@pytest.mark.closed_loop
def test_the_readme_status_table_is_the_demos(demo_build) -> None:
    """The README's "Status" rows for hover and recover are what the demo measures: RMS
    position and attitude within 10 % (the design's solver path may differ in the last
    digits between machines; a changed model or default moves them by more, as the
    fading span coupling moved hover from 1.89 to 1.67 mm)."""
    import re

    from conftest import REPO

    build, _ = demo_build
    readme = (REPO / "README.md").read_text()
    for name in ("hover", "recover"):
        row = re.search(rf"^\| `{name}`[^|]*\| ([0-9.]+) mm \| ([0-9.]+)° \|", readme, flags=re.M)
        assert row, f"README.md: no status row for {name}"
        m = json.loads((build / "results" / name / "metrics.json").read_text())
        assert float(row.group(1)) == pytest.approx(1e3 * m["rms_position_m"], rel=0.1), name
        assert float(row.group(2)) == pytest.approx(np.degrees(m["rms_attitude_rad"]), rel=0.1), name


@pytest.mark.solver
@pytest.mark.closed_loop
def test_simulate_and_codegen_from_files_and_bad_input(demo_build, tmp_path: Path, capsys) -> None:
    build, _ = demo_build
    sc = tmp_path / "short.toml"
    sc.write_text('description = "short hover"\nduration = 0.5\nsettle_time = 0.1\n')
    res = tmp_path / "res"
    args = ["simulate", "--model", str(build), "--design", str(build / "design.json"), "--scenario", str(sc)]
    assert main([*args, "--out", str(res)]) == 0
    assert (res / "metrics.json").is_file() and (res / "timeseries.csv").is_file()
    assert "short: 0.5 s" in capsys.readouterr().out
    assert main([*args[:-1], "hoover", "--out", str(tmp_path / "x")]) == 2
    assert "no such scenario; shipped: dropout, gust, hover, recover, shaker, step" in capsys.readouterr().err
    assert not (tmp_path / "x").exists()
    fw = tmp_path / "fw"
    assert main(["codegen", "--model", str(build), "--design", str(build / "design.json"), "--out", str(fw)]) == 0
    assert (fw / "src" / "aerobat_gen.c").is_file() and "divisions per control period" in capsys.readouterr().out
    assert main(["codegen", "--model", str(build), "--design", str(tmp_path / "nope.json"), "--out", str(fw)]) == 1
    assert "run `aerobat design` first" in capsys.readouterr().err
    assert (fw / "src" / "aerobat_gen.c").is_file()  # the good component was not clobbered
    # a design with the swing damper on exports: its gains are in the component
    data = json.loads((build / "design.json").read_text())
    data["spec"].update(swing_damping_roll=15.0, swing_damping_pitch=1.0, swing_damping_yaw=1.0)
    (tmp_path / "damped.json").write_text(json.dumps(data))
    fw2 = tmp_path / "fw-damped"
    assert main(["codegen", "--model", str(build), "--design", str(tmp_path / "damped.json"), "--out", str(fw2),
                 "--no-measure"]) == 0  # fmt: skip
    header = (fw2 / "include" / "aerobat_swing.h").read_text()
    assert "#define AEROBAT_SWING_ON 1 " in header and "#define AEROBAT_SWING_GAIN_ROLL 15.0F " in header


@pytest.mark.solver
@pytest.mark.closed_loop
def test_design_json_carries_rechecked_certificates(demo_build) -> None:
    from aerobat.design.artefacts import Bounds, Design

    build, _ = demo_build
    d = Design.load(build / "design.json")
    b = Bounds.load(build / "bounds.json")
    assert d.config_hash == b.config_hash
    assert [c.channel for c in d.observer] == list(b.channels)
    # the hang's stability analysed and recorded (tests/design/test_floquet.py: on the default
    # preset a slow yaw swing with the guard held, 1.0026 per cycle, that the closed loop holds)
    assert b.hang is not None and not b.hang.stable and b.hang.mode == "body_yaw" and b.hang.orbit_residual < 1e-8
    # and beside it the wings' damping of the body against blade elements (tests/symbolic/test_body_damping.py)
    assert b.body_damping is not None and b.body_damping.ratio[3] == pytest.approx(1.0, abs=0.1)
    for ch in d.observer:
        for obs in (ch.continuous, ch.discrete):
            cert = obs.certificate
            assert cert.recheck["simulated_peak_e3"] <= cert.bound_e3
            assert len(obs.L) == 3 and np.all(np.linalg.eigvalsh(cert.P) > 0)
        # continuous poles inside the region of the spec
        assert ch.continuous.poles.real.max() <= -d.spec.decay * (1 - 1e-6)
    c = d.controller
    assert c.structure.value == "cascaded"  # the paper's rank-5 thruster layout
    assert max(c.closed_loop_max_real_eig) < 0 and list(c.thrust_vertices) == [0.7, 1.0, 1.3]


@pytest.mark.solver
@pytest.mark.closed_loop
def test_bounds_and_design_from_files(demo_build, tmp_path: Path, capsys) -> None:
    build, _ = demo_build
    assert main(["design", "--bounds", str(build / "bounds.json"), "--out", str(tmp_path)]) == 0
    assert (tmp_path / "design.json").is_file()
    bad = tmp_path / "spec.toml"
    bad.write_text("sample_time = -1.0\n")
    out2 = tmp_path / "other"
    assert main(["design", "--bounds", str(build / "bounds.json"), "--spec", str(bad), "--out", str(out2)]) == 2
    assert "sample_time = -1.0: must be in (0, 0.1) s" in capsys.readouterr().err
    assert not out2.exists()
    assert main(["design", "--bounds", str(tmp_path / "missing.json"), "--out", str(out2)]) == 1
    assert "run `aerobat bounds` first" in capsys.readouterr().err
    # bounds that record an unstable hang (the default preset's, guard held): with the default
    # spec (the swing damper off) the design warns that its observer and controller add no
    # damping and says to fly it; with the swing damper on it says the damper damps it
    assert main(["design", "--bounds", str(build / "bounds.json"), "--out", str(tmp_path / "d")]) == 0
    err = capsys.readouterr().err
    assert "UNSTABLE, largest Floquet multiplier 1.0026" in err and "simulate the design to see whether" in err
    on = tmp_path / "on.toml"
    on.write_text("swing_damping_roll = 15.0\nswing_damping_pitch = 1.0\nswing_damping_yaw = 1.0\n")
    assert (
        main(["design", "--bounds", str(build / "bounds.json"), "--spec", str(on), "--out", str(tmp_path / "u")]) == 0
    )
    cap = capsys.readouterr()
    assert (
        "UNSTABLE, largest Floquet multiplier 1.0026" in cap.out and "swing damper (swing_damping_roll = 15" in cap.out
    )
    assert "warning" not in cap.err


def test_unknown_subcommand_exits_nonzero() -> None:
    out = subprocess.run([sys.executable, "-m", "aerobat", "fly"], capture_output=True, text=True)
    assert out.returncode == 2 and "invalid choice" in out.stderr
