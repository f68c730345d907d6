"""The compositional check: deadlock freedom and invariants from one small network per link.

The full product of a per-link protocol grows exponentially with the links; on the complete
graph of 5 or 6 vehicles no explicit search reaches its end. This check proves the same
properties from the links one at a time, for protocols whose links meet only through resources:
every template is per link, receives only from `peer` and sends only to `peer` (or `sender`).
Then the machines of link {i, j} (both directions, every template) touch only the queues
between i and j, their rendezvous, and the resources of i and j.

The *link network* of {i, j} keeps those machines and stands in for the other links of each end
vehicle by one machine per resource ("others:R") that takes the free resource and gives it back
whenever it likes, as a non-urgent input (it never stops time). It runs on the real topology, so
`self`, `peer`, `degree` and `N` keep their values, under the same semantics (`Network`, with
`keep`). Every run of the full network projects onto a run of each link network: a step of
another link is a step of a stand-in (it takes or returns a resource) or no step; a tick is a
tick or no step. Hence:

- invariants: every reachable state projects onto reachable states of every link network. An
  invariant instance that reads one link holds if it holds in all of that link network's states;
  one that reads several holds if it holds on every combination of their states that agrees on
  who owns the resources those links share (a Cartesian abstraction);
- deadlock: a deadlock of the full network (no step, tick included, and some machine not at an
  end state) projects onto a state of every link network where none of the link's own steps is
  possible. (A) if no such reachable state has a link machine holding a resource, every
  resource is free in the deadlock; (B) if moreover every such state with the resources of i
  and j free has the link's machines at end states, the deadlock is a valid end state: so no
  deadlock exists.

The method is sound, not complete: when a condition fails the verdict is inconclusive and the
report names the link and shows the path in its link network (the full check decides). When
that path, with every other machine resting in its initial state, is a path of the full network
too (no stand-in moves in it, and its ticks are ticks there), the verdict is "violated" with it
as the counterexample.

Livelock (`fsmspec.checks.compose.livelock`): no link network may have a weakly fair cycle without
progress that takes a step of the link's own machines. It is sound for the same reason, and
weaker: a stand-in may hold a resource forever, which real links need not do. So a link whose
network has such a cycle is checked again in its *window* (`window_network`: the link with the
links that share its vehicles, stand-ins beyond); a cycle there too is reported (inconclusive),
not claimed, unless the window is the whole network.
"""

from __future__ import annotations

import itertools
import time
from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np

from fsmspec.lang.invariants import conjunct_tables
from fsmspec.lang.model import (
    PEER,
    SENDER,
    Acquire,
    Release,
    Send,
    StateDecl,
    Template,
    Transition,
    Trigger,
)
from fsmspec.semantics.network import Network, State
from fsmspec.semantics.trace import Trace, label_trace
from textio.errors import Diagnostic, SpecError
from verify import Limits, Stats, explore
from verify.memory import peak_rss

STAND_IN_INPUT = "other links"  # not an identifier: no protocol can declare it (or its delay)
ENV = -1  # a resource owner value: one of the vehicle's other links
MAX_COMBINATIONS = 2_000_000  # per invariant instance that reads several links


def applicability(protocol) -> list[Diagnostic]:
    """Why `protocol` cannot be checked link by link (empty when it can)."""
    out = []
    hint = "check without --compositional"
    for t in protocol.templates:
        where = f"templates.{t.name}"
        if t.per != "link":
            out.append(Diagnostic("error", t.loc, where,
                                  f"--compositional needs per-link templates; '{t.name}' is per "
                                  "vehicle, and such a machine can couple all its vehicle's links",
                                  hint))
            continue
        for tr in t.transitions:
            if tr.trigger.kind == "receive" and tr.trigger.source != PEER:
                out.append(Diagnostic("error", tr.loc, f"{where}.transitions",
                                      f"--compositional needs receives from the peer; "
                                      f"{tr.src}->{tr.dst} receives from "
                                      f"{tr.trigger.source}", hint))
            for a in tr.actions:
                if isinstance(a, Send) and a.to not in (PEER, SENDER):
                    out.append(Diagnostic("error", a.loc or tr.loc, f"{where}.transitions",
                                          f"--compositional needs sends to the peer; "
                                          f"{tr.src}->{tr.dst} sends {a.signal} to {a.to}", hint))
    return out


