"""Imports on first use: a module (`np = LazyModule("numpy", globals(), "np")` in place of
`import numpy as np`), and the names a package exports (`lazy_exports`, PEP 562).

The first attribute read (`np.zeros`) imports the module and rebinds the name in the importing
module's namespace to the module itself, so every later read is a plain global lookup. For a
module whose functions need the library only when they run: parsing a protocol
(`fsmspec validate`) builds the invariants' evaluators, numpy code that runs only when an
invariant is tabled for a network (`fsmspec check`), and so loads without numpy.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Mapping
from types import ModuleType
from typing import Any


class LazyModule:
    def __init__(self, name: str, namespace: dict[str, Any], alias: str) -> None:
        self._name, self._namespace, self._alias = name, namespace, alias

    def load(self) -> ModuleType:
        module = importlib.import_module(self._name)
        self._namespace[self._alias] = module
        return module

    def __getattr__(self, attr: str) -> Any:
        return getattr(self.load(), attr)

    def __repr__(self) -> str:
        return f"<module {self._name!r}, imported on first use>"


def lazy_exports(namespace: dict[str, Any], where: Mapping[str, str]
                 ) -> tuple[Callable[[str], Any], Callable[[], list[str]]]:
    """A package's `__getattr__` and `__dir__` for the names of `where` (name -> module that
    defines it): each name is imported when first read, then bound in the package, so that
    importing the package costs nothing and later reads are plain attribute reads."""
    package = namespace["__name__"]

    def __getattr__(name: str) -> Any:
        module = where.get(name)
        if module is None:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        value = getattr(importlib.import_module(module), name)
        namespace[name] = value
        return value

    def __dir__() -> list[str]:
        return sorted(set(namespace) | set(where))

    return __getattr__, __dir__
