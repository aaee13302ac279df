"""The rules of schema fields, as data (:mod:`aerobat.schema` declares fields with them).

A :class:`Rule` checks one field's value once it has the field's type, and states itself
for the configuration reference (:meth:`Rule.text`, the *valid* column of
docs/configuration.md): :class:`Range` (open or closed bounds), :class:`OneOf`,
:class:`Length`, :class:`NonEmpty`, :class:`NonZero` (a direction, normalised on load),
:class:`SpdInertia` (a physical inertia tensor) and :class:`Keys` (the keys of a table of
values). A :class:`CrossRule` checks several fields of one table; :func:`cross_rule`
registers one with its schema.
"""

from __future__ import annotations

import dataclasses
from abc import ABC, abstractmethod
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from typing import Any, TypeVar

import numpy as np


def _num(x: float) -> str:
    """A bound as a rule states it: ``600``, ``0.1``, ``1e-06``."""
    return str(int(x)) if float(x).is_integer() and abs(x) < 1e15 else repr(float(x))


def _unit(unit: str) -> str:
    return f" {unit}" if unit else ""


class Rule(ABC):
    """What a field's value must satisfy once it has the field's type."""

    @abstractmethod
    def text(self) -> str:
        """How the rule reads in the reference's *valid* column."""

    @abstractmethod
    def problem(self, value: Any, unit: str) -> str | None:
        """Why ``value`` breaks the rule (``"must be ..."``, with ``unit`` where it helps), or None."""

    def phrase(self) -> str:
        """The rule as it follows "must be a number" in the message on a value of the wrong type."""
        return f"({self.text()})"

    def convert(self, value: Any) -> Any:
        """The value as stored once the rule holds (unchanged unless the rule says otherwise)."""
        return value


@dataclass(frozen=True)
class Range(Rule):
    """``lo <= x <= hi``, each bound optional and either open (excluded) or closed; on an
    array, every entry."""

    lo: float | None = None
    hi: float | None = None
    lo_open: bool = False
    hi_open: bool = False

    def __post_init__(self) -> None:
        if self.lo is None and self.hi is None:
            raise ValueError("Range needs a lower or an upper bound")
        if self.lo is not None and self.hi is not None and not self.lo <= self.hi:
            raise ValueError(f"Range({self.lo}, {self.hi}): lo > hi")

    def contains(self, x: float) -> bool:
        """Whether ``x`` is in the range."""
        if self.lo is not None and not (x > self.lo if self.lo_open else x >= self.lo):
            return False
        return self.hi is None or bool(x < self.hi if self.hi_open else x <= self.hi)

    def text(self) -> str:
        lo, hi = self.lo, self.hi
        if lo is not None and hi is not None:
            return f"{'(' if self.lo_open else '['}{_num(lo)}, {_num(hi)}{')' if self.hi_open else ']'}"
        if lo is not None:
            return f"{'>' if self.lo_open else '>='} {_num(lo)}"
        assert hi is not None
        return f"{'<' if self.hi_open else '<='} {_num(hi)}"

    def phrase(self) -> str:
        return f"in {self.text()}" if self.lo is not None and self.hi is not None else self.text()

    def problem(self, value: Any, unit: str) -> str | None:
        if isinstance(value, tuple):
            return None if all(self.contains(x) for x in value) else f"entries must be {self.phrase()}{_unit(unit)}"
        if self.contains(value):
            return None
        return f"must be {'an integer ' if isinstance(value, int) else ''}{self.phrase()}{_unit(unit)}"


@dataclass(frozen=True, init=False)
class OneOf(Rule):
    """One of the given strings; on an array of strings, every entry, each at most once."""

    choices: tuple[str, ...]

    def __init__(self, *choices: str) -> None:
        object.__setattr__(self, "choices", tuple(choices))

    def text(self) -> str:
        return "one of " + ", ".join(self.choices)

    def problem(self, value: Any, unit: str) -> str | None:
        if isinstance(value, tuple):
            if all(v in self.choices for v in value) and len(set(value)) == len(value):
                return None
            return f"entries must be {self.text()}, each at most once"
        return None if value in self.choices else f"must be {self.text()}"


