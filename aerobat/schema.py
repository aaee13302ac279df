"""The schemas of the toolbox's TOML files: fields declared as data, and one validator.

A schema is a frozen dataclass whose fields declare, each with :func:`documented`, their
meaning, unit, default and rules (the objects of :mod:`aerobat.rules`, re-exported here:
:class:`Range`, :class:`OneOf`, :class:`Length`, :class:`NonEmpty`, :class:`NonZero`,
:class:`SpdInertia`, :class:`Keys`). A rule over several fields of one table is a small
function registered with :func:`cross_rule`.

:func:`read` walks a schema over parsed TOML and collects *every* problem, each naming
the field's path, the offending value and what would be valid
(``guard.mass = -0.07: must be > 0 kg``), then raises :class:`~aerobat.errors.ConfigError`
listing them all; nothing is built from an invalid file. ``tools/reference.py`` writes the
*valid* column of docs/configuration.md from the same rule objects (:meth:`Rule.text` and
:attr:`CrossRule.text`), so the reference states what the validator enforces.

Field types: ``float`` (a finite number; a TOML integer is accepted, a boolean is not),
``int``, ``bool``, ``str``, arrays of floats (``tuple[float, float, float]`` of a fixed
length, or ``tuple[float, ...]``), arrays of strings (``tuple[str, ...]``), :data:`Mat3`
(3 numbers, its diagonal, or a 3x3 array),
a nested schema (a table), ``X | None`` (an optional value or table), ``tuple[X, ...]`` of
a schema (an array of tables), ``dict[str, X]`` (a table of X, its keys checked by
:class:`Keys`), and any class with a ``from_toml`` class method (which raises
:class:`Invalid`) and a ``toml_type`` text.
"""

from __future__ import annotations

import dataclasses
import difflib
import json
import math
import tomllib
import types
from collections.abc import Mapping
from dataclasses import field
from pathlib import Path
from typing import Any, TypeVar, Union, get_args, get_origin, get_type_hints

from aerobat.errors import ConfigError

# the rule objects, re-exported: a schema imports everything it declares fields with from here
from aerobat.rules import CrossRule as CrossRule
from aerobat.rules import Keys, Rule, cross_rules
from aerobat.rules import Length as Length
from aerobat.rules import NonEmpty as NonEmpty
from aerobat.rules import NonZero as NonZero
from aerobat.rules import OneOf as OneOf
from aerobat.rules import Range as Range
from aerobat.rules import SpdInertia as SpdInertia
from aerobat.rules import cross_rule as cross_rule
from aerobat.rules import inertia_problem as inertia_problem

Vec3 = tuple[float, float, float]
Mat3 = tuple[Vec3, Vec3, Vec3]
T = TypeVar("T")
MISSING: Any = dataclasses.MISSING


def is_number(value: Any) -> bool:
    """An int or a float, not a bool (TOML's and JSON's ``true`` is not 1)."""
    return isinstance(value, int | float) and not isinstance(value, bool)


class Invalid(Exception):
    """A value that cannot be read: what it ``must`` be; ``where`` (e.g. ``.uniform``) and
    ``value`` point below the field when the problem is in a part of it."""

    def __init__(self, must: str, where: str = "", value: Any = MISSING, wrong_type: bool = False) -> None:
        super().__init__(must)
        self.must, self.where, self.value, self.wrong_type = must, where, value, wrong_type


def number(raw: Any) -> float:
    """``raw`` as a finite float (for ``from_toml`` readers); :class:`Invalid` otherwise."""
    if not is_number(raw):
        raise Invalid("must be a number", wrong_type=True)
    if not math.isfinite(raw):
        raise Invalid("must be finite")
    return float(raw)


def expected(rules: tuple[Rule, ...], unit: str) -> str:
    """What else a value must be, appended to the message on a value of the wrong type:
    ``must be a number`` + `` in (0, 0.1) s``."""
    said = " and ".join(r.phrase() for r in rules if not isinstance(r, Keys))
    if said:
        return f" {said}" + (f" {unit}" if unit else "")
    return f" in {unit}" if unit else ""


# --- declaring fields -------------------------------------------------------------------


