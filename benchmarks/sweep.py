"""Monte Carlo sweep throughput on Dask (design/sweep.py): draws per minute of the default
uncertainty spec on a LocalCluster with 1 and 2 workers, in the same run, and the ratio
(ideal: the number of workers, on a machine with that many free cores). Baseline in the
same run: the same draws in one process, without Dask (Simulator.run in a loop).

Run: .venv/bin/python benchmarks/sweep.py [samples] [duration_s]
"""

from __future__ import annotations

import dataclasses
import sys
import tempfile
import time
from pathlib import Path

from aerobat.config import load_config
from aerobat.design.pipeline import DesignSpec, run_bounds, run_design
from aerobat.design.sweep import bundle, load_spec, run_draw, run_sweep
from aerobat.symbolic.model import derive, save_model


def main() -> None:
    samples = int(sys.argv[1]) if len(sys.argv) > 1 else 16
    duration = float(sys.argv[2]) if len(sys.argv) > 2 else 4.0
    model = derive(load_config("paper"))
    ds = DesignSpec()
    design = run_design(run_bounds(model, ds), ds)
    spec = dataclasses.replace(load_spec(), samples=samples, duration=duration)
    with tempfile.TemporaryDirectory() as tmp:
        save_model(model, tmp)
        b = bundle(Path(tmp), design)
        run_draw(b, spec, 0)  # builds the simulator once (warms the compile cache)
        t0 = time.perf_counter()
        for i in range(samples):
            run_draw(b, spec, i)
        serial = 60 * samples / (time.perf_counter() - t0)
        print(f"{samples} draws of {duration:g} s (default spec), hover")
        print(f"one process, no Dask (baseline): {serial:.1f} draws/min")
        rates = {}
        for w in (1, 2):
            t0 = time.perf_counter()
            r = run_sweep(Path(tmp), design, spec, Path(tmp) / f"sweep{w}", workers=w, progress=False)
            wall = time.perf_counter() - t0
            rates[w] = 60 * samples / wall
            print(
                f"LocalCluster, {w} worker(s): {rates[w]:.1f} draws/min including the cluster start and the "
                f"workers' model load ({wall:.1f} s); {r.summary['success']['meets_requirement']}/{samples} meet "
                f"the requirement; vs baseline {rates[w] / serial:.2f}x"
            )
        print(f"2 workers / 1 worker: {rates[2] / rates[1]:.2f}x (ideal 2.0 on 2 free cores)")


if __name__ == "__main__":
    main()
