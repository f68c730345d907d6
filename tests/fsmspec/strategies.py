"""Random protocols for the property tests, as YAML text, and small topologies.

`protocol_yaml` writes small random protocols (every trigger kind, fifo and rendezvous
channels, lossy or not, sends to peer/all/sender, guards and assignments on one variable,
acquire/release of a resource, end/progress/timeout flags; with `timed`, a `time:` section,
timeouts and input delays); `topologies` picks a small topology with the edges it should give.
Shared by the differential tests (test_oracle, test_fastcheck, test_dfs, test_liveness,
test_invariants, test_symmetry, test_compose, tests/promela).
"""

from __future__ import annotations

from hypothesis import strategies as st

from fsmspec import SpecError, build_topology, compile_network, parse_protocol_text
from fsmspec.lang.model import ALL, ANY, PEER, SENDER

# ---------------------------------------------------------------------------------------------
# Random protocols, rendered as YAML text
# ---------------------------------------------------------------------------------------------

GUARDS = {
    None: ["true"],
    "bool": ["b", "not b", "b or self == 0"],
    "int": ["x < 1", "x == 0", "x >= 1", "x + 1 <= 1"],
    "enum": ["e == 'lo'", "e != 'lo'"],
}
BUILTIN_GUARDS = {"vehicle": ["self == 0", "degree > 1", "N == 2"],
                  "link": ["self < peer", "self > peer", "degree > 1"]}
ASSIGN = {
    "bool": ["not b", "true", "false"],
    "int": ["x + 1", "x - 1", "0", "1 - x", "x * 2"],
    "enum": ["'hi'", "lo", "'lo' if e == 'hi' else 'hi'"],
}
VAR_NAME = {"bool": "b", "int": "x", "enum": "e"}
# With `params:` (K an int parameter): guards and assignments that read it.
PARAM_GUARDS = {"bool": ["b or K > 0", "b and lead"], "int": ["x < K", "x + K >= 2"],
                "enum": ["K == 1", "not lead"], None: ["self < K", "K == 0", "lead"]}
PARAM_ASSIGN = {"bool": ["K > 1"], "int": ["K", "x + K - 1"], "enum": ["'hi' if K > 0 else 'lo'"]}


def _flow(d: dict) -> str:
    return "{" + ", ".join(f"{k}: {v}" for k, v in d.items()) + "}"


def _q(expr: str) -> str:
    return '"' + expr + '"'


