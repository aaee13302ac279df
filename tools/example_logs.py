"""The example flight logs shipped in aerobat/data/example_logs/: a simulated lab session
(the Motive export of the guard and the flight controller's telemetry) of the default
preset, written by the log writer (:mod:`aerobat.verify.logs.writer`).

The session: preset ``paper``, the default design spec, the shipped ``hover`` scenario
shortened to ``--duration`` s (2 s) with its default sensors (motion capture at 240 Hz,
5 ms latency, +-0.3 mm noise; IMU at 500 Hz) plus 2 % of the frames lost at random, flown
by the generated C (the firmware's law, through the host build of ``aerobat codegen``).
Motive's default y-up frame, positions in millimetres, quaternions; telemetry in
microseconds and single precision (what the firmware holds). The design it was flown with
is shipped beside them (design.json of that run): the logs replay against it on any
machine, where the design a pipeline makes may differ in its last digits (the SDP
solvers' paths differ across CPUs).

Regenerate (after a change of the model, the design or a format):

    .venv/bin/python -m tools.example_logs
"""

from __future__ import annotations

import argparse
import dataclasses
import tempfile
from pathlib import Path

OUT = Path(__file__).resolve().parents[1] / "aerobat" / "data" / "example_logs"
MOCAP, TELEMETRY, DESIGN = "hover_motive.csv", "hover_telemetry.csv", "hover_design.json"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=OUT, help=f"folder (default {OUT})")
    ap.add_argument("--duration", type=float, default=2.0, help="seconds of hover (default 2)")
    args = ap.parse_args(argv)

    from aerobat.codegen.esp_idf import build_component, write_component
    from aerobat.codegen.sil import CController
    from aerobat.config import load_config
    from aerobat.design.pipeline import DesignSpec, run_bounds, run_design
    from aerobat.symbolic.model import derive
    from aerobat.verify.logs.writer import simulate_session
    from aerobat.verify.scenario import load_scenario
    from aerobat.verify.simulate import Simulator

    model = derive(load_config("paper"))
    design = run_design(run_bounds(model, DesignSpec()), DesignSpec())
    sim = Simulator.build(model, design)
    base = load_scenario("hover")
    sc = dataclasses.replace(base, duration=args.duration, settle_time=min(base.settle_time, args.duration / 2))
    args.out.mkdir(parents=True, exist_ok=True)
    notes = (
        "simulated: preset paper, default design spec, scenario hover "
        f"({args.duration:g} s, 2 % of the frames lost), flown by the generated C",
        f"design {design.digest()}, model {model.config.digest()}",
    )
    with tempfile.TemporaryDirectory() as tmp:
        write_component(build_component(model, design, "host", law=sim.law), Path(tmp))
        simulate_session(
            sim, sc, args.out / MOCAP, args.out / TELEMETRY, loss_probability=0.02, controller=CController(Path(tmp)),
            unit="Millimeters", precision="single", notes=notes,
        )  # fmt: skip
    design.save(args.out / DESIGN)
    for name in (MOCAP, TELEMETRY, DESIGN):
        print(f"wrote {args.out / name} ({(args.out / name).stat().st_size / 1e3:.0f} kB)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
