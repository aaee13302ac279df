"""The filling of the component's templates (codegen/templates/): a placeholder left
unfilled is an error that names it."""

from __future__ import annotations

import re

import pytest

from aerobat.codegen.esp_idf import PLACEHOLDER, _fill, _template


def test_the_pattern_sees_placeholders_with_digits() -> None:
    assert PLACEHOLDER.findall("@X3@ @XBAR3@ {@TRIM_X3@} @NX@ a@b.c x@2@") == ["@X3@", "@XBAR3@", "@TRIM_X3@", "@NX@"]


@pytest.mark.parametrize("left", ["X3", "XBAR3", "TRIM_X3"])
def test_a_placeholder_left_unfilled_raises_naming_it(left: str) -> None:
    text = _template("aerobat_guard.c.in")
    # every placeholder of the template filled but ``left`` (found here without PLACEHOLDER)
    values = {name: "0" for name in re.findall(r"@(\w+)@", text) if name != left}
    assert len(values) > 10 and re.search(f"@{left}@", text)
    with pytest.raises(ValueError, match=f"unfilled: \\['@{left}@'\\]"):
        _fill(text, values)
