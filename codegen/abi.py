"""The component's interface as the compilers and ctypes see it: the strict flags of the
firmware checks (:data:`STRICT`) and its sources (:data:`SOURCES`), the host build
(:func:`compile_host`), the ctypes mirrors of ``aerobat_state_t`` and ``aerobat_swing_t``
(:func:`c_state`, :func:`c_swing_state`) and their sizes from the component's
``manifest.json`` (:func:`component_sizes`, :func:`component_swing`).

The software in the loop (:mod:`aerobat.codegen.sil`), the cross targets
(:mod:`aerobat.codegen.targets`) and the resource report (:mod:`aerobat.codegen.report`)
build on it.
"""

from __future__ import annotations

import ctypes
import functools
import json
import shutil
import subprocess
from pathlib import Path

from aerobat.errors import AerobatError, ArtefactError

STRICT = ("-std=c99", "-Wall", "-Wextra", "-Werror", "-Wdouble-promotion", "-Wfloat-conversion", "-Wshadow")
SOURCES = ("src/aerobat_gen.c", "src/aerobat_guard.c", "src/aerobat_swing.c")


class FirmwareBuildError(AerobatError):
    """The generated C did not compile (or the compiler is missing)."""


def compile_host(component: Path, out: Path, extra: tuple[str, ...] = (), compiler: str = "gcc") -> Path:
    """Compile the component in ``component`` into the shared library ``out``."""
    if shutil.which(compiler) is None:
        raise FirmwareBuildError(f"C compiler {compiler!r} not found on PATH")
    cmd = [
        compiler,
        *STRICT,
        "-O2",
        "-fPIC",
        "-shared",
        *extra,
        f"-I{component / 'include'}",
        f"-I{component / 'src'}",
        *[str(component / s) for s in SOURCES],
        "-lm",
        "-o",
        str(out),
    ]
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        raise FirmwareBuildError(f"{' '.join(cmd)}\n{r.stderr[-3000:]}")
    return out


@functools.cache
def c_state(nx: int, nu: int) -> type[ctypes.Structure]:
    """The ctypes mirror of ``aerobat_state_t`` for ``nx`` estimate entries and ``nu`` thrusters."""
    if nx < 1 or nu < 1:
        raise ValueError(f"nx = {nx}, nu = {nu}: aerobat_state_t needs at least one estimate entry and one thruster")
    fields = [("xhat", ctypes.c_float * nx), ("u", ctypes.c_float * nu), ("status", ctypes.c_uint32)]
    return type(f"CState_{nx}_{nu}", (ctypes.Structure,), {"_fields_": fields})


@functools.cache
def c_swing_state(notches: int) -> type[ctypes.Structure]:
    """The ctypes mirror of ``aerobat_swing_t`` with ``notches`` pitch notches."""
    if notches < 1:
        raise ValueError(f"notches = {notches}: aerobat_swing_t has at least one notch")
    fields = [
        ("rate_z", (ctypes.c_float * 2) * 3),
        ("notch_z", (ctypes.c_float * 2) * notches),
        ("started", ctypes.c_uint32),
    ]
    return type(f"CSwing_{notches}", (ctypes.Structure,), {"_fields_": fields})


def component_sizes(component: Path) -> tuple[int, int]:
    """(nx, nu) of the component in ``component``, from its ``manifest.json``."""
    path = Path(component) / "manifest.json"
    try:
        manifest = json.loads(path.read_text())
        nx, nu = manifest["nx"], manifest["nu"]
    except (OSError, ValueError, KeyError, TypeError) as e:
        raise ArtefactError(f"{path}: no nx and nu ({e}): write the component with `aerobat codegen`") from None
    if not (isinstance(nx, int) and isinstance(nu, int) and nx >= 1 and nu >= 1):
        raise ArtefactError(f"{path}: nx = {nx!r}, nu = {nu!r}: must be integers >= 1")
    return nx, nu


def component_swing(component: Path) -> dict:
    """The swing damper of the component in ``component`` (``manifest.json``'s ``swing``)."""
    path = Path(component) / "manifest.json"
    try:
        swing = json.loads(path.read_text())["swing"]
        swing["gains_per_s"], swing["notches"], swing["on"]
    except (OSError, ValueError, KeyError, TypeError) as e:
        raise ArtefactError(f"{path}: no swing damper ({e}): write the component with `aerobat codegen`") from None
    return swing
