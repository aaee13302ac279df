"""The `aerobat` command line."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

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


def test_demo_runs_the_pipeline(tmp_path: Path, capsys) -> None:
    assert main(["demo", "--out", str(tmp_path / "build")]) == 0
    out = capsys.readouterr().out
    assert "hover: weight 1.086 N" in out
    assert "cycle-mean force on Aerobat" in out and "of Aerobat's weight" in out
    assert (tmp_path / "build" / "model" / "free_dynamics.casadi").is_file()


def test_unknown_subcommand_exits_nonzero() -> None:
    out = subprocess.run([sys.executable, "-m", "aerobat", "fly"], capture_output=True, text=True)
    assert out.returncode == 2 and "invalid choice" in out.stderr
