"""The compositional check (`fsmspec check --compositional`, fsmspec/checks/compose/safety.py).

Soundness against the full product on random per-link protocols whose links meet only through
a resource: whenever the check says "holds" the full search must find no deadlock, broken
invariant or semantic error, and whenever it says "violated" its counterexample must replay on
the full network and end in a bad state. The lemma it rests on — every reachable state of the
full network projects onto a reachable state of each link network — is tested directly with a
projection written here. And the shipped protocols: ACS and SCS hold for N = 2..6 on rings and
complete graphs under both semantics, the naive ones are not passed.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from fsmspec import SpecError, build_topology, check_safety, compile_network, parse_protocol_text
from fsmspec.checks.compose.livelock import check_compositional_livelock
from fsmspec.checks.compose.safety import applicability, link_network
from fsmspec.checks.liveness import check_livelock
from fsmspec.cli.main import main
from tests.fsmspec.strategies import topologies
from tests.fsmspec.test_invariants import invariant, reachable, with_invariants
from tests.fsmspec.test_liveness import RETRY_TEXT, assert_lasso
from verify import Limits

EXAMPLES = Path(__file__).parents[2] / "examples" / "protocols"
FULL_CAP = 30_000


@st.composite
def link_template(draw, name: str, channels: dict, timed: bool) -> str:
    """A per-link template that talks to its peer only and may take the vehicle's resource."""
    nstates = draw(st.integers(2, 4))
    timeouts = [draw(st.booleans()) for _ in range(nstates)]
    lines = [f"  {name}:", "    per: link"]
    var = draw(st.booleans())
    if var:
        lines += ["    variables:", "      x: {type: int, min: 0, max: 1, init: 0}"]
    lines.append("    states:")
    for i in range(nstates):
        flags = {"initial": "true"} if i == 0 else {}
        if draw(st.booleans()):
            flags["end"] = "true"
        if timeouts[i]:
            flags["timeout"] = str(draw(st.integers(1, 3))) if timed else "5"
        lines.append(f"      S{i}: {{{', '.join(f'{k}: {v}' for k, v in flags.items())}}}")
    lines.append("    transitions:")
    for _ in range(draw(st.integers(2, 6))):
        src, dst = draw(st.integers(0, nstates - 1)), draw(st.integers(0, nstates - 1))
        kinds = ["internal", "input", "receive", "receive"] + (["timeout"] if timeouts[src] else [])
        kind = draw(st.sampled_from(kinds))
        tr = [f"from: S{src}", f"to: S{dst}"]
        trig_rv = False
        if kind == "input":
            tr.append("on: {input: go}")
        elif kind == "timeout":
            tr.append("on: timeout")
        elif kind == "receive":
            chan = draw(st.sampled_from(sorted(channels)))
            trig_rv = channels[chan] == "rendezvous"
            src_txt = draw(st.sampled_from(["", ", from: peer"]))
            tr.append(f"on: {{receive: {draw(st.sampled_from(['a', 'b']))}, via: {chan}{src_txt}}}")
        if draw(st.integers(0, 3)) == 0:
            guards = ['"self < peer"', '"self > peer"', '"degree > 1"']
            guards += ['"x == 0"'] if var else []
            tr.append("guard: " + draw(st.sampled_from(guards)))
        actions = []
        for _ in range(draw(st.integers(0, 3))):
            what = draw(st.sampled_from(["send", "send", "acquire", "release"]
                                        + (["set"] if var else [])))
            if what == "send":
                chan = draw(st.sampled_from(sorted(channels)))
                if channels[chan] == "rendezvous" and (trig_rv or any("rv" in a for a in actions)):
                    continue
                to = draw(st.sampled_from(["peer", "sender"] if kind == "receive" else ["peer"]))
                actions.append(f"{{send: {draw(st.sampled_from(['a', 'b']))}, to: {to}, "
                               f"via: {chan}}}")
            elif what == "set":
                actions.append('{set: {x: "x + 1"}}')
            else:
                actions.append(f"{{{what}: r}}")
        if actions:
            tr.append(f"do: [{', '.join(actions)}]")
        lines.append(f"      - {{{', '.join(tr)}}}")
    return "\n".join(lines)


