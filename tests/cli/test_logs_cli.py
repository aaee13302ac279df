"""``aerobat replay`` and ``aerobat identify`` on the command line: a simulated session
replayed (exit 0), a tampered one (exit 1, the row named), bad files (exit 2, file, row
and column named, nothing written)."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import pytest

from aerobat.cli import main
from aerobat.symbolic.model import save_model
from aerobat.verify.logs.telemetry import first_data_line
from aerobat.verify.logs.writer import write_session
from aerobat.verify.scenario import load_scenario
from aerobat.verify.simulate import Simulator

pytestmark = [pytest.mark.solver, pytest.mark.closed_loop]


@pytest.fixture(scope="module")
def session(paper_model, paper_design, tmp_path_factory):
    """(build folder with model/ and design.json, Motive file, telemetry file) of a 0.6 s hover."""
    build = tmp_path_factory.mktemp("build")
    save_model(paper_model, build)
    paper_design.save(build / "design.json")
    sim = Simulator.build(paper_model, paper_design)
    base = load_scenario("hover")
    r = sim.run(dataclasses.replace(base, duration=0.6, settle_time=0.3))
    write_session(r, sim.Ts, build / "take.csv", build / "telemetry.csv")
    return build, build / "take.csv", build / "telemetry.csv"


def _replay(build: Path, mocap: Path, telemetry: Path, out: Path, *extra: str) -> int:
    args = ["replay", "--mocap", str(mocap), "--telemetry", str(telemetry), "--design", str(build / "design.json")]
    return main([*args, "--out", str(out), *extra])


def test_replay_agrees_and_writes_its_summary(session, tmp_path: Path, capsys) -> None:
    build, m, t = session
    assert _replay(build, m, t, tmp_path / "out", "--model", str(build)) == 0
    out = capsys.readouterr().out
    assert "offset 5.000 ms" in out and "agree with the logged ones" in out and "f6: max error" in out
    s = json.loads((tmp_path / "out" / "replay.json").read_text())
    assert s["diverged"] is False and s["rows"] == 300 and set(s["files"]) == {"take.csv", "telemetry.csv"}
    assert (tmp_path / "out" / "replay.png").is_file()


def test_replay_of_a_tampered_log_exits_1_at_its_row(session, tmp_path: Path, capsys) -> None:
    build, m, t = session
    lines = t.read_text().splitlines()
    first = first_data_line(t)
    cells = lines[first - 1 + 123].split(",")
    cells[-2] = f"{float(cells[-2]) + 0.01:.9g}"  # the last thruster, f6, at row 123
    lines[first - 1 + 123] = ",".join(cells)
    bad = tmp_path / "tampered.csv"
    bad.write_text("\n".join(lines) + "\n")
    assert _replay(build, m, bad, tmp_path / "out", "--model", str(build)) == 1
    out = capsys.readouterr().out
    assert f"DIVERGED: first at row 123 (line {first + 123} of the telemetry), t = 0.246000 s, thruster f6" in out


def _edit(path: Path, line: int, col: int, value: str, dest: Path) -> Path:
    lines = path.read_text().splitlines()
    cells = lines[line - 1].split(",")
    cells[col - 1] = value
    lines[line - 1] = ",".join(cells)
    dest.write_text("\n".join(lines) + "\n")
    return dest


@pytest.mark.parametrize("command", ["replay", "identify"])
def test_bad_files_exit_2_naming_row_and_column(command, session, tmp_path: Path, capsys) -> None:
    build, m, t = session
    first = first_data_line(t)
    cases = [
        # (which file, line, column, new text, what the message says)
        ("telemetry", first + 10, 3, "x", "row {line}, column 3 ('y_meas'): 'x' is not a number"),
        ("telemetry", first - 1, 2, "x_meas [mm]", "row {line}, column 2 ('x_meas'): unit [mm]: expected [m]"),
        ("mocap", 20, 5, "zz", "row 20, column 5 ('guard Rotation Z'): 'zz' is not a number"),
        ("mocap", 1, 22, "Feet", "row 1: Length Units = 'Feet'"),
    ]
    for which, line, col, text, msg in cases:
        src = t if which == "telemetry" else m
        bad = _edit(src, line, col, text, tmp_path / f"bad_{which}.csv")
        files = {"mocap": m, "telemetry": t, which: bad}
        out = tmp_path / f"out_{which}_{line}"
        args = [command, "--mocap", str(files["mocap"]), "--telemetry", str(files["telemetry"])]
        args += ["--model", str(build), "--out", str(out)]
        if command == "replay":
            args += ["--design", str(build / "design.json")]
        assert main(args) == 2, (which, line, col)
        err = capsys.readouterr().err
        assert f"bad_{which}.csv, " + msg.format(line=line) in err, err
        assert not out.exists()


def test_replay_needs_a_law(session, tmp_path: Path, capsys) -> None:
    build, m, t = session
    assert _replay(build, m, t, tmp_path / "out") == 2
    assert "give --model DIR" in capsys.readouterr().err
    assert _replay(build, m, t, tmp_path / "out", "--model", str(build), "--tolerance", "0") == 2
    assert "--tolerance 0.0: must be > 0 N" in capsys.readouterr().err
    args = ["replay", "--mocap", "nope.csv", "--telemetry", str(t), "--design", "d.json", "--model", str(build)]
    assert main([*args, "--out", str(tmp_path / "o")]) == 2
    assert "--mocap nope.csv: no such file" in capsys.readouterr().err


def test_the_shipped_example_logs_replay(session, paper_model, tmp_path: Path, capsys) -> None:
    """The example pair (aerobat/data/example_logs/, flown by the generated C of the default
    design) against the design shipped with it (hover_design.json, the one the telemetry
    names): the Python law and the C generated from it both within the tolerance."""
    from importlib import resources

    from aerobat.codegen.esp_idf import build_component, write_component
    from aerobat.design.artefacts import Design

    build = session[0]
    logs = resources.files("aerobat.data") / "example_logs"
    m, t = Path(logs / "hover_motive.csv"), Path(logs / "hover_telemetry.csv")
    flown = Design.load(Path(logs / "hover_design.json"))
    head = [ln for ln in t.read_text().splitlines()[:8] if ln.startswith("#")]
    assert any(ln.startswith(f"# design {flown.digest()}, model ") for ln in head), head  # the design it names
    logged = tmp_path / "flown"
    logged.mkdir()
    flown.save(logged / "design.json")
    write_component(build_component(paper_model, flown, "host"), tmp_path / "firmware")
    for law in (["--model", str(build)], ["--firmware", str(tmp_path / "firmware")]):
        out = tmp_path / law[0].strip("-")
        assert _replay(logged, m, t, out, *law) == 0, capsys.readouterr()
        s = json.loads((out / "replay.json").read_text())
        assert s["rows"] == 1000 and max(v["max_error_N"] for v in s["per_thruster"].values()) < 1e-4
    assert "dropped frames" in capsys.readouterr().out  # the example's lost frames are reported
