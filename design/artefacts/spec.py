"""The ``spec`` table of bounds.json and design.json: the :class:`~aerobat.design.spec.DesignSpec`
the artefact was made with, every field."""

from __future__ import annotations

from dataclasses import asdict, fields
from typing import Any

from aerobat.design.artefacts.fields import Fields
from aerobat.design.spec import DesignSpec
from aerobat.errors import ArtefactError, ConfigError

#: spec fields added to schema_version 1 after its layout was fixed, and the value a file
#: written before them implies: the law of those files evaluated the exact g and had no
#: integral action and no swing damper (docs/design.md, "Pipeline and artefacts")
ADDED_FIELDS: dict[str, Any] = {
    "law_g": "exact",
    "law_g_uncovered": "exact",
    "rate_envelope": (0.2, 0.6, 0.2),
    "acceleration_envelope": (10.0, 30.0, 10.0),
    "integral_rate": 0.0,
    "integral_band": 0.02,
    "integral_limit": 0.05,
    "swing_damping_roll": 0.0,
    "swing_damping_pitch": 0.0,
    "swing_damping_yaw": 0.0,
    "swing_rate_bandwidth": 31.4,
}


def spec_to_json(spec: DesignSpec) -> dict[str, Any]:
    """The ``spec`` table: every field, arrays as JSON lists."""
    return {k: list(v) if isinstance(v, tuple) else v for k, v in asdict(spec).items()}


def spec_from_json(f: Fields) -> DesignSpec:
    """The spec of the table ``f``; its ranges are checked as a spec file's are. A field of
    :data:`ADDED_FIELDS` that the file does not have takes the value it implies."""
    raw = {}
    for fld in fields(DesignSpec):
        if fld.name in ADDED_FIELDS and fld.name not in f.data:
            raw[fld.name] = ADDED_FIELDS[fld.name]
            continue
        if fld.type in ("str", str):
            raw[fld.name] = f.text(fld.name)
        elif str(fld.type).startswith("tuple"):
            raw[fld.name] = tuple(f.numbers(fld.name, 3))
        else:
            raw[fld.name] = f.number(fld.name)
    f.finish()
    try:
        return DesignSpec(**raw)
    except ConfigError as exc:
        raise ArtefactError(f"{f.source}: " + "; ".join(f"{f.path}.{p}" for p in exc.problems)) from None