@st.composite
def link_protocol(draw, timed: bool = False) -> str:
    channels = {"f": "fifo"}
    chan_lines = [f"  f: {{kind: fifo, capacity: {draw(st.integers(1, 2))}, "
                  f"lossy: {draw(st.sampled_from(['true', 'false']))}}}"]
    if draw(st.booleans()):
        channels["rv"] = "rendezvous"
        chan_lines.append("  rv: {kind: rendezvous}")
    templates = [draw(link_template(f"T{i}", channels, timed))
                 for i in range(draw(st.sampled_from([1, 1, 2])))]
    return "\n".join(["protocol: gen"] + (["time: {tick: 1}"] if timed else [])
                     + ["signals: [a, b]", "inputs: [go]", "resources: [r]", "channels:",
                        *chan_lines, "templates:", *templates]) + "\n"


def _full_check(protocol, graph, time):
    return check_safety(protocol, graph, Limits(max_states=FULL_CAP),
                 properties=("deadlock", "invariants") if protocol.invariants else ("deadlock",),
                 time=time, coverage=True)


def _named_is_unused(comp, full) -> None:
    """What the link networks never use (named by the compositional check), the full network
    never uses either: the names are a subset of the full search's."""
    for mine, theirs in ((comp.unreached, full.unreached), (comp.untaken, full.untaken)):
        exact = dict(theirs)
        for template, items in mine:
            assert set(items) <= set(exact.get(template, ())), (template, items, exact)
    if comp.unreached or comp.untaken:
        event("compositional names unused states or transitions")


def _sound(text: str, spec: str, n: int, time: str) -> None:
    protocol, _ = parse_protocol_text(text, "gen.yaml")
    assert applicability(protocol) == []
    graph = build_topology(spec, n)
    props = ("deadlock", "invariants") if protocol.invariants else ("deadlock",)
    try:
        comp = check_safety(protocol, graph, Limits(max_states=FULL_CAP), properties=props,
                            time=time, compositional=True, coverage=True)
    except SpecError:
        return  # an invariant instance too large for its truth table on this topology
    full = _full_check(protocol, graph, time)
    event(f"compositional {comp.verdict}, full {full.verdict}")
    if comp.verdict == "holds":
        assert full.verdict != "violated", (text, spec, n, full.kind, full.reason)
        if full.verdict == "holds":
            _named_is_unused(comp, full)
    if comp.verdict == "violated":
        net = compile_network(protocol, graph, time)
        states = comp.trace.states
        assert states[0] == net.initial_state
        for a, b in zip(states, states[1:], strict=False):
            assert b in net.successor_states(a)
        last = states[-1]
        assert (net.violation(last) is not None
                or (not net.successor_states(last) and not net.is_valid_end(last)))
        if full.verdict != "inconclusive":
            assert full.verdict == "violated"
            assert len(full.trace) <= len(comp.trace)


def _sound_on_a_random_case(data, timed: bool) -> None:
    """A random link protocol, with random invariants half the time, on a random topology."""
    text = data.draw(link_protocol(timed=timed))
    spec, n, _ = data.draw(topologies())
    base, _ = parse_protocol_text(text, "gen.yaml")
    if data.draw(st.booleans()):
        invs = data.draw(st.lists(invariant(base), min_size=1, max_size=2))
        text = with_invariants(text, [t for t, _ in invs])
    _sound(text, spec, n, "discrete" if timed else "untimed")


@settings(max_examples=250, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.data())
def test_holds_implies_the_full_check_holds(data):
    _sound_on_a_random_case(data, timed=False)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.data())
