"""The wings' damping of Aerobat's body (symbolic/aero/body_damping.py; docs/aerodynamics.md,
"Span coupling at high incidence").

A flapping wing damps a rotation and a translation of the body it is on: flapping
counter-torque and counter-force, predicted by quasi-steady blade elements and measured on
animals and robotic wings (Hedrick, Cheng & Deng, Science 324, 2009, "Wingbeat time and the
scaling of passive rotational damping in flapping flight"; Cheng & Deng, IEEE Transactions
on Robotics 27, 2011, "Translational and rotational damping of flapping flight and its
dynamics and stability at hovering"). The reference is the blade-element closed form
c_k = rho C_N sum A |u_n| (dp/dq_k . n)^2 on the wing corners, computed without the strip
models; each strip model's own damping is measured from its cycle-mean generalized force
under a small body rate.
"""

from __future__ import annotations

import numpy as np
import pytest

from aerobat.symbolic import coordinates as co
from aerobat.symbolic.aero.body_damping import AXES, blade_element_damping, body_damping, strip_model_damping
from aerobat.symbolic.aero.models import dickinson_coefficients
from aerobat.symbolic.model import derive

pytestmark = pytest.mark.slow

#: the issue's band, and the project's target: the model within 0.5-2x of the blade elements
BAND = (0.5, 2.0)
ROTATING = [AXES.index(n) for n in ("body_y", "body_z", "body_roll", "body_pitch", "body_yaw")]


@pytest.fixture(scope="module")
def default_damping(paper_model):
    return body_damping(paper_model)


def test_the_default_model_damps_every_body_axis_as_blade_elements_do(default_damping) -> None:
    """The default (separated, fading span coupling, added mass): every axis that the
    normal forces reach within 0.5-2x of the reference with the model's own C_N; body roll,
    the flap axis and so the largest counter-torque, within 10 %."""
    d = default_damping
    assert np.all(d.blade_element >= 0.0)  # a sum of squares times |u_n|
    for k in ROTATING:
        assert BAND[0] <= d.ratio[k] <= BAND[1], (AXES[k], d.ratio[k])
    assert d.ratio[AXES.index("body_roll")] == pytest.approx(1.0, abs=0.1)
    # the wings flap about body x and their normals stay perpendicular to it: no damping along x
    x = AXES.index("body_x")
    assert d.blade_element[x] == 0.0 and abs(d.strip_model[x]) < 1e-9


def test_the_reference_is_the_quasi_steady_models_damping_at_its_broadside_coefficient(paper_config) -> None:
    """Second derivation of the reference: the quasi-steady blade elements of Dickinson et
    al. (1999) on the strips, at the gait's 90 deg incidence, are the normal force
    1/2 rho C_D(90 deg) A U^2 along the relative velocity: on the axes whose strip velocity is
    along the normal (the flap's, y, z and roll) the model's damping is the reference's with
    C_N = C_D(90 deg) = 3.46 (their fit), to the discretisation (20 elements against 8 strips
    a wing: 2 %)."""
    model = derive(paper_config.with_aero(model="quasi_steady", added_mass=False))
    C_D90 = float(dickinson_coefficients(90.0)[1])
    ref = blade_element_damping(model, C_D90)
    measured = strip_model_damping(model)
    for name in ("body_y", "body_z", "body_roll"):
        k = AXES.index(name)
        assert measured[k] == pytest.approx(ref[k], rel=0.02), name


def test_without_the_lag_the_model_is_the_reference_on_every_axis(paper_config) -> None:
    """Wagner's lag off (psi_1 = psi_2 = 0): at the gait's broadside incidence (span coupling
    near 0) the separated strip is the quasi-steady normal force 1/2 rho (eta K_v) A u_n|u_n|
    (Gamma = pi c u_n, the |u_t| term small), so its damping is the reference's on every axis
    (measured 1.00-1.02): what remains between them with the lag on (0.78-1.00) is the lag."""
    model = derive(paper_config.with_aero(wagner_psi1=0.0, wagner_psi2=0.0))
    d = body_damping(model)
    for k in ROTATING:
        assert d.ratio[k] == pytest.approx(1.0, abs=0.03), AXES[k]


def test_the_planar_span_coupling_cancels_the_roll_damping(paper_config) -> None:
    """The model before the fade (Prandtl's straight line at every incidence) takes the
    roll damping below the band (it measured negative: the downwash reverses the circulation
    against its own normal-wash on a quarter of the strip samples); pitch stays in the band."""
    d = body_damping(derive(paper_config.with_aero(span_coupling="planar")))
    assert d.ratio[AXES.index("body_roll")] < BAND[0]
    assert BAND[0] <= d.ratio[AXES.index("body_pitch")] <= BAND[1]


def test_the_damping_rate_and_its_record(default_damping) -> None:
    d = default_damping
    rec = d.to_json()
    assert rec["axes"] == list(AXES) == [co.NAMES[i] for i in co.index_set("body")]
    assert np.allclose(rec["rate"], d.strip_model / d.body_inertia)
    # the roll inertia with the wings is a few 1e-5 kg m^2: the rate is of order 1/s
    assert 0.5 < d.rate[AXES.index("body_roll")] < 10.0
    assert "body_roll" in d.table() and f"{d.broadside_coefficient:.2f}" in d.table()
