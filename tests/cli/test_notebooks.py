"""The notebooks in notebooks/ run from top to bottom and draw their figures.

Each notebook is copied into a temporary folder and executed there with nbclient (it
writes its ./build there, not into the repository), on a kernel that is this
interpreter: a kernelspec written into a temporary folder with ``sys.executable`` as its
command, so neither a ``python3`` kernelspec of the user nor one of the system can
substitute another Python (checked by comparing ``sys.prefix`` inside the kernel).
Nothing is downloaded. The committed notebooks must carry no outputs and no execution
counts (they are stripped before committing).
"""

from __future__ import annotations

import json
import os
import shutil
import sys
import tempfile
import time
from pathlib import Path

import ipykernel  # noqa: F401 (the kernel's package: an ImportError here is a missing 'test' extra)
import nbclient
import nbformat
import pytest
from jupyter_client.kernelspec import KernelSpecManager
from jupyter_client.manager import KernelManager

from conftest import REPO

NOTEBOOKS = REPO / "notebooks"
EXPECTED = ["01_derive.ipynb", "02_aerodynamics.ipynb", "03_design.ipynb", "04_hover.ipynb"]
NAMES = sorted(p.name for p in NOTEBOOKS.glob("*.ipynb"))  # every notebook there is tested
#: notebooks not yet executed here, with why: they are checked for being stripped only
NOT_RUN: dict[str, str] = {}  # notebook name -> why the tests do not execute it
RUN = [n for n in NAMES if n not in NOT_RUN]
CELL_TIMEOUT = 600  # s per cell; a whole notebook takes well under 3 min on 2 cores
KERNEL = "aerobat-test-python"


@pytest.fixture(scope="module")
def kernel_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A kernelspec folder whose only kernel runs this interpreter's ipykernel."""
    root = tmp_path_factory.mktemp("kernels")
    spec = root / KERNEL
    spec.mkdir()
    (spec / "kernel.json").write_text(
        json.dumps(
            {
                "argv": [sys.executable, "-m", "ipykernel_launcher", "-f", "{connection_file}"],
                "display_name": f"Python ({sys.prefix})",
                "language": "python",
            }
        )
    )
    return root


def _execute(nb: nbformat.NotebookNode, cwd: Path, kernel_dir: Path) -> nbformat.NotebookNode:
    """Run ``nb`` in ``cwd`` on the kernel of ``kernel_dir``; the connection file and the
    IPython profile live in temporary folders (no user profile or startup script applies)."""
    ksm = KernelSpecManager(kernel_dirs=[str(kernel_dir)], ensure_native_kernel=False)
    runtime = Path(tempfile.mkdtemp(prefix="kernel-", dir=kernel_dir))
    km = KernelManager(kernel_name=KERNEL, kernel_spec_manager=ksm, connection_file=str(runtime / "connection.json"))
    env = {k: v for k, v in os.environ.items() if k != "MPLBACKEND"}  # the notebooks draw inline
    env["IPYTHONDIR"] = str(runtime / "ipython")
    env["PYDEVD_DISABLE_FILE_VALIDATION"] = "1"  # ipykernel's debugger warns about frozen modules otherwise
    client = nbclient.NotebookClient(
        nb, km=km, timeout=CELL_TIMEOUT, allow_errors=False, resources={"metadata": {"path": str(cwd)}}
    )
    return client.execute(env=env)


def test_the_four_notebooks_of_the_pipeline_exist() -> None:
    missing = [n for n in EXPECTED if n not in NAMES]
    assert not missing, f"missing in {NOTEBOOKS}: {missing}"


def test_the_kernel_is_this_interpreter(kernel_dir: Path, tmp_path: Path) -> None:
    nb = nbformat.v4.new_notebook()
    nb.cells.append(nbformat.v4.new_code_cell("import sys, aerobat\nprint(sys.prefix)"))
    out = _execute(nb, tmp_path, kernel_dir)
    printed = "".join(o.get("text", "") for o in out.cells[0].outputs if o.output_type == "stream")
    assert printed.strip() == sys.prefix


@pytest.mark.parametrize("name", NAMES)
def test_committed_notebook_is_stripped(name: str) -> None:
    nb = nbformat.read(NOTEBOOKS / name, as_version=4)
    nbformat.validate(nb)
    code = [c for c in nb.cells if c.cell_type == "code"]
    assert code, f"{name}: no code cell"
    for k, cell in enumerate(code):
        assert cell.outputs == [], f"{name}: code cell {k} has outputs (strip them before committing)"
        assert cell.execution_count is None, f"{name}: code cell {k} has an execution count"


def _images(nb: nbformat.NotebookNode) -> int:
    return sum(
        1
        for c in nb.cells
        if c.cell_type == "code"
        for o in c.outputs
        if o.output_type in ("display_data", "execute_result") and "image/png" in o.get("data", {})
    )


@pytest.mark.slow
@pytest.mark.parametrize("name", RUN)
@pytest.mark.solver
@pytest.mark.closed_loop
@pytest.mark.dask
def test_notebook_runs_and_draws(name: str, kernel_dir: Path, tmp_path: Path) -> None:
    src = tmp_path / name
    shutil.copy(NOTEBOOKS / name, src)
    nb = nbformat.read(src, as_version=4)
    t0 = time.perf_counter()
    out = _execute(nb, tmp_path, kernel_dir)  # raises CellExecutionError with the cell's traceback
    elapsed = time.perf_counter() - t0
    nbformat.write(out, tmp_path / f"executed_{name}")  # kept in pytest's temporary folder for inspection
    errors = [o for c in out.cells if c.cell_type == "code" for o in c.outputs if o.output_type == "error"]
    assert not errors, errors
    assert _images(out) >= 1, f"{name}: no figure was drawn"
    print(f"{name}: executed in {elapsed:.1f} s, {_images(out)} figures")