def test_holds_implies_the_full_check_holds_under_discrete_time(data):
    _sound_on_a_random_case(data, timed=True)


@settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.data())
def test_livelock_holds_implies_the_full_check_holds(data):
    timed = data.draw(st.booleans())
    text = data.draw(link_protocol(timed))
    if data.draw(st.booleans()):  # some progress states (else every cycle is one)
        text = text.replace("S1: {", "S1: {progress: true, ", 1)
    protocol, _ = parse_protocol_text(text, "gen.yaml")
    spec, n, _ = data.draw(topologies())
    full_net = compile_network(protocol, build_topology(spec, n),
                               "discrete" if timed else "untimed")
    comp = check_compositional_livelock(full_net, Limits(max_states=FULL_CAP))
    full = check_livelock(full_net, Limits(max_states=FULL_CAP))
    event(f"compositional {comp.verdict}, full {full.verdict}")
    if comp.verdict == "holds":
        assert full.verdict != "violated", (text, spec, n)
    if comp.verdict == "violated":  # its window (or its one link) is the whole network
        assert_lasso(full_net, comp, shortest=False)  # a livelock of the network itself
        # the full check, cut at FULL_CAP states, may not store the lasso (inconclusive)
        assert full.verdict == "violated" or full.limit, (text, spec, n)
        if full.verdict == "violated" and full_net.graph.number_of_edges() == 1:
            assert len(full.trace) == len(comp.trace)  # the same network, machine for machine


def _project(full, ln, state):
    """The link network's view of a full state, written from the definitions: the link's
    machines and queues, and each resource of its two vehicles owned by a link machine, by
    nobody, or (the stand-in) by another machine of its vehicle; the slots of other links are
    left as they start."""
    net = ln.net
    out = []
    owner_of = {}
    for k, m in enumerate(net.machines):
        if k in ln.stand_ins:
            r = m.template.name.split(":", 1)[1]
            o = full.owner(state, m.vehicle, r)
            held = o is not None and o not in ln.full_index
            out.append(net._local_index(m, "held" if held else "free", {}))
            owner_of[(m.vehicle, r)] = k
        else:
            out.append(state[ln.full_index[k]])
    link = set(ln.link)
    for c, i, j in full.queues:  # the other links' queues stay empty there
        out.append(state[full.queue_slot[(c, i, j)]] if {i, j} == link else 0)
    for v, r in full.resource_slots:
        o = full.owner(state, v, r)
        if o is None or v not in link:
            out.append(0)
        elif o in ln.full_index:
            out.append(ln.full_index.index(o) + 1)
        else:
            out.append(owner_of[(v, r)] + 1)
    return net.pack(out)


@settings(max_examples=120, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.data())
def test_every_full_state_projects_onto_a_reachable_link_state(data):
    timed = data.draw(st.booleans())
    protocol, _ = parse_protocol_text(data.draw(link_protocol(timed)), "gen.yaml")
    spec, n, _ = data.draw(topologies())
    full = compile_network(protocol, build_topology(spec, n), "discrete" if timed else "untimed")
    states = reachable(full, 5000)
    if states is None:
        return
    for i, j in full.graph.edges:
        ln = link_network(full, min(i, j), max(i, j))
        link_states = reachable(ln.net, 50_000)
        assert link_states is not None
        for s in states:
            assert _project(full, ln, s) in link_states


# ---- the shipped protocols, through the command line ----------------------------------------
def _run(capsys, *args: str) -> tuple[int, str, str]:
    code = main(["check", *args])
    out, err = capsys.readouterr()
    return code, out, err


