"""The plant state's table (aerobat.symbolic.state): its blocks and rows agree with the
coordinate table and with model.json's ``plant_state``, and pack/unpack are inverse on
NumPy and CasADi alike."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from aerobat.symbolic import coordinates as co
from aerobat.symbolic import state as st


def test_the_rows_follow_the_coordinate_table() -> None:
    rows = st.table(4)
    assert len(rows) == st.size(4) == 2 * len(co.FREE) + 4
    for i in co.FREE:
        assert rows[st.q_row(i)]["name"] == co.NAMES[i]
        assert rows[st.dq_row(i)]["name"] == f"d_{co.NAMES[i]}"
    assert [rows[r]["name"] for r in st.GUARD_Q] == list(co.GUARD_NAMES)
    assert [rows[r]["name"] for r in st.BODY_DQ] == [f"d_{co.NAMES[i]}" for i in co.BODY]
    assert st.GUARD_Q == co.GUARD_IN_FREE
    assert rows[st.XI_START]["name"] == "z1_strip0" and rows[-1]["name"] == "z2_strip1"


def test_pack_and_unpack_are_inverse() -> None:
    rng = np.random.default_rng(0)
    q_f, dq_f, xi = rng.normal(size=st.NF), rng.normal(size=st.NF), rng.normal(size=6)
    x = st.pack(q_f, dq_f, xi)
    assert isinstance(x, np.ndarray) and x.shape == (st.size(6),)
    for a, b in zip(st.unpack(x), (q_f, dq_f, xi), strict=True):
        assert np.array_equal(a, b)
    assert st.pack(q_f, dq_f).shape == (st.size(0),)
    sym = st.pack(ca.SX.sym("q", st.NF), ca.SX.sym("dq", st.NF), ca.SX.sym("xi", 2))
    assert isinstance(sym, ca.SX) and sym.shape == (st.size(2), 1)
    with pytest.raises(ValueError, match="a plant state has at least"):
        st.unpack(np.zeros(5))


def test_pack_free_places_the_guard_and_the_body() -> None:
    rng = np.random.default_rng(1)
    gq, gdq, bq, bdq = (rng.normal(size=6) for _ in range(4))
    x = st.pack_free(gq, gdq, bq, bdq, np.ones(2))
    assert np.array_equal(x[st.GUARD_Q], gq) and np.array_equal(x[st.GUARD_DQ], gdq)
    assert np.array_equal(x[st.BODY_Q], bq) and np.array_equal(x[st.BODY_DQ], bdq)
    assert np.array_equal(x[st.XI_START :], np.ones(2))
    sym = st.pack_free(ca.SX.sym("g", 6), np.zeros(6), ca.SX.sym("b", 6), np.zeros(6))
    assert isinstance(sym, ca.SX) and sym.shape == (st.size(0), 1)