def documented(
    doc: str,
    unit: str = "",
    rule: Rule | tuple[Rule, ...] = (),
    *,
    default: Any = MISSING,
    default_factory: Any = MISSING,
    default_doc: str = "",
) -> Any:
    """A schema field: its meaning (``doc``), unit, rules (checked in order), default (none:
    the key is required) and, where the default is not a value, how the reference states it."""
    rules = (rule,) if isinstance(rule, Rule) else tuple(rule)
    md = {"doc": doc, "unit": unit, "rules": rules, "default_doc": default_doc}
    if default_factory is not MISSING:
        return field(default_factory=default_factory, metadata=md)
    return field(default=default, metadata=md)


def rules_of(f: dataclasses.Field[Any]) -> tuple[Rule, ...]:
    """A field's rules; TypeError when its metadata holds anything but :class:`Rule` objects."""
    rules = f.metadata.get("rules", ())
    if "check" in f.metadata:
        rules = (f.metadata["check"],)  # a rule written as text: not something the validator applies
    if not all(isinstance(r, Rule) for r in rules):
        raise TypeError(f"field {f.name!r}: {rules!r} are not Rule objects; use documented(doc, unit, Range(...))")
    return tuple(rules)


# --- types ---------------------------------------------------------------------------------


def optional_of(tp: Any) -> Any:
    """X for ``X | None`` (else None)."""
    if get_origin(tp) in (Union, types.UnionType):
        args = [a for a in get_args(tp) if a is not type(None)]
        if len(args) == 1 and len(get_args(tp)) == 2:
            return args[0]
    return None


def array_item(tp: Any) -> Any:
    """X for ``tuple[X, ...]`` (else None)."""
    if get_origin(tp) is tuple and get_args(tp)[1:] == (Ellipsis,):
        return get_args(tp)[0]
    return None


def mapping_of(tp: Any) -> Any:
    """X for ``dict[str, X]`` (else None)."""
    return get_args(tp)[1] if get_origin(tp) is dict and get_args(tp)[:1] == (str,) else None


def is_schema(tp: Any) -> bool:
    """Whether ``tp`` is read as a table (a dataclass without its own ``from_toml``)."""
    return isinstance(tp, type) and dataclasses.is_dataclass(tp) and not hasattr(tp, "from_toml")


def _float_array(tp: Any) -> int | None:
    """n for ``tuple[float, ...n]``, 0 for ``tuple[float, ...]``, None for anything else."""
    args = get_args(tp)
    if get_origin(tp) is not tuple or not args or args[0] is not float:
        return None
    if args[1:] == (Ellipsis,):
        return 0
    return len(args) if all(a is float for a in args) else None


_SCALARS = {float: "float", int: "int", str: "string", bool: "bool"}


def type_name(tp: Any) -> str:
    """How a field's type reads in TOML terms; TypeError for a type the validator cannot read."""
    tp = optional_of(tp) or tp
    if tp in _SCALARS:
        return _SCALARS[tp]
    if tp == Mat3:
        return "3 floats (the diagonal) or a 3x3 array"
    if tp == tuple[str, ...]:
        return "array of strings"
    n = _float_array(tp)
    if n is not None:
        return f"{n} floats" if n else "array of floats"
    if hasattr(tp, "toml_type"):
        return str(tp.toml_type)
    if is_schema(tp) or mapping_of(tp) is not None:
        return "table"
    if is_schema(array_item(tp)):
        return "array of tables"
    raise TypeError(f"type {tp!r}: not a type the schema validator reads")


def valid_text(tp: Any, rules: tuple[Rule, ...]) -> str:
    """The reference's *valid* column for a field of type ``tp`` with ``rules``."""
    if rules:
        return " and ".join(r.text() for r in rules)
    tp = optional_of(tp) or tp
    if tp is float or _float_array(tp) is not None:
        return "finite"
    return "any string" if tp is str else ""


def key_paths(cls: type, prefix: str = "") -> list[str]:
    """The TOML path of every field of schema ``cls`` and of the tables it holds
    (``bands[].stiffness`` below an array of tables), depth first."""
    hints = get_type_hints(cls)
    out = []
    for f in dataclasses.fields(cls):
        tp = optional_of(hints[f.name]) or hints[f.name]
        out.append(prefix + f.name)
        if is_schema(tp):
            out += key_paths(tp, f"{prefix}{f.name}.")
        elif is_schema(array_item(tp)):
            out += key_paths(array_item(tp), f"{prefix}{f.name}[].")
    return out


# --- the validator -------------------------------------------------------------------------


