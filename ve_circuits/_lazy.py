"""Modules loaded on first use, so that a numeric run does not pay for sympy or scipy.

``sp = lazy_module("sympy")`` at the top of a module reads like ``import sympy as sp``
but imports nothing until an attribute is asked for (``sp.Symbol``); from then on the
real module's names are copied onto the stand-in, so later look-ups cost what they
cost on the module itself.  Until then the module is not in ``sys.modules``, so the
start-up tests (``tests/cli/test_startup.py``) see what a command really loaded.

>>> m = lazy_module("fractions")
>>> m.Fraction(1, 3)
Fraction(1, 3)
>>> loaded("fractions")
True
"""

from __future__ import annotations

import importlib
import sys
import types
from collections.abc import Callable, Mapping

__all__ = ["issparse", "lazy_module", "lazy_names", "loaded"]


class _LazyModule(types.ModuleType):
    """A stand-in that imports the named module the first time an attribute is read."""

    def __getattr__(self, attr: str) -> object:
        if attr.startswith("__") and attr.endswith("__"):
            raise AttributeError(attr)  # copy/pickle/inspect probes do not trigger an import
        module = importlib.import_module(self.__name__)
        self.__dict__.update((k, v) for k, v in vars(module).items()
                             if not (k.startswith("__") and k.endswith("__")))
        return getattr(module, attr)


def lazy_module(name: str) -> types.ModuleType:
    """The module ``name``, imported when first used (at once if already imported).

    >>> lazy_module("math").sqrt(4.0)
    2.0
    """
    if name in sys.modules:
        return sys.modules[name]
    return _LazyModule(name)


def loaded(name: str) -> bool:
    """Whether the module ``name`` has really been imported.

    >>> loaded("sys")
    True
    """
    return name in sys.modules


def issparse(value: object) -> bool:
    """``scipy.sparse.issparse`` without importing scipy.sparse when nothing can be sparse.

    >>> import numpy as np
    >>> issparse(np.eye(2))
    False
    """
    return loaded("scipy.sparse") and sys.modules["scipy.sparse"].issparse(value)


def lazy_names(package: str, table: Mapping[str, str], namespace: dict
               ) -> tuple[Callable[[str], object], Callable[[], list[str]]]:
    """A package's ``__getattr__`` and ``__dir__`` for names loaded on first use.

    ``table`` maps each public name to the submodule (relative to ``package``) that
    defines it; the first look-up imports that submodule and keeps the value in
    ``namespace`` (the package's ``globals()``), so later ones cost a dict look-up.

    >>> ns = {}
    >>> get, names = lazy_names("ve_circuits", {"median": "numerics.stats"}, ns)
    >>> get("median")([3.0, 1.0, 2.0]), "median" in ns, names()
    (2.0, True, ['median'])
    """
    def __getattr__(name: str) -> object:
        module = table.get(name)
        if module is None:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        value = getattr(importlib.import_module(f".{module}", package), name)
        namespace[name] = value
        return value

    def __dir__() -> list[str]:
        return sorted({*namespace, *table})

    return __getattr__, __dir__
