"""Differential test: the compiled network against a naive reference explorer.

Hypothesis writes small random protocols as YAML text (every trigger kind, fifo and rendezvous
channels, lossy or not, sends to peer/all/sender, guards and assignments on one variable,
acquire/release of a resource, end/progress/timeout flags) and picks a small topology. The
reference explorer below interprets the *parsed model* directly — guards through
`expr.evaluate(env)` — on a readable global state, following the semantics written in the
docstring of `fsmspec.semantics.network`; it shares no code with `fsmspec.semantics.network`.

The same explorer also implements the discrete-time semantics of docs/language.md ("Time"):
a clock per machine, read against timeouts and input delays, reset when the control state
changes, and a tick step when no urgent step is enabled. The property runs under both.

Both state spaces are explored completely and compared as sets of readable states, edge by
edge; deadlock and violation states must agree; and the counterexample of `check` must replay
through `net.successors` and be as short as the reference explorer's BFS distance.
"""

from __future__ import annotations

import itertools
from collections import deque
from dataclasses import dataclass
from pathlib import Path

import pytest
from hypothesis import HealthCheck, assume, event, given, settings
from hypothesis.control import currently_in_test_context

from fsmspec import SpecError, build_topology, check_safety, compile_network, parse_protocol_text
from fsmspec.lang.model import (
    ALL,
    ANY,
    PEER,
    SENDER,
    Acquire,
    Assign,
    Protocol,
    Release,
    Send,
    VehicleExpr,
)

from .strategies import protocol_yaml, topologies

MAX_STATES = 1500


# ---------------------------------------------------------------------------------------------
# The reference explorer
# ---------------------------------------------------------------------------------------------

# A readable global state:
#   (((control, (var values in declaration order), clock) per machine key ...),
#    (queue content as a tuple of signal names per (channel, src, dst) ...),
#    (owner machine key or None per (vehicle, resource) ...))
# in the order of Oracle.keys, Oracle.queues and Oracle.slots.


class Blocked(Exception):
    pass


@dataclass
class _World:
    """A mutable copy of a readable state while one step is being built."""

    locs: list
    queues: dict
    owners: dict