@st.composite
def template_yaml(draw, name: str, signals, channels: dict, inputs, resources,
                  ids: bool, timed: bool = False, params: bool = False) -> str:
    """The YAML text of one template (explicit vehicle ids as endpoints only when `ids`;
    timeouts of 1 to 3 ticks when `timed`, else 5 s; with `params`, the parameter T as every
    timeout, and guards and assignments that read K)."""
    per = draw(st.sampled_from(["vehicle", "link"]))
    var = draw(st.sampled_from([None, "bool", "int", "enum"]))
    lines = [f"  {name}:", f"    per: {per}"]
    if var == "bool":
        init = draw(st.sampled_from(["true", "false"]))
        lines += ["    variables:", f"      b: {{type: bool, init: {init}}}"]
    elif var == "int":
        hi = draw(st.integers(1, 2))
        lines += ["    variables:",
                  f"      x: {{type: int, min: 0, max: {hi}, init: {draw(st.integers(0, hi))}}}"]
    elif var == "enum":
        lines += ["    variables:",
                  f"      e: {{type: enum, values: [lo, hi], init: "
                  f"{draw(st.sampled_from(['lo', 'hi']))}}}"]
    nstates = draw(st.sampled_from([2, 2, 3, 3, 4]))
    timeouts = [draw(st.booleans()) for _ in range(nstates)]
    lines.append("    states:")
    for i in range(nstates):
        flags = {}
        if i == 0:
            flags["initial"] = "true"
        if draw(st.booleans()):
            flags["end"] = "true"
        if draw(st.integers(0, 3)) == 0:
            flags["progress"] = "true"
        if timeouts[i]:
            flags["timeout"] = "T" if params else str(draw(st.integers(1, 3))) if timed else "5"
        lines.append(f"      S{i}: {_flow(flags)}")
    lines.append("    transitions:")
    ntrans = draw(st.integers(2, 5))
    reached = {0}
    for k in range(ntrans):
        starter = k == 0 and draw(st.integers(0, 3)) > 0  # spontaneous and sending, from S0
        # leave a state already reached (mostly), so that the machine does something
        src = draw(st.sampled_from(sorted(reached))) if draw(st.integers(0, 4)) else \
            draw(st.integers(0, nstates - 1))
        if starter:
            src = 0
        dst = draw(st.integers(0, nstates - 1))
        reached.add(dst)
        kinds = ["internal", "receive", "receive"]
        if inputs:
            kinds.append("input")
        if timeouts[src]:
            kinds.append("timeout")
        kind = draw(st.sampled_from([k for k in kinds if k != "receive"] if starter else kinds))
        tr = {"from": f"S{src}", "to": f"S{dst}"}
        trig_chan = None
        if kind == "internal":
            style = draw(st.integers(0, 2))
            if style == 1:
                tr["on"] = "internal"
            elif style == 2:
                tr["on"] = "{internal: true}"
        elif kind == "input":
            tr["on"] = "{input: go}"
        elif kind == "timeout":
            tr["on"] = "timeout"
        else:
            trig_chan = draw(st.sampled_from(sorted(channels)))
            trig = {"receive": draw(st.sampled_from(signals))}
            sources = [None, ANY] + ([PEER] if per == "link" else [])
            source = draw(st.sampled_from(sources))
            if ids and draw(st.integers(0, 3)) == 0:
                source = draw(st.integers(0, 2))
            elif params and draw(st.integers(0, 5)) == 0:
                source = _q("(self + N - 1) % N")
            if source is not None:
                trig["from"] = source
            if len(channels) > 1 or draw(st.booleans()):
                trig["via"] = trig_chan
            tr["on"] = _flow(trig)
        if draw(st.integers(0, 2)) == 0:
            tr["guard"] = _q(draw(st.sampled_from(GUARDS[var] + BUILTIN_GUARDS[per]
                                                  + (PARAM_GUARDS[var] if params else []))))
        actions = []
        rv_sent = False
        for j in range(draw(st.integers(1 if starter else 0, 3))):
            what = "send" if starter and j == 0 else \
                draw(st.sampled_from(["send", "send", "set", "acquire", "release"]))
            if what == "send":
                chan = draw(st.sampled_from(sorted(channels)))
                rv = channels[chan] == "rendezvous"
                if rv and (rv_sent or (trig_chan is not None and channels[trig_chan] ==
                                       "rendezvous")):
                    continue
                targets = ([] if rv else [ALL]) + ([PEER] if per == "link" else []) + \
                    ([SENDER] if kind == "receive" else [])
                if ids and draw(st.integers(0, 3)) == 0:
                    targets = [draw(st.integers(0, 2))]
                elif params and draw(st.integers(0, 5)) == 0:  # often not a neighbour
                    targets = [_q(draw(st.sampled_from(["(self + 1) % N", "(self + K) % N"])))]
                if not targets:
                    continue
                send = {"send": draw(st.sampled_from(signals)),
                        "to": draw(st.sampled_from(targets))}
                if len(channels) > 1 or draw(st.booleans()):
                    send["via"] = chan
                rv_sent = rv_sent or rv
                actions.append(_flow(send))
            elif what == "set" and var is not None:
                expr = draw(st.sampled_from(ASSIGN[var] + (PARAM_ASSIGN[var] if params else [])))
                actions.append(f"{{set: {{{VAR_NAME[var]}: {_q(expr)}}}}}")
            elif what in ("acquire", "release") and resources:
                actions.append(f"{{{what}: r}}")
        if actions:
            tr["do"] = "[" + ", ".join(actions) + "]"
        lines.append(f"      - {_flow(tr)}")
    return "\n".join(lines)