@pytest.mark.parametrize("name", ["acs", "scs"])
@pytest.mark.parametrize("time", ["untimed", "discrete"])
def test_acs_and_scs_hold_for_n_up_to_6(capsys, name, time):
    code, out, _ = _run(capsys, str(EXAMPLES / f"{name}.yaml"), "-n", "2..6",
                        "-t", "ring,complete", "--time", time, "--compositional", "--json",
                        "-p", "deadlock,invariants")
    assert code == 0
    runs = json.loads(out)["runs"]
    assert [(r["vehicles"], r["topology"]) for r in runs] == \
        [(n, t) for t in ("ring", "complete") for n in range(2, 7)]
    assert {r["verdict"] for r in runs} == {"holds"}
    assert runs[-1]["compositional"]["link_networks"] == 15


def test_link_network_of_two_vehicles_is_the_full_network(capsys):
    # no other links, so no stand-ins: the link network's states are the full state space
    comp = check_safety(parse_protocol_text((EXAMPLES / "acs.yaml").read_text(), "acs.yaml")[0],
                 build_topology("line", 2), properties=("deadlock", "invariants"),
                 time="discrete", compositional=True)
    full = check_safety(parse_protocol_text((EXAMPLES / "acs.yaml").read_text(), "acs.yaml")[0],
                 build_topology("line", 2), properties=("deadlock", "invariants"),
                 time="discrete")
    assert comp.verdict == full.verdict == "holds"
    assert comp.stats.states == full.stats.states == 139


def test_naive_protocol_is_not_passed_and_the_path_is_shown(capsys):
    code, out, _ = _run(capsys, str(EXAMPLES / "acs_naive.yaml"), "-n", "3",
                        "--compositional")
    assert code == 3
    assert "INCONCLUSIVE — the compositional check cannot conclude on link v0-v1" in out
    assert "v1.link->0 holds a resource" in out
    assert "path in the network of link v0-v1" in out
    assert "others:modem=free" in out
    assert "run without --compositional" in out


def test_a_link_path_without_stand_ins_is_a_real_counterexample(capsys):
    code, out, _ = _run(capsys, str(EXAMPLES / "acs_naive.yaml"), "-n", "2",
                        "--compositional")
    assert code == 1
    assert "verdict: DEADLOCK — no step is enabled; counterexample, 3 steps" in out


def test_ranging_needs_discrete_time_link_by_link_too(capsys):
    path = str(EXAMPLES / "ranging.yaml")
    assert _run(capsys, path, "-n", "5", "-t", "complete", "--compositional")[0] == 3
    assert _run(capsys, path, "-n", "5", "-t", "complete", "--compositional",
                "--time", "discrete")[0] == 0


PER_VEHICLE = """\
protocol: p
signals: [a]
channels: {f: {kind: fifo, capacity: 1}}
templates:
  ctrl:
    per: vehicle
    states: {S: {initial: true, end: true}}
    transitions:
      - {from: S, to: S, on: {receive: a, from: any}}
"""


def test_protocols_that_are_not_made_of_links_are_refused(tmp_path, capsys):
    f = tmp_path / "p.yaml"
    f.write_text(PER_VEHICLE)
    code, _, err = _run(capsys, str(f), "-n", "3", "--compositional")
    assert code == 2
    assert f"{f}:5:3: error: --compositional needs per-link templates; 'ctrl' is per vehicle" \
        in err


def test_symmetry_does_not_combine_with_it(capsys):
    path = str(EXAMPLES / "acs.yaml")
    code, _, err = _run(capsys, path, "-n", "3", "--symmetry", "--compositional")
    assert code == 2 and "choose one" in err


