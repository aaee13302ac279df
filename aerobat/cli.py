"""The ``aerobat`` command line: one subcommand per pipeline stage (DESIGN.md §1).

Exit codes: 0 success, 1 a stage failed (missing or corrupt artefact), 2 bad input
(invalid configuration or arguments). Outputs are written atomically.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import aerobat
from aerobat.config import load_config, preset_names, preset_text
from aerobat.errors import AerobatError, ArtefactError, ConfigError

if TYPE_CHECKING:
    from aerobat.symbolic.model import Model

EXIT_OK, EXIT_FAILED, EXIT_BAD_INPUT = 0, 1, 2


def _add_config_args(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("configuration")
    g.add_argument("--preset", metavar="NAME", help=f"shipped preset ({', '.join(preset_names())}); default paper")
    g.add_argument("--config", metavar="FILE", type=Path, help="TOML file overriding the preset's fields")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="aerobat",
        description="Derive, design, export and verify the hovering control of Aerobat in its guard.",
        epilog="Each subcommand has --help. Docs: README.md and docs/.",
    )
    parser.add_argument("--version", action="version", version=f"aerobat {aerobat.__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)

    p = sub.add_parser("presets", help="list the shipped presets, or show one", description="List or show presets.")
    p.add_argument("action", nargs="?", choices=["list", "show"], default="list")
    p.add_argument("name", nargs="?", help="preset to show")

    p = sub.add_parser(
        "derive",
        help="derive the 14-DoF model and save it to OUT/model/",
        description="Derive the 14-DoF model symbolically and save its CasADi Functions and model.json "
        "to OUT/model/ (atomically: a failure leaves an existing model untouched).",
    )
    _add_config_args(p)
    p.add_argument("--out", type=Path, required=True, metavar="DIR", help="build folder (model/ goes inside)")
    p.add_argument("--quiet", action="store_true", help="do not print the model summary")

    p = sub.add_parser(
        "demo",
        help="run the whole pipeline on the default preset into ./build",
        description="Run every implemented stage on a preset (default: paper) into OUT (default ./build). "
        "Stages so far: derive (with the aerodynamic plant) and the gait's cycle-mean force.",
    )
    _add_config_args(p)
    p.add_argument("--out", type=Path, default=Path("build"), metavar="DIR", help="build folder (default ./build)")
    return parser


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
    from aerobat.summary import model_summary
    from aerobat.symbolic.model import derive, save_model

    cfg = load_config(args.preset, args.config)
    model = derive(cfg)
    path = save_model(model, args.out)
    if not quiet:
        print(model_summary(model))
    print(f"wrote {path}/ ({len(model.functions)} functions + model.json)")
    return model


def _cmd_demo(args: argparse.Namespace) -> int:
    from aerobat.summary import aero_summary

    print(f"== aerobat demo: preset {args.preset or 'paper'} -> {args.out}/")
    print("== derive")
    model = _derive(args, quiet=False)
    print("== aerodynamics")
    print(aero_summary(model))
    return EXIT_OK


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        if args.command == "presets":
            return _cmd_presets(args)
        if args.command == "derive":
            _derive(args, args.quiet)
            return EXIT_OK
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
