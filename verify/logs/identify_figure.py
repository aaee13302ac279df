"""identify.png: what :func:`aerobat.verify.logs.identify.identify` found, against the model."""

from __future__ import annotations

from pathlib import Path
from typing import Protocol

import numpy as np

from aerobat.design.artefacts import Bounds
from aerobat.symbolic import coordinates as co
from aerobat.verify.scenario import AXES

#: units of x_3 and G per channel
X3_UNITS = tuple("N" if co.guard_is_position(j) else "N m" for j in range(co.NG))


class Identified(Protocol):
    """What the figure draws of an :class:`aerobat.verify.logs.identify.Identification`
    (its fields of the same names)."""

    @property
    def t(self) -> np.ndarray: ...
    @property
    def window(self) -> np.ndarray: ...
    @property
    def x3(self) -> np.ndarray: ...
    @property
    def x3_sigma(self) -> np.ndarray: ...
    @property
    def observer_x3(self) -> np.ndarray | None: ...
    @property
    def model_x3(self) -> np.ndarray: ...
    @property
    def G(self) -> np.ndarray: ...
    @property
    def model_G(self) -> np.ndarray: ...
    @property
    def bounds(self) -> Bounds: ...
    @property
    def model_G_bar(self) -> np.ndarray: ...
    @property
    def gait_frequency(self) -> float: ...


def identify_figure(ident: Identified, path: Path) -> Path:
    """identify.png: per channel x_3 (smoothed with its band, the observer's, the model's
    mean), |G| against the model's and the measured G_bar, and the spectrum of G with the
    wingbeat harmonics."""
    from matplotlib.figure import Figure
    from scipy.signal import welch

    t, w = ident.t, ident.window
    fig = Figure(figsize=(15, 16))
    ax = fig.subplots(co.NG, 3)
    dt = float(np.median(np.diff(t)))
    for j in range(co.NG):
        a = ax[j, 0]
        lo, hi = ident.x3[:, j] - 2 * ident.x3_sigma[:, j], ident.x3[:, j] + 2 * ident.x3_sigma[:, j]
        a.fill_between(t, lo, hi, color="C0", alpha=0.25, lw=0)
        a.plot(t, ident.x3[:, j], "C0", lw=0.7, label="smoothed (2 sigma)")
        if ident.observer_x3 is not None:
            a.plot(t, ident.observer_x3[:, j], "C1", lw=0.6, label="onboard observer")
        a.plot(t, ident.model_x3[:, j], "k--", lw=0.6, label="model along the motion")
        a.set_ylabel(f"x3 {AXES[j]} [{X3_UNITS[j]}]")
        a = ax[j, 1]
        a.plot(t[w], np.abs(ident.model_G[w, j]), color="0.6", lw=0.5, label="|G| model along the motion")
        a.plot(t[w], np.abs(ident.G[w, j]), "C0", lw=0.6, label="|G| smoothed")
        a.axhline(ident.bounds.design_G_bar[j], color="C3", lw=1.0, label="measured G_bar")
        a.axhline(ident.model_G_bar[j], color="k", ls="--", lw=1.0, label="model G_bar")
        a.set_ylabel(f"|G| {AXES[j]} [{X3_UNITS[j]}/s]")
        a = ax[j, 2]
        f, P = welch(ident.G[w, j], fs=1.0 / dt, nperseg=min(int(w.sum()), 1024))
        a.semilogy(f[1:], P[1:], "C0", lw=0.8)
        top = min(float(f[-1]), 10.5 * ident.gait_frequency)  # the first ten harmonics
        for m in range(1, int(top / ident.gait_frequency) + 1):
            a.axvline(m * ident.gait_frequency, color="grey", lw=0.6, ls=":")
        a.set_xlim(0.0, top)
        a.set_ylabel(f"PSD of G {AXES[j]}")
        for b in ax[j]:
            b.grid(alpha=0.3)
    ax[0, 0].legend(fontsize=7)
    ax[0, 1].legend(fontsize=7)
    ax[0, 2].set_title(f"spectrum; dotted: wingbeat harmonics of {ident.gait_frequency:g} Hz")
    ax[-1, 0].set_xlabel("t [s]")
    ax[-1, 1].set_xlabel("t [s]")
    ax[-1, 2].set_xlabel("f [Hz]")
    fig.suptitle("identified from the flight log against the model")
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    return path
