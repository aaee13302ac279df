"""The ``aerobat`` command line: one subcommand per pipeline stage (docs/design.md,
"Pipeline and artefacts"); the flight-log commands are in :mod:`aerobat.cli.logs`.

Exit codes: 0 success, 1 a stage failed (missing or corrupt artefact; ``aerobat replay``:
also the replayed thrusts diverged from the logged ones), 2 bad input (an invalid
configuration, scenario, spec, log file or argument). Outputs are written atomically.
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import sys
import warnings
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import TYPE_CHECKING

from aerobat.cli.exits import EXIT_BAD_INPUT, EXIT_FAILED, EXIT_OK
from aerobat.cli.parser import build_parser
from aerobat.config import load_config, preset_names, preset_text
from aerobat.errors import AerobatError, ArtefactError, ConfigError

if TYPE_CHECKING:
    from aerobat.design.artefacts import Bounds, Design
    from aerobat.design.law import OnboardLaw
    from aerobat.design.spec import DesignSpec
    from aerobat.symbolic.model import Model
    from aerobat.verify.metrics import Metrics
    from aerobat.verify.scenario import Scenario
    from aerobat.verify.simulate import Simulator
    from aerobat.verify.sweep import SweepSpec


def _cmd_presets(args: argparse.Namespace) -> int:
    if args.action == "list":
        for name in preset_names():
            cfg = load_config(name)
            print(f"{name:<14} {cfg.description}")
        return EXIT_OK
    if not args.name:
        raise ConfigError([f"presets show: name a preset ({', '.join(preset_names())})"])
    print(preset_text(args.name), end="")
    return EXIT_OK


def _derive(args: argparse.Namespace, quiet: bool) -> Model:
    from aerobat.symbolic.model import derive, save_model
    from aerobat.symbolic.summary import model_summary

    cfg = load_config(args.preset, args.config)
    model = derive(cfg)
    _warn_domain(model)
    path = save_model(model, args.out)
    if not quiet:
        print(model_summary(model))
    print(f"wrote {path}/ ({len(model.functions)} functions + model.json)")
    return model


def _warn_domain(model: Model) -> None:
    """A ``warning:`` line on stderr when the aerodynamic model is used outside its domain."""
    from aerobat.symbolic.aero.diagnostics import DomainWarning, domain_report

    with _warnings_printed(DomainWarning):
        domain_report(model)


@contextlib.contextmanager
def _warnings_printed(category: type[Warning]) -> Iterator[None]:
    """Within the block, each warning of ``category`` a ``warning:`` line on stderr; the
    others passed on."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", category)
        yield
    for w in caught:
        if issubclass(w.category, category):
            print(f"warning: {w.message}", file=sys.stderr)
        else:
            warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)


def _load_bounds(path: Path) -> Bounds:
    from aerobat.design.artefacts import Bounds

    return Bounds.load(path)


def _load_design(path: Path) -> Design:
    from aerobat.design.artefacts import Design

    return Design.load(path)


def _bounds(model: Model, spec: DesignSpec, out: Path, stability: bool = True) -> Bounds:
    from aerobat.design.floquet import HangAnalysisWarning
    from aerobat.design.pipeline import run_bounds
    from aerobat.symbolic import coordinates as co

    with _warnings_printed(HangAnalysisWarning):
        b = run_bounds(model, spec, stability=stability)
    if b.hang is not None:  # a body free in its bands: is its hang stable?
        if b.hang.stable:
            print(b.hang.report())
        else:
            print(f"warning: {b.hang.report()}", file=sys.stderr)
    if b.body_damping is not None:
        print(b.body_damping.table())
    b.save(out / "bounds.json")
    G = b.G
    pitch = b.trim.q_f[co.GUARD_IN_FREE[co.GUARD_PITCH]]
    print(f"trim thrusts {[round(x, 4) for x in b.trim.u.tolist()]} N; guard pitch {pitch:+.4f} rad")
    print(f"|G| peak per channel {[round(x, 3) for x in G.peak]} ({G.method})")
    print(f"wrote {out / 'bounds.json'}")
    return b


