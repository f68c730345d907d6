"""Diagrams as neutral data: state graphs (templates, reachable products) and sequence charts.

This module decides *what* a diagram shows; `render_mermaid`, `render_dot` and `render_svg` decide
only how it looks. Nothing here knows a file format, and nothing in the model knows diagrams.

- `template_graph`: one node per control state (its flags as notes), one edge per transition,
  labelled `trigger [guard] / actions` (`Transition.label`).
- `product_graph`: the reachable global states of a compiled network, explored with
  `Network.successors` (the single semantics); deadlock states and the checker's shortest
  counterexample are marked.
- `sequence_chart`: a counterexample (`fsmspec.semantics.trace.Trace`) as one lifeline per vehicle,
each
  sent message an arrow and each local move a note.

Roles (a small closed vocabulary the renderers style):
  nodes: initial, end, progress, timeout, deadlock, violation, trace
  edges: trace
  arrows: fifo, rendezvous, dropped; notes: move, loss, final, verdict
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING

from fsmspec.lang.model import Template, Transition

if TYPE_CHECKING:  # annotations only: `fsmspec diagram --help` does not load the network
    from fsmspec.semantics.network import Network, State, Step
    from fsmspec.semantics.trace import Trace

NODE_ROLES = ("initial", "end", "progress", "timeout", "deadlock", "violation", "trace")

#: Reachable products larger than this are refused by default (the exploration stays quick;
#: above PRODUCT_READABLE states the diagram is a summary).
PRODUCT_LIMIT = 1000
#: Above this many states a product is drawn as a summary (one box per combination of control
#: states) unless every state is asked for: twenty boxes with their notes fill a page column.
PRODUCT_READABLE = 20
#: A summary with more boxes than this is not drawn when there is a counterexample to show:
#: the counterexample's neighbourhood is (`trace_neighbourhood`).
SUMMARY_LIMIT = 60
#: How far a refused product is still counted, to say how many states it has.
PRODUCT_COUNT_CAP = 250_000


class ProductTooLarge(Exception):
    """The reachable product has more states than the limit; `states` counts them (or the cap)."""

    def __init__(self, states: int, limit: int, exact: bool) -> None:
        self.states, self.limit, self.exact = states, limit, exact
        count = f"{states:,}" if exact else f"more than {states - 1:,}"
        super().__init__(f"the reachable product has {count} states, more than the limit of "
                         f"{limit:,}")


# ---- state graphs ---------------------------------------------------------------------------
@dataclass(frozen=True)
class Node:
    """A box of a state graph: a stable id (letters, digits, underscore), a name, note lines."""

    id: str
    label: str
    notes: tuple[str, ...] = ()
    roles: frozenset[str] = frozenset()


@dataclass(frozen=True)
class Edge:
    """An arrow of a state graph; `step` numbers it along the counterexample (0: not on it)."""

    src: str
    dst: str
    label: str
    roles: frozenset[str] = frozenset()
    step: int = 0


@dataclass(frozen=True)
class Graph:
    """A directed state graph. `initial` lists the ids entered from the start marker."""

    name: str
    title: str
    nodes: tuple[Node, ...]
    edges: tuple[Edge, ...]
    initial: tuple[str, ...] = ()
    notes: tuple[str, ...] = ()

    def node(self, node_id: str) -> Node:
        return next(n for n in self.nodes if n.id == node_id)


def state_flags(template: Template, name: str) -> tuple[str, ...]:
    """The flags of one control state, as short words: initial, valid end, progress, timeout."""
    s = template.state(name)
    flags = []
    if s.initial:
        flags.append("initial")
    if s.end:
        flags.append("valid end")
    if s.progress:
        flags.append("progress")
    if s.timeout is not None:
        flags.append(f"timeout {s.timeout:g} s")
    return tuple(flags)


def edge_label(t: Transition) -> str:
    """A transition's label in a template diagram: its `name`, if it has one, before
    `trigger [guard] / actions` ("start searching: ?ack<-peer")."""
    label = t.label()
    return f"{t.name}: {label}" if t.name and label else t.name or label


def template_graph(template: Template, protocol_name: str = "") -> Graph:
    """One template as a state graph: its control states with flags, its transitions."""
    ids = {s.name: f"s{k}" for k, s in enumerate(template.states)}
    nodes = []
    for s in template.states:
        roles = {r for r, on in (("initial", s.initial), ("end", s.end),
                                 ("progress", s.progress), ("timeout", s.timeout is not None))
                 if on}
        nodes.append(Node(ids[s.name], s.name, state_flags(template, s.name), frozenset(roles)))
    edges = tuple(Edge(ids[t.src], ids[t.dst], edge_label(t)) for t in template.transitions)
    title = f"{protocol_name} · {template.name}" if protocol_name else template.name
    return Graph(template.name, f"{title} (one per {template.per})", tuple(nodes), edges,
                 tuple(ids[s.name] for s in template.states if s.initial))


# ---- the reachable product ------------------------------------------------------------------
def step_label(net: Network, step: Step) -> str:
    """One global step in a line: who moved (and why), what was sent, received or lost."""
    if step.kind == "tick":
        return "tick"
    parts = []
    for mv in step.moves:
        m = net.machines[mv.machine]
        tr = m.template.transitions[mv.transition]
        label = tr.label()
        parts.append(f"{m.full_name} {mv.src}→{mv.dst}" + (f" ({label})" if label else ""))
    for msg in getattr(step, "dropped", ()):
        parts.append(f"{msg.signal} {msg.src}→{msg.dst} lost, queue full ({msg.channel})")
    if step.lost is not None:
        msg = step.lost
        parts.append(f"lost {msg.signal} {msg.src}→{msg.dst} ({msg.channel})")
    return " + ".join(parts)


def state_lines(net: Network, state: State) -> tuple[str, ...]:
    """A global state, one line per vehicle, then the queues and resources in use."""
    lines = []
    for v in range(net.n):
        parts = []
        for m in net.machines_of(v):
            control, values = net.local(state, m)
            vals = ",".join(f"{k}={val}" for k, val in values.items())
            at = f"@{net.clock(state, m)}" if net.clock_matters(state, m) else ""
            parts.append(f"{net.machines[m].name}={control}" + (f"({vals})" if vals else "") + at)
        lines.append(f"v{v} " + " ".join(parts))
    for chan, i, j in net.queues:
        content = net.queue(state, chan, i, j)
        if content:
            lines.append(f"{chan} {i}→{j} holds {','.join(content)}")
    for v, r in net.resource_slots:
        owner = net.owner(state, v, r)
        if owner is not None:
            lines.append(f"v{v}.{r} held by {net.machines[owner].name}")
    return tuple(lines)


@dataclass(frozen=True)
class Product:
    """The reachable product as data, before it becomes a `Graph`."""

    states: tuple[State, ...]
    steps: tuple[tuple[int, Step, int], ...]  # (source index, step, target index)


def explore_product(net: Network, limit: int = PRODUCT_LIMIT,
                    count_cap: int = PRODUCT_COUNT_CAP) -> Product:
    """Every reachable state and step, in breadth-first order (raises ProductTooLarge)."""
    from fsmspec.semantics.network import require_machines  # noqa: PLC0415 (see the imports)

    require_machines(net.protocol, net.graph)
    net.require_invariants()  # its states are marked where one fails
    index: dict[State, int] = {net.initial_state: 0}
    order: list[State] = [net.initial_state]
    steps: list[tuple[int, Step, int]] = []
    cursor = 0
    while cursor < len(order):
        for step, target in net.successors(order[cursor]):
            if target not in index:
                if len(order) >= limit:
                    raise _too_large(net, index, order, limit, count_cap)
                index[target] = len(order)
                order.append(target)
            steps.append((cursor, step, index[target]))
        cursor += 1
    return Product(tuple(order), tuple(steps))


def _too_large(net: Network, index: dict, order: list, limit: int, cap: int) -> ProductTooLarge:
    """Count on (states only, up to `cap`) so the refusal can say how big the product is."""
    seen = set(index)
    frontier = list(order)
    cursor = 0
    while cursor < len(frontier):
        for target in net.successor_states(frontier[cursor]):
            if target not in seen:
                if len(seen) >= cap:
                    return ProductTooLarge(cap + 1, limit, False)
                seen.add(target)
                frontier.append(target)
        cursor += 1
    return ProductTooLarge(len(seen), limit, True)


def product_graph(net: Network, trace: Trace | None = None, limit: int = PRODUCT_LIMIT,
                  title: str = "", count_cap: int = PRODUCT_COUNT_CAP,
                  summary_above: int | None = None) -> Graph:
    """The reachable product of `net`, deadlocks marked and `trace` (a counterexample) drawn.

    With `summary_above`, a product of more states is drawn as `product_summary` instead; when
    that has more than SUMMARY_LIMIT boxes too and there is a counterexample, as
    `trace_neighbourhood`.
    """
    prod = explore_product(net, limit, count_cap)
    if summary_above is None or len(prod.states) <= summary_above:
        return _states_graph(net, prod, trace, title)
    summary = product_summary(net, prod, trace, title)
    if len(summary.nodes) > SUMMARY_LIMIT and trace is not None:
        return trace_neighbourhood(net, prod, trace, title)
    return summary


def trace_neighbourhood(net: Network, prod: Product, trace: Trace, title: str = "") -> Graph:
    """The counterexample's states, the states one step off it and the steps from the path:
    what a product too large even to summarise shows of a violation."""
    index = {s: k for k, s in enumerate(prod.states)}
    path = {index[s] for s in trace.states}
    keep = path | {dst for src, _, dst in prod.steps if src in path}
    g = _states_graph(net, prod, trace, title, keep, path)
    note = (f"{len(prod.states)} reachable states and {len(prod.steps)} steps; drawn: the "
            f"counterexample's {len(path)} states and the {len(keep) - len(path)} states one "
            "step off it; 'fsmspec diagram --product --full --format svg' draws every state")
    return replace(g, notes=(note,))


def _states_graph(net: Network, prod: Product, trace: Trace | None, title: str,
                  keep: set[int] | None = None, sources: set[int] | None = None) -> Graph:
    """One box per state of `prod` (those in `keep`), one arrow per step (those from
    `sources`, into `keep`)."""
    on_trace_states: set[State] = set(trace.states) if trace else set()
    trace_steps: dict[tuple[State, Step, State], int] = {}
    if trace:
        for k, (a, st, b) in enumerate(zip(trace.states, trace.steps, trace.states[1:],
                                                   strict=False), 1):
            trace_steps.setdefault((a, st, b), k)
    has_out = {src for src, _, _ in prod.steps}
    nodes = []
    for k, s in enumerate(prod.states):
        if keep is not None and k not in keep:
            continue
        roles = set()
        if k == 0:
            roles.add("initial")
        if net.is_valid_end(s):
            roles.add("end")
        elif k not in has_out:
            roles.add("deadlock")
        if net.violation(s) is not None:
            roles.add("violation")
        if s in on_trace_states:
            roles.add("trace")
        notes = state_lines(net, s)
        if "deadlock" in roles:
            notes = ("DEADLOCK", *notes)
        nodes.append(Node(f"p{k}", f"S{k}", notes, frozenset(roles)))
    edges = []
    for src, st, dst in prod.steps:
        if sources is not None and src not in sources or keep is not None and dst not in keep:
            continue
        k = trace_steps.pop((prod.states[src], st, prod.states[dst]), 0)
        edges.append(Edge(f"p{src}", f"p{dst}", step_label(net, st),
                          frozenset({"trace"}) if k else frozenset(), k))
    notes = (f"{len(nodes)} reachable states, {len(edges)} steps",)
    return Graph("product", title or f"{net.protocol.name}: reachable product, N={net.n}",
                 tuple(nodes), tuple(edges), ("p0",), notes)


def control_key(net: Network, state: State) -> tuple[str, ...]:
    """The control state of every machine: what a summary box of the product stands for."""
    return tuple(net.local(state, m)[0] for m in range(len(net.machines)))


def product_summary(net: Network, prod: Product, trace: Trace | None = None,
                    title: str = "") -> Graph:
    """The product with the states that agree on every machine's control state merged into one
    box (values, queues, clocks and resources differ inside it), the steps between two boxes
    merged into one arrow labelled by the vehicles that move. A box holding a deadlock state
    is a deadlock box; the counterexample's boxes are outlined, its arrows numbered by their
    first step."""
    group: dict[tuple[str, ...], int] = {}
    member = []
    for s in prod.states:
        member.append(group.setdefault(control_key(net, s), len(group)))
    count = [0] * len(group)
    for g in member:
        count[g] += 1
    has_out = {src for src, _, _ in prod.steps}
    roles: list[set[str]] = [set() for _ in group]
    roles[member[0]].add("initial")
    for k, s in enumerate(prod.states):
        r = roles[member[k]]
        if net.is_valid_end(s):
            r.add("end")
        elif k not in has_out:
            r.add("deadlock")
        if net.violation(s) is not None:
            r.add("violation")
    index = {s: k for k, s in enumerate(prod.states)}
    trace_steps: dict[tuple[int, int], int] = {}
    if trace:
        for s in trace.states:
            roles[member[index[s]]].add("trace")
        for k, (a, b) in enumerate(zip(trace.states, trace.states[1:], strict=False), 1):
            trace_steps.setdefault((member[index[a]], member[index[b]]), k)
    nodes = []
    for key, g in group.items():
        lines = []
        for v in range(net.n):
            parts = [f"{net.machines[m].name}={key[m]}" for m in net.machines_of(v)]
            lines.append(f"v{v} " + " ".join(parts))
        lines.append(f"{count[g]} state" + ("" if count[g] == 1 else "s"))
        if "deadlock" in roles[g]:
            lines.insert(0, "DEADLOCK")
        nodes.append(Node(f"g{g}", f"C{g}", tuple(lines), frozenset(roles[g])))
    arrows: dict[tuple[int, int], list[str]] = {}
    for src, st, dst in prod.steps:
        labels = arrows.setdefault((member[src], member[dst]), [])
        label = _summary_label(net, st)
        if label not in labels:
            labels.append(label)
    edges = []
    for (a, b), labels in arrows.items():
        k = trace_steps.get((a, b), 0)
        edges.append(Edge(f"g{a}", f"g{b}", ", ".join(labels),
                          frozenset({"trace"}) if k else frozenset(), k))
    notes = (f"{len(prod.states)} reachable states and {len(prod.steps)} steps, drawn as "
             f"{len(nodes)} boxes of the states with the same control states; "
             "'fsmspec diagram --product --full' draws every state",)
    return Graph("product", title or f"{net.protocol.name}: reachable product, N={net.n}",
                 tuple(nodes), tuple(edges), (f"g{member[0]}",), notes)


def _summary_label(net: Network, step: Step) -> str:
    """A step in a summary: only which vehicles moved (the boxes say from where to where), or
    tick, or loss; long labels made the summaries as wide as the products they summarise."""
    if step.kind == "tick":
        return "tick"
    movers = sorted({net.machines[mv.machine].vehicle for mv in step.moves})
    parts = ["+".join(f"v{v}" for v in movers)] if movers else []
    if getattr(step, "dropped", ()) or step.lost is not None:
        parts.append("loss")
    return " ".join(parts)


# ---- sequence charts ------------------------------------------------------------------------
@dataclass(frozen=True)
class Arrow:
    """A message from one lifeline to another, drawn at the step that sent it."""

    step: int
    src: int
    dst: int
    label: str
    role: str  # "fifo" | "rendezvous" | "dropped" (sent into a full lossy FIFO, lost)


@dataclass(frozen=True)
class Note:
    """Text over one or more lifelines: a local move, a loss, a final state, the verdict."""

    step: int
    over: tuple[int, ...]
    text: str
    role: str  # "move" | "loss" | "time" | "final" | "verdict"


@dataclass(frozen=True)
class SequenceChart:
    """A counterexample as a message sequence chart: lifelines are vehicles."""

    title: str
    lifelines: tuple[str, ...]
    events: tuple[Arrow | Note, ...]
    steps: int = 0
    notes: tuple[str, ...] = field(default=())


def _move_text(net: Network, step: Step, k: int) -> dict[int, list[str]]:
    """Per vehicle, what its machines did in step k (one note line per move)."""
    out: dict[int, list[str]] = {}
    for i, mv in enumerate(step.moves):
        m = net.machines[mv.machine]
        tr = m.template.transitions[mv.transition]
        why = tr.label()
        if i == 0 and step.cause == "timeout" and "timeout" not in why:
            why = f"timeout {why}".strip()
        text = f"{k}. {m.name}: {mv.src} → {mv.dst}" + (f" ({why})" if why else "")
        out.setdefault(m.vehicle, []).append(text)
    return out


def sequence_chart(net: Network, trace: Trace, title: str = "",
                   verdict: str = "") -> SequenceChart:
    """A trace as a chart: per step, the movers' notes, then one arrow per message sent.

    A FIFO message is drawn when it is sent (what the receiver does with it is its note later);
    a loss is a note over the receiving vehicle; a rendezvous is one arrow; a message sent into
    a full lossy queue is a crossed arrow; a run of discrete-time ticks is one note over every
    lifeline. The chart ends with
    each vehicle's final control states and, when given, the verdict over every lifeline.
    """
    events: list[Arrow | Note] = []
    for k, step in enumerate(trace.steps, 1):
        if step.kind == "tick":
            if k < len(trace.steps) and trace.steps[k].kind == "tick":
                continue  # the run of ticks is noted at its last tick
            first = k
            while first > 1 and trace.steps[first - 2].kind == "tick":
                first -= 1
            what = f"{k}. tick" if first == k else f"{first}-{k}. {k - first + 1} ticks"
            events.append(Note(k, tuple(range(net.n)), what, "time"))
            continue
        for v, lines in sorted(_move_text(net, step, k).items()):
            for line in lines:
                events.append(Note(k, (v,), line, "move"))
        for msg in step.sent:
            role = "rendezvous" if net.protocol.channel(msg.channel).kind == "rendezvous" \
                else "fifo"
            events.append(Arrow(k, msg.src, msg.dst, f"{msg.signal} ({msg.channel})", role))
        for msg in getattr(step, "dropped", ()):  # sent into a full lossy FIFO
            events.append(Arrow(k, msg.src, msg.dst,
                                f"{msg.signal} ({msg.channel}) lost: queue full", "dropped"))
        if step.lost is not None:
            msg = step.lost
            events.append(Note(k, (msg.dst,), f"{k}. {msg.signal} from v{msg.src} lost "
                                              f"({msg.channel})", "loss"))
    last = trace.states[-1]
    stuck = set(net.not_at_end(last))
    end = len(trace.steps) + 1
    for v in range(net.n):
        parts = []
        for m in net.machines_of(v):
            control, _ = net.local(last, m)
            parts.append(f"{net.machines[m].name}={control}" + ("" if m in stuck else " (end)"))
        events.append(Note(end, (v,), "final: " + ", ".join(parts), "final"))
    if verdict:
        events.append(Note(end, tuple(range(net.n)), verdict, "verdict"))
    queued = net.describe(last)["queues"]
    notes = tuple(f"still queued: {q} [{','.join(c)}]" for q, c in queued.items())
    return SequenceChart(title or f"{net.protocol.name}: counterexample, N={net.n}",
                         tuple(f"v{v}" for v in range(net.n)), tuple(events),
                         len(trace.steps), notes)


def chart_as_dict(chart: SequenceChart) -> dict:
    """A chart as JSON-ready data."""
    events = []
    for e in chart.events:
        if isinstance(e, Arrow):
            events.append({"step": e.step, "type": "message", "from": e.src, "to": e.dst,
                           "label": e.label, "role": e.role})
        else:
            events.append({"step": e.step, "type": "note", "over": list(e.over),
                           "text": e.text, "role": e.role})
    return {"title": chart.title, "lifelines": list(chart.lifelines), "steps": chart.steps,
            "events": events, "notes": list(chart.notes)}


def graphs_for(templates: Sequence[Template], protocol_name: str) -> list[Graph]:
    return [template_graph(t, protocol_name) for t in templates]