def _stand_in(resource: str) -> Template:
    """A vehicle's other links, as seen by one link: they take and return `resource`."""
    free = Trigger("input", STAND_IN_INPUT)
    return Template(
        f"others:{resource}", "vehicle", (),
        (StateDecl("free", initial=True, end=True), StateDecl("held", end=True)),
        (Transition(0, "free", "held", free, None, (Acquire(resource),)),
         Transition(1, "held", "free", free, None, (Release(resource),))))


@dataclass(frozen=True)
class LinkNetwork:
    """The network of link {i, j} (or of a window of links around it): its machines and the
    stand-ins for the other links of its vehicles."""

    link: tuple[int, int]
    net: Network
    stand_ins: frozenset[int]  # machine indices in `net`
    full_index: tuple[int, ...]  # each machine's index in the full network (-1: a stand-in)
    links: tuple[tuple[int, int], ...] = ()  # a window's links, `link` first (() : just it)

    def names(self) -> str:
        """"link v0-v1" or "links v0-v1, v0-v4, v1-v2"."""
        links = self.links or (self.link,)
        return ("links " if len(links) > 1 else "link ") + ", ".join(
            f"v{i}-v{j}" for i, j in links)

    def column(self, full: Network, slot: int) -> int:
        """The slot of `net` that holds the full network's `slot` (-1 when it has none)."""
        nf, nl = len(full.machines), len(self.net.machines)
        if slot < nf:
            return self.full_index.index(slot) if slot in self.full_index else -1
        return slot - nf + nl

    def owner_map(self) -> np.ndarray:
        """Resource slot value here -> the full network's value (ENV for a stand-in)."""
        return np.array([0] + [ENV if k < 0 else k + 1 for k in self.full_index], np.int64)

    def to_full(self, full: Network, state: State) -> State:
        """The full state whose link machines, queues and resources are those of `state` and
        whose other machines rest in their initial states (`state` must hold no stand-in)."""
        out = list(full.initial_state)
        nl, nf = len(self.net.machines), len(full.machines)
        owners = self.owner_map()
        for k, f in enumerate(self.full_index):
            if f >= 0:
                out[f] = state[k]
        for s in range(nl, len(state)):
            v = state[s]
            out[s - nl + nf] = int(owners[v]) if s >= nl + len(full.queues) else v
        return full.pack(out)


def _acquires(template: Template, resource: str) -> bool:
    return any(isinstance(a, Acquire) and a.resource == resource
               for tr in template.transitions for a in tr.actions)


def link_edges(net: Network) -> list[tuple[int, int]]:
    """The graph's edges (i < j), in order."""
    return [tuple(sorted(e)) for e in sorted(net.graph.edges, key=sorted)]  # type: ignore[misc]


def limits_left(limits: Limits, states: int, start: float) -> Limits:
    """What remains of `limits` after `states` states and the time since `start`."""
    return replace(limits, max_states=None if limits.max_states is None else
                   max(limits.max_states - states, 0),
                   time_limit=None if limits.time_limit is None else
                   limits.time_limit - (time.perf_counter() - start))


def link_network(full: Network, i: int, j: int) -> LinkNetwork:
    return window_network(full, ((i, j),))


def window_network(full: Network, links: tuple[tuple[int, int], ...]) -> LinkNetwork:
    """The machines of `links` (the first names it), and a stand-in per resource for the other
    links of each of their vehicles that has some outside `links`."""
    p = full.protocol
    taken = [r for r in p.resources if any(_acquires(t, r) for t in p.templates)]
    stand_ins = tuple(_stand_in(r) for r in taken)
    names = {t.name for t in stand_ins}
    window = {frozenset(link) for link in links}
    outside = {v for link in window for v in link
               if any(frozenset((v, u)) not in window for u in full.neighbours[v])}

    def keep(m) -> bool:
        if m.template.name in names:
            return m.vehicle in outside
        return frozenset((m.vehicle, m.peer)) in window

    proto = replace(p, templates=p.templates + stand_ins, inputs=p.inputs + (STAND_IN_INPUT,),
                    invariants=())
    net = Network(proto, full.graph, full.time, keep)
    index = tuple(-1 if m.template.name in names
                  else full.machine_of[(m.template.name, m.vehicle, m.peer)]
                  for m in net.machines)
    return LinkNetwork(links[0], net, frozenset(k for k, f in enumerate(index) if f < 0), index,
                       links if len(links) > 1 else ())


