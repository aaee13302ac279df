"""The configuration reference (docs/configuration.md): generated from the schemas, current,
complete, and its stated valid ranges are the ones the validators enforce."""

from __future__ import annotations

import copy
import dataclasses
import math
import re
import tomllib
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any, get_args, get_origin, get_type_hints

import pytest

from aerobat.config import Config, config_from_dict, load_config, preset_text
from aerobat.design.pipeline import DesignSpec
from aerobat.errors import ConfigError
from aerobat.schema import NonZero, Range, SpdInertia, documented
from aerobat.verify.scenario import Scenario, scenario_from_dict, shipped_scenarios
from aerobat.verify.sweep.spec import SweepSpec, shipped_spec_path, spec_from_dict
from tools.reference import (
    DOC_PATH,
    SchemaDocError,
    cross_rule_texts,
    field_docs,
    generate,
    main,
)


@pytest.fixture(scope="module")
def text() -> str:
    return generate()


# --- the committed file -----------------------------------------------------------------


def test_committed_reference_is_generated(text: str) -> None:
    assert DOC_PATH.is_file(), "docs/configuration.md is missing: run `python -m tools.reference`"
    assert DOC_PATH.read_text() == text, "docs/configuration.md is out of date: run `python -m tools.reference`"
    assert generate() == text  # deterministic


