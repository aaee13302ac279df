"""A stage package's entry points, imported when first used (PEP 562).

A stage's ``__init__`` names its entry points and artefacts in ``__all__`` without importing
the modules that define them: ``import aerobat.design.law.state`` does not pull in the
design stage's solvers, and no ``__init__`` takes part in an import cycle. The names are
imported under ``TYPE_CHECKING`` too, for the type checker.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Mapping
from typing import Any


def lazy_exports(
    namespace: dict[str, Any], exports: Mapping[str, str]
) -> tuple[Callable[[str], Any], Callable[[], list[str]]]:
    """``(__getattr__, __dir__)`` for a package: each name of ``exports`` (name -> the
    module that defines it) read from its module on first access, then kept in the package.

    Parameters
    ----------
    namespace : dict
        The package's ``globals()``.
    exports : Mapping[str, str]
        Exported name -> absolute name of the module that defines it.

    Returns
    -------
    tuple
        The package's module-level ``__getattr__`` and ``__dir__``.
    """
    package = namespace["__name__"]

    def __getattr__(name: str) -> Any:
        if name not in exports:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        value = getattr(importlib.import_module(exports[name]), name)
        namespace[name] = value  # later accesses skip __getattr__
        return value

    def __dir__() -> list[str]:
        return sorted(set(namespace) | set(exports))

    return __getattr__, __dir__
