"""Exhaustive exploration of any finite transition system given by initial states and a
successor function. Knows nothing of YAML or of fsmspec.

The names below load their module on first use (PEP 562), so that importing a submodule
(`verify.sigint`, `verify.jit`) costs no more than that submodule.
"""

from __future__ import annotations

import importlib

_MODULES = {"Limits": "verify.bfs", "Result": "verify.bfs", "Stats": "verify.bfs",
            "explore": "verify.bfs"}

__all__ = sorted(_MODULES)


def __getattr__(name: str) -> object:
    module = _MODULES.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value  # once: later reads are plain attribute reads
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