class Oracle:
    def __init__(self, protocol: Protocol, n: int, edges: frozenset[tuple[int, int]],
                 timed: bool = False) -> None:
        self.p = protocol
        self.timed = timed
        self.n = n
        self.nb = {v: sorted({b for a, b in edges if a == v} | {a for a, b in edges if b == v})
                   for v in range(n)}
        self.tmpl = {t.name: t for t in protocol.templates}
        self.chan = {c.name: c for c in protocol.channels}
        self.keys = [(v, t.name, p) for v in range(n) for t in protocol.templates
                     for p in (self.nb[v] if t.per == "link" else [None])]
        self.queues = [(c.name, i, j) for c in protocol.channels if c.kind == "fifo"
                       for i in range(n) for j in self.nb[i]]
        self.slots = [(v, r) for v in range(n) for r in protocol.resources]
        self.urgent = False  # whether an urgent step was found while expanding a state
        self.taken: set[tuple[str, int]] = set()  # (template, transition) of a step found

    # -- clocks (discrete time) -----------------------------------------------------------
    def ticks(self, seconds: float) -> int:
        assert self.p.time is not None
        n = seconds / self.p.time.tick
        assert n == int(n)
        return int(n)

    def delay(self, name: str) -> tuple[int, int] | None:
        for d in self.p.delays:
            if d.name == name:
                return self.ticks(d.lo), self.ticks(d.hi)
        return None

    def cap(self, tname: str, control: str) -> int:
        """The largest constant compared with the clock in this control state."""
        t = self.tmpl[tname]
        timeout = t.state(control).timeout
        consts = [0 if timeout is None else self.ticks(timeout)]
        for tr in t.transitions:
            if tr.src == control and tr.trigger.kind == "input":
                consts += list(self.delay(tr.trigger.name) or ())
        return max(consts)

    def trigger_now(self, tname: str, tr, clock: int) -> tuple[bool, bool]:
        """(may fire now, forbids a tick while it can)."""
        kind = tr.trigger.kind
        if not self.timed:
            return True, False
        if kind == "timeout":
            return clock >= self.ticks(self.tmpl[tname].state(tr.src).timeout), True
        if kind == "input":
            d = self.delay(tr.trigger.name)
            return (True, False) if d is None else (clock >= d[0], clock >= d[1])
        return True, True

    def tick(self, s):
        """The state after one tick, None when no clock changes."""
        locs = tuple((c, vals, min(clock + 1, self.cap(t, c)))
                     for (_, t, _), (c, vals, clock) in zip(self.keys, s[0], strict=True))
        return None if locs == s[0] else (locs, s[1], s[2])

    # -- static checks --------------------------------------------------------------------
    def bad_endpoints(self) -> bool:
        """Whether some instance names, as an explicit id, a vehicle that is not a neighbour,
        in a transition whose guard can hold there (one that cannot is never enabled)."""
        for key in self.keys:
            v, tname, _ = key
            t = self.tmpl[tname]
            for tr in t.transitions:
                if tr.guard is not None and not any(
                        tr.guard.evaluate(self.env(key, values))
                        for values in itertools.product(*(d.domain for d in t.variables))):
                    continue
                ids = [self.vehicle(key, a.to) for a in tr.actions if isinstance(a, Send)]
                if tr.trigger.kind == "receive":
                    ids.append(self.vehicle(key, tr.trigger.source))
                if any(isinstance(w, int) and w not in self.nb[v] for w in ids):
                    return True
        return False

    # -- states ---------------------------------------------------------------------------
    def initial(self):
        locs = tuple((self.tmpl[t].initial.name, tuple(d.init for d in self.tmpl[t].variables), 0)
                     for _, t, _ in self.keys)
        return (locs, tuple(() for _ in self.queues), tuple(None for _ in self.slots))

    def thaw(self, s) -> _World:
        return _World(list(s[0]), dict(zip(self.queues, s[1], strict=True)),
                      dict(zip(self.slots, s[2], strict=True)))

    def freeze(self, w: _World):
        return (tuple(w.locs), tuple(w.queues[q] for q in self.queues),
                tuple(w.owners[r] for r in self.slots))

    def all_end(self, s) -> bool:
        return all(self.tmpl[t].state(control).end
                   for (_, t, _), (control, _, _) in zip(self.keys, s[0], strict=True))

    def vehicle(self, key, who):
        """An endpoint with an expression (`to: (self + 1) % N`) evaluated for `key`."""
        return who.expr.evaluate(self.env(key, ())) if isinstance(who, VehicleExpr) else who

    def sources(self, key, source) -> list[int]:
        v, _, peer = key
        if source == PEER:
            return [peer]
        if source == ANY:
            return list(self.nb[v])
        return [self.vehicle(key, source)]

    # -- steps ----------------------------------------------------------------------------
    def step(self, s) -> tuple[set, bool]:
        """(successor states, whether an out-of-range assignment is enabled here)."""
        succ: set = set()
        flags = {"violation": False}
        self.urgent = False
        for mi, key in enumerate(self.keys):
            v = key[0]
            control, _, clock = s[0][mi]
            for tr in self.tmpl[key[1]].transitions:
                if tr.src != control:
                    continue
                now, urgent = self.trigger_now(key[1], tr, clock)
                if not now:
                    continue
                flags["urgent"] = urgent
                trig = tr.trigger
                if trig.kind != "receive":
                    self.fire(self.thaw(s), mi, tr, None, succ, flags)
                    continue
                if self.chan[trig.channel].kind == "rendezvous":
                    continue  # joins a sender's step
                for src in self.sources(key, trig.source):
                    if src not in self.nb[v]:
                        continue  # no such queue; its guard never holds (see bad_endpoints)
                    w = self.thaw(s)
                    q = w.queues[(trig.channel, src, v)]
                    if q and q[0] == trig.name:
                        w.queues[(trig.channel, src, v)] = q[1:]
                        self.fire(w, mi, tr, src, succ, flags)
        for q in self.queues:
            if self.chan[q[0]].lossy:
                w = self.thaw(s)
                if w.queues[q]:
                    w.queues[q] = w.queues[q][1:]
                    succ.add(self.freeze(w))
        if self.timed and not self.urgent and (after := self.tick(s)) is not None:
            succ.add(after)
        return succ, flags["violation"]

    def fire(self, w: _World, mi: int, tr, sender, succ: set, flags: dict) -> None:
        key = self.keys[mi]
        try:
            outcome = self.local_effects(w, mi, tr, sender)
        except Blocked:
            return
        if outcome is None:
            return
        rv = [a for a in tr.actions if isinstance(a, Send)
              and self.chan[a.channel].kind == "rendezvous"]
        if not rv:
            if outcome == "overflow":
                flags["violation"] = True
            else:
                succ.add(self.freeze(w))
                self.taken.add((key[1], tr.index))
                self.urgent = self.urgent or flags["urgent"]
            return
        a = rv[0]
        dst = sender if a.to == SENDER else key[2] if a.to == PEER else self.vehicle(key, a.to)
        for mj, key2 in enumerate(self.keys):
            if key2[0] != dst:
                continue
            for tr2 in self.tmpl[key2[1]].transitions:
                trig = tr2.trigger
                if (tr2.src != w.locs[mj][0] or trig.kind != "receive"
                        or trig.channel != a.channel or trig.name != a.signal
                        or key[0] not in self.sources(key2, trig.source)):
                    continue
                w2 = _World(list(w.locs), dict(w.queues), dict(w.owners))
                try:
                    outcome2 = self.local_effects(w2, mj, tr2, key[0])
                except Blocked:
                    continue
                if outcome2 is None:
                    continue
                if "overflow" in (outcome, outcome2):
                    flags["violation"] = True
                else:
                    succ.add(self.freeze(w2))
                    self.taken |= {(key[1], tr.index), (key2[1], tr2.index)}
                    self.urgent = self.urgent or flags["urgent"]

    def env(self, key, values) -> dict:
        """The names a guard or an assignment of machine `key` sees."""
        v, tname, peer = key
        env = {"self": v, "degree": len(self.nb[v]), "N": self.n,
               **{a.name: a.init for a in self.p.attributes}}  # the defaults: no topology sets them
        if peer is not None:
            env["peer"] = peer
        # values (): an endpoint expression, which reads no variable
        env.update(zip((d.name for d in self.tmpl[tname].variables), values, strict=False))
        return env

    def local_effects(self, w: _World, mi: int, tr, sender) -> str | None:
        """Apply one machine's transition to `w`: None if its guard is false, "overflow" if an
        assignment leaves its range, else "ok"; raises Blocked for a full fifo or a busy or
        foreign resource. Rendezvous sends are left to `fire`."""
        key = self.keys[mi]
        v, tname, peer = key
        t = self.tmpl[tname]
        env = self.env(key, w.locs[mi][1])
        if tr.guard is not None and not tr.guard.evaluate(env):
            return None
        outcome = "ok"
        decls = {d.name: d for d in t.variables}
        for a in tr.actions:
            if isinstance(a, Assign):
                value = a.expr.evaluate(env)
                d = decls[a.var]
                if d.type.kind == "int" and not d.lo <= value <= d.hi:
                    outcome = "overflow"
                env[a.var] = value
            elif isinstance(a, Send):
                if self.chan[a.channel].kind == "rendezvous":
                    continue
                if a.to == ALL:
                    dests = self.nb[v]
                elif a.to == SENDER:
                    dests = [sender]
                elif a.to == PEER:
                    dests = [peer]
                else:
                    dests = [self.vehicle(key, a.to)]
                for dst in dests:
                    q = w.queues[(a.channel, v, dst)]
                    if len(q) >= self.chan[a.channel].capacity:
                        raise Blocked
                    w.queues[(a.channel, v, dst)] = q + (a.signal,)
            elif isinstance(a, Acquire):
                if w.owners[(v, a.resource)] is not None:
                    raise Blocked
                w.owners[(v, a.resource)] = key
            elif isinstance(a, Release):
                if w.owners[(v, a.resource)] != key:
                    raise Blocked
                w.owners[(v, a.resource)] = None
        clock = w.locs[mi][2] if tr.dst == tr.src else 0  # a new control state restarts it
        w.locs[mi] = (tr.dst, tuple(env[d.name] for d in t.variables), clock)
        return outcome

    # -- exploration ----------------------------------------------------------------------
    def explore(self, cap: int = MAX_STATES):
        """BFS: distance of each reachable state, its successors, and its violation flag."""
        init = self.initial()
        dist = {init: 0}
        graph: dict = {}
        violating: set = set()
        todo = deque([init])
        while todo:
            s = todo.popleft()
            succ, bad = self.step(s)
            graph[s] = succ
            if bad:
                violating.add(s)
            for t in succ:
                if t not in dist:
                    dist[t] = dist[s] + 1
                    if len(dist) > cap:
                        return None
                    todo.append(t)
        return dist, graph, violating


