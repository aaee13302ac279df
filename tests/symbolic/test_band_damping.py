"""The rubber's hysteresis as an equivalent viscous damping (symbolic/bands.py)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import quad

from aerobat.config import load_config
from aerobat.symbolic.bands import equivalent_damping


@pytest.mark.parametrize(("k", "eta", "f"), [(2.5, 0.1, 5.5), (2.0, 0.05, 1.0), (8.0, 0.15, 20.0)])
def test_the_dashpot_dissipates_what_the_hysteresis_does(k: float, eta: float, f: float) -> None:
    X = 0.01  # m, amplitude of x = X sin(omega t)
    omega = 2 * np.pi * f
    c = equivalent_damping(k, eta, f)
    # the dashpot's force c xdot times xdot, integrated over one period
    dissipated, _ = quad(lambda t: c * (X * omega * np.cos(omega * t)) ** 2, 0.0, 2 * np.pi / omega)
    # the hysteretic model's loop: pi eta k X^2 (its force eta k |x| in phase with the velocity)
    assert dissipated == pytest.approx(np.pi * eta * k * X**2, rel=1e-10)


def test_the_presets_rubber_at_the_gait_frequency() -> None:
    """docs/model.md, "Band damping": eta = 0.1 (natural rubber, 0.02-0.15) on k = 2.5 N/m at
    5.5 Hz gives 0.1 * 2.5 / (2 pi 5.5) = 7.23e-3 N s/m: the default preset's value (and on
    paper-lumped's k = 2 N/m, 5.79e-3), 28 times below paper-attached's equivalent 0.2."""
    for preset in ("paper", "paper-lumped"):
        cfg = load_config(preset)
        k, f = cfg.bands[0].stiffness, cfg.gait.frequency
        c = equivalent_damping(k, 0.1, f)
        assert all(b.damping == pytest.approx(c, rel=1e-3) and b.lateral_damping == 0.0 for b in cfg.bands)
    assert equivalent_damping(2.5, 0.1, 5.5) == pytest.approx(7.234e-3, rel=1e-3)
    attached = load_config("paper-attached")
    assert attached.bands[0].damping / equivalent_damping(2.5, 0.1, 5.5) == pytest.approx(27.6, rel=1e-2)


def test_bad_input_is_named() -> None:
    with pytest.raises(ValueError, match=r"frequency = 0\.0 Hz"):
        equivalent_damping(2.5, 0.1, 0.0)