@st.composite
def protocol_yaml(draw, timed: bool = False, params: bool | None = None) -> str:
    """A random protocol; `timed` adds `time: {tick: 1}`, and sometimes a delay to the input;
    `params` (drawn when None) a `params:` section: K (0 to 2) read by guards and assignments,
    C the fifo's capacity, T every timeout, and D the input delay's upper bound; a vehicle
    attribute `lead` read by guards; and destinations and sources given as expressions."""
    if params is None:
        params = draw(st.integers(0, 2)) == 0
    signals = ["a", "b"][: draw(st.integers(1, 2))]
    channels: dict[str, str] = {}
    chan_lines = []
    declared = {}
    if params:
        declared["K"] = str(draw(st.integers(0, 2)))
        declared["T"] = f"{{type: duration, default: {draw(st.integers(1, 3)) if timed else 5}}}"
    if draw(st.booleans()):
        channels["f"] = "fifo"
        capacity = str(draw(st.integers(1, 2)))
        if params:
            declared["C"] = f"{{default: {capacity}, min: 1, max: 2}}"
            capacity = "C"
        chan_lines.append(f"  f: {{kind: fifo, capacity: {capacity}, "
                          f"lossy: {draw(st.sampled_from(['true', 'false']))}}}")
    if not channels or draw(st.booleans()):
        channels["rv"] = "rendezvous"
        chan_lines.append("  rv: {kind: rendezvous}")
    inputs = ["go"] if draw(st.booleans()) else []
    delay = None
    if timed and inputs and draw(st.booleans()):
        lo = draw(st.integers(0, 2))
        delay = (lo, draw(st.integers(lo, 3)))
    resources = ["r"] if draw(st.booleans()) else []
    ids = draw(st.integers(0, 9)) == 0  # sometimes name vehicles by id (often not neighbours)
    templates = [draw(template_yaml(f"T{i}", signals, channels, inputs, resources, ids, timed,
                                    params))
                 for i in range(draw(st.integers(1, 2)))]
    hi = str(delay[1]) if delay else ""
    if params and delay:
        declared["D"] = f"{{type: duration, default: {delay[1]}, min: {delay[0]}}}"
        hi = "D"
    text = ["protocol: gen"] + (["time: {tick: 1}"] if timed else []) + \
        [f"signals: [{', '.join(signals)}]"]
    if declared:
        text += ["params:", *(f"  {k}: {v}" for k, v in declared.items())]
        text.append(f"attributes: {{lead: {{type: bool, default: "
                    f"{draw(st.sampled_from(['true', 'false']))}}}}}")
    if inputs:
        text.append("inputs: [go]" if delay is None else
                    f"inputs: [{{name: go, delay: [{delay[0]}, {hi}]}}]")
    if resources:
        text.append("resources: [r]")
    text += ["channels:", *chan_lines, "templates:", *templates]
    return "\n".join(text) + "\n"


def generated_network(text: str, spec: str, n: int, time: str = "untimed"):
    """The network of a generated protocol on the topology (spec, n) under `time`, or None
    when the two do not fit (a SpecError: e.g. a vehicle id that is not a neighbour; or an
    invariant instance too large to table, which only the checks that read it report)."""
    protocol, _ = parse_protocol_text(text, "gen.yaml")
    try:
        net = compile_network(protocol, build_topology(spec, n), time)
    except SpecError:
        return None
    return None if net.invariant_errors else net


@st.composite
def topologies(draw) -> tuple[str, int, frozenset[tuple[int, int]]]:
    """(spec for build_topology, N, the undirected edges the spec is meant to give)."""
    n = draw(st.integers(2, 3))
    kind = draw(st.sampled_from(["ring", "line", "star", "complete", "custom"]))
    pairs = [(i, j) for i in range(n) for j in range(i + 1, n)]
    if kind == "ring":
        edges = {(i, (i + 1) % n) for i in range(n)}
    elif kind == "line":
        edges = {(i, i + 1) for i in range(n - 1)}
    elif kind == "star":
        edges = {(0, i) for i in range(1, n)}
    elif kind == "complete":
        edges = set(pairs)
    else:
        chosen = draw(st.lists(st.sampled_from(pairs), min_size=1, unique=True))
        edges = set(chosen)
        kind = ",".join(f"{a}-{b}" if draw(st.booleans()) else f"{b}-{a}" for a, b in chosen)
    return kind, n, frozenset(tuple(sorted(e)) for e in edges)