def format_value(value: Any, quote: str = '"') -> str:
    """A value as a message shows it, in TOML terms; strings in ``quote`` (``'`` for a
    TOML literal string)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return json.dumps(value) if quote == '"' else repr(value)
    if isinstance(value, list | tuple):
        return "[" + ", ".join(format_value(v, quote) for v in value) + "]"
    if isinstance(value, Mapping):
        return "{" + ", ".join(f"{k} = {format_value(v, quote)}" for k, v in value.items()) + "}"
    return repr(value)


def _read_plain(tp: Any, raw: Any) -> Any:
    """``raw`` as a value of the scalar or array type ``tp``; :class:`Invalid` otherwise."""
    if tp is float:
        return number(raw)
    if tp is int:
        if isinstance(raw, bool) or not isinstance(raw, int):
            raise Invalid("must be an integer", wrong_type=True)
        return raw
    if tp is bool or tp is str:
        if not isinstance(raw, tp):
            raise Invalid("must be true or false" if tp is bool else "must be a string", wrong_type=True)
        return raw
    if tp == tuple[str, ...]:
        if not (isinstance(raw, list | tuple) and all(isinstance(x, str) for x in raw)):
            raise Invalid("must be an array of strings", wrong_type=True)
        return tuple(raw)
    if tp == Mat3:
        rows = [[r if i == j else 0 for j in range(3)] for i, r in enumerate(raw)] if _numbers(raw, 3) else raw
        if not (isinstance(rows, list | tuple) and len(rows) == 3 and all(_numbers(r, 3) for r in rows)):
            raise Invalid("must be 3 numbers (the diagonal) or a 3x3 array", wrong_type=True)
        if not all(math.isfinite(x) for r in rows for x in r):
            raise Invalid("entries must be finite")
        return tuple(tuple(float(x) for x in r) for r in rows)
    n = _float_array(tp)
    if n is None:
        raise TypeError(f"type {tp!r}: not a type the schema validator reads")  # a programming error
    if not _numbers(raw, None):
        raise Invalid(f"must be an array of {f'{n} ' if n else ''}numbers", wrong_type=True)
    if n and len(raw) != n:
        raise Invalid(f"must have {n} entries")
    if not all(math.isfinite(x) for x in raw):
        raise Invalid("entries must be finite")
    return tuple(float(x) for x in raw)


def _numbers(raw: Any, n: int | None) -> bool:
    return isinstance(raw, list | tuple) and (n is None or len(raw) == n) and all(is_number(x) for x in raw)


_BAD: Any = object()  # the result of reading an invalid value (None is a valid one)


class _Walk:
    """One pass of the validator: the problems found so far."""

    def __init__(self, quote: str) -> None:
        self.problems: list[str] = []
        self.quote = quote

    def bad(self, path: str, value: Any, must: str) -> Any:
        self.problems.append(f"{path} = {format_value(value, self.quote)}: {must}")
        return _BAD

    def table(self, cls: type, raw: Any, path: str, build: bool = True) -> Any:
        if isinstance(raw, cls):  # an instance: its own fields are checked
            raw = {f.name: getattr(raw, f.name) for f in dataclasses.fields(cls)}
        if not isinstance(raw, Mapping):
            return self.bad(path or "<top level>", raw, "must be a table")
        fields = {f.name: f for f in dataclasses.fields(cls)}
        pre = f"{path}." if path else ""
        for key in raw:
            if key not in fields:
                near = difflib.get_close_matches(str(key), fields, n=1)
                hint = f"did you mean {near[0]!r}? " if near else ""
                self.problems.append(f"{pre}{key}: unknown key; {hint}valid keys here: {', '.join(fields)}")
        hints = get_type_hints(cls)
        values: dict[str, Any] = {}
        ok = True
        for name, f in fields.items():
            if name in raw:
                values[name] = self.value(hints[name], f, raw[name], pre + name)
            elif f.default is not MISSING:
                values[name] = f.default
            elif callable(f.default_factory):
                values[name] = f.default_factory()
            else:
                self.problems.append(f"{pre}{name}: missing (required)")
            ok = ok and values.get(name, _BAD) is not _BAD
        valid = {k: v for k, v in values.items() if v is not _BAD}
        for rule in cross_rules(cls):
            if all(n in valid for n in rule.needs):
                for where, value, must in rule.check(valid):
                    self.bad(pre + where, value, must)
                    ok = False
        return cls(**values) if ok and build else _BAD

    def value(self, tp: Any, f: dataclasses.Field[Any], raw: Any, path: str) -> Any:
        unit = f.metadata.get("unit", "")
        if raw is None and optional_of(tp) is not None:  # an optional value left out (TOML has no null)
            return None
        v = self.typed(optional_of(tp) or tp, f, raw, path)
        for rule in rules_of(f):
            if v is _BAD:
                break
            why = rule.problem(v, unit)
            v = self.bad(path, raw, why) if why else rule.convert(v)
        return v

    def typed(self, tp: Any, f: dataclasses.Field[Any], raw: Any, path: str) -> Any:
        if hasattr(tp, "from_toml"):
            try:
                return tp.from_toml(raw)
            except Invalid as exc:
                return self.bad(path + exc.where, raw if exc.value is MISSING else exc.value, exc.must)
        if is_schema(tp):
            return self.table(tp, raw, path)
        item, of = array_item(tp), mapping_of(tp)
        if is_schema(item):
            if not isinstance(raw, list | tuple):
                return self.bad(path, raw, f"must be an array of tables ([[{path}]])")
            items = [self.table(item, x, f"{path}[{i}]") for i, x in enumerate(raw)]
            return _BAD if any(x is _BAD for x in items) else tuple(items)
        if of is not None:
            if not isinstance(raw, Mapping):
                return self.bad(path, raw, "must be a table")
            keys = next((r for r in rules_of(f) if isinstance(r, Keys)), None)
            out = {}
            for k, x in raw.items():
                if keys is not None and k not in keys.names:
                    self.problems.append(f"{path}.{k}: {keys.unknown(k)}")
                    out[k] = _BAD
                else:
                    out[k] = self.typed(of, f, x, f"{path}.{k}")
            return _BAD if any(x is _BAD for x in out.values()) else out
        try:
            return _read_plain(tp, raw)
        except Invalid as exc:
            more = expected(rules_of(f), f.metadata.get("unit", "")) if exc.wrong_type else ""
            return self.bad(path, raw, exc.must + more)

    def raise_if_any(self, where: str) -> None:
        if self.problems:
            raise ConfigError([f"{where}: {p}" if where else p for p in self.problems])


def read(cls: type[T], raw: Any, *, where: str = "", quote: str = '"') -> T:
    """Schema ``cls`` built from parsed TOML ``raw``.

    Parameters
    ----------
    cls : the schema (a dataclass whose fields are :func:`documented`).
    raw : the parsed file (a dict, as from :func:`parse_toml`).
    where : prefix of every message (the file, e.g. ``"scenario 'step'"``); none if empty.
    quote : how messages quote strings: ``'"'`` (TOML basic strings) or ``"'"``.

    Raises
    ------
    ConfigError
        listing every problem: unknown and missing keys, wrong types, broken rules.
    """
    walk = _Walk(quote)
    out = walk.table(cls, raw, "")
    walk.raise_if_any(where)
    return out


def check(obj: Any, *, where: str = "", quote: str = '"') -> None:
    """Check the fields of schema instance ``obj`` (built in Python, e.g. in ``__post_init__``)
    as :func:`read` checks a file; :class:`ConfigError` listing every problem."""
    walk = _Walk(quote)
    walk.table(type(obj), obj, "", build=False)
    walk.raise_if_any(where)


def read_toml(path: str | Path, flag: str) -> dict[str, Any]:
    """The TOML file ``path`` (given with the command-line option ``flag``) as a dict;
    :class:`ConfigError` if it is missing, not UTF-8 text or not valid TOML."""
    path = Path(path)
    if not path.is_file():
        raise ConfigError([f"{flag} {str(path)!r}: no such file"])
    try:
        text = path.read_bytes().decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ConfigError([f"{path}: not UTF-8 text ({exc.reason} at byte {exc.start})"]) from exc
    return parse_toml(text, str(path))


def parse_toml(text: str, where: str) -> dict[str, Any]:
    """TOML text as a dict; invalid TOML is a :class:`ConfigError` naming ``where`` (the
    file) and the line and column of the syntax error."""
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        last = text.count("\n") + (0 if text.endswith("\n") else 1)  # tomllib names no line at the end
        msg = str(exc).replace("(at end of document)", f"(at end of document, after line {last})")
        raise ConfigError([f"{where}: not valid TOML: {msg}"]) from exc
