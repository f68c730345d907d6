"""Exhaustive exploration of any finite transition system given by initial states and a
successor function. Knows nothing of YAML or of fsmspec."""

from verify.bfs import Limits, Result, Stats, explore

__all__ = ["Limits", "Result", "Stats", "explore"]