def _design(bounds: Bounds, spec: DesignSpec, out: Path) -> Design:
    from aerobat.design.pipeline import design_table, run_design

    if bounds.hang is not None and not bounds.hang.stable:
        from aerobat.design.law.swing import spec_gains

        on = {k: v for k, v in spec_gains(spec).items() if v > 0}
        if on:
            gains = ", ".join(f"{k} = {v:g}" for k, v in on.items())
            print(
                f"note: the bounds record {bounds.hang.summary()}; the spec's swing damper ({gains} 1/s) damps it "
                "through the guard, from Aerobat's attitude relative to the guard (docs/design.md, 'Swing damper')"
            )
        else:
            print(
                f"warning: the bounds record {bounds.hang.summary()}, with the swing damper off (every "
                "swing_damping gain 0): the observer and controller hold the guard and add no damping of their "
                "own; simulate the design to see whether the closed loop holds the swing (docs/design.md, "
                "'Swing damper')",
                file=sys.stderr,
            )
    d = run_design(bounds, spec)
    d.save(out / "design.json")
    print(
        f"observer at Ts = {spec.sample_time:g} s; certificates re-checked (NumPy eigenvalues, LMI margins, "
        "worst-case simulation); Gao's ESO at equal noise gain for comparison"
    )
    print(design_table(d))
    c = d.controller
    print(
        f"controller ({c.structure.value}): Kp {[round(k, 2) for k in c.Kp.tolist()]}, "
        f"Kd {[round(k, 2) for k in c.Kd.tolist()]}; "
        f"closed loop with the observer stable at thrust x{list(c.thrust_vertices)}"
    )
    if d.law_g is not None:
        uses = ", ".join(f"{ch.removeprefix('guard_')} {u}" for ch, u in zip(d.channels, d.g_uses, strict=True))
        print(f"onboard law g (law_g = {d.law_g.law!r}, checked over the hover envelope): {uses}")
        for ch, v in zip(d.channels, d.law_g.verdict, strict=True):
            if v != "pass":
                print(f"  {ch}: exact g kept, the simplified one would {v}")
        for ch, g0 in zip(d.observer, d.law_g.G_bar_from_bounds or [], strict=False):
            if ch.spec.G_bar > g0:
                print(
                    f"  {ch.channel}: G bound widened {g0:.4g} -> {ch.spec.G_bar:.4g} to cover the simplified g's "
                    f"extra disturbance rate (spec law_g_uncovered = 'widen'; its certified error grows with it)"
                )
    print(f"wrote {out / 'design.json'}")
    return d


def _cmd_bounds(args: argparse.Namespace) -> int:
    from aerobat.design.spec import DesignSpec
    from aerobat.symbolic.model import load_model

    spec = DesignSpec.load(args.spec)  # bad input is reported before the model is loaded
    _bounds(load_model(args.model), spec, args.out, stability=not args.no_stability)
    return EXIT_OK


def _cmd_design(args: argparse.Namespace) -> int:
    from aerobat.design.spec import DesignSpec

    spec = DesignSpec.load(args.spec)  # bad input is reported before the bounds are read
    _design(_load_bounds(args.bounds), spec, args.out)
    return EXIT_OK


