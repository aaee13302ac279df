"""Golden copies of the generated sources for the default preset (tests/golden/paper/).

The comparison masks the numbers (float literals and the banner's hashes): the LMI
solver's last digits differ between machines and solver versions, while the structure of
the code (every operation, name, API and build file) must not change unnoticed. The
numbers themselves are checked by the software-in-the-loop tests.

Refresh after an intended change of the generated code:

    .venv/bin/python -m tools.golden --update
"""

from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path

GOLDEN_FILES = (
    "include/aerobat_guard.h",
    "src/aerobat_guard.c",
    "include/aerobat_swing.h",
    "src/aerobat_swing.c",
    "src/aerobat_gen.c",
    "src/aerobat_gen.h",
    "CMakeLists.txt",
    "idf_component.yml",
    "examples/hover_task/main/main.c",
)
GOLDEN_DIR = Path(__file__).resolve().parents[1] / "tests" / "golden" / "paper"
_NUM = re.compile(r"(?<![\w.])-?(?:\d+\.\d*(?:[eE][+-]?\d+)?|\.\d+(?:[eE][+-]?\d+)?|\d+[eE][+-]?\d+)F?(?![\w.])")
_HASH = re.compile(r"\b[0-9a-f]{16}\b")


def mask(text: str) -> str:
    return _HASH.sub("<hash>", _NUM.sub("<num>", text))


def generate_default() -> dict[str, str]:
    """The component of the default pipeline (preset paper, default design spec)."""
    from aerobat.codegen.esp_idf import build_component
    from aerobat.config import load_config
    from aerobat.design.pipeline import DesignSpec, run_bounds, run_design
    from aerobat.symbolic.model import derive

    model = derive(load_config("paper"))
    spec = DesignSpec()
    design = run_design(run_bounds(model, spec), spec)
    return build_component(model, design).files


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description="Compare or refresh the golden generated sources (tests/golden/paper/).")
    p.add_argument("--update", action="store_true", help="write the current output as the new golden files")
    args = p.parse_args(argv)
    files = generate_default()
    bad = []
    for rel in GOLDEN_FILES:
        g = GOLDEN_DIR / rel
        if args.update:
            g.parent.mkdir(parents=True, exist_ok=True)
            g.write_text(files[rel])
        elif not g.is_file() or mask(g.read_text()) != mask(files[rel]):
            bad.append(rel)
    if args.update:
        print(f"wrote {len(GOLDEN_FILES)} golden files to {GOLDEN_DIR}")
        return 0
    print("golden files " + ("differ: " + ", ".join(bad) if bad else "match"))
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
