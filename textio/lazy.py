"""A module imported on first use: `np = LazyModule("numpy", globals(), "np")` in place of
`import numpy as np`.

The first attribute read (`np.zeros`) imports the module and rebinds the name in the importing
module's namespace to the module itself, so every later read is a plain global lookup. For a
module whose functions need the library only when they run: parsing a protocol
(`fsmspec validate`) builds the invariants' evaluators, numpy code that runs only when an
invariant is tabled for a network (`fsmspec check`), and so loads without numpy.
"""

from __future__ import annotations

import importlib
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
