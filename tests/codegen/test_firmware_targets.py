"""The component on the MCU targets (codegen/targets.py): cross-compiled for a
Cortex-M4F and for Xtensa lx106 with no double-precision routine, and run on an
emulated Cortex-M4F (qemu mps2-an386) against the reference. The tools are Debian
packages that .ci/run installs; there AEROBAT_REQUIRE_TARGETS=1 turns a missing tool into
a failure. Elsewhere a missing tool is a skip with its reason in the summary (-rs)."""

from __future__ import annotations

import os
import subprocess

import numpy as np
import pytest
from tests_helpers import double_symbols

from aerobat.codegen import targets as T
from aerobat.codegen.esp_idf import onboard_law
from tools.golden import GOLDEN_DIR, GOLDEN_FILES, mask

pytestmark = [pytest.mark.solver, pytest.mark.cross_compiler]


def require(*tools: str) -> None:
    """Skip (or, with AEROBAT_REQUIRE_TARGETS set, fail) naming each missing tool and its package;
    the Cortex-M4F builds need picolibc's specs as well as the compiler."""
    if T.ARM_CC in tools:
        tools = (*tools, T.PICOLIBC_SPECS)
    missing = T.missing(*tools)
    if missing:
        msg = f"missing {', '.join(missing)}"
        if os.environ.get("AEROBAT_REQUIRE_TARGETS"):
            pytest.fail(msg)
        pytest.skip(msg)


@pytest.mark.parametrize("target", ["arm", "xtensa"])
def test_cross_compiled_objects_reference_no_double_routine(paper_component, tmp_path, target) -> None:
    require(T.ARM_CC if target == "arm" else T.XTENSA_CC)
    _, folder = paper_component
    rep = T.compile_objects(folder, tmp_path, target)
    assert double_symbols(rep.undefined) == [], rep.undefined
    if target == "xtensa":  # no FPU: the float arithmetic shows as soft-float calls, so the check sees it
        assert {"__addsf3", "__mulsf3"} <= set(rep.undefined)
    assert rep.text > 0 and rep.data == 0 and rep.bss == 0  # no mutable static data at all


def test_linked_arm_harness_holds_no_double_routine(paper_component, tmp_path) -> None:
    require(T.ARM_CC, "arm-none-eabi-nm")
    _, folder = paper_component
    elf = T.build_arm_harness(folder, tmp_path / "h.elf")
    names = [
        ln.split()[-1]
        for ln in subprocess.run(
            ["arm-none-eabi-nm", str(elf)], capture_output=True, text=True, check=True
        ).stdout.splitlines()
        if ln.strip()
    ]
    assert double_symbols(names) == [], double_symbols(names)
    assert "aerobat_thrust" in names


def test_emulated_cortex_m4f_matches_the_reference(paper_component, tmp_path, paper_model, paper_design) -> None:
    """The harness on qemu: every thrust in limits ("bad 0"), and the outputs within the
    software-in-the-loop tolerances of tests/codegen/test_codegen.py (1e-4 N, relative 1e-4) against the double reference
    (the observer re-run in double with the MCU's thrust)."""
    require(T.ARM_CC, T.QEMU)
    comp, folder = paper_component
    rc, out = T.run_qemu(T.build_arm_harness(folder, tmp_path / "h.elf"))
    assert rc == 0 and out.strip().endswith("bad 0"), out[-500:]
    got = T.parse_harness(out)
    cases = comp.vectors["cases"]
    assert len(got) == len(cases)
    law = onboard_law(paper_model, paper_design)
    du, dx = [], []
    for (u, x), case in zip(got, cases, strict=True):
        du.append(np.abs(np.array(u) - case["u"]).max())
        y = np.array([np.nan if v is None else v for v in case["y"]])
        valid = [(case["valid_mask"] >> k) & 1 for k in range(6)]
        ref = law.next_estimate(case["xhat"], case["ref"], u, y, valid, case["dt"])[0]
        dx.append((np.abs(np.array(x) - ref) / (np.abs(ref) + 1e-2)).max())
    assert max(du) <= 1e-4, max(du)
    assert max(dx) <= 1e-4, max(dx)


def test_emulated_fuzz_keeps_thrusts_finite_and_in_limits(paper_component, tmp_path) -> None:
    require(T.ARM_CC, T.QEMU)
    _, folder = paper_component
    rc, out = T.run_qemu(T.build_arm_harness(folder, tmp_path / "f.elf", fuzz=5000), timeout=300)
    assert rc == 0 and "fuzz 5000 steps" in out and out.strip().endswith("bad 0"), out[-500:]


def test_generated_sources_match_the_golden_files(paper_component) -> None:
    """Structure of the generated code against tests/golden/paper/ (numbers and hashes
    masked: tools/golden.py; refresh with `python -m tools.golden --update`)."""
    comp, _ = paper_component
    for rel in GOLDEN_FILES:
        golden = GOLDEN_DIR / rel
        assert golden.is_file(), f"{golden} missing: run python -m tools.golden --update"
        assert mask(golden.read_text()) == mask(comp.files[rel]), f"{rel} differs from its golden copy"


def test_a_compiler_without_picolibc_is_reported_as_missing_picolibc(tmp_path, monkeypatch) -> None:
    """gcc-arm-none-eabi installed without picolibc-arm-none-eabi: gcc prints the bare name
    back for ``-print-file-name`` of a file it does not find (GCC manual, "Developer
    Options"), so the specs count as missing and the message names their package. A
    stand-in compiler on PATH that answers like that gcc does."""
    fake = tmp_path / T.ARM_CC
    fake.write_text('#!/bin/sh\necho "${1#-print-file-name=}"\n')
    fake.chmod(0o755)
    monkeypatch.setenv("PATH", f"{tmp_path}{os.pathsep}{os.environ['PATH']}")
    assert T.have(T.ARM_CC)
    assert not T.have(T.PICOLIBC_SPECS)
    assert T.missing(T.ARM_CC, T.PICOLIBC_SPECS) == ["picolibc.specs (Debian: picolibc-arm-none-eabi)"]