@dataclass(frozen=True)
class CompositionReport:
    """What the compositional check did: the link networks and, if it could not conclude, why
    (with the path to the state in question in that link's network)."""

    links: int
    largest: int  # states of the largest link network
    largest_link: tuple[int, int]
    failure: str = ""
    link: LinkNetwork | None = None
    trace: Trace | None = None
    cycle_start: int | None = None  # a lasso (livelock)
    windows: int = 0  # livelock: windows searched (a link with its neighbouring links)
    largest_window: int = 0  # states of the largest

    def as_dict(self) -> dict:
        return {"method": "compositional", "link_networks": self.links,
                "largest_link_network_states": self.largest,
                "largest_link": list(self.largest_link), "failure": self.failure or None,
                **({"windows": self.windows, "largest_window_states": self.largest_window}
                   if self.windows else {}),
                **({"failure_link": list(self.link.link)} if self.link else {}),
                **({"failure_window": [list(e) for e in self.link.links]}
                   if self.link and self.link.links else {})}

    def line(self) -> str:
        i, j = self.largest_link
        windows = "" if not self.windows else (
            f"; {self.windows} window{'s' if self.windows != 1 else ''} (a link with the "
            f"links that share its vehicles), the largest with {self.largest_window:,} states")
        return (f"compositional: {self.links} link network{'s' if self.links != 1 else ''} "
                f"(each link with stand-ins for its vehicles' other links), the largest "
                f"v{i}-v{j} with {self.largest:,} states{windows}")


class _Instance:
    """An invariant instance of the full network, as the link networks read it."""

    def __init__(self, full: Network, k: int, slots: tuple[int, ...], table: np.ndarray) -> None:
        self.k, self.slots, self.table = k, slots, table
        nf, nq = len(full.machines), len(full.queues)
        self.links: list[frozenset[int]] = []
        self.kinds: list[tuple[str, object]] = []
        for s in slots:
            if s < nf:
                m = full.machines[s]
                key = ("link", frozenset((m.vehicle, m.peer)))
            elif s < nf + nq:
                _, a, b = full.queues[s - nf]
                key = ("link", frozenset((a, b)))
            else:
                key = ("resource", full.resource_slots[s - nf - nq][0])
            self.kinds.append(key)
            if key[0] == "link" and key[1] not in self.links:
                self.links.append(key[1])  # type: ignore[arg-type]

    def within(self, link: frozenset[int]) -> bool:
        return self.links == [link] and all(k[0] == "link" or k[1] in link for k in self.kinds)


def _candidates(full: Network, slot: int) -> list[int]:
    """Owner values a resource slot of the full network can take: free, or a machine of its
    vehicle whose template acquires the resource."""
    nf, nq = len(full.machines), len(full.queues)
    v, r = full.resource_slots[slot - nf - nq]
    return [0] + [m + 1 for m in full.machines_of(v) if _acquires(full.machines[m].template, r)]


def _values(full: Network, ln: LinkNetwork, slot: int, column: np.ndarray) -> np.ndarray:
    """A column of link-network states as values of the full network's `slot`."""
    nf, nq = len(full.machines), len(full.queues)
    if slot < nf:
        return column // full.machine_info[slot].clocks
    if slot < nf + nq:
        return column.astype(np.int64)
    return ln.owner_map()[column]


def _env_choices(full: Network, ln: LinkNetwork, inst: _Instance) -> list[tuple[int, list[int]]]:
    """Per resource column of the instance, the owners ENV may stand for in this link network
    (machines of the vehicle's other links); columns without any are left out (no ENV there)."""
    choices = []
    for c, s in enumerate(inst.slots):
        if inst.kinds[c][0] != "resource":
            continue
        others = [v for v in _candidates(full, s) if v > 0 and v - 1 not in ln.full_index]
        if others:
            choices.append((c, others))
    return choices


