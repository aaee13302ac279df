"""The plant x = [q_f; dq_f; xi] with the gait prescribed and the aerodynamics coupled."""

from __future__ import annotations

import json

import numpy as np
import pytest

from aerobat.symbolic import coordinates as co
from aerobat.symbolic.aero.strips import strip_layout
from aerobat.symbolic.model import derive, save_model
from aerobat.symbolic.plant import full_coordinates
from conftest import random_state


def _state(model, rng):
    q, dq = random_state(rng, 0.5)
    n_xi = model["aero"].size_in(2)[0]
    return np.concatenate([q[co.FREE], dq[co.FREE], rng.normal(0, 0.5, n_xi)])


def test_plant_is_free_dynamics_plus_aero_forces(paper_model) -> None:
    rng = np.random.default_rng(1)
    x, u, t = _state(paper_model, rng), rng.uniform(0, 0.3, 6), 0.037
    dx = np.array(paper_model["plant"](x, u, t)).ravel()
    a, da, dda = (np.array(v).ravel() for v in paper_model["gait"](t))
    nf = len(co.FREE)
    q, dq = np.zeros(14), np.zeros(14)
    q[co.FREE], dq[co.FREE], q[co.WINGS], dq[co.WINGS] = x[:nf], x[nf : 2 * nf], a, da
    out = paper_model["aero"](q, dq, x[2 * nf :])
    Q = np.array(out[1]).ravel()
    assert np.allclose(np.array(paper_model["aero_forces"](x, t)).ravel(), Q, rtol=1e-12, atol=1e-15)
    ddq_f = np.array(paper_model["free_dynamics_ext"](q, dq, u, dda, Q)).ravel()
    assert np.allclose(dx[:nf], x[nf : 2 * nf]) and np.allclose(dx[nf : 2 * nf], ddq_f, rtol=1e-12, atol=1e-12)
    assert np.allclose(dx[2 * nf :], np.array(out[0]).ravel(), rtol=1e-12, atol=1e-12)


def test_generalized_aero_force_does_the_strips_work(paper_model) -> None:
    """Virtual power: Q_aero . dq = sum_i F_i . v_i (F_i at the strip points)."""
    import casadi as ca

    from aerobat.symbolic.aero.select import make_strip_model
    from aerobat.symbolic.aero.strips import strip_kinematics
    from aerobat.symbolic.kinematics import build_tree

    cfg = paper_model.config
    tree, strips = build_tree(cfg), strip_layout(cfg)
    model = make_strip_model(cfg, strips)
    q, dq = ca.SX.sym("q", 14), ca.SX.sym("dq", 14)
    xi = ca.SX.sym("xi", model.n_states)
    kin = strip_kinematics(tree, strips, q, dq)
    ev = model.evaluate(kin, xi)
    power = sum(ca.dot(f, -v) for f, v in zip(ev.forces, kin.v_rel, strict=True))  # v_point = -v_rel in still air
    fp = ca.Function("p", [q, dq, xi], [power])
    rng = np.random.default_rng(3)
    for _ in range(3):
        qn, dqn = random_state(rng)
        z = rng.normal(size=model.n_states)
        Q = np.array(paper_model["aero"](qn, dqn, z)[1]).ravel()
        assert float(Q @ dqn) == pytest.approx(float(fp(qn, dqn, z)), rel=1e-10)


def test_plant_without_aero_is_the_rigid_model(paper_config) -> None:
    cfg = paper_config.with_aero(model="none")
    m = derive(cfg)
    rng = np.random.default_rng(2)
    x = _state(m, rng)
    assert x.size == 24
    t = 0.01
    g = m["gait"](t)
    q, dq = (np.array(v).ravel() for v in full_coordinates(x, [np.array(v).ravel() for v in g]))
    ddq_f = np.array(m.free_dynamics(q, dq, np.zeros(6), np.array(g[2]).ravel())).ravel()
    assert np.allclose(np.array(m["plant"](x, np.zeros(6), t)).ravel()[12:24], ddq_f, rtol=1e-12, atol=1e-12)


def test_plant_state_table_in_model_json(paper_model, tmp_path) -> None:
    meta = json.loads((save_model(paper_model, tmp_path) / "model.json").read_text())
    rows = meta["plant_state"]
    n = paper_model["plant"].size_in(0)[0]
    assert len(rows) == n == 24 + 2 * len(strip_layout(paper_model.config))
    assert rows[0]["name"] == "guard_x" and rows[12]["name"] == "d_guard_x" and rows[24]["name"] == "z1_strip0"
    assert meta["aero"]["model"] == "separated" and len(meta["aero"]["strips"]) == 16