# ---------------------------------------------------------------------------------------------
# Mapping the compiled network's states to readable ones
# ---------------------------------------------------------------------------------------------


def readable_of(net, oracle: Oracle):
    index = {(m.vehicle, m.template.name, m.peer): m.index for m in net.machines}
    assert sorted(index) == sorted(oracle.keys)
    assert sorted(net.queues) == sorted(oracle.queues)
    assert sorted(net.resource_slots) == sorted(oracle.slots)
    key_of = {i: k for k, i in index.items()}
    order = [index[k] for k in oracle.keys]
    decls = {t.name: [d.name for d in t.variables] for t in net.protocol.templates}

    def readable(state):
        locs = []
        for k, m in zip(oracle.keys, order, strict=True):
            control, values = net.local(state, m)
            assert sorted(values) == sorted(decls[k[1]])
            locs.append((control, tuple(values[name] for name in decls[k[1]]),
                         net.clock(state, m)))
        queues = tuple(net.queue(state, c, i, j) for c, i, j in oracle.queues)
        owners = []
        for v, r in oracle.slots:
            o = net.owner(state, v, r)
            owners.append(None if o is None else key_of[o])
        return (tuple(locs), queues, tuple(owners))
    return readable


def explore_network(net, cap: int):
    init = net.initial_state
    seen = {init: 0}
    todo = deque([init])
    graph = {}
    while todo:
        s = todo.popleft()
        graph[s] = net.successor_states(s)
        for t in graph[s]:
            if t not in seen:
                seen[t] = seen[s] + 1
                assert len(seen) <= cap, "the network has more states than the reference"
                todo.append(t)
    return seen, graph


