"""The ctypes mirror of the component's state (codegen/abi.py), sized from its manifest."""

from __future__ import annotations

import ctypes
import json
from pathlib import Path

import pytest

from aerobat.codegen.abi import c_state, component_sizes
from aerobat.errors import ArtefactError


def test_state_struct_is_sized_by_the_component(tmp_path: Path) -> None:
    """xhat (nx floats), u (nu floats), status (uint32): 4 (nx + nu + 1) bytes, no padding."""
    (tmp_path / "manifest.json").write_text(json.dumps({"nx": 24, "nu": 4}))
    nx, nu = component_sizes(tmp_path)
    assert (nx, nu) == (24, 4)
    State = c_state(nx, nu)
    assert ctypes.sizeof(State) == 4 * (24 + 4 + 1)
    assert len(State().u) == 4 and len(State().xhat) == 24
    assert ctypes.sizeof(c_state(24, 6)) == 4 * (24 + 6 + 1)


def test_a_component_without_sizes_is_an_artefact_error(tmp_path: Path) -> None:
    with pytest.raises(ArtefactError, match=r"manifest\.json: no nx and nu"):
        component_sizes(tmp_path)
    (tmp_path / "manifest.json").write_text(json.dumps({"nx": 24, "nu": 0}))
    with pytest.raises(ArtefactError, match="nu = 0: must be integers >= 1"):
        component_sizes(tmp_path)
