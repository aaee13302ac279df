"""``aerobat identify`` and ``aerobat replay``: the lab's flight logs read onto one
timeline, identified (bounds.json marked measured) or replayed through the onboard law
(docs/flight_logs.md). Exit codes: :mod:`aerobat.cli.exits`."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from aerobat.cli.exits import EXIT_FAILED, EXIT_OK
from aerobat.design.artefacts import Design
from aerobat.errors import ConfigError
from aerobat.io import write_into, write_json
from aerobat.verify.logs import FlightLog


def read_logs(args: argparse.Namespace) -> FlightLog:
    """The session's two files on one timeline, its gaps printed (bad files: ConfigError)."""
    from aerobat.verify.logs.align import read_session
    from aerobat.verify.logs.frames import MocapMount

    for opt, path in (("--mocap", args.mocap), ("--telemetry", args.telemetry)):
        if not path.is_file():
            raise ConfigError([f"{opt} {path}: no such file"])
    mount = MocapMount(up_axis=args.up_axis, pivot_offset=tuple(args.pivot_offset))
    log = read_session(args.mocap, args.telemetry, mount, args.rigid_body)
    m = log.mocap
    print(
        f"read {len(log.t)} control periods ({log.duration:.3f} s) from {args.telemetry.name}, "
        f"{len(m.t) if m else 0} frames from {args.mocap.name}"
    )
    if m is not None:
        print(
            f"  motion capture on the controller's clock: offset {m.offset * 1e3:.3f} ms, {m.matched:.0%} of the "
            f"logged positions matched a frame (RMS {m.residual:.2g} m)"
        )
    if log.gaps:
        print(f"  {len(log.gaps)} gaps (reported, not interpolated):")
        for g in log.gaps[:10]:
            print(f"    [{g.start:.4f}, {g.end:.4f}) s {g.source}: {g.kind}")
        if len(log.gaps) > 10:
            print(f"    ... and {len(log.gaps) - 10} more")
    return log


def cmd_identify(args: argparse.Namespace) -> int:
    """``aerobat identify``: the logs read, identified against the model, the table
    printed and bounds.json, identify.json, identify.png written into ``--out``."""
    from aerobat.symbolic.model import load_model

    log = read_logs(args)  # bad input is reported before the model is loaded
    design = Design.load(args.design) if args.design else None
    from aerobat.verify.logs.identify import identify

    result = identify(log, load_model(args.model), design=design, progress=sys.stderr.isatty())
    print(result.table())
    names = write_into(args.out, result.write)
    print(f"wrote {args.out}/ ({', '.join(names)})")
    return EXIT_OK


def cmd_replay(args: argparse.Namespace) -> int:
    """``aerobat replay``: the onboard law (Python with ``--model``, the generated C with
    ``--firmware``) on the logged inputs against the logged thrusts; exit 1 when they
    diverge beyond ``--tolerance``."""
    from aerobat.verify.logs.replay import CReplay, PythonReplay, Replayer, replay
    from aerobat.verify.logs.telemetry import first_data_line

    if not args.tolerance > 0:
        raise ConfigError([f"--tolerance {args.tolerance!r}: must be > 0 N"])
    if args.model is None and args.firmware is None:
        raise ConfigError(["replay: give --model DIR (the onboard law in Python) or --firmware DIR (the generated C)"])
    log = read_logs(args)
    design = Design.load(args.design)
    law: Replayer
    if args.firmware is not None:
        law = CReplay(args.firmware)
        if law.design_hash != design.digest():
            print(
                f"warning: {args.firmware} was generated from design {law.design_hash}, {args.design} is "
                f"{design.digest()}: the firmware is not this design",
                file=sys.stderr,
            )
        nu = law.c.nu
    else:
        from aerobat.design.compat import check_compatible
        from aerobat.design.law import onboard_law
        from aerobat.symbolic.model import load_model

        model = load_model(args.model)
        check_compatible(model.config, design, str(args.design), f"the model in {args.model}")
        onboard = onboard_law(model, design)
        law = PythonReplay(onboard, design)
        nu = onboard.params.W.shape[1]
    if log.n_thrusters != nu:
        raise ConfigError(
            [f"--telemetry {args.telemetry}: {log.n_thrusters} thrust columns, the law has {nu} thrusters"]
        )
    res = replay(log, law, args.tolerance, first_data_line(args.telemetry))
    summary = res.summary()
    summary["files"] = {s.name: {"format": s.format, "sha256": s.sha256} for s in log.sources}
    summary["design_hash"] = design.digest()
    summary["gaps"] = [{"start_s": g.start, "end_s": g.end, "source": g.source, "kind": g.kind} for g in log.gaps]

    def write(folder: Path) -> None:
        write_json(folder / "replay.json", summary)
        res.figure(folder / "replay.png")

    names = write_into(args.out, write)
    print(
        f"replay ({res.controller}) of {len(res.t)} periods against the logged thrusts, tolerance {res.tolerance:g} N:"
    )
    for k in range(res.u_logged.shape[1]):
        print(f"  f{k + 1}: max error {res.max_error[k]:.3g} N, RMS {res.rms_error[k]:.3g} N")
    if len(res.status_mismatch):
        print(f"  status bits differ on {len(res.status_mismatch)} rows (first: row {res.status_mismatch[0]})")
    print(f"wrote {args.out}/ ({', '.join(names)})")
    if res.first_divergence is not None:
        print(f"DIVERGED: first at {res.first_divergence.describe()}")
        return EXIT_FAILED
    print("the replayed thrusts agree with the logged ones within the tolerance")
    return EXIT_OK