# ---------------------------------------------------------------------------------------------
# The property
# ---------------------------------------------------------------------------------------------


def compare(text: str, spec: str, n: int, edges: frozenset[tuple[int, int]],
            cap: int = MAX_STATES, time: str = "untimed") -> str:
    protocol, _ = parse_protocol_text(text, "gen.yaml")
    graph = build_topology(spec, n)
    assert sorted(graph.nodes) == list(range(n))
    assert {tuple(sorted(e)) for e in graph.edges} == set(edges)
    oracle = Oracle(protocol, n, edges, timed=time == "discrete")
    if oracle.bad_endpoints():
        with pytest.raises(SpecError, match="not a neighbour"):
            compile_network(protocol, graph, time)
        return "compile error"
    net = compile_network(protocol, graph, time)
    explored = oracle.explore(cap)
    if explored is None:
        assume(False)  # more than `cap` states: too big for a generated case
    dist, ograph, oviolating = explored
    size = "<10" if len(dist) < 10 else "<100" if len(dist) < 100 else ">=100"
    readable = readable_of(net, oracle)
    assert readable(net.initial_state) == oracle.initial()

    seen, ngraph = explore_network(net, cap + 1)
    as_readable = {s: readable(s) for s in seen}
    assert len(set(as_readable.values())) == len(seen), "two network states read the same"
    assert set(as_readable.values()) == set(dist), "reachable state sets differ"
    for s, succ in ngraph.items():
        r = as_readable[s]
        assert {as_readable[t] for t in succ} == ograph[r], f"successors differ at {r}"
        assert net.is_valid_end(s) == oracle.all_end(r)
        assert (net.violation(s) is not None) == (r in oviolating), f"violation differs at {r}"
        assert set(net.not_at_end(s)) == {
            i for i, m in enumerate(net.machines)
            if not net.protocol.template(m.template.name).state(net.local(s, i)[0]).end}

    deadlocks = {r for r, succ in ograph.items() if not succ and not oracle.all_end(r)}
    bad = deadlocks | oviolating
    report = check_safety(protocol, graph, time=time, coverage=True)
    if not bad:
        assert report.verdict == "holds"
        assert report.trace is None
        assert report.stats.states == len(dist)
        # the control states no reachable state visits, per template (fsmspec.checks.coverage)
        visited: dict[str, set[str]] = {}
        for r in dist:
            for (_, t, _), (c, _, _) in zip(oracle.keys, r[0], strict=True):
                visited.setdefault(t, set()).add(c)
        expected = tuple((t.name, tuple(st.name for st in t.states
                                        if st.name not in visited.get(t.name, ())))
                         for t in protocol.templates)
        assert report.unreached == tuple(e for e in expected if e[1]), "unreached states differ"
        untaken = tuple((t.name, tuple(tr.index for tr in t.transitions
                                       if (t.name, tr.index) not in oracle.taken))
                        for t in protocol.templates)
        assert report.untaken == tuple(e for e in untaken if e[1]), "untaken transitions differ"
        if report.unreached and currently_in_test_context():
            event("some control state is never reached")
        return f"holds, {size} states"
    assert report.verdict == "violated"
    trace = report.trace
    assert trace is not None
    assert trace.states[0] == net.initial_state
    assert len(trace.states) == len(trace.steps) + 1
    for k, step in enumerate(trace.steps):
        a, b = trace.states[k], trace.states[k + 1]
        targets = [t for st_, t in net.successors(a) if st_ == step]
        assert b in targets, "the counterexample does not replay through net.successors"
    last = trace.states[-1]
    shortest = min(dist[r] for r in bad)
    assert len(trace) == shortest == dist[readable(last)]
    if report.kind == "deadlock":
        assert net.successors(last) == []
        assert not net.is_valid_end(last)
        assert readable(last) in deadlocks
        assert readable(last) not in oviolating  # a violation is reported before a deadlock
    else:
        assert report.kind == "violation"
        assert readable(last) in oviolating
        assert net.violation(last) == report.reason
    return f"{report.kind}, {size} states"


