"""An independent second derivation: Pinocchio's numeric CRBA/RNEA on the same tree
(docs/design.md, "What the tests show"). Agreement to 1e-10 relative at random states, D
and H (with gravity and the band forces through Pinocchio's frame Jacobians), on the presets'
rigid trees (without the strips' added mass, which Pinocchio's rigid bodies cannot carry:
its second derivation is the Lagrangian's definition, tests/symbolic/test_added_mass.py)."""

from __future__ import annotations

import numpy as np
import pytest

from aerobat.symbolic.crosscheck import pinocchio_tree
from conftest import random_state


@pytest.mark.parametrize("preset_model", ["rigid_paper_model", "rigid_lumped_model"])
def test_pinocchio_agrees_on_D_and_H(request, preset_model: str) -> None:
    model = request.getfixturevalue(preset_model)
    pt = pinocchio_tree(model.config)
    rng = np.random.default_rng(42)
    for _ in range(20):
        q, dq = random_state(rng)
        D1, D2 = np.array(model.mass_matrix(q)), pt.mass_matrix(q)
        H1, H2 = np.array(model.bias_forces(q, dq)).ravel(), pt.bias_forces(q, dq)
        assert np.abs(D1 - D2).max() <= 1e-10 * np.abs(D1).max()
        assert np.abs(H1 - H2).max() <= 1e-10 * np.abs(H1).max()


def test_pinocchio_sees_a_different_model_when_parameters_differ(rigid_paper_model, rigid_lumped_model) -> None:
    """The check can fail: the two presets' band forces differ in Pinocchio too."""
    pt = pinocchio_tree(rigid_lumped_model.config)
    q, dq = random_state(np.random.default_rng(1))
    H1 = np.array(rigid_paper_model.bias_forces(q, dq)).ravel()
    assert np.abs(H1 - pt.bias_forces(q, dq)).max() > 1e-6
