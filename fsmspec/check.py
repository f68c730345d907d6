"""Checking a protocol on a topology: the bridge between the compiled network and `verify`."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import networkx as nx

from verify import Limits, Stats, explore

from .fastcheck import explore_network
from .model import Protocol
from .network import Network, compile_network
from .trace import Trace, label_trace

PROPERTIES = ("deadlock", "livelock")
ENGINES = ("auto", "compiled", "python")


@dataclass(frozen=True)
class CheckReport:
    """The verdict of one check, with its counterexample (labelled) and statistics."""

    network: Network
    verdict: str  # "holds" | "violated" | "inconclusive"
    kind: str
    reason: str
    trace: Trace | None
    stats: Stats
    limit: str
    cycle_start: int | None = None  # livelock: the trace state where the cycle begins
    components: int | None = None  # livelock: strongly connected components examined

    @property
    def exit_code(self) -> int:
        return {"holds": 0, "violated": 1, "inconclusive": 3}[self.verdict]


def check_network(net: Network, limits: Limits | None = None,
                  progress: Callable[[Stats], None] | None = None,
                  engine: str = "auto") -> CheckReport:
    """Explore `net` exhaustively for deadlocks and semantic violations.

    engine: "compiled" (`fsmspec.fastcheck`, needs states that are bytes), "python"
    (`verify.explore` over `Network.successor_states`), or "auto": compiled when it can be.
    Both explore the same states in the same order and give the same report.
    """
    if engine not in ENGINES:
        raise ValueError(f"engine must be one of {ENGINES}")
    if engine == "compiled" or (engine == "auto" and isinstance(net.initial_state, bytes)):
        result = explore_network(net, limits or Limits(), progress)
    else:
        result = explore([net.initial_state], net.successor_states,
                         is_deadlock=lambda s: not net.is_valid_end(s),
                         violation=net.violation, limits=limits or Limits(), progress=progress)
    trace = label_trace(net, result.trace) if result.trace else None
    return CheckReport(net, result.verdict, result.kind, result.reason, trace, result.stats,
                       result.limit)


def check(protocol: Protocol, graph: nx.Graph, limits: Limits | None = None,
          progress: Callable[[Stats], None] | None = None, engine: str = "auto") -> CheckReport:
    """Compile `protocol` on `graph` and check it."""
    return check_network(compile_network(protocol, graph), limits, progress, engine)
