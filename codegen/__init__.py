"""aerobat.codegen: stage 3, the onboard law as single-precision C for the ESP32.

- :mod:`~aerobat.codegen.casadi_c`: CasADi's C generator in single precision;
- :mod:`~aerobat.codegen.esp_idf`: the ESP-IDF component (templates in ``templates/``);
- :mod:`~aerobat.codegen.abi`: the component's interface: compile flags, host build, ctypes structs;
- :mod:`~aerobat.codegen.sil`: the component compiled for the host and called through ctypes;
- :mod:`~aerobat.codegen.targets`: cross-compilation for Cortex-M4F and Xtensa, the emulated MCU;
- :mod:`~aerobat.codegen.pipeline`: the stage, ``aerobat codegen`` as a function;
- :mod:`~aerobat.codegen.report`: the component's resource report.

Entry points, importable from ``aerobat.codegen`` (``__all__``; each module imported on
first use): :func:`~aerobat.codegen.pipeline.run_codegen` (Model, Design -> the component
in a folder, compiled and with its resource report:
:class:`~aerobat.codegen.pipeline.CodegenResult`), the component builder
:func:`~aerobat.codegen.esp_idf.build_component` (in memory,
:class:`~aerobat.codegen.esp_idf.Component`) and
:func:`~aerobat.codegen.esp_idf.write_component`,
:func:`~aerobat.codegen.abi.compile_host` and
:class:`~aerobat.codegen.sil.CController` (the component in the loop through ctypes),
:class:`~aerobat.codegen.abi.FirmwareBuildError`.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from aerobat.lazy import lazy_exports

if TYPE_CHECKING:
    from aerobat.codegen.abi import FirmwareBuildError, compile_host
    from aerobat.codegen.esp_idf import Component, build_component, write_component
    from aerobat.codegen.pipeline import CodegenResult, run_codegen
    from aerobat.codegen.sil import CController

#: exported name -> the module that defines it (imported on first use, :mod:`aerobat.lazy`)
_EXPORTS = {
    "CodegenResult": "aerobat.codegen.pipeline",
    "run_codegen": "aerobat.codegen.pipeline",
    "Component": "aerobat.codegen.esp_idf",
    "build_component": "aerobat.codegen.esp_idf",
    "write_component": "aerobat.codegen.esp_idf",
    "CController": "aerobat.codegen.sil",
    "FirmwareBuildError": "aerobat.codegen.abi",
    "compile_host": "aerobat.codegen.abi",
}

__all__ = [
    "CController",
    "CodegenResult",
    "Component",
    "FirmwareBuildError",
    "build_component",
    "compile_host",
    "run_codegen",
    "write_component",
]

__getattr__, __dir__ = lazy_exports(globals(), _EXPORTS)