def test_livelock_link_by_link_shows_why_it_cannot_conclude_for_acs_v2(capsys):
    # another link may hold the peer's modem until the request's Wait is due, and the timeout
    # then wins over the answer, forever: the stand-in does, and so do the stand-ins beyond a
    # window of three links of the ring of 4, so the check stays inconclusive and shows the
    # window's lasso (the full check proves acs_v2 free of livelock on the ring of 4)
    path = str(EXAMPLES / "acs_v2.yaml")
    code, out, _ = _run(capsys, path, "-n", "4", "--time", "discrete", "-p", "livelock",
                        "--compositional")
    assert code == 3
    assert "cannot conclude on link v0-v1, even with the links that share its vehicles kept " \
           "whole: a weakly fair cycle without progress" in out
    assert "lasso in the network of links v0-v1, v0-v3, v1-v2 (others:R" in out
    assert "v2.others:modem" in out and "back to cycle:" in out
    # on the ring of 3 the window of a link is the whole network: the check is the full one
    code, out, _ = _run(capsys, path, "-n", "3", "--time", "discrete", "-p", "livelock",
                        "--compositional")
    assert code == 0 and "HOLDS — no weakly fair cycle without progress" in out
    assert "1 window (a link with the links that share its vehicles), the largest with " \
           "305,419 states" in out


@pytest.mark.parametrize("name", ["acs", "scs"])
def test_the_poll_proves_acs_and_scs_free_of_livelock_link_by_link(capsys, name):
    """With the poll (Wait's timeout polls and waits once more), no link network of acs.yaml
    or scs.yaml has a fair cycle without progress: the check holds without any window, for
    any N and topology, and the full check agrees where it completes."""
    path = str(EXAMPLES / f"{name}.yaml")
    for topology, n in (("ring", 6), ("complete", 6), ("star", 5), ("line", 7)):
        code, out, _ = _run(capsys, path, "-n", str(n), "-t", topology, "--time", "discrete",
                            "--compositional")
        assert code == 0, out
        assert "HOLDS — no weakly fair cycle without progress" in out and "window" not in out
    net = compile_network(parse_protocol_text(Path(path).read_text(), path)[0],
                          build_topology("ring", 4), "discrete")
    assert check_compositional_livelock(net).verdict == "holds"
    assert check_livelock(net).verdict == "holds"


HOLD = str(Path(__file__).parents[2] / "docs" / "examples" / "hold.yaml")


def test_a_window_concludes_where_its_link_cannot(capsys):
    """hold.yaml takes the modem only in a progress state: a stand-in may hold it through a
    request's wait, forever, but a real neighbouring link on a cycle without progress never
    does, so every window of the ring is free of livelock (and so, by the full check, is the
    ring of 5); the windows stay the same size for any N."""
    net = compile_network(parse_protocol_text(Path(HOLD).read_text(), HOLD)[0],
                          build_topology("ring", 5), "discrete")
    report = check_compositional_livelock(net)
    assert report.verdict == "holds" and report.composition.windows == 5  # every link needed it
    assert check_livelock(net).verdict == "holds"
    code, out, _ = _run(capsys, HOLD, "-n", "12", "--time", "discrete", "-p", "livelock",
                        "--compositional")
    assert code == 0 and "12 windows (a link with the links that share its vehicles), the " \
        "largest with 27,556 states" in out


def test_a_window_that_is_the_whole_network_reports_the_livelock():
    """retry.yaml livelocks: on the line of 3 the window of either link is the whole network,
    so its lasso is a lasso of the network (replayed step by step)."""
    net = compile_network(parse_protocol_text(RETRY_TEXT, "retry.yaml")[0],
                          build_topology("line", 3))
    report = check_compositional_livelock(net)
    assert report.verdict == "violated" and report.kind == "livelock"
    assert_lasso(net, report, shortest=False)


def test_a_window_past_the_states_limit_is_named(capsys):
    path = str(EXAMPLES / "acs_v2.yaml")
    code, out, _ = _run(capsys, path, "-n", "4", "-t", "complete", "--time", "discrete", "-p",
                        "livelock", "--compositional", "--max-states", "20000")
    assert code == 3
    assert "(its window, links v0-v1, v0-v2, v0-v3, v1-v2, v1-v3, was not searched to the " \
           "end: max states " in out
    assert "lasso in the network of link v0-v1 (others:R" in out