def _fails_somewhere(inst: _Instance, choices: list[tuple[int, list[int]]],
                     rows: np.ndarray) -> np.ndarray:
    """Per row of full-network slot values (ENV allowed for resources): whether some owner
    that ENV may stand for (`_env_choices`) breaks the instance."""
    bad = np.zeros(len(rows), bool)
    for combo in itertools.product(*(vals for _, vals in choices)) if choices else [()]:
        idx = rows.copy()
        for (c, _), v in zip(choices, combo, strict=True):
            env = idx[:, c] == ENV
            idx[env, c] = v
        ok = np.all(idx >= 0, axis=1)
        hit = np.zeros(len(rows), bool)
        hit[ok] = inst.table[tuple(idx[ok].T)] == 0
        bad |= hit
    return bad


def check_compositional(net: Network, properties: tuple[str, ...],
                        limits: Limits | None = None,
                        progress: Callable[[Stats], None] | None = None,
                        coverage: bool = False):
    """Check `properties` (deadlock, invariants) of `net` link by link (module doc); the
    report's `composition` says what was done. Raises SpecError when the protocol is not
    made of links that meet only through resources.

    When it holds, the report names the control states (and with `coverage` the transitions)
    that no link network uses. A step of the full network projects onto a step of each link
    network by the same transitions, so what is named is never used by the full network
    either; what a link network uses, the full network may not (its stand-ins do more)."""
    from fsmspec.checks.coverage import Coverage, unreached, untaken
    from fsmspec.checks.report import CheckReport, violation_kind

    problems = applicability(net.protocol)
    if problems:
        raise SpecError(problems)
    limits = limits or Limits()
    start = time.perf_counter()
    deadlocks, invariants = "deadlock" in properties, "invariants" in properties
    instances = [_Instance(net, k, slots, table)
                 for k, (slots, table) in enumerate(conjunct_tables(net))] if invariants else []
    totals = [0, 0, 0]  # states, transitions, depth
    links = link_edges(net)
    joined = [inst for inst in instances
              if not (len(inst.links) == 1 and inst.within(inst.links[0]))]
    seen: dict[frozenset[int], tuple[LinkNetwork, np.ndarray]] = {}  # states kept for joins
    largest = (0, links[0] if links else (0, 0))
    props = tuple(p for p in ("deadlock", "invariants") if p in properties)
    covers: list[Coverage] = []

    def stats() -> Stats:
        return Stats(totals[0], totals[1], totals[2], time.perf_counter() - start, peak_rss())

    def report(verdict: str, kind: str = "", reason: str = "", trace=None, limit: str = "",
               comp: CompositionReport | None = None) -> CheckReport:
        comp = comp or CompositionReport(len(seen), largest[0], largest[1])
        holds = verdict == "holds"
        return CheckReport(net, verdict, kind, reason, trace, stats(), limit, props,
                           composition=comp, shortest=False,  # one link's path, not the net's
                           unreached=unreached(net.protocol, covers) if holds else None,
                           untaken=untaken(net.protocol, covers) if holds else None)

    for i, j in links:
        ln = link_network(net, i, j)
        key = frozenset((i, j))
        local = [inst for inst in instances if inst.within(key)]
        predicate = _LinkPredicate(net, ln, local, deadlocks)
        states: list[State] = []
        cover = Coverage(ln.net, coverage)
        covers.append(cover)

        def visit(s: State, cover=cover, states=states) -> None:
            cover.visit(s)
            if joined:
                states.append(s)

        result = explore([ln.net.initial_state], predicate.successors, is_deadlock=lambda s: False,
                         violation=predicate, limits=limits_left(limits, totals[0], start),
                         visit=visit, progress=progress)
        totals[0] += result.stats.states
        totals[1] += result.stats.transitions
        totals[2] = max(totals[2], result.stats.depth)
        seen[key] = (ln, np.array([list(s) for s in states], np.int64))
        if result.stats.states > largest[0]:
            largest = (result.stats.states, (i, j))
        if result.verdict == "inconclusive":
            return report("inconclusive", limit=result.limit)
        if result.verdict == "violated":
            path = result.trace
            concrete = _concretise(net, ln, path)
            abstract = label_trace(ln.net, path)
            comp = CompositionReport(len(seen), largest[0], largest[1],
                                     f"on link v{i}-v{j}: {result.reason}", ln, abstract)
            if concrete is not None:
                kind = violation_kind(net, concrete[0], concrete[1])
                return report("violated", kind, concrete[2], label_trace(net, concrete[1]),
                              comp=comp)
            return report("inconclusive", reason=comp.failure, comp=comp)
    for inst in joined:  # the others were checked in their link networks
        why = _join(net, inst, seen)
        if why:
            c = net.conjuncts[inst.k]
            where = ", ".join(f"{k} = {v}" for k, v in c.binding)
            failure = (f"invariant '{c.invariant.name}'" + (f" ({where})" if where else "")
                       + f": the link networks reach states that together break it: {why}")
            comp = CompositionReport(len(seen), largest[0], largest[1], failure)
            return report("inconclusive", reason=failure, comp=comp)
    return report("holds")


