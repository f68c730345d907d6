"""The compositional livelock check: link networks, then windows (`fsmspec.checks.compose.safety`).

No link network may have a weakly fair cycle without progress that takes a step of the link's
own machines; where one has, the link's window (the link with every link sharing its vehicles,
stand-ins beyond) may not have one taking a step of the middle link's machines. Sound by the
projection of `check_compositional_livelock`'s docstring; inconclusive otherwise, unless the
window is the whole network.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import replace

import numpy as np

from fsmspec.checks.compose.safety import (
    CompositionReport,
    LinkNetwork,
    applicability,
    limits_left,
    link_edges,
    link_network,
    window_network,
)
from fsmspec.semantics.network import Network, require_machines
from textio.errors import SpecError
from verify import Limits, Stats
from verify.liveness import fair_cycles
from verify.memory import peak_rss

WINDOW_STATES = 5_000_000  # a window's states when no --max-states bounds it


def _own_cycle(ln: LinkNetwork, own_links: set[frozenset[int]], limits: Limits, progress,
               exact: bool = False):
    """(graph, fair cycle search, stop) of `ln`: a weakly fair cycle without progress that
    takes a step of the machines of `own_links` (stand-ins are not held to fairness, and
    their steps alone do not count). Time is held to fairness only when `ln` is `exact`, the
    network itself: elsewhere the missing links' urgent steps could stop time where `ln`
    lets it pass, so a cycle that never ticks is kept."""
    from fsmspec.checks.liveness import agents, build_graph, time_agent

    graph, stop = build_graph(ln.net, limits, progress)
    if graph is None:
        return None, None, stop
    movers = graph.movers.copy()
    movers[np.isin(movers, list(ln.stand_ins))] = -1
    if not exact:
        movers[movers == time_agent(ln.net)] = -1
    mine = [k for k, m in enumerate(ln.net.machines)
            if k not in ln.stand_ins and frozenset((m.vehicle, m.peer)) in own_links]
    own = np.isin(movers, mine).any(axis=1)
    return graph, fair_cycles(graph.states, graph.src, graph.dst, movers, agents(ln.net),
                              graph.progress, graph.loss, graph.parent, own), None


def check_compositional_livelock(net: Network, limits: Limits | None = None,
                                 progress: Callable[[Stats], None] | None = None):
    """Search every link network for a weakly fair cycle without progress that takes a step
    of the link's own machines (stand-ins are not held to fairness, and their steps alone do
    not count). A livelock of the full network projects onto such a cycle of some link: its
    steps are machine steps (ticks alone cannot repeat, losses are progress), a machine
    belongs to one link, and a link machine's enabledness is the same in the projection.

    Where a link network has one, its *window* is searched: the link with every link that
    shares one of its vehicles kept whole, stand-ins only beyond (the projection argument is
    the same, with the cycle taking a step of the middle link's machines). A stand-in at the
    link's own vehicles may hold a resource whenever it likes; the real neighbouring links
    hold it only as their machines do, so a window often concludes where its link did not.
    When neither has a cycle, for every link, no livelock exists; when a window has one, the
    verdict is inconclusive with its lasso, except when the window is the whole network (no
    stand-ins): then it is a livelock. A window larger than WINDOW_STATES states (or than
    what --max-states leaves) is not searched, and the link's lasso is reported."""
    require_machines(net.protocol, net.graph)
    from fsmspec.checks.liveness import lasso_trace
    from fsmspec.checks.report import CheckReport

    problems = applicability(net.protocol)
    if problems:
        raise SpecError(problems)
    limits = limits or Limits()
    start = time.perf_counter()
    totals = [0, 0, 0]
    links = link_edges(net)
    largest, done, windows, widest = (0, links[0] if links else (0, 0)), 0, 0, 0

    def report(verdict: str, reason: str = "", trace=None, cycle: int | None = None,
               limit: str = "", comp: CompositionReport | None = None) -> CheckReport:
        stats = Stats(totals[0], totals[1], totals[2], time.perf_counter() - start,
                      peak_rss())
        return CheckReport(net, verdict, "livelock", reason, trace, stats, limit,
                           ("livelock",), cycle_start=cycle,
                           composition=comp or CompositionReport(
                               done, *largest, windows=windows, largest_window=widest))

    def count(graph) -> None:
        totals[0] += graph.states
        totals[1] += len(graph.src)
        totals[2] = max(totals[2], graph.depth)

    for i, j in links:
        ln = link_network(net, i, j)
        left = limits_left(limits, totals[0], start)
        graph, found, stop = _own_cycle(ln, {frozenset((i, j))}, left, progress,
                                        len(links) == 1 and not ln.stand_ins)
        if graph is None:
            totals[0] += stop.stats.states
            return report("inconclusive", limit=stop.limit)
        done += 1
        count(graph)
        if graph.states > largest[0]:
            largest = (graph.states, (i, j))
        if found.lasso is None:
            continue
        window = ((i, j),) + tuple(e for e in links if e != (i, j) and {i, j} & set(e))
        note = ""
        whole = len(window) == len(links)  # then a cycle with any step is a livelock
        if len(window) > 1:
            wn = window_network(net, window)
            left = limits_left(limits, totals[0], start)
            cap = WINDOW_STATES if left.max_states is None else left.max_states
            mine = {frozenset(e) for e in (window if whole else ((i, j),))}
            wgraph, wfound, wstop = _own_cycle(wn, mine, replace(left, max_states=cap),
                                               progress, whole and not wn.stand_ins)
            if wgraph is None:
                totals[0] += wstop.stats.states
                note = (f" (its window, {wn.names()}, was not searched to the end: "
                        f"{wstop.limit})")
            else:
                windows, widest = windows + 1, max(widest, wgraph.states)
                count(wgraph)
                if wfound.lasso is None:
                    if whole:  # the whole network, any step: no livelock anywhere
                        return report("holds")
                    continue
                ln, graph, found = wn, wgraph, wfound
        trace, reason = lasso_trace(ln.net, graph, found.lasso)
        if len(ln.links or (ln.link,)) == len(links) and not ln.stand_ins:
            # the window searched (or the one link) is the network itself: a livelock. A link
            # network without stand-ins is not, when other links exist: they must move too
            return report("violated", reason, trace, found.lasso.cycle_start)
        kept = ", even with the links that share its vehicles kept whole" if ln.links else ""
        comp = CompositionReport(done, *largest, f"on link v{i}-v{j}{kept}: {reason}{note}", ln,
                                 trace, found.lasso.cycle_start, windows=windows,
                                 largest_window=widest)
        return report("inconclusive", comp.failure, comp=comp)
    return report("holds")