CLASH = """\
protocol: clash
signals: [x]
time: {tick: 1}
inputs: [{name: others, delay: [2, 2]}]
resources: [modem]
templates:
  T:
    per: link
    states:
      Idle: {initial: true, end: true}
      Hold: {}
      Try: {timeout: 1}
      Wait: {timeout: 1}
      Prog: {progress: true, end: true}
    transitions:
      - {from: Idle, to: Hold, guard: self == 2 and peer == 3, do: [{acquire: modem}]}
      - {from: Idle, to: Try, guard: self == 2 and peer == 1}
      - {from: Try, to: Prog, do: [{acquire: modem}]}
      - {from: Try, to: Wait, on: timeout}
      - {from: Wait, to: Try, on: timeout}
"""


@pytest.mark.parametrize("topology", ["line", "ring"])
def test_a_protocol_input_named_like_the_stand_ins_does_not_time_them(topology):
    """Regression (found in review): the stand-ins moved on an input named "others", so a
    protocol declaring an input of that name with a delay made them wait 2 ticks and then
    hurry, unable to hold the modem forever as v2-v3 does here: "holds" on a network whose
    link v2-v1 livelocks (it retries for the modem v2-v3 keeps). Their input now has a name
    no protocol can declare."""
    net = compile_network(parse_protocol_text(CLASH, "clash.yaml")[0],
                          build_topology(topology, 5), "discrete")
    assert check_livelock(net).verdict == "violated"
    assert check_compositional_livelock(net).verdict != "holds"


@st.composite
def larger_topologies(draw) -> tuple[str, int]:
    """Graphs where a window (a link and the links sharing its vehicles) is not the whole."""
    return draw(st.sampled_from(["line", "ring", "star"])), draw(st.integers(4, 5))


@st.composite
def hold_like(draw) -> str:
    """Variants of hold.yaml (docs/examples), where windows matter: the modem taken at the
    request or only when busy, a request that can or cannot be taken while asking, progress
    when busy or nowhere, a rendezvous or a FIFO, an input or an internal step to ask."""
    reserve = draw(st.sampled_from([False, False, True]))
    fifo = draw(st.sampled_from(["", "", "true", "false"]))  # "": rendezvous; else FIFO, lossy?
    channel = "{kind: rendezvous}" if not fifo else f"{{kind: fifo, capacity: 1, lossy: {fifo}}}"
    ask = "on: {input: want}, " if draw(st.booleans()) else ""
    take = "" if reserve else "{acquire: modem}, "
    back = ", do: [{release: modem}]" if reserve else ""
    lines = [f"      - {{from: Idle, to: Asking, {ask}do: [{'{acquire: modem}' * reserve}]}}",
             f"      - {{from: Asking, to: Busy, do: [{take}{{send: req, to: peer}}]}}",
             "      - {from: Idle, to: Busy, on: {receive: req}, do: [{acquire: modem}]}",
             f"      - {{from: Asking, to: Idle, on: timeout{back}}}",
             "      - {from: Busy, to: Idle, do: [{release: modem}]}"]
    if draw(st.booleans()):
        lines.append(f"      - {{from: Asking, to: Busy, on: {{receive: req}}"
                     f"{'' if reserve else ', do: [{acquire: modem}]'}}}")
    busy = "{progress: true}" if draw(st.sampled_from([True, True, False])) else "{}"
    return "\n".join([
        "protocol: hold", "signals: [req]", "time: {tick: 1}", "inputs: [want]",
        "resources: [modem]", "channels:", f"  radio: {channel}", "templates:", "  link:",
        "    per: link", "    states:", "      Idle: {initial: true, end: true}",
        f"      Asking: {{timeout: {draw(st.integers(1, 4))}}}", f"      Busy: {busy}",
        "    transitions:", *lines]) + "\n"