@pytest.mark.slow
@settings(max_examples=400, deadline=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])
@given(protocol_yaml(), topologies())
def test_network_agrees_with_reference_explorer(text, topo):
    spec, n, edges = topo
    outcome = compare(text, spec, n, edges)
    event(outcome)  # see the mix with --hypothesis-show-statistics


@pytest.mark.slow
@settings(max_examples=300, deadline=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])
@given(protocol_yaml(timed=True), topologies())
def test_discrete_network_agrees_with_reference_explorer(text, topo):
    spec, n, edges = topo
    outcome = compare(text, spec, n, edges, time="discrete")
    event(outcome)


EXAMPLES = sorted((Path(__file__).parents[2] / "examples" / "protocols").glob("*.yaml"))
# Every example untimed, and discrete too where it declares a tick.
RUNS = [(p, "untimed") for p in EXAMPLES] + [
    (p, "discrete") for p in EXAMPLES
    if parse_protocol_text(p.read_text(encoding="utf-8"))[0].time is not None]


TOPOS = [("line", 2, frozenset({(0, 1)})), ("star", 3, frozenset({(0, 1), (0, 2)}))]
# The previous designs (acs_v1, scs_v1) have ~96 k discrete-time states on the star of 3, beyond
# the reference explorer's budget: under discrete time they are compared on the line of 2.
CASES = [(p, t, *topo) for p, t in RUNS for topo in TOPOS
         if not (t == "discrete" and p.stem.endswith("_v1") and topo[0] == "star")]


@pytest.mark.parametrize("path,time,spec,n,edges", CASES,
                         ids=lambda r: getattr(r, "stem", r) if not isinstance(r, frozenset)
                         else "")
def test_examples_agree_with_reference_explorer(path, time, spec, n, edges):
    explored = compare(path.read_text(encoding="utf-8"), spec, n, edges, cap=40_000, time=time)
    assert explored.split(",")[0] in ("holds", "deadlock", "violation")
