"""Focused semantic tests of the compiled network, through the public API.

Each test builds a tiny protocol whose behaviour the semantics in `fsmspec.semantics.network` fixes,
and checks the successor relation (steps, queues, owners) or the verdict of `check` / the CLI.
"""

from __future__ import annotations

import json
from collections import deque

from fsmspec import Message, build_topology, check_safety, compile_network, parse_protocol_text
from fsmspec.cli.main import main


def network(text: str, topology: str, n: int):
    protocol, _ = parse_protocol_text(text)
    return compile_network(protocol, build_topology(topology, n))


def reachable(net) -> list:
    seen = {net.initial_state}
    order = [net.initial_state]
    todo = deque(order)
    while todo:
        s = todo.popleft()
        for t in net.successor_states(s):
            if t not in seen:
                seen.add(t)
                order.append(t)
                todo.append(t)
    return order


def control(net, state, vehicle: int, template: str | None = None) -> str:
    (m,) = [m for m in net.machines_of(vehicle)
            if template is None or net.machines[m].template.name == template]
    return net.local(state, m)[0]


def only(steps):
    assert len(steps) == 1, steps
    return steps[0]


# ---- FIFO order and capacity --------------------------------------------------------------

FIFO = """\
signals: [a, b]
channels:
  f: {kind: fifo, capacity: CAP, lossy: LOSSY}
templates:
  snd:
    states:
      S0: {initial: true, end: true}
      S1: {end: true}
      S2: {end: true}
    transitions:
      - {from: S0, to: S1, guard: self == 0, do: [{send: a, to: all}]}
      - {from: S1, to: S2, guard: self == 0, do: [{send: b, to: all}]}
  rcv:
    states:
      R0: {initial: true, end: true}
      R1: {end: true}
      R2: {end: true}
      Wrong: {end: true}
    transitions:
      - {from: R0, to: R1, on: {receive: a}, guard: self == 1}
      - {from: R0, to: Wrong, on: {receive: b}, guard: self == 1}
      - {from: R1, to: R2, on: {receive: b}, guard: self == 1}
"""


def fifo(cap: int, lossy: bool = False) -> str:
    return FIFO.replace("CAP", str(cap)).replace("LOSSY", "true" if lossy else "false")


def test_fifo_delivers_in_order():
    net = network(fifo(2), "line", 2)
    states = reachable(net)
    both = [s for s in states if net.queue(s, "f", 0, 1) == ("a", "b")]
    assert both, "both messages can be queued at once"
    for s in both:
        received = [m for step in net.enabled(s) for m in step.received]
        assert received == [Message("f", 0, 1, "a")], "only the head can be received"
    assert all(control(net, s, 1, "rcv") != "Wrong" for s in states)
    assert any(control(net, s, 1, "rcv") == "R2" for s in states)
    assert check_safety(net.protocol, net.graph).verdict == "holds"


def test_send_into_a_full_fifo_blocks():
    net = network(fifo(1).replace("guard: self == 1}", "guard: self == 9}"), "line", 2)
    (s1,) = [s for s in net.successor_states(net.initial_state)]
    assert net.queue(s1, "f", 0, 1) == ("a",)
    assert control(net, s1, 0, "snd") == "S1"
    assert net.successors(s1) == []  # the second send waits for room that never comes
    # every machine is in an end state there, so this is not a deadlock
    assert net.is_valid_end(s1)
    net2 = network(fifo(2).replace("guard: self == 1}", "guard: self == 9}"), "line", 2)
    (s1,) = net2.successor_states(net2.initial_state)
    (s2,) = net2.successor_states(s1)
    assert net2.queue(s2, "f", 0, 1) == ("a", "b")
    assert control(net2, s2, 0, "snd") == "S2"


def test_full_fifo_blocking_is_a_deadlock_when_not_at_end():
    text = fifo(1).replace("S1: {end: true}", "S1: {}").replace("guard: self == 1}",
                                                                   "guard: self == 9}")
    report = check_safety(*_protocol_and_graph(text, "line", 2))
    assert (report.verdict, report.kind, len(report.trace)) == ("violated", "deadlock", 1)
    assert report.network.queue(report.trace.states[-1], "f", 0, 1) == ("a",)


def _protocol_and_graph(text, topology, n):
    return parse_protocol_text(text)[0], build_topology(topology, n)


# ---- lossy channels -----------------------------------------------------------------------