def _simulate(
    model: Model, design: Design, sc: Scenario, controller: str, out: Path, sim: Simulator | None = None
) -> Metrics:
    """One scenario into ``out``; ``sim``: a Simulator already built for model and design
    (the demo runs several scenarios on one)."""
    import numpy as np

    from aerobat.io import atomic_folder
    from aerobat.verify.results import write_results
    from aerobat.verify.simulate import Simulator

    sim = sim or Simulator.build(model, design)
    ctrl = None
    if controller == "c":
        from aerobat.codegen.sil import CController

        ctrl = CController.from_law(model, design, sim.law)
    r = sim.run(sc, ctrl, progress=sys.stderr.isatty())
    with atomic_folder(out) as tmp:
        m = write_results(r, design, sim.es, tmp)
    print(
        f"{sc.name}: {sc.duration:g} s in {r.wall_seconds:.1f} s ({m.real_time_factor:.1f}x real time); "
        f"RMS position {m.rms_position_m * 1e3:.2f} mm, attitude {np.degrees(m.rms_attitude_rad):.2f} deg "
        f"(t >= {sc.settle_time:g} s)"
    )
    print(
        "  RMS per axis: "
        + ", ".join(
            f"{a} {v.rms * (1e3 if v.unit == 'm' else np.degrees(1)):.2f} {'mm' if v.unit == 'm' else 'deg'}"
            for a, v in m.tracking.items()
        )
    )
    th = m.thrust
    print(
        f"  thrust: a thruster at its upper limit {th.fraction_any_at_upper_limit:.0%} of the time, outside the "
        f"limits by at most {th.largest_excursion_outside_limits:.2g} N; x3 estimate within the certified bound: "
        f"{m.estimation_within_bound}"
    )
    print(f"wrote {out}/ (timeseries.npz, timeseries.csv, metrics.json, {', '.join(m.figures)})")
    return m


def _codegen(
    model: Model, design: Design, target: str, out: Path, law: OnboardLaw | None = None, measure: bool = True
) -> dict:
    from aerobat.codegen import report
    from aerobat.codegen.pipeline import run_codegen

    r = run_codegen(model, design, out, target, law=law, measure=measure)
    print(
        f"wrote {out}/ ({len(r.component.files)} files; {r.divisions_per_step} divisions per control period); "
        "compiled with gcc -Werror -Wdouble-promotion"
    )
    table = r.resources
    skipped = sorted({row.source for row in table if row.value is None})
    print(f"resources ({r.report_seconds:.1f} s): " + (f"{'; '.join(skipped)}" if skipped else "every row measured"))
    for row in table:
        if row.key in ("instructions.period.typical", "instructions.period.worst", "esp32.worst", "text.arm"):
            print(f"  {row.measure}: {'not measured' if row.value is None else f'{row.value:g} {row.unit}'}")
    return {"divisions": r.divisions_per_step, "resources": report.as_json(list(table))}


def _cmd_codegen(args: argparse.Namespace) -> int:
    from aerobat.io import replaceable_folder
    from aerobat.symbolic.model import load_model

    replaceable_folder(args.out)  # refused before the work

    design = _load_design(args.design)
    _codegen(load_model(args.model), design, args.target, args.out, measure=not args.no_measure)
    return EXIT_OK


def _cmd_simulate(args: argparse.Namespace) -> int:
    from aerobat.io import replaceable_folder
    from aerobat.symbolic.model import load_model
    from aerobat.verify.scenario import load_scenario

    replaceable_folder(args.out)  # refused before the work

    sc = load_scenario(args.scenario)  # bad input is reported before the model is loaded
    design = _load_design(args.design)
    _simulate(load_model(args.model), design, sc, args.controller, args.out)
    return EXIT_OK


def _sweep(
    model_dir: Path, design: Design, spec: SweepSpec, out: Path, scheduler: str | None, workers: int | None
) -> dict:
    from aerobat.verify.sweep import format_summary, run_sweep

    if workers is not None and workers < 1:
        raise ConfigError([f"--workers {workers}: must be >= 1"])
    r = run_sweep(model_dir, design, spec, out, scheduler=scheduler, workers=workers, progress=sys.stderr.isatty())
    print(format_summary(r.summary))
    print(f"  {r.computed} draws run now, {len(r.rows) - r.computed} found done")
    return r.summary