@pytest.mark.slow
@settings(max_examples=80, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.data())
def test_livelock_holds_with_windows_implies_the_full_check_holds(data):
    if data.draw(st.booleans()):
        text, timed = data.draw(hold_like()), data.draw(st.sampled_from([True, True, False]))
    else:
        timed = data.draw(st.booleans())
        text = data.draw(link_protocol(timed))
        if data.draw(st.booleans()):
            text = text.replace("S1: {", "S1: {progress: true, ", 1)
    protocol, _ = parse_protocol_text(text, "gen.yaml")
    spec, n = data.draw(larger_topologies())
    full_net = compile_network(protocol, build_topology(spec, n),
                               "discrete" if timed else "untimed")
    # the budget is shared by the link networks and the windows (hold.yaml's are 27,556 each)
    comp = check_compositional_livelock(full_net, Limits(max_states=6 * FULL_CAP))
    full = check_livelock(full_net, Limits(max_states=6 * FULL_CAP))
    windows = comp.composition.windows if comp.composition else 0
    event(f"compositional {comp.verdict} ({'with' if windows else 'no'} windows), "
          f"full {full.verdict}")
    if comp.verdict == "holds":
        assert full.verdict != "violated", (text, spec, n)
    if comp.verdict == "violated":  # a window that is the whole network: a lasso of it
        assert_lasso(full_net, comp, shortest=False)


TWO_BUSY = """\
protocol: p
signals: [a]
resources: [r]
channels: {f: {kind: fifo, capacity: 1}}
templates:
  T:
    per: link
    states: {S: {initial: true, end: true}, H: {end: true}}
    transitions:
      - {from: S, to: H, do: [ACQUIRE]}
      - {from: H, to: S, do: [RELEASE]}
invariants:
  one-busy: "all(sum(T(i, j) == H for j in neighbours(i)) <= 1 for i in vehicles)"
"""


def test_an_invariant_over_several_links_is_proved_only_through_the_shared_resource(
        tmp_path, capsys):
    # without the resource nothing ties two links of a vehicle: the combination breaking the
    # invariant is named (and is real); with it, the owner of v0's resource rules it out
    f = tmp_path / "p.yaml"
    f.write_text(TWO_BUSY.replace("ACQUIRE", "").replace("RELEASE", ""))
    code, out, _ = _run(capsys, str(f), "-n", "3", "--compositional")
    assert code == 3
    assert ("cannot conclude invariant 'one-busy' (i = 0): the link networks reach states "
            "that together break it: v0.T->1=H, v0.T->2=H") in out
    f.write_text(TWO_BUSY.replace("ACQUIRE", "{acquire: r}").replace("RELEASE", "{release: r}"))
    assert _run(capsys, str(f), "-n", "5", "-t", "complete", "--compositional")[0] == 0


# ---- regressions found by the soundness properties while the check was built ------------------
ANY_OWNS = """\
protocol: gen
signals: [a]
resources: [r]
channels: {f: {kind: fifo, capacity: 1}}
templates:
  T1:
    per: link
    variables: {x: {type: int, min: 0, max: 1, init: 0}}
    states: {S0: {initial: true, end: true}, S1: {end: true}}
    transitions:
      - {from: S0, to: S1, do: [{acquire: r}]}
invariants:
  inv0: "any(not (T1(i, j).x == 0 or owns(T1(i, j), r)) for i in vehicles for j in neighbours(i))"
"""


def test_an_instance_reading_a_resource_nobody_else_can_hold_is_still_checked(tmp_path, capsys):
    # N = 2: no other links, so no stand-in; the instance (false in the initial state) was
    # once skipped because the resource column had no other owner to try
    f = tmp_path / "p.yaml"
    f.write_text(ANY_OWNS)
    code, out, _ = _run(capsys, str(f), "-n", "2", "--compositional")
    assert code == 1 and "INVARIANT VIOLATED — invariant 'inv0' is violated" in out


