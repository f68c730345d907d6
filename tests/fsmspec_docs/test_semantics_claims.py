"""The prose claims of docs/language.md §Semantics and §Topologies, each run on a tiny protocol."""

from __future__ import annotations

from fsmspec import build_topology, check_safety, compile_network, parse_protocol_text


def net(text: str, topology: str = "line", n: int = 2):
    protocol, _ = parse_protocol_text(text)
    return compile_network(protocol, build_topology(topology, n))


def moves(network, state) -> list[tuple[str, ...]]:
    """Each enabled step as its kind and the (src->dst) of the machines that move."""
    return sorted((st.kind, *(f"{m.src}->{m.dst}" for m in st.moves))
                  for st, _ in network.successors(state))


def after(network, state, *path: str):
    """The state reached by taking, in turn, the steps whose first move is src->dst."""
    for want in path:
        state = next(t for st, t in network.successors(state)
                     if st.moves and f"{st.moves[0].src}->{st.moves[0].dst}" == want)
    return state


TWO_SENDS = """\
signals: [a]
channels: {c: {kind: fifo, capacity: 1, lossy: LOSSY}}
templates:
  T:
    per: link
    states:
      S0: {initial: true}
      S1: {}
      S2: {end: true}
    transitions:
      - {from: S0, to: S1, guard: self == 0, do: [{send: a}]}
      - {from: S1, to: S2, do: [{send: a}]}
      - {from: S0, to: S2, guard: self == 1}
"""


def test_a_send_into_a_full_queue_blocks_lossy_or_not():
    for lossy in ("true", "false"):
        n = net(TWO_SENDS.replace("LOSSY", lossy))
        s = after(n, n.initial_state, "S0->S1")  # vehicle 0's queue to 1 is now full
        kinds = moves(n, s)
        assert ("local", "S1->S2") not in kinds
        assert (("loss",) in kinds) == (lossy == "true")


def test_a_broadcast_blocks_while_any_queue_is_full_and_is_one_step():
    text = """\
signals: [a, b]
channels: {c: {kind: fifo, capacity: 1}}
templates:
  T:
    states:
      S0: {initial: true}
      S1: {end: true}
      S2: {end: true}
    transitions:
      - {from: S0, to: S1, guard: self == 0, do: [{send: a, to: all}]}
      - {from: S1, to: S2, do: [{send: b, to: all}]}
      - {from: S0, to: S2, guard: self != 0, on: {receive: a}}
"""
    n = net(text, "star", 3)
    s = after(n, n.initial_state, "S0->S1")
    assert n.queue(s, "c", 0, 1) == ("a",) and n.queue(s, "c", 0, 2) == ("a",)
    s = after(n, s, "S0->S2")  # vehicle 1 reads its copy; vehicle 2's queue is still full
    assert n.queue(s, "c", 0, 1) == () and ("local", "S1->S2") not in moves(n, s)


def test_release_of_a_resource_not_held_blocks_and_acquire_waits_for_the_holder():
    text = """\
signals: []
resources: [modem]
templates:
  L:
    per: link
    states:
      Idle: {initial: true, end: true}
      Busy: {}
    transitions:
      - {from: Idle, to: Busy, do: [{acquire: modem}]}
      - {from: Busy, to: Idle, do: [{release: modem}]}
      - {from: Idle, to: Idle, do: [{release: modem}]}
"""
    n = net(text, "star", 3)  # vehicle 0 has two link machines sharing one modem
    assert moves(n, n.initial_state).count(("local", "Idle->Idle")) == 0
    s = after(n, n.initial_state, "Idle->Busy")  # v0.L->1 holds v0's modem
    holder = n.owner(s, 0, "modem")
    assert holder is not None and n.machines[holder].full_name == "v0.L->1"
    waiting = [st for st, _ in n.successors(s) if st.moves[0].machine == 1]  # v0.L->2
    assert waiting == []
    assert n.owner(s, 1, "modem") is None  # a resource is per vehicle