def _cmd_sweep(args: argparse.Namespace) -> int:
    from aerobat.verify.sweep import load_spec

    spec = load_spec(args.spec)
    if args.controller:
        spec = dataclasses.replace(spec, controller=args.controller)
    if args.samples is not None:
        if args.samples < 1:
            raise ConfigError([f"--samples {args.samples}: must be >= 1"])
        spec = dataclasses.replace(spec, samples=args.samples)
    _sweep(args.model, _load_design(args.design), spec, args.out, args.scheduler, args.workers)
    print(f"wrote {args.out}/ (runs.csv, sweep.json, summary.json, histograms.png, influence.png)")
    return EXIT_OK


def _cmd_demo(args: argparse.Namespace) -> int:
    from aerobat.symbolic.summary import aero_summary

    print(f"== aerobat demo: preset {args.preset or 'paper'} -> {args.out}/")
    print("== derive")
    model = _derive(args, quiet=False)
    print("== aerodynamics")
    print(aero_summary(model))
    print("== bounds")
    from aerobat.design.spec import DesignSpec

    b = _bounds(model, DesignSpec(), args.out)
    print("== design")
    d = _design(b, DesignSpec(), args.out)
    from aerobat.verify.scenario import load_scenario
    from aerobat.verify.simulate import SimulationError, Simulator

    sim = Simulator.build(model, d)
    print("== codegen")
    _codegen(model, d, "esp32", args.out / "firmware", sim.law)
    for name in ("hover", "recover"):
        print(f"== simulate {name}")
        try:
            _simulate(model, d, load_scenario(name), "python", args.out / "results" / name, sim)
        except SimulationError as exc:  # a finding about the model, reported, not a crash of the demo
            print(f"simulate {name}: FAILED: {exc} (known limitation, see README 'Status')")
    import shutil

    print("== sweep")
    shutil.rmtree(args.out / "sweep", ignore_errors=True)  # the demo starts its sweep afresh
    from aerobat.verify.sweep import load_spec

    # 24 draws of the shipped spec, flown with the generated C in the loop
    spec = dataclasses.replace(load_spec(), samples=24, controller="c")
    _sweep(args.out, d, spec, args.out / "sweep", None, None)
    print(
        f"wrote {args.out}/sweep/ (runs.csv, summary.json, histograms.png, influence.png; the generated C in the loop)"
    )
    return EXIT_OK


def main(argv: Sequence[str] | None = None) -> int:
    """Run the ``aerobat`` command (the console script and ``python -m aerobat``).

    Parameters
    ----------
    argv
        The arguments after the program name, e.g. ``["derive", "--out", "build"]``;
        None reads ``sys.argv[1:]``.

    Returns
    -------
    int
        The exit code: 0 success, 1 a stage failed (a missing or corrupt artefact), 2 bad
        input (an invalid configuration, spec or argument). Errors are printed to stderr.
    """
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        if args.command == "presets":
            return _cmd_presets(args)
        if args.command == "derive":
            _derive(args, args.quiet)
            return EXIT_OK
        if args.command == "bounds":
            return _cmd_bounds(args)
        if args.command == "design":
            return _cmd_design(args)
        if args.command == "codegen":
            return _cmd_codegen(args)
        if args.command == "simulate":
            return _cmd_simulate(args)
        if args.command == "sweep":
            return _cmd_sweep(args)
        if args.command in ("identify", "replay"):
            from aerobat.cli import logs

            return logs.cmd_identify(args) if args.command == "identify" else logs.cmd_replay(args)
        if args.command == "demo":
            return _cmd_demo(args)
    except ConfigError as exc:
        print(f"aerobat {args.command}: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except ArtefactError as exc:
        print(f"aerobat {args.command}: error: {exc}", file=sys.stderr)
        return EXIT_FAILED
    except AerobatError as exc:
        print(f"aerobat {args.command}: error: {exc}", file=sys.stderr)
        return EXIT_FAILED
    parser.error(f"unknown command {args.command!r}")
    return EXIT_BAD_INPUT


if __name__ == "__main__":
    sys.exit(main())