@dataclass(frozen=True)
class Length(Rule):
    """An array of exactly ``n`` entries."""

    n: int

    def text(self) -> str:
        return f"{self.n} entries"

    def problem(self, value: Any, unit: str) -> str | None:
        return None if len(value) == self.n else f"must have {self.n} entries"


@dataclass(frozen=True)
class NonEmpty(Rule):
    """An array (of tables) with at least one entry."""

    def text(self) -> str:
        return "at least one entry"

    def problem(self, value: Any, unit: str) -> str | None:
        return None if len(value) > 0 else "must have at least one entry"


@dataclass(frozen=True)
class NonZero(Rule):
    """A non-zero vector (a direction), normalised to unit length on load."""

    def text(self) -> str:
        return "non-zero (normalised to unit length on load)"

    def problem(self, value: Any, unit: str) -> str | None:
        return None if float(np.linalg.norm(value)) > 1e-12 else "must be a non-zero direction"

    def convert(self, value: Any) -> Any:
        v = np.asarray(value, dtype=float)
        return tuple(float(x) for x in v / np.linalg.norm(v))


def inertia_problem(m: np.ndarray, rtol: float = 1e-9) -> str:
    """Why ``m`` is not a physical inertia tensor ('' if it is)."""
    if not np.all(np.isfinite(m)):
        return "entries must be finite"
    scale = max(float(np.max(np.abs(m))), 1e-300)
    if not np.allclose(m, m.T, rtol=0, atol=rtol * scale):
        return "must be symmetric"
    eig = np.linalg.eigvalsh(0.5 * (m + m.T))
    if not eig[0] > 0:
        return f"must be positive definite (eigenvalues {eig.tolist()} kg m^2)"
    a, b, c = eig
    if a + b < c * (1 - rtol):
        return (
            f"violates the triangle inequality of principal moments "
            f"({a:.6g} + {b:.6g} < {c:.6g} kg m^2); no rigid body has these moments"
        )
    return ""


@dataclass(frozen=True)
class SpdInertia(Rule):
    """A physical inertia tensor (:func:`inertia_problem`)."""

    def text(self) -> str:
        return "symmetric positive definite, principal moments satisfying the triangle inequality"

    def problem(self, value: Any, unit: str) -> str | None:
        return inertia_problem(np.asarray(value, dtype=float)) or None


@dataclass(frozen=True)
class Keys(Rule):
    """The keys a ``dict[str, X]`` table may have (the validator checks them one by one)."""

    names: tuple[str, ...]
    noun: str = "key"

    def text(self) -> str:
        return f"the {self.noun}s listed below"

    def problem(self, value: Any, unit: str) -> str | None:
        return None  # each unknown key is reported on its own, by the validator

    def unknown(self, key: str) -> str:
        return f"unknown {self.noun}; valid: {', '.join(self.names)}"


@dataclass(frozen=True)
class CrossRule:
    """A rule over fields of one table: ``check(values)`` yields ``(path below the table,
    value, "must ...")`` for each violation; it runs when every field in ``needs`` is valid.
    ``at`` (``f_min``, or ``thrusters[].name`` below an array) is where the reference lists
    ``text``."""

    at: str
    needs: tuple[str, ...]
    text: str
    check: Callable[[Mapping[str, Any]], Iterable[tuple[str, Any, str]]]


_CROSS: dict[type, list[CrossRule]] = {}
F = TypeVar("F", bound=Callable[[Mapping[str, Any]], Iterable[tuple[str, Any, str]]])


def cross_rule(cls: type, at: str, needs: tuple[str, ...], text: str) -> Callable[[F], F]:
    """Register the decorated function as a :class:`CrossRule` of schema ``cls``."""
    names = {f.name for f in dataclasses.fields(cls)}
    unknown = [n for n in (*needs, at.split(".")[0].split("[")[0]) if n not in names]
    if unknown:
        raise ValueError(f"cross rule of {cls.__name__}: no field {unknown}")

    def register(check: F) -> F:
        _CROSS.setdefault(cls, []).append(CrossRule(at, tuple(needs), text, check))
        return check

    return register


def cross_rules(cls: type) -> tuple[CrossRule, ...]:
    """The cross rules registered for ``cls`` (and its base classes)."""
    return tuple(r for base in reversed(cls.__mro__) for r in _CROSS.get(base, ()))
