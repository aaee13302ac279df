"""The codegen stage as a function of saved artefacts (docs/design.md, "Pipeline and
artefacts"): ``run_codegen(model, design, out) -> CodegenResult``, the ESP-IDF component
written into a folder, compiled with strict warnings and its resource report filled in
(``aerobat codegen``)."""

from __future__ import annotations

import json
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from aerobat.codegen import report
from aerobat.codegen.abi import compile_host
from aerobat.codegen.esp_idf import Component, build_component, write_component
from aerobat.io import atomic_folder

if TYPE_CHECKING:
    from aerobat.design.artefacts import Design
    from aerobat.design.law import OnboardLaw
    from aerobat.symbolic.model import Model

#: the reason a row reads when the measurement was not asked for (``measure=False``)
NOT_MEASURED = "not measured: aerobat codegen --no-measure"


@dataclass(frozen=True)
class CodegenResult:
    """What :func:`run_codegen` wrote: the component (its files as written, before the
    report was filled in), the resource report's rows (:mod:`aerobat.codegen.report`) and
    how long counting and measuring them took [s]."""

    component: Component
    resources: tuple[report.Row, ...]
    report_seconds: float

    @property
    def divisions_per_step(self) -> int:
        """Divisions per control period in the generated code."""
        return self.component.divisions_per_step


def run_codegen(
    model: Model,
    design: Design,
    out: Path,
    target: str = "esp32",
    law: OnboardLaw | None = None,
    measure: bool = True,
) -> CodegenResult:
    """The codegen stage (``aerobat codegen``): the component of ``model`` and ``design``
    into ``out`` (atomically: nothing is left there when a step fails), compiled for the
    host with ``gcc -Werror -Wdouble-promotion`` before it lands, its manifest's and
    README's resource report filled in.

    Parameters
    ----------
    model : Model
        The derived model.
    design : Design
        The design made for ``model`` (design.json).
    out : Path
        The component's folder (replaced when it holds an earlier component).
    target : str
        The flavour, ``"esp32"`` or ``"host"`` (:func:`aerobat.codegen.esp_idf.build_component`).
    law : OnboardLaw or None
        The onboard law of model and design if already built; None builds it.
    measure : bool
        Measure the instruction counts and object sizes with the cross tools
        (:func:`aerobat.codegen.report.measure`; rows of absent tools read "not measured");
        False counts only.

    Returns
    -------
    CodegenResult
        The component, the resource rows and the time the report took [s].

    Raises
    ------
    FirmwareBuildError
        The generated C does not compile cleanly.
    """
    comp = build_component(model, design, target, law=law)
    with atomic_folder(out) as tmp:
        write_component(comp, tmp)
        with tempfile.TemporaryDirectory() as build:
            compile_host(tmp, Path(build) / "libaerobat_guard.so")  # strict-warning check before it lands
            t0 = time.perf_counter()
            counted = report.counted(json.loads(comp.files["manifest.json"]))
            measured = report.measure(tmp, Path(build) / "targets") if measure else None
            table = report.rows(counted, measured, NOT_MEASURED)
            report.update_component(tmp, table)
            took = time.perf_counter() - t0
    return CodegenResult(component=comp, resources=tuple(table), report_seconds=took)
