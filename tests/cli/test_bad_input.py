"""Bad input files on the command line: exit status 2, a message naming the key, the value
and what would be valid, no traceback, nothing written.

Each command reads its input file before any work: ``bounds``, ``design``, ``simulate`` and
``sweep`` check their spec or scenario before they open the model or design named on the
command line, so these cases name folders that do not exist (a valid file would then fail
with status 1, a missing artefact: :func:`test_a_valid_file_reaches_the_artefacts`)."""

from __future__ import annotations

from pathlib import Path

import pytest

from aerobat.cli import main

#: (command, its file option, file text, what the message must contain: key = value, and the rule)
CASES = [
    # the model configuration (derive --config)
    ("derive", "--config", '[guard]\nmass = "heavy"\n', 'guard.mass = "heavy"', "must be a number > 0 kg"),
    ("derive", "--config", "[guard]\nmass = -0.07\n", "guard.mass = -0.07", "must be > 0 kg"),
    ("derive", "--config", "[guard]\nmas = 0.07\n", "guard.mas: unknown key", "valid keys here: mass, com, inertia"),
    ("derive", "--config", '[aero]\nmodel = "laminar"\n', 'aero.model = "laminar"', "must be one of unsteady"),
    ("derive", "--config", "[gait]\nharmonics = true\n", "gait.harmonics = true", "must be an integer in [1, 64]"),
    # the design spec (design --spec, bounds --spec)
    ("design", "--spec", 'sample_time = "fast"\n', 'sample_time = "fast"', "must be a number in (0, 0.1) s"),
    ("design", "--spec", "tilt = 1.2\n", "tilt = 1.2", "must be in (0, 1.2) rad"),
    ("design", "--spec", "colour = 1\n", "colour: unknown key", "valid keys here: sample_time"),
    ("design", "--spec", 'G_method = "measured"\n', 'G_method = "measured"', "must be one of held_body, free_body"),
    ("design", "--spec", "decay = 150.0\n", "decay = 150.0", "below the pole radius radius_factor / sample_time = 100"),
    ("bounds", "--spec", 'sample_time = "fast"\n', 'sample_time = "fast"', "must be a number in (0, 0.1) s"),
    ("bounds", "--spec", "G_margin = 0.5\n", "G_margin = 0.5", "must be >= 1"),
    # a scenario (simulate --scenario); strings quoted as Python does
    ("simulate", "--scenario", 'duration = "long"\n', "duration = 'long'", "must be a number in (0, 600] s"),
    ("simulate", "--scenario", "duration = 601.0\n", "duration = 601.0", "must be in (0, 600] s"),
    (
        "simulate",
        "--scenario",
        "[sensors]\nmocap_rat = 240\n",
        "sensors.mocap_rat: unknown key",
        "did you mean 'mocap_rate'?",
    ),
    (
        "simulate",
        "--scenario",
        '[[reference_steps]]\ntime = 1.0\naxis = "w"\nvalue = 0.1\n',
        "reference_steps[0].axis = 'w'",
        "must be one of x, y, z, roll, pitch, yaw",
    ),
    ("simulate", "--scenario", "settle_time = 25.0\n", "settle_time = 25.0", "must be < duration = 20.0 s"),
    # the sweep spec (sweep --spec)
    ("sweep", "--spec", 'samples = "many"\n', 'samples = "many"', "must be an integer >= 1"),
    ("sweep", "--spec", "seed = -1\n", "seed = -1", "must be an integer >= 0"),
    ("sweep", "--spec", 'colour = "red"\n', "colour: unknown key", "valid keys here: scenario, duration"),
    ("sweep", "--spec", 'controller = "rust"\n', 'controller = "rust"', "must be one of python, c"),
    (
        "sweep",
        "--spec",
        "[parameters]\naero_scale = { uniform = [1.2, 0.8] }\n",
        "parameters.aero_scale.uniform = [1.2, 0.8]",
        "lo <= hi",
    ),
    ("sweep", "--spec", "duration = 2.0\n", "duration = 2.0", "must exceed the scenario 'hover''s settle_time 3.0 s"),
]

