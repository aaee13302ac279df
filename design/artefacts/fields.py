"""Reading a JSON artefact one field at a time (:class:`Fields`).

Every refusal is an :class:`~aerobat.errors.ArtefactError` that names the file, the field
(a dotted path such as ``observer[2].discrete.L``) and the value found, and says what
would be valid. Numbers are returned as the file has them (an integer stays an integer),
so that writing a table back gives the same JSON, and the same hash, as the file.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from aerobat.errors import ArtefactError
from aerobat.schema import is_number

_MISSING = object()


def _show(value: Any, limit: int = 160) -> str:
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 5] + " ...]"


class Fields:
    """The JSON table ``data`` found at ``path`` in the artefact ``source`` (a file name).

    Each accessor reads one key, checks it and returns it typed; :meth:`finish` refuses
    the keys that no accessor read (a field this toolbox does not know).
    """

    def __init__(self, data: Any, source: str, path: str = "") -> None:
        self.source = source
        self.path = path
        if not isinstance(data, Mapping):
            raise ArtefactError(f"{source}: {path or 'the file'} = {_show(data)}: must be a JSON object (a table)")
        self.data = data
        self._read: set[str] = set()

    def where(self, key: str) -> str:
        """The dotted path of ``key`` in the file."""
        return f"{self.path}.{key}" if self.path else key

    def refuse(self, key: str, value: Any, valid: str) -> ArtefactError:
        """The error for ``key`` holding ``value``, which should be ``valid``."""
        return ArtefactError(f"{self.source}: {self.where(key)} = {_show(value)}: {valid}")

    def raw(self, key: str, expected: str) -> Any:
        """The value of ``key`` as the file has it; ``expected`` says what it should be."""
        value = self.data.get(key, _MISSING)
        if value is _MISSING:
            raise ArtefactError(f"{self.source}: {self.where(key)}: missing (expected {expected})")
        self._read.add(key)
        return value

    def finish(self) -> None:
        """Refuse the keys no accessor read."""
        unknown = sorted(set(self.data) - self._read)
        if unknown:
            known = ", ".join(sorted(self._read))
            raise ArtefactError(f"{self.source}: {self.where(unknown[0])}: unknown field (the fields here are {known})")

    def table(self, key: str) -> Fields:
        value = self.raw(key, "a table")
        if not isinstance(value, Mapping):
            raise self.refuse(key, value, "must be a table")
        return Fields(value, self.source, self.where(key))

    def tables(self, key: str, n: int) -> list[Fields]:
        """A list of ``n`` tables (``observer``: one per channel)."""
        value = self.raw(key, f"a list of {n} tables")
        if not isinstance(value, list) or len(value) != n:
            raise self.refuse(key, value, f"must be a list of {n} tables")
        return [Fields(v, self.source, f"{self.where(key)}[{j}]") for j, v in enumerate(value)]

    def text(self, key: str) -> str:
        value = self.raw(key, "a string")
        if not isinstance(value, str):
            raise self.refuse(key, value, "must be a string")
        return value

    def texts(self, key: str, n: int | None = None) -> tuple[str, ...]:
        """A list of strings (``n`` of them if given)."""
        count = f"{n} " if n is not None else ""
        value = self.raw(key, f"a list of {count}strings")
        ok = isinstance(value, list) and (n is None or len(value) == n)
        if not (ok and all(isinstance(v, str) for v in value)):
            raise self.refuse(key, value, f"must be a list of {count}strings")
        return tuple(value)

    def schema_version(self, expected: int, what: str) -> None:
        """The table's ``schema_version`` must be ``expected`` (``what``: the kind of file)."""
        value = self.raw("schema_version", f"the integer {expected}")
        if not (isinstance(value, int) and not isinstance(value, bool) and value == expected):
            raise self.refuse("schema_version", value, f"this toolbox reads {what} files of schema_version {expected}")

    def integer(self, key: str, lo: int, hi: int) -> int:
        value = self.raw(key, f"an integer in [{lo}, {hi}]")
        if not (isinstance(value, int) and not isinstance(value, bool) and lo <= value <= hi):
            raise self.refuse(key, value, f"must be an integer in [{lo}, {hi}]")
        return value

    def number(self, key: str, lo: float = -math.inf, positive: bool = False) -> float:
        """A finite number (``>= lo``; ``> 0`` when ``positive``), as the file has it."""
        need = "a finite number" + (" > 0" if positive else f" >= {lo:g}" if lo > -math.inf else "")
        value = self.raw(key, need)
        if not (is_number(value) and math.isfinite(value) and value >= lo and (value > 0 or not positive)):
            raise self.refuse(key, value, f"must be {need}")
        return value

    def optional_number(self, key: str) -> float | None:
        value = self.raw(key, "a finite number or null")
        if value is None:
            return None
        if not (is_number(value) and math.isfinite(value)):
            raise self.refuse(key, value, "must be a finite number or null")
        return value

    def numbers(self, key: str, n: int | None = None, lo: float = -math.inf) -> tuple[float, ...]:
        """A list of finite numbers (``n`` of them if given, each ``>= lo``), as the file has them."""
        count = f"{n} " if n is not None else ""
        need = f"a list of {count}finite numbers" + (f" >= {lo:g}" if lo > -math.inf else "")
        value = self.raw(key, need)
        ok = isinstance(value, list) and (n is None or len(value) == n)
        if not (ok and all(is_number(v) and math.isfinite(v) and v >= lo for v in value)):
            raise self.refuse(key, value, f"must be {need}")
        return tuple(value)

    def array(self, key: str, shape: tuple[int | None, ...]) -> np.ndarray:
        """A float array of ``shape`` (None: any length), every entry finite."""
        dims = " x ".join("n" if d is None else str(d) for d in shape)
        need = f"a {dims} array of finite numbers"
        value = self.raw(key, need)
        try:
            arr = np.array(value, dtype=float)
        except (TypeError, ValueError):
            raise self.refuse(key, value, f"must be {need}") from None
        fits = arr.ndim == len(shape) and all(d is None or s == d for s, d in zip(arr.shape, shape, strict=True))
        if not (fits and _numbers_only(value) and np.all(np.isfinite(arr))):
            raise self.refuse(key, value, f"must be {need}")
        return arr

    def number_table(self, key: str, required: tuple[str, ...]) -> dict[str, float]:
        """A table of finite numbers holding at least the keys ``required``."""
        f = self.table(key)
        for k in required:
            f.number(k)
        return {k: f.number(k) for k in f.data}  # in the file's order


def _numbers_only(value: Any) -> bool:
    """Nested lists of numbers only (no strings, booleans or nulls that NumPy would accept)."""
    if isinstance(value, list):
        return all(_numbers_only(v) for v in value)
    return is_number(value)
