"""The ``spec`` table of bounds.json and design.json: the :class:`~aerobat.design.spec.DesignSpec`
the artefact was made with, every field."""

from __future__ import annotations

import warnings
from dataclasses import asdict, fields
from typing import Any

from aerobat.design.artefacts.fields import Fields
from aerobat.design.spec import DesignSpec
from aerobat.errors import ArtefactError, ConfigError


class FilledInWarning(UserWarning):
    """A bounds.json or design.json written before some of the spec's fields: they were
    filled in (:data:`ADDED_FIELDS`), the warning names them."""


_DEFAULT = DesignSpec()

#: the spec's fields added to schema_version 1 after its layout was fixed, in the spec's
#: order; a file written before one reads as today's default for it, but for those of
#: :data:`IMPLIED`
_ADDED = (
    "law_g",
    "law_g_uncovered",
    "rate_envelope",
    "acceleration_envelope",
    "integral_rate",
    "integral_band",
    "integral_limit",
    "swing_damping_roll",
    "swing_damping_pitch",
    "swing_damping_yaw",
    "swing_rate_bandwidth",
    "position_range",
    "rate_limit_position",
    "rate_limit_attitude",
    "innovation_limit_position",
    "innovation_limit_attitude",
    "filtered_compensation",
    "dt_max_factor",
    "soft_force_weight",
)
#: the added fields whose value in a file written before them is not today's default: the
#: law of those files evaluated the exact g and had no integral action and no swing damper
IMPLIED: dict[str, Any] = {
    "law_g": "exact",
    "law_g_uncovered": "exact",
    "integral_rate": 0.0,
    "swing_damping_roll": 0.0,
    "swing_damping_pitch": 0.0,
    "swing_damping_yaw": 0.0,
}
#: every added field and the value a file written before it implies (docs/design.md,
#: "Pipeline and artefacts")
ADDED_FIELDS: dict[str, Any] = {k: IMPLIED.get(k, getattr(_DEFAULT, k)) for k in _ADDED}


def spec_to_json(spec: DesignSpec) -> dict[str, Any]:
    """The ``spec`` table: every field, arrays as JSON lists."""
    return {k: list(v) if isinstance(v, tuple) else v for k, v in asdict(spec).items()}


def spec_from_json(f: Fields) -> DesignSpec:
    """The spec of the table ``f``; its ranges are checked as a spec file's are. A field of
    :data:`ADDED_FIELDS` that the file does not have takes the value it implies, with a
    :class:`FilledInWarning` naming the fields filled in."""
    raw = {}
    filled = []
    for fld in fields(DesignSpec):
        if fld.name in ADDED_FIELDS and fld.name not in f.data:
            raw[fld.name] = ADDED_FIELDS[fld.name]
            filled.append(fld.name)
            continue
        if fld.type in ("tuple[str, ...]", tuple[str, ...]):
            raw[fld.name] = f.texts(fld.name)
        elif fld.type in ("str", str):
            raw[fld.name] = f.text(fld.name)
        elif str(fld.type).startswith("tuple"):
            raw[fld.name] = tuple(f.numbers(fld.name, 3))
        else:
            raw[fld.name] = f.number(fld.name)
    f.finish()
    try:
        spec = DesignSpec(**raw)
    except ConfigError as exc:
        raise ArtefactError(f"{f.source}: " + "; ".join(f"{f.path}.{p}" for p in exc.problems)) from None
    if filled:
        values = ", ".join(f"{k} = {ADDED_FIELDS[k]!r}" for k in filled)
        warnings.warn(
            f"{f.source}: written before {len(filled)} fields of its {f.path} table, which read as {values}",
            FilledInWarning,
            stacklevel=2,
        )
    return spec