class _LinkPredicate:
    """The checks made in every state of one link network; it keeps the last expansion so the
    search's successor call reuses it."""

    def __init__(self, full: Network, ln: LinkNetwork, local: list[_Instance],
                 deadlocks: bool) -> None:
        self.full, self.ln, self.net = full, ln, ln.net
        self.local, self.deadlocks = local, deadlocks
        self.last: tuple[State, list] | None = None
        self.links = [k for k in range(len(ln.net.machines)) if k not in ln.stand_ins]
        nl = len(ln.net.machines)
        self.res = range(nl + len(ln.net.queues), nl + len(ln.net.queues)
                         + len(ln.net.resource_slots))
        # per instance and slot: (column here, clock divisor, whether it is a resource owner)
        nf, nq = len(full.machines), len(full.queues)
        info = full.machine_info
        self.cols = [[(ln.column(full, f), info[f].clocks if f < nf else 1, f >= nf + nq)
                      for f in inst.slots] for inst in local]
        self.owner = ln.owner_map()
        self.choices = [_env_choices(full, ln, inst) for inst in local]
        self.semantic = any(any(row) for t in ln.net.overflow_rows for row in t) or \
            any(any(row) for t in ln.net.passive_overflow_rows for row in t)

    def expand(self, s: State) -> list:
        if self.last is None or self.last[0] != s:
            self.last = (s, self.net.expand_state(s))
        return self.last[1]

    def successors(self, s: State) -> list[State]:
        return [t for _, t in self.expand(s)]

    def __call__(self, s: State) -> str | None:
        net, ln = self.net, self.ln
        if self.semantic and (err := net.semantic_error(s)):
            return err
        for inst, cols, choices in zip(self.local, self.cols, self.choices, strict=True):
            row = np.array([[self.owner[s[c]] if owner else s[c] // div
                             for c, div, owner in cols]], np.int64)  # as `_values` reads them
            if _fails_somewhere(inst, choices, row)[0]:
                return self.full.conjuncts[inst.k].describe()
        if not self.deadlocks:
            return None
        own = any(not (info[0] == "local" and info[1] in ln.stand_ins)
                  for info, _ in self.expand(s))
        if own:
            return None
        holders = [net.machines[s[r] - 1].full_name for r in self.res
                   if s[r] and s[r] - 1 not in ln.stand_ins]
        if holders:
            return (f"no step of the link is possible while {', '.join(holders)} holds a "
                    "resource (the other links may be waiting for it: a deadlock cannot be "
                    "ruled out link by link)")
        if all(s[r] == 0 for r in self.res):
            stuck = [net.machines[m].full_name for m in self.links if not net.end_states[m][s[m]]]
            if stuck:
                return f"no step is enabled and {', '.join(stuck)} not in an end state"
        return None