def test_lossy_fifo_has_loss_steps_dropping_the_head():
    net = network(fifo(2, lossy=True).replace("guard: self == 1}", "guard: self == 9}"),
                  "line", 2)
    (s1,) = [t for step, t in net.successors(net.initial_state)]  # nothing to lose yet
    steps = net.successors(s1)
    kinds = sorted(step.kind for step, _ in steps)
    assert kinds == ["local", "loss"]
    loss, after = next((step, t) for step, t in steps if step.kind == "loss")
    assert loss.lost == Message("f", 0, 1, "a")
    assert loss.moves == () and loss.sent == () and loss.received == ()
    assert net.queue(after, "f", 0, 1) == ()
    s2 = next(t for step, t in steps if step.kind == "local")
    assert net.queue(s2, "f", 0, 1) == ("a", "b")
    loss, after = only([(st, t) for st, t in net.successors(s2) if st.kind == "loss"])
    assert loss.lost.signal == "a"
    assert net.queue(after, "f", 0, 1) == ("b",)  # the head goes, not the tail


def test_reliable_fifo_has_no_loss_steps():
    net = network(fifo(2), "line", 2)
    assert all(step.kind != "loss" for s in reachable(net) for step in net.enabled(s))


def test_a_lost_message_can_leave_a_receiver_waiting():
    # The receiver waits (not at end) in R1 for b; over a lossy channel b may be lost.
    text = fifo(2, lossy=True).replace("R1: {end: true}", "R1: {}")
    report = check_safety(*_protocol_and_graph(text, "line", 2))
    assert (report.verdict, report.kind) == ("violated", "deadlock")
    assert [st.kind for st in report.trace.steps].count("loss") == 1
    assert control(report.network, report.trace.states[-1], 1, "rcv") == "R1"
    lossless = check_safety(*_protocol_and_graph(text.replace("lossy: true", "lossy: false"),
                                          "line", 2))
    assert lossless.verdict == "holds"


# ---- rendezvous ---------------------------------------------------------------------------

RV = """\
signals: [a]
channels:
  rv: {kind: rendezvous}
templates:
  snd:
    per: link
    states:
      S0: {initial: true, end: true}
      S1: {end: true}
    transitions:
      - {from: S0, to: S1, guard: self == 0, do: [{send: a, to: peer}]}
  rcv:
    per: link
    states:
      R0: {initial: true, end: true}
      R1: {end: true}
      R2: {end: true}
    transitions:
      - {from: R0, to: R1, on: {receive: a}}
      - {from: R0, to: R2, on: {receive: a}, guard: ENABLED}
"""


def test_rendezvous_is_one_joint_step_of_sender_and_receiver():
    net = network(RV.replace("ENABLED", "false"), "line", 2)
    step, after = only(net.successors(net.initial_state))
    assert step.kind == "rendezvous"
    assert [net.machines[m.machine].full_name for m in step.moves] == ["v0.snd->1", "v1.rcv->0"]
    assert [(m.src, m.dst) for m in step.moves] == [("S0", "S1"), ("R0", "R1")]
    assert step.sent == (Message("rv", 0, 1, "a"),)
    assert control(net, after, 0, "snd") == "S1" and control(net, after, 1, "rcv") == "R1"
    assert net.queues == ()  # a rendezvous channel has no queue
    assert net.successors(after) == []


def test_rendezvous_offers_one_joint_step_per_matching_receiver():
    net = network(RV.replace("ENABLED", "true"), "line", 2)
    targets = {control(net, t, 1, "rcv") for _, t in net.successors(net.initial_state)}
    assert targets == {"R1", "R2"}


def test_rendezvous_sender_blocks_without_a_ready_receiver():
    text = RV.replace("ENABLED", "false").replace("R0: {initial: true, end: true}",
                                                  "R0: {end: true}").replace(
        "R2: {end: true}", "R2: {initial: true, end: true}")
    net = network(text, "line", 2)
    assert net.successors(net.initial_state) == []
    text = text.replace("S0: {initial: true, end: true}", "S0: {initial: true}")
    report = check_safety(*_protocol_and_graph(text, "line", 2))
    assert (report.kind, len(report.trace)) == ("deadlock", 0)


# ---- broadcast ----------------------------------------------------------------------------

BROADCAST = """\
signals: [a, b]
channels:
  f: {kind: fifo, capacity: CAP}
templates:
  hub:
    states:
      S0: {initial: true, end: true}
      S1: {end: true}
      S2: {end: true}
    transitions:
      - {from: S0, to: S1, guard: self == 0, do: [{send: b, to: 2}]}
      - {from: S1, to: S2, guard: self == 0, do: [{send: a, to: all}]}
"""


