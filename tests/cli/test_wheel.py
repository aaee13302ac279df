"""The installed package: the wheel built from the tracked files, installed into a fresh
virtualenv outside the source tree, runs the pipeline through code generation.

The fresh virtualenv gets its dependencies (CasADi, NumPy, ...) from the test
environment through a ``.pth`` line naming the test environment's site-packages; the
``.pth`` files inside that folder (among them the editable install of this checkout) are
not processed, so ``aerobat`` can only come from the wheel.
"""

from __future__ import annotations

import os
import shutil
import site
import subprocess
import sys
import venv
import zipfile
from dataclasses import dataclass
from pathlib import Path

import pytest

from conftest import REPO
from tools.golden import GOLDEN_DIR, GOLDEN_FILES, mask

pytestmark = [pytest.mark.slow, pytest.mark.solver, pytest.mark.closed_loop]

#: source folder -> its place in the wheel (setup.py's STAGES)
STAGE_FOLDERS = {
    "aerobat": "aerobat",
    "symbolic": "aerobat/symbolic",
    "design": "aerobat/design",
    "codegen": "aerobat/codegen",
    "verify": "aerobat/verify",
}
#: what setuptools prints when a folder with files is not a package (they would be left out)
NOT_A_PACKAGE = "is absent from the `packages` configuration"


@dataclass(frozen=True)
class Installed:
    wheel: Path
    venv: Path
    build_log: str
    install_log: str

    @property
    def python(self) -> Path:
        return self.venv / "bin" / "python"

    @property
    def script(self) -> Path:
        return self.venv / "bin" / "aerobat"


def _clean_env() -> dict[str, str]:
    """The environment without anything that would put the checkout on ``sys.path``."""
    return {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME", "PYTHONSTARTUP")}


def _run(cmd: list[str | Path], cwd: Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run([str(c) for c in cmd], cwd=cwd, env=_clean_env(), capture_output=True, text=True)


def _tracked_files() -> list[str]:
    out = subprocess.run(["git", "-C", str(REPO), "ls-files", "-z"], capture_output=True, text=True)
    assert out.returncode == 0, (
        f"git ls-files failed in {REPO} (the wheel is built from the tracked files): {out.stderr}"
    )
    return [f for f in out.stdout.split("\0") if f and (REPO / f).is_file()]


@pytest.fixture(scope="module")
def installed(tmp_path_factory: pytest.TempPathFactory) -> Installed:
    """Build the wheel from a copy of the tracked files, install it into a fresh venv."""
    root = tmp_path_factory.mktemp("wheel")
    assert not root.resolve().is_relative_to(REPO), "the fresh venv must lie outside the source tree"
    src, dist, env = root / "src", root / "dist", root / "venv"
    for rel in _tracked_files():
        (src / rel).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(REPO / rel, src / rel)
    build = _run(
        [
            sys.executable,
            "-m",
            "pip",
            "wheel",
            "-v",
            "--no-deps",
            "--no-build-isolation",
            "--no-index",
            "-w",
            dist,
            src,
        ],
        root,
    )
    assert build.returncode == 0, build.stdout[-3000:] + build.stderr[-3000:]
    (wheel,) = dist.glob("aerobat-*.whl")

    venv.create(env, with_pip=False, symlinks=True)
    # pip of the test environment installs into the fresh one (--python); no .pth yet, so
    # pip sees an empty environment and cannot take the checkout's install for this one
    install = _run(
        [sys.executable, "-m", "pip", "--python", env / "bin" / "python", "install", "--no-deps", "--no-index", wheel],
        root,
    )
    assert install.returncode == 0, install.stdout[-3000:] + install.stderr[-3000:]
    purelib = _run([env / "bin" / "python", "-c", "import sysconfig; print(sysconfig.get_path('purelib'))"], root)
    deps = [p for p in site.getsitepackages() if Path(p).is_dir()]
    (Path(purelib.stdout.strip()) / "test_environment.pth").write_text("\n".join(deps) + "\n")
    return Installed(wheel, env, build.stdout + build.stderr, install.stdout + install.stderr)


def test_the_build_and_install_print_no_packaging_warning(installed: Installed) -> None:
    """Every folder of files is a package (setup.py finds them), so none is left out."""
    assert NOT_A_PACKAGE not in installed.build_log
    assert NOT_A_PACKAGE not in installed.install_log
    assert "Successfully installed aerobat" in installed.install_log


def test_the_wheel_holds_every_installed_file_and_no_tools_or_tests(installed: Installed) -> None:
    names = set(zipfile.ZipFile(installed.wheel).namelist())
    # the package data the stages read through importlib.resources
    for pattern in ("presets/*.toml", "scenarios/*.toml", "sweeps/*.toml", "data/*.csv"):
        shipped = sorted(p.relative_to(REPO).as_posix() for p in (REPO / "aerobat").glob(pattern))
        assert shipped, f"aerobat/{pattern}: nothing in the checkout"
        assert set(shipped) <= names, f"aerobat/{pattern}: {sorted(set(shipped) - names)} not in the wheel"
    templates = {f"aerobat/{f}" for f in _tracked_files() if f.startswith("codegen/templates/")}
    assert templates and templates <= names, f"templates missing from the wheel: {sorted(templates - names)}"
    # every tracked file of the stage folders, whatever its kind
    expected = {
        f"{STAGE_FOLDERS[f.split('/', 1)[0]]}/{f.split('/', 1)[1]}"
        for f in _tracked_files()
        if f.split("/", 1)[0] in STAGE_FOLDERS and "/" in f
    }
    assert not expected - names, f"tracked files missing from the wheel: {sorted(expected - names)}"
    top = {n.split("/", 1)[0] for n in names}
    assert {t for t in top if not t.endswith(".dist-info")} == {"aerobat"}, top
    assert not [n for n in names if "/tools/" in n or "/tests/" in n or n.startswith(("tools/", "tests/"))]


def test_aerobat_is_imported_from_the_wheel(installed: Installed, tmp_path: Path) -> None:
    out = _run([installed.python, "-c", "import aerobat, casadi; print(aerobat.__file__)"], tmp_path)
    assert out.returncode == 0, out.stderr
    assert Path(out.stdout.strip()).resolve().is_relative_to(installed.venv.resolve())
    out = _run([installed.python, "-c", "import tools"], tmp_path)
    assert out.returncode != 0 and "ModuleNotFoundError" in out.stderr


def test_the_installed_command_runs_the_pipeline_through_codegen(
    installed: Installed, tmp_path: Path, paper_component
) -> None:
    steps = [
        ["derive", "--out", "B"],
        ["bounds", "--model", "B", "--out", "B"],
        ["design", "--bounds", "B/bounds.json", "--out", "B"],
        ["codegen", "--model", "B", "--design", "B/design.json", "--out", "B/firmware"],
    ]
    for args in steps:
        r = _run([installed.script, *args], tmp_path)
        assert r.returncode == 0, f"aerobat {' '.join(args)}: rc {r.returncode}\n{r.stdout[-2000:]}\n{r.stderr[-3000:]}"
    fw = tmp_path / "B" / "firmware"
    written = {p.relative_to(fw).as_posix() for p in fw.rglob("*") if p.is_file()}
    comp, _ = paper_component  # the component the checkout builds for the same preset and spec
    assert written == set(comp.files)
    for rel in GOLDEN_FILES:  # the same code as the golden copies (numbers and hashes masked)
        assert mask((fw / rel).read_text()) == mask((GOLDEN_DIR / rel).read_text()), rel