def test_check_mode(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "configuration.md"
    assert main(["--check", "--output", str(out)]) == 1
    assert "missing" in capsys.readouterr().err
    assert main(["--output", str(out)]) == 0
    assert main(["--check", "--output", str(out)]) == 0
    out.write_text(out.read_text().replace("| `guard.mass` |", "| `guard.weight` |"))
    assert main(["--check", "--output", str(out)]) == 1
    err = capsys.readouterr().err
    assert "out of date" in err and "python -m tools.reference" in err and "guard.weight" in err


# --- completeness -----------------------------------------------------------------------


def _dataclass_in(tp: Any) -> Any:
    """The dataclass a field's type holds as a table (X, X | None) or array (tuple[X, ...])."""
    if dataclasses.is_dataclass(tp):
        return tp, "."
    args = get_args(tp)
    if get_origin(tp) is tuple and args[1:] == (Ellipsis,) and dataclasses.is_dataclass(args[0]):
        return args[0], "[]."
    if get_origin(tp) is dict:  # a table of values (the sweep's parameters), not of fields
        return None, ""
    for a in args:
        if dataclasses.is_dataclass(a):
            return a, "."
    return None, ""


def schema_fields(cls: type, prefix: str = "") -> list[tuple[str, str, bool]]:
    """(TOML path, doc, is a table) of every field, walked independently of the generator."""
    out = []
    hints = get_type_hints(cls)
    for f in dataclasses.fields(cls):
        path = prefix + f.name
        child, sep = _dataclass_in(hints[f.name])
        out.append((path, f.metadata.get("doc", ""), child is not None and sep == "."))
        if child is not None:
            out += schema_fields(child, path + sep)
    return out


def _sections(text: str) -> dict[str, str]:
    parts = re.split(r"^## \d\. ", text, flags=re.M)
    assert len(parts) == 5, "expected four sections: configuration, scenarios, design spec, sweep spec"
    return {"config": parts[1], "scenario": parts[2], "spec": parts[3], "sweep": parts[4]}


@pytest.mark.parametrize(
    ("schema", "section"), [(Config, "config"), (Scenario, "scenario"), (DesignSpec, "spec"), (SweepSpec, "sweep")]
)
def test_every_schema_field_is_in_the_reference(text: str, schema: type, section: str) -> None:
    body = _sections(text)[section]
    lines = body.splitlines()
    fields_ = schema_fields(schema)
    assert len(fields_) > 8
    flat = section in ("spec", "sweep")  # one table, a row per key (tables too)
    for path, doc, is_table in fields_:
        assert doc, f"{schema.__name__}: {path} has no doc"
        escaped = doc.replace("|", "\\|")
        rows = [ln for ln in lines if ln.startswith(f"| `{path}` |")]
        headings = [ln for ln in lines if ln.startswith(f"### `[{path}]`")]
        if is_table and "." not in path and not flat:  # a top-level table: its heading documents it
            assert len(headings) == 1 and escaped in headings[0], path
        else:
            assert len(rows) == 1, f"{path}: {len(rows)} rows in the {section} section"
            assert rows[0].rstrip(" |").endswith(escaped), path


def test_preset_values_shown(text: str) -> None:
    body = _sections(text)["config"]
    row = next(ln for ln in body.splitlines() if ln.startswith("| `bands[].stiffness` |"))
    assert "`2.5` (each of 4)" in row and "`2.0` (each of 4)" in row  # paper, paper-lumped
    row = next(ln for ln in body.splitlines() if ln.startswith("| `guard.mass` |"))
    cells = [c.strip() for c in row.strip("|").split("|")]
    assert cells[1:6] == ["float", "kg", "> 0", "`0.07`", "="]
    assert load_config().name == "paper" and "| `paper` | `paper-attached` | `paper-lumped` |" in body


# --- a field without documentation --------------------------------------------------------


@dataclass(frozen=True)
class _Documented:
    a: float = documented("a length", "m", Range(0, lo_open=True), default=1.0)


@dataclass(frozen=True)
class _Undocumented:
    a: float = documented("a length", "m", Range(0, lo_open=True), default=1.0)
    b: float = 2.0


@dataclass(frozen=True)
class _EmptyDoc:
    a: float = documented("  ", "m", default=1.0)


@dataclass(frozen=True)
class _Outer:
    inner: _Undocumented = field(default_factory=_Undocumented, metadata={"doc": "a table"})
    items: tuple[_Documented, ...] = field(default=(), metadata={"doc": "an array of tables"})


@dataclass(frozen=True)
class _OuterOk:
    inner: _Documented = field(default_factory=_Documented, metadata={"doc": "a table"})
    items: tuple[_Documented, ...] = field(default=(), metadata={"doc": "an array of tables"})


@dataclass(frozen=True)
class _BadCheck:
    a: float = field(default=1.0, metadata={"doc": "a length", "unit": "m", "rules": ("prime",)})


@dataclass(frozen=True)
class _TextCheck:
    a: float = field(default=1.0, metadata={"doc": "a length", "unit": "m", "check": "> 0"})


def test_field_without_doc_raises() -> None:
    rows = field_docs(_Documented)
    assert [(r.path, r.type, r.unit, r.rule, r.doc) for r in rows] == [("a", "float", "m", "> 0", "a length")]
    with pytest.raises(SchemaDocError, match=r"_Undocumented\.b .*'b'.*no 'doc'"):
        field_docs(_Undocumented)
    with pytest.raises(SchemaDocError, match=r"_EmptyDoc\.a"):
        field_docs(_EmptyDoc)
    with pytest.raises(SchemaDocError, match=r"'inner\.b'"):  # nested tables are walked too
        field_docs(_Outer)
    assert [r.path for r in field_docs(_OuterOk)] == ["inner", "inner.a", "items", "items[].a"]
    with pytest.raises(SchemaDocError, match="prime"):  # a rule that is not a Rule object
        field_docs(_BadCheck)
    with pytest.raises(SchemaDocError, match=r"'> 0'.*not Rule objects"):  # a rule stated only as text
        field_docs(_TextCheck)


# --- the stated ranges are the validators' ---------------------------------------------------

_NUM = r"-?\d+(?:\.\d+)?(?:e-?\d+)?"
#: rule texts that are not numeric bounds: checked by their own tests (tests/core/test_schema.py
#: for the rule objects, the cross-rule cases below) or any value of the type
_TEXT_RULES = {
    "",
    "any string",
    NonZero().text(),
    SpdInertia().text(),
    "a shipped scenario or a TOML file",
    "the parameters listed below",
}
#: the texts of the rules over several fields (each tested by the cross-rule cases below)
_CROSS_TEXTS = {
    t for schema in (Config, Scenario, DesignSpec, SweepSpec) for ts in cross_rule_texts(schema).values() for t in ts
}


@dataclass
class _Rule:
    bounds: list[tuple[str, float]]
    choices: list[str] | None = None
    finite: bool = False
    length: int | None = None
    complete: bool = True  # every part understood (then an inside value can be made)


def parse_rule(rule: str) -> _Rule:
    out = _Rule([])
    for text in sorted(_CROSS_TEXTS, key=len, reverse=True):  # the cross rules follow "; "
        if rule.endswith(text):
            rule, out.complete = rule[: -len(text)].removesuffix("; "), False
    for part in rule.split(" and "):
        if m := re.fullmatch(rf"(>=|>|<=|<) ({_NUM})", part):
            out.bounds.append((m[1], float(m[2])))
        elif m := re.fullmatch(rf"([\[(])({_NUM}), ({_NUM})([\])])", part):
            out.bounds += [(">=" if m[1] == "[" else ">", float(m[2])), ("<=" if m[4] == "]" else "<", float(m[3]))]
        elif m := re.fullmatch(r"one of (.+)", part):
            out.choices = m[1].split(", ")
        elif m := re.fullmatch(r"(\d+) entries", part):
            out.length = int(m[1])
        elif part == "finite":
            out.finite = True
        else:
            assert part in _TEXT_RULES, f"rule {rule!r}: part {part!r} is neither a bound nor a known text rule"
            out.complete = out.complete and part in ("", "any string")
    return out


def _outside(rule: _Rule, integer: bool) -> list[Any]:
    vals: list[Any] = []
    for op, b in rule.bounds:
        eps = 1 if integer else 1e-6 * max(1.0, abs(b))
        v = {">": b, ">=": b - eps, "<": b, "<=": b + eps}[op]
        vals.append(int(v) if integer else v)
    if rule.choices is not None:
        vals.append("no-such-choice")
    if rule.finite:
        vals.append(math.inf)
    if rule.length is not None:
        vals += [[0.0] * (rule.length - 1), [0.0] * (rule.length + 1)]
    return vals


def _inside(rule: _Rule, integer: bool) -> list[Any]:
    if not rule.complete:
        return []
    if rule.choices is not None:
        return list(rule.choices)
    if rule.length is not None:
        return [[0.0] * rule.length]
    lo = max((b for op, b in rule.bounds if op[0] == ">"), default=None)
    hi = min((b for op, b in rule.bounds if op[0] == "<"), default=None)
    vals = [b for op, b in rule.bounds if op in (">=", "<=")]  # closed bounds belong
    for op, b in rule.bounds:  # and values just inside open ones (a stated range wider than the real one fails)
        eps = 1 if integer else 1e-6 * max(1.0, abs(b))
        if op in (">", "<"):
            vals.append(b + eps if op == ">" else b - eps)
    if lo is not None and hi is not None:
        vals.append((lo + hi) / 2)
    elif lo is not None:
        vals.append(lo + 0.5)
    elif hi is not None:
        vals.append(hi - 0.5)
    return [round(v) if integer else v for v in vals]


def _set(raw: dict[str, Any], path: str, value: Any) -> None:
    """Set TOML ``path`` (``a[].b``: in the first entry) in a parsed file."""
    *head, last = path.split(".")
    node: Any = raw
    for tok in head:
        node = node[tok[:-2]][0] if tok.endswith("[]") else node.setdefault(tok, {})
    node[last] = value


def _error_pattern(path: str) -> str:
    """The path in an error message: ``a[].b`` as ``a[3].b``."""
    return re.escape(path).replace(r"\[\]\.", r"\[\d+\].*")


def _vector(rule_value: Any, tp_name: str) -> Any:
    """A scalar test value as a value of the field's type: ``[v, 0, 0]`` for "3 floats",
    ``[v]`` for an array of strings."""
    if isinstance(rule_value, list):
        return rule_value
    if tp_name == "array of strings":
        return [rule_value]
    m = re.fullmatch(r"(\d+) floats", tp_name)
    return [rule_value] + [0.0] * (int(m[1]) - 1) if m else rule_value


def _config_case(path: str, value: Any) -> None:
    raw = tomllib.loads(preset_text(load_config().name))
    _set(raw, path, value)
    config_from_dict(raw)


def _scenario_case(path: str, value: Any) -> None:
    """``path`` set in a shipped scenario that has its table (else ``hover``), with
    settle_time 0 so that a short duration is valid on its own."""
    folder = resources.files("aerobat.scenarios")
    top = path.split(".")[0].split("[")[0]
    raws = {s: tomllib.loads(folder.joinpath(f"{s}.toml").read_text()) for s in shipped_scenarios()}
    raw = copy.deepcopy(next((r for r in raws.values() if top in r and path != top), raws["hover"]))
    raw["settle_time"] = 0.0
    _set(raw, path, value)
    scenario_from_dict(raw, "test")


def _spec_case(path: str, value: Any) -> None:
    """``path`` set, with a decay small enough for any valid sample_time and radius_factor,
    and no integral action (whose rate must stay below sqrt(2) x position_bandwidth) unless
    it is the field tested, then with a position bandwidth above any valid rate."""
    base: dict[str, Any] = {"decay": 1e-4, "integral_rate": 0.0}
    if path == "integral_rate":
        base["position_bandwidth"] = 1e9
    DesignSpec(**(base | {path: value}))


def _sweep_case(path: str, value: Any) -> None:
    """``path`` set in the shipped sweep spec."""
    raw = tomllib.loads(shipped_spec_path().read_text())
    _set(raw, path, value)
    spec_from_dict(raw)


def test_zero_sample_time_is_a_config_error() -> None:
    """It divided by sample_time before reporting it out of range (ZeroDivisionError)."""
    with pytest.raises(ConfigError, match=r"sample_time = 0\.0"):
        DesignSpec(sample_time=0.0)


@pytest.mark.parametrize(
    ("schema", "case"),
    [(Config, _config_case), (Scenario, _scenario_case), (DesignSpec, _spec_case), (SweepSpec, _sweep_case)],
    ids=["config", "scenario", "spec", "sweep"],
)
def test_stated_ranges_are_enforced(schema: type, case: Any) -> None:
    checked = 0
    for r in field_docs(schema):
        if r.kind != "value":
            continue
        parsed = parse_rule(r.rule)
        integer = r.type == "int"
        pattern = _error_pattern(r.path)
        for v in _outside(parsed, integer):
            with pytest.raises(ConfigError, match=pattern):
                case(r.path, _vector(v, r.type))
            checked += 1
        for v in _inside(parsed, integer):
            case(r.path, _vector(v, r.type))  # accepted
            checked += 1
    assert checked >= 10


def _first(table: str, key: str, value: Any) -> Any:
    return lambda r: r[table][0].__setitem__(key, value(r) if callable(value) else value)


#: one violation of each rule that is not a bound on one value (the cross-field rules and the
#: rules on arrays of tables), by the path the reference states it at, and a value that meets it
_CROSS_CASES: dict[str, tuple[Any, Any]] = {
    "bands": (lambda r: r.__setitem__("bands", []), None),
    "thrusters": (lambda r: r.__setitem__("thrusters", []), None),
    "thrusters[].name": (
        lambda r: r["thrusters"][1].__setitem__("name", r["thrusters"][0]["name"]),
        lambda r: r["thrusters"][1].__setitem__("name", "lift-2"),
    ),
    "thrusters[].f_min": (
        lambda r: r["thrusters"][0].__setitem__("f_min", r["thrusters"][0]["f_max"] + 0.01),
        lambda r: r["thrusters"][0].__setitem__("f_min", r["thrusters"][0]["f_max"]),
    ),
    "wing.shoulder": (
        lambda r: r["wing"].__setitem__("shoulder", [0.0, -0.001, 0.0]),
        lambda r: r["wing"].__setitem__("shoulder", [0.0, 0.0, 0.0]),
    ),
    "aero.wagner_psi1": (
        lambda r: r["aero"].__setitem__("wagner_psi1", 1.0 - r["aero"]["wagner_psi2"]),
        lambda r: r["aero"].__setitem__("wagner_psi1", 0.99 - r["aero"]["wagner_psi2"]),
    ),
}

#: the same for the scenarios (on the shipped ``step``), the design spec (on the defaults:
#: radius_factor 0.2 / sample_time 0.002 s = 100 1/s) and the sweep spec (on the shipped
#: default.toml, whose scenario ``hover`` settles at 3 s)
_OTHER_CROSS_CASES: dict[tuple[type, str], tuple[Any, Any]] = {
    (Scenario, "settle_time"): (lambda r: r.update(settle_time=20.0), lambda r: r.update(settle_time=19.9)),
    (Scenario, "reference_steps[].time"): (
        _first("reference_steps", "time", 20.0),
        _first("reference_steps", "time", 19.9),
    ),
    (DesignSpec, "decay"): (lambda r: r.update(decay=100.0), lambda r: r.update(decay=99.9)),
    # K_i < K_d K_p (Routh) with K_d = sqrt(2) w: on the default w = 3 rad/s, rates below 4.243 1/s
    (DesignSpec, "integral_rate"): (lambda r: r.update(integral_rate=4.25), lambda r: r.update(integral_rate=4.24)),
    (SweepSpec, "duration"): (lambda r: r.update(duration=3.0), lambda r: r.update(duration=3.01)),
    (SweepSpec, "degradation.scale"): (
        lambda r: r["degradation"].update(scale=[0.8, 0.7]),
        lambda r: r["degradation"].update(scale=[0.8, 0.8]),
    ),
}


def _special_rules(schema: type) -> set[str]:
    """Paths with a cross rule, or with a rule on an array of tables."""
    return set(cross_rule_texts(schema)) | {r.path for r in field_docs(schema) if r.kind != "value" and r.rule}


def test_cross_field_rules_are_enforced() -> None:
    assert set(_CROSS_CASES) == _special_rules(Config), "a cross-field rule in the reference without a test case"
    for path, (bad, good) in _CROSS_CASES.items():
        raw = tomllib.loads(preset_text("paper"))
        bad(raw)
        with pytest.raises(ConfigError, match=_error_pattern(path)):
            config_from_dict(raw)
        if good is not None:
            raw = tomllib.loads(preset_text("paper"))
            good(raw)
            config_from_dict(raw)


def _load(schema: type, raw: dict[str, Any]) -> None:
    if schema is Scenario:
        scenario_from_dict(raw, "step")
    elif schema is DesignSpec:
        DesignSpec(**raw)
    else:
        spec_from_dict(raw)


def _base(schema: type) -> dict[str, Any]:
    if schema is Scenario:
        return tomllib.loads(resources.files("aerobat.scenarios").joinpath("step.toml").read_text())
    if schema is DesignSpec:
        return {}
    return tomllib.loads(shipped_spec_path().read_text())


@pytest.mark.parametrize("schema", [Scenario, DesignSpec, SweepSpec], ids=["scenario", "spec", "sweep"])
def test_cross_field_rules_of_the_other_files_are_enforced(schema: type) -> None:
    cases = {path: c for (s, path), c in _OTHER_CROSS_CASES.items() if s is schema}
    assert set(cases) == _special_rules(schema), "a cross-field rule in the reference without a test case"
    for path, (bad, good) in cases.items():
        raw = _base(schema)
        bad(raw)
        with pytest.raises(ConfigError, match=_error_pattern(path)):
            _load(schema, raw)
        raw = _base(schema)
        good(raw)
        _load(schema, raw)