def test_broadcast_fills_every_neighbour_queue_in_one_step():
    net = network(BROADCAST.replace("CAP", "2"), "star", 3)
    (s1,) = net.successor_states(net.initial_state)
    step, s2 = only(net.successors(s1))
    assert step.sent == (Message("f", 0, 1, "a"), Message("f", 0, 2, "a"))
    assert net.queue(s2, "f", 0, 1) == ("a",)
    assert net.queue(s2, "f", 0, 2) == ("b", "a")
    assert net.queue(s2, "f", 1, 0) == () and net.queue(s2, "f", 2, 0) == ()


def test_broadcast_is_atomic_one_full_queue_blocks_it_all():
    net = network(BROADCAST.replace("CAP", "1"), "star", 3)
    (s1,) = net.successor_states(net.initial_state)
    assert net.queue(s1, "f", 0, 2) == ("b",)
    assert net.successors(s1) == []
    assert all(net.queue(s, "f", 0, 1) == () for s in reachable(net))


# ---- resources ----------------------------------------------------------------------------

RESOURCE = """\
signals: [a]
resources: [modem]
templates:
  link:
    per: link
    states:
      Idle: {initial: true, end: true}
      Hold: {}
    transitions:
      - {from: Idle, to: Hold, do: [{acquire: modem}]}
      - {from: Hold, to: Idle, do: [{release: modem}]}
      - {from: Idle, to: Idle, do: [{release: modem}]}
"""


def test_a_vehicle_resource_is_held_by_one_machine_at_a_time():
    net = network(RESOURCE, "star", 3)
    states = reachable(net)
    centre = net.machines_of(0)
    assert len(centre) == 2
    for s in states:
        holding = [m for m in centre if net.local(s, m)[0] == "Hold"]
        assert len(holding) <= 1
        assert net.owner(s, 0, "modem") == (holding[0] if holding else None)
        for leaf in (1, 2):
            (m,) = net.machines_of(leaf)
            assert net.owner(s, leaf, "modem") == (m if net.local(s, m)[0] == "Hold" else None)
    # each centre machine can hold it, and two leaves hold theirs at the same time
    assert {net.owner(s, 0, "modem") for s in states} == {None, *centre}
    assert any(net.owner(s, 1, "modem") is not None and net.owner(s, 2, "modem") is not None
               for s in states)
    # the Idle -> Idle release of a resource the machine does not hold never fires
    for s in states:
        for step in net.enabled(s):
            for mv in step.moves:
                assert (mv.src, mv.dst) != ("Idle", "Idle")
    assert check_safety(net.protocol, net.graph).verdict == "holds"


def test_waiting_for_a_resource_held_forever_is_a_deadlock():
    text = RESOURCE.replace("      - {from: Hold, to: Idle, do: [{release: modem}]}\n", "")
    text = text.replace("Hold: {}", "Hold: {end: true}").replace(
        "Idle: {initial: true, end: true}", "Idle: {initial: true}")
    report = check_safety(*_protocol_and_graph(text, "star", 3))
    assert (report.verdict, report.kind) == ("violated", "deadlock")
    final = report.trace.states[-1]
    waiting = report.network.not_at_end(final)
    (m,) = waiting  # one centre machine holds the modem, the other waits for it forever
    assert report.network.machines[m].vehicle == 0
    assert report.network.local(final, m)[0] == "Idle"
    assert report.network.owner(final, 0, "modem") is not None


# ---- out-of-range assignments -------------------------------------------------------------

COUNTER = """\
signals: [a]
templates:
  counter:
    variables:
      x: {type: int, min: 0, max: 1}
    states:
      S0: {initial: true, end: true}
    transitions:
      - {from: S0, to: S0, do: [{set: {x: "x + 1"}}]}
"""


def test_out_of_range_assignment_is_a_violation_not_a_step():
    net = network(COUNTER, "line", 1)
    (s1,) = net.successor_states(net.initial_state)
    assert net.local(s1, 0) == ("S0", {"x": 1})
    assert net.violation(net.initial_state) is None
    assert net.successor_states(s1) == []
    assert net.violation(s1) == "v0.counter: assignment x := x + 1 gives 2, outside [0, 1]"
    report = check_safety(net.protocol, net.graph)
    assert (report.verdict, report.kind, len(report.trace)) == ("violated", "violation", 1)
    assert report.exit_code == 1