URGENT_NEIGHBOUR = """\
protocol: gen
time: {tick: 1}
signals: [a]
resources: [r]
channels: {f: {kind: fifo, capacity: 1, lossy: true}}
templates:
  T0:
    per: link
    states: {S0: {initial: true}, S1: {timeout: 1}, S2: {}}
    transitions:
      - {from: S0, to: S1, guard: "self < peer"}
      - {from: S1, to: S2, on: timeout}
invariants:
  never-s2: "all(T0(i, j) != S2 for i in vehicles for j in neighbours(i))"
"""


def test_a_link_path_with_ticks_is_not_claimed_when_other_links_forbid_them(tmp_path, capsys):
    # the link network's path ticks while v0's other link sits in S0 with an urgent internal
    # step, so it is no path of the full network: inconclusive, with the link's path (once it
    # crashed turning that path into a full-network trace)
    f = tmp_path / "p.yaml"
    f.write_text(URGENT_NEIGHBOUR)
    code, out, _ = _run(capsys, str(f), "-n", "3", "--time", "discrete", "--compositional")
    assert code == 3
    assert "cannot conclude on link v0-v1: invariant 'never-s2' is violated" in out
    assert "tick 2" in out
    assert _run(capsys, str(f), "-n", "3", "--time", "discrete")[0] == 1  # the full check


SPIN01 = """\
protocol: spin01
signals: []
templates:
  T:
    per: link
    states:
      S0: {initial: true}
      Done: {progress: true, end: true}
    transitions:
      - {from: S0, to: S0, guard: "self + peer == 1"}
      - {from: S0, to: Done, guard: "self + peer != 1"}
"""


@pytest.mark.parametrize("max_states", ["6", "12"])
def test_a_link_without_stand_ins_is_no_livelock_while_other_links_must_move(
        tmp_path, capsys, max_states):
    """Regression: when a window was cut by its states cap, the link's own cycle was reported
    as a LIVELOCK of the network if the link had no stand-ins (no resource taken) — but the
    other links' machines must move too, and here they reach a progress state for good: the
    network holds."""
    path = tmp_path / "spin01.yaml"
    path.write_text(SPIN01)
    assert main(["check", str(path), "-n", "3", "-p", "livelock", "-q"]) == 0  # the truth
    capsys.readouterr()
    code = main(["check", str(path), "-n", "3", "-p", "livelock", "--compositional",
                 "--max-states", max_states, "-q"])
    out = capsys.readouterr().out
    assert code == 3 and "INCONCLUSIVE" in out and "was not searched to the end" in out, out
    assert main(["check", str(path), "-n", "3", "-p", "livelock", "--compositional"]) == 0


def test_cli_names_what_no_link_network_uses(capsys):
    """--compositional names the states and transitions no link network uses (one-sided:
    `coverage_exact` is false), which the full search names too; relay.yaml on a ring never
    relays, whatever N."""
    relay = str(EXAMPLES.parents[1] / "docs" / "examples" / "relay.yaml")
    assert main(["check", relay, "-n", "4", "-t", "ring", "--coverage", "--json",
                 "-p", "deadlock"]) == 0
    full = json.loads(capsys.readouterr().out)["runs"][0]
    assert main(["check", relay, "-n", "4", "-t", "ring", "--coverage", "--json",
                 "--compositional", "-p", "deadlock"]) == 0
    comp = json.loads(capsys.readouterr().out)["runs"][0]
    assert comp["unreached_states"] == full["unreached_states"] == {"link": ["Relay"]}
    assert comp["untaken_transitions"] == full["untaken_transitions"]
    assert (comp["coverage_exact"], full["coverage_exact"]) == (False, True)
    assert main(["check", relay, "-n", "12", "-t", "ring", "--compositional", "-q"]) == 0
    assert "no reachable state has a 'link' machine in Relay" in capsys.readouterr().err
    acs = str(EXAMPLES / "acs.yaml")
    assert main(["check", acs, "-n", "6", "-t", "ring", "--compositional", "--coverage",
                 "-q", "-p", "deadlock,invariants"]) == 0
    assert "every transition taken in some link network (the full network may use less)" in \
        capsys.readouterr().err