def _concretise(full: Network, ln: LinkNetwork, path):
    """(kind, full trace, reason) when the link network's path, with every other machine left
    in its initial state, is a path of the full network (it uses no stand-in, and its ticks
    are ticks there too) whose last state is bad; else None."""
    if any(s[k] != path[0][k] for s in path for k in ln.stand_ins):
        return None
    states = [ln.to_full(full, s) for s in path]
    if any(b not in full.successor_states(a) for a, b in zip(states, states[1:], strict=False)):
        return None  # a tick that the other links' clocks or urgent steps change or forbid
    last = states[-1]
    if (err := full.semantic_error(last)) or (err := full.broken_invariant(last)):
        return "violation", states, err
    if not full.successor_states(last) and not full.is_valid_end(last):
        return "deadlock", states, "no step is enabled"
    return None


def _join(full: Network, inst: _Instance, seen) -> str:
    """'' when the instance holds on every consistent combination of the states of the link
    networks it reads; else which combination breaks it."""
    count: dict[int, int] = {}
    for link in inst.links:
        for v in link:
            count[v] = count.get(v, 0) + 1
    nf, nq = len(full.machines), len(full.queues)
    glue = sorted({s for c, s in enumerate(inst.slots) if inst.kinds[c][0] == "resource"}
                  | {nf + nq + k for k, (v, _) in enumerate(full.resource_slots)
                     if count.get(v, 0) >= 2})
    parts = []  # per link: (positions in inst.slots, glue slots it sees, distinct rows)
    for link in inst.links:
        ln, states = seen[link]
        pos = [c for c, k in enumerate(inst.kinds) if k == ("link", link)]
        mine = [g for g in glue if full.resource_slots[g - nf - nq][0] in link]
        cols = [_values(full, ln, f, states[:, ln.column(full, f)])
                for f in [inst.slots[c] for c in pos] + mine]
        rows = np.unique(np.stack(cols, axis=1), axis=0) if cols else np.zeros((1, 0), np.int64)
        parts.append((pos, mine, rows, ln))
    options = [_candidates(full, g) for g in glue]
    for owners in itertools.product(*options):
        chosen = dict(zip(glue, owners, strict=True))
        picks = []
        for pos, mine, rows, ln in parts:
            want = [_seen_as(ln, chosen[g]) for g in mine]
            match = rows[np.all(rows[:, len(pos):] == np.array(want, np.int64), axis=1)] \
                if mine else rows
            picks.append(np.unique(match[:, :len(pos)], axis=0))
        if any(len(p) == 0 for p in picks):
            continue
        if np.prod([len(p) for p in picks], dtype=np.float64) > MAX_COMBINATIONS:
            return f"more than {MAX_COMBINATIONS:,} combinations to examine"
        grids = np.meshgrid(*[np.arange(len(p)) for p in picks], indexing="ij")
        idx = np.zeros((grids[0].size if grids else 1, len(inst.slots)), np.int64)
        for (pos, _, _, _), pick, grid in zip(parts, picks, grids, strict=True):
            idx[:, pos] = pick[grid.ravel()]
        for c, s in enumerate(inst.slots):
            if inst.kinds[c][0] == "resource":
                idx[:, c] = chosen[s]
        bad = np.flatnonzero(inst.table[tuple(idx.T)] == 0)
        if len(bad):
            return _describe_combo(full, inst, [int(v) for v in idx[bad[0]]])
    return ""


def _seen_as(ln: LinkNetwork, owner: int) -> int:
    """How a link network sees a full-network owner value: itself, free, or a stand-in."""
    return owner if owner == 0 or owner - 1 in ln.full_index else ENV


def _describe_combo(full: Network, inst: _Instance, idx: list[int]) -> str:
    nf, nq = len(full.machines), len(full.queues)
    parts = []
    for s, v in zip(inst.slots, idx, strict=True):
        if s < nf:
            mi = full.machine_info[s]
            parts.append(f"{full.machines[s].full_name}={mi.controls[mi.split(v * mi.clocks)[0]]}")
        elif s < nf + nq:
            c, a, b = full.queues[s - nf]
            content = full.queue_contents[full.channel_id[c]][v]
            parts.append(f"queue {c}:{a}->{b} [{', '.join(full.signals[x - 1] for x in content)}]")
        else:
            w, r = full.resource_slots[s - nf - nq]
            parts.append(f"v{w}.{r} " + ("free" if v == 0 else
                                         f"held by {full.machines[v - 1].full_name}"))
    return ", ".join(parts)