#: malformed TOML of each kind: (command, option, text, the line the message names)
MALFORMED = [
    ("derive", "--config", "[guard\nmass = 0.07\n", "line 1"),
    ("design", "--spec", "sample_time = 0.002\ndecay = = 2\n", "line 2"),
    ("bounds", "--spec", "tilt = [0.3\n", "after line 1"),
    ("simulate", "--scenario", 'description = "x"\nduration 5.0\n', "line 2"),
    ("sweep", "--spec", "samples = 4\nseed = 0\n[parameters\n", "line 3"),
]


def _argv(command: str, option: str, file: Path, tmp_path: Path) -> tuple[list[str], Path]:
    """The command line (with missing model, design and bounds: never reached) and its output folder."""
    out = tmp_path / "out"
    missing = tmp_path / "missing"
    argv = [command, option, str(file), "--out", str(out)]
    if command in ("simulate", "sweep"):
        argv += ["--model", str(missing), "--design", str(missing / "design.json")]
    elif command == "bounds":
        argv += ["--model", str(missing)]
    elif command == "design":
        argv += ["--bounds", str(missing / "bounds.json")]
    return argv, out


@pytest.mark.parametrize(("command", "option", "text", "key_value", "valid"), CASES, ids=[c[3] for c in CASES])
def test_bad_value_exits_2_naming_key_value_and_valid_range(
    command: str, option: str, text: str, key_value: str, valid: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    f = tmp_path / "bad.toml"
    f.write_text(text)
    argv, out = _argv(command, option, f, tmp_path)
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert key_value in err and valid in err, err
    assert "Traceback" not in err
    assert not out.exists()  # nothing written


@pytest.mark.parametrize(("command", "option", "text", "line"), MALFORMED, ids=[c[0] for c in MALFORMED])
def test_malformed_toml_exits_2_naming_file_and_line(
    command: str, option: str, text: str, line: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    f = tmp_path / "broken.toml"
    f.write_text(text)
    argv, out = _argv(command, option, f, tmp_path)
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert f"{f}: not valid TOML" in err and line in err, err
    assert "Traceback" not in err and not out.exists()


@pytest.mark.parametrize(
    ("command", "option"), [("bounds", "--spec"), ("design", "--spec"), ("simulate", "--scenario")]
)
def test_a_valid_file_reaches_the_artefacts(
    command: str, option: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """The same command lines with a valid file fail later, on the missing artefact (status 1):
    the status 2 above came from the file."""
    f = tmp_path / "good.toml"
    f.write_text("duration = 1.0\nsettle_time = 0.5\n" if command == "simulate" else "tilt = 0.3\n")
    argv, out = _argv(command, option, f, tmp_path)
    assert main(argv) == 1
    assert "Traceback" not in capsys.readouterr().err and not out.exists()


def test_every_problem_in_a_file_is_listed(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    f = tmp_path / "spec.toml"
    f.write_text('sample_time = "fast"\ntilt = -1.0\ncolour = 1\nG_method = 2\n')
    argv, _ = _argv("design", "--spec", f, tmp_path)
    assert main(argv) == 2
    err = capsys.readouterr().err
    for part in ('sample_time = "fast"', "tilt = -1.0", "colour: unknown key", "G_method = 2: must be a string"):
        assert part in err, err


def test_the_current_folder_as_output_is_refused_before_any_work(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    """`aerobat codegen` and `aerobat simulate` replace their output folder atomically,
    which the current folder (or a parent of it) cannot be: ``--out .`` and ``--out ..``
    exit 1 naming the value, before the command's work, and leave nothing in the folder."""
    from aerobat.io import atomic_folder

    work = tmp_path / "here"
    work.mkdir()
    (work / "keep.txt").write_text("mine")
    monkeypatch.chdir(work)
    for out in (".", ".."):
        for cmd in (["codegen"], ["simulate", "--scenario", "hover"]):
            # checked first: the model and design named here do not even exist
            assert main([*cmd, "--model", "nowhere", "--design", "nothing.json", "--out", out]) == 1
            err = capsys.readouterr().err
            assert f"output folder '{out}'" in err and "cannot be replaced" in err, err
    assert sorted(p.name for p in work.iterdir()) == ["keep.txt"]
    with pytest.raises(Exception, match="current folder"), atomic_folder(work):
        raise AssertionError("not reached")
    with atomic_folder(work / "sub") as tmp:  # a folder of its own is fine
        (tmp / "a.txt").write_text("x")
    assert (work / "sub" / "a.txt").read_text() == "x"