def test_timeouts_are_untimed_and_assignments_are_sequential():
    text = """\
signals: [a]
channels: {c: {kind: fifo, capacity: 1}}
templates:
  L:
    per: link
    variables:
      sent: {type: int, min: 0, max: 2}
      last: {type: int, min: 0, max: 2}
    states:
      Idle: {initial: true, end: true}
      Wait: {timeout: 100}
    transitions:
      - {from: Idle, to: Wait, guard: self == 0 and sent < 2,
         do: [{send: a}, {set: {sent: sent + 1, last: sent}}]}
      - {from: Wait, to: Idle, on: {receive: a}}
      - {from: Wait, to: Idle, on: timeout}
      - {from: Idle, to: Wait, guard: self == 1, on: {receive: a}}
"""
    n = net(text)
    s = after(n, n.initial_state, "Idle->Wait")
    assert n.local(s, 0) == ("Wait", {"sent": 1, "last": 1})
    # vehicle 0 may time out before vehicle 1 has even read the message
    assert any(st.cause == "timeout" and st.moves[0].machine == 0 for st, _ in n.successors(s))


def test_a_rendezvous_send_waits_for_a_receiver_and_both_move_in_one_step():
    text = """\
signals: [data]
channels: {o: {kind: rendezvous}}
inputs: [ready]
templates:
  L:
    per: link
    states:
      Start: {initial: true}
      Listen: {}
      Done: {end: true}
    transitions:
      - {from: Start, to: Done, guard: self == 0, do: [{send: data}]}
      - {from: Start, to: Listen, guard: self == 1, on: {input: ready}}
      - {from: Listen, to: Done, on: {receive: data}}
"""
    n = net(text)
    assert moves(n, n.initial_state) == [("local", "Start->Listen")]
    s = after(n, n.initial_state, "Start->Listen")
    assert moves(n, s) == [("rendezvous", "Start->Done", "Listen->Done")]


def test_deadlock_is_no_step_with_a_machine_outside_an_end_state():
    text = """\
signals: [x]
channels: {c: {kind: fifo, capacity: 1}}
templates:
  L:
    per: link
    states:
      A: {initial: true}
      B: {END}
    transitions:
      - {from: A, to: B}
      - {from: B, to: B, on: {receive: x}}
"""
    protocol, _ = parse_protocol_text(text.replace("{END}", "{end: true}"))
    assert check_safety(protocol, build_topology("line", 2)).verdict == "holds"
    protocol, _ = parse_protocol_text(text.replace("{END}", "{}"))
    report = check_safety(protocol, build_topology("line", 2))
    assert (report.verdict, report.kind) == ("violated", "deadlock")
    assert len(report.trace) == 2  # shortest: both machines move to B


def test_an_unexpected_message_at_the_head_blocks_the_queue():
    text = """\
signals: [x, y]
channels: {c: {kind: fifo, capacity: 2}}
templates:
  L:
    per: link
    states:
      A: {initial: true}
      B: {end: true}
    transitions:
      - {from: A, to: B, guard: self == 0, do: [{send: x}, {send: y}]}
      - {from: A, to: B, guard: self == 1, on: {receive: y}}
"""
    protocol, _ = parse_protocol_text(text)
    report = check_safety(protocol, build_topology("line", 2))
    assert report.kind == "deadlock"
    assert report.network.describe(report.trace.states[-1])["queues"] == {"c:0->1": ["x", "y"]}


def test_the_named_topologies():
    assert sorted(build_topology("ring", 2).edges) == [(0, 1)]
    assert build_topology("ring", 1).number_of_nodes() == 1
    assert sorted(build_topology("ring", 4).edges) == [(0, 1), (0, 3), (1, 2), (2, 3)]
    assert sorted(build_topology("line", 3).edges) == [(0, 1), (1, 2)]
    assert sorted(build_topology("star", 4).edges) == [(0, 1), (0, 2), (0, 3)]
    assert build_topology("complete", 4).number_of_edges() == 6
    g = build_topology("0-1,1-2", None)
    assert g.number_of_nodes() == 3 and sorted(g.edges) == [(0, 1), (1, 2)]
    assert build_topology("0-1", 4).number_of_nodes() == 4
