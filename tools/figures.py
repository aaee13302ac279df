"""Figures of docs/ that are computed from the model (not installed).

``python -m tools.figures aero-models`` writes ``docs/figures/aero_models.png``: the
aerodynamic force on Aerobat over one gait cycle, body held on its mount, for each strip
model on the ``paper`` geometry, and a table of the free-body ‖G‖ bounds (``aerobat
bounds``), the hover trim and the Floquet multiplier of Aerobat's hang
(:mod:`aerobat.design.floquet`) for each configuration the docs compare.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from aerobat.config import Config, load_config
from aerobat.errors import AerobatError
from aerobat.symbolic.model import derive

FIGURES = Path(__file__).resolve().parents[1] / "docs" / "figures"


#: (label, configuration) of the ‖G‖ table: the strip models on the "paper-attached" preset
#: (nose-up mount, its equivalent band dampings), and the default "paper" preset (level
#: mount, the rubber's own damping)
def configurations() -> list[tuple[str, Config]]:
    attached = load_config("paper-attached")
    return [
        ("unsteady (paper-attached)", attached),
        ("quasi_steady (paper-attached)", attached.with_aero(model="quasi_steady", added_mass=False)),
        ("separated + added mass (paper-attached)", attached.with_aero(model="separated", added_mass=True)),
        ("paper (default: separated, rubber damping)", load_config("paper")),
    ]


def bounds_row(cfg: Config) -> list[str]:
    """‖G‖ peaks on x, z, pitch [N/s, N m/s], the lift thrusters' trim range and the Floquet
    multiplier, or the reason there are none."""
    from aerobat.design.floquet import held_guard_floquet
    from aerobat.design.pipeline import run_bounds
    from aerobat.design.spec import DesignSpec

    model = derive(cfg)
    try:
        b = run_bounds(model, DesignSpec())
    except AerobatError as e:
        return ["—", "—", "—", "—", "no trim: " + str(e).split(":")[0][:30]]
    G = b.G.peak
    fl = held_guard_floquet(model, b.trim)
    lift = b.trim.u[:4]
    return [
        f"{G[0]:.2f}",
        f"{G[2]:.2f}",
        f"{G[4]:.2f}",
        f"{lift.min():.3f}-{lift.max():.3f}",
        f"{fl.spectral_radius:.4f} ({'stable' if fl.stable else 'UNSTABLE'}, {fl.modes[0].removeprefix('body_')})",
    ]


def aero_models(out: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from aerobat.symbolic.aero.flapping import held_gait

    paper = load_config("paper")
    fig, axes = plt.subplots(3, 1, figsize=(9, 10), gridspec_kw={"height_ratios": [1, 1, 0.8]})
    for name, style in (("unsteady", "-"), ("quasi_steady", "--"), ("separated", "-")):
        r = held_gait(derive(paper.with_aero(model=name, added_mass=False)), cycles=1, periodic_start=True)
        phase = r.t * paper.gait.frequency
        mean = r.mean_F
        axes[0].plot(phase, r.F_body[:, 0], style, label=f"{name}: mean {mean[0]:+.3f} N")
        axes[1].plot(phase, r.F_body[:, 2], style, label=f"{name}: mean {mean[2]:+.4f} N")
    axes[0].set_ylabel("F_x, body frame [N]")
    axes[1].set_ylabel("F_z, body frame [N]")
    axes[1].set_xlabel(f"gait phase t f (f = {paper.gait.frequency:g} Hz)")
    for ax in axes[:2]:
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="upper right")
    axes[0].set_title("aerodynamic force on Aerobat over one gait cycle, body held (paper geometry)")
    rows = []
    for label, cfg in configurations():
        print(f"bounds: {label}", file=sys.stderr)
        rows.append([label, *bounds_row(cfg)])
    axes[2].axis("off")
    table = axes[2].table(
        cellText=rows,
        colLabels=[
            "configuration",
            "|G| x [N/s]",
            "|G| z [N/s]",
            "|G| pitch [N m/s]",
            "lift trim [N]",
            "Floquet max |mu|",
        ],
        loc="center",
        cellLoc="left",
        colWidths=[0.3, 0.1, 0.1, 0.12, 0.12, 0.26],
    )
    table.auto_set_font_size(False)
    table.set_fontsize(7)
    table.scale(1, 1.6)
    axes[2].set_title("free-body bounds (guard held at the trim, aerobat bounds) per configuration", fontsize=9)
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)
    plt.close(fig)
    for r in rows:
        print(" | ".join(r))
    return out


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m tools.figures", description=__doc__.split("\n\n")[0])
    p.add_argument("figure", choices=["aero-models"], help="which figure to write")
    p.add_argument("--out", type=Path, help="output file (default: docs/figures/<figure>.png)")
    args = p.parse_args(argv)
    out = args.out or FIGURES / f"{args.figure.replace('-', '_')}.png"
    print(f"wrote {aero_models(out)}")
    return 0


if __name__ == "__main__":
    np.set_printoptions(precision=4)
    sys.exit(main())