def test_out_of_range_assignment_exit_code_1_through_the_cli(capsys, tmp_path):
    path = tmp_path / "counter.yaml"
    path.write_text(COUNTER)
    assert main(["check", str(path), "--vehicles", "2", "--topology", "line"]) == 1
    out = capsys.readouterr().out
    assert "VIOLATION" in out and "x := x + 1 gives 2, outside [0, 1]" in out
    assert main(["check", str(path), "-n", "2", "-t", "line", "--json"]) == 1
    data = json.loads(capsys.readouterr().out)["runs"][0]
    assert data["verdict"] == "violated" and data["property"] == "violation"
    assert data["counterexample_length"] == 1
    assert data["counterexample"][-1]["state"]["variables"]["v0.counter"] == {"x": 1}
    path.write_text(COUNTER.replace("max: 1", "max: 1, init: 0").replace('"x + 1"',
                                                                          '"1 - x"'))
    assert main(["check", str(path), "-n", "2", "-t", "line"]) == 0
    capsys.readouterr()


def test_blocked_transition_with_an_out_of_range_assignment_is_no_violation():
    # The increment would also send into a full reliable queue: it cannot fire, so no violation.
    text = """\
signals: [a]
channels:
  f: {kind: fifo, capacity: 1}
templates:
  t:
    variables:
      x: {type: int, min: 0, max: 1}
    states:
      S0: {initial: true, end: true}
    transitions:
      - {from: S0, to: S0, guard: self == 0, do: [{set: {x: "x + 1"}}, {send: a, to: all}]}
"""
    net = network(text, "line", 2)
    (s1,) = net.successor_states(net.initial_state)
    assert net.local(s1, 0)[1] == {"x": 1} and net.queue(s1, "f", 0, 1) == ("a",)
    assert net.violation(s1) is None
    assert check_safety(net.protocol, net.graph).verdict == "holds"


# ---- replies to the sender ----------------------------------------------------------------

REPLY = """\
signals: [req, ack]
channels:
  f: {kind: fifo, capacity: 1}
templates:
  t:
    states:
      Start: {initial: true}
      Asked: {}
      Done: {end: true}
      Serve: {initial: false, end: true}
    transitions:
      - {from: Start, to: Asked, guard: self != 0, do: [{send: req, to: all}]}
      - {from: Start, to: Serve, guard: self == 0}
      - {from: Serve, to: Serve, on: {receive: req}, do: [{send: ack, to: sender}]}
      - {from: Asked, to: Done, on: {receive: ack}}
"""


def test_sender_reply_goes_back_to_the_vehicle_that_sent():
    net = network(REPLY, "star", 3)
    states = reachable(net)
    replies = 0
    for s in states:
        for step in net.enabled(s):
            if step.received and step.received[0].signal == "req":
                (got,) = step.received
                assert step.sent == (Message("f", 0, got.src, "ack"),)
                replies += 1
    assert replies > 0
    assert {got for s in states for step in net.enabled(s) for got in step.received
            if got.signal == "req"} == {Message("f", 1, 0, "req"), Message("f", 2, 0, "req")}
    assert check_safety(net.protocol, net.graph).verdict == "holds"
    final = [s for s in states if not net.successor_states(s)]
    assert final and all(control(net, s, v) == "Done" for s in final for v in (1, 2))


def test_sender_reply_over_rendezvous():
    text = REPLY.replace("channels:\n  f: {kind: fifo, capacity: 1}",
                         "channels:\n  f: {kind: fifo, capacity: 1}\n  rv: {kind: rendezvous}")
    text = text.replace("{send: ack, to: sender}", "{send: ack, to: sender, via: rv}")
    text = text.replace("{send: req, to: all}", "{send: req, to: all, via: f}")
    text = text.replace("on: {receive: req}", "on: {receive: req, via: f}")
    text = text.replace("on: {receive: ack}", "on: {receive: ack, via: rv}")
    net = network(text, "star", 3)
    joint = [step for s in reachable(net) for step in net.enabled(s) if step.kind == "rendezvous"]
    assert joint
    for step in joint:
        got, ack = step.received  # the hub's fifo receive, the leaf's joint receive
        assert got.signal == "req" and got.dst == 0
        assert step.sent == (Message("rv", 0, got.src, "ack"),) == (ack,)
        assert net.machines[step.moves[1].machine].vehicle == got.src
    assert check_safety(net.protocol, net.graph).verdict == "holds"
