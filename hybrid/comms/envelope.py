"""Envelope monitor: does a run stay inside the timing that ``fsmspec check --time discrete``
assumed? (docs/model.md §8.1)

The discrete-time verdicts (fsmspec/semantics/clocks.py, docs/language.md "Time") hold for a
physical run only if its timing is one the discrete semantics can produce. This monitor reads
the bounds the protocol's timed model assumes from ``fsmspec.lang.envelope.declared_envelope``
(the declared delays, the tick as the message latency bound) and each state's ``timeout``,
and checks every applied step against them:

* ``input_early`` / ``input_late``: an input with a declared delay [lo, hi] is available from
  lo and urgent from hi seconds after its machine entered the state that waits for it (the
  closed bounds of ``InputDelay``, in seconds). Applied less than lo after that entry is
  ``input_early``; applied more than hi after it is ``input_late``, and so is time passing
  beyond hi while the input's step stayed enabled and was not taken (the search goes on, the
  peer's timer runs out, the run ends): the discrete model forces the input by hi. Checked at
  every step against the steps enabled before it, once per visit of the state.
* ``message_latency``: in discrete time steps take no time: a FIFO message is receivable the
  moment it is sent (and a receive is urgent). The simulated medium takes time (back-off,
  propagation, airtime); a message that arrives more than one tick after it was sent is a
  violation (bound: the tick, the resolution of the discrete clocks). Checked at each
  reception; lost packets are not deliveries.
* ``timeout_early``: a timeout fired before its duration had elapsed since the entry into the
  state. (A timeout later than its duration is not a violation: its step is enabled only when
  its actions can run, a full queue or a busy resource blocks it, under discrete time too.)
* ``timeout_over_receive``: a timeout fired while a receive of the same machine had been
  enabled in the network (a message it could take at the head of its queue) for more than one
  tick: receives are urgent, so discrete time takes the receive before any tick passes.

Only protocols with a ``time:`` section are checked; an untimed one reports ``held = None``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from fsmspec.lang.envelope import declared_envelope
from fsmspec.lang.model import Protocol
from fsmspec.semantics.network import Message, Network, Step

EPS = 1e-6

KINDS = ("input_late", "input_early", "message_latency", "timeout_early",
         "timeout_over_receive")


@dataclass(frozen=True)
class EnvelopeViolation:
    """One step outside the verified timing (JSON-ready through :meth:`as_record`)."""

    time: float
    step: int
    vehicle: int
    machine: str
    kind: str
    observed_s: float
    bound_s: float
    what: str  # the input, the message or the timeout, in words
    input: str | None = None  # the delayed input of input_late / input_early

    def as_record(self) -> dict:
        return {"t": round(self.time, 6), "step": None if self.step < 0 else self.step,
                "vehicle": self.vehicle, "machine": self.machine, "trigger": "envelope",
                "kind": self.kind,
                "observed_s": round(self.observed_s, 6), "bound_s": self.bound_s,
                **({} if self.input is None else {"input": self.input}),
                "message": self.what}


@dataclass
class Envelope:
    """Checks the steps of one run against the protocol's declared timing (module doc)."""

    protocol: Protocol
    net: Network
    dt: float
    violations: list[EnvelopeViolation] = field(default_factory=list)
    _since: dict[tuple[int, tuple], float] = field(default_factory=dict)
    _late: set[tuple[int, float]] = field(default_factory=set)  # (machine, entry) flagged
    _last: list = field(default_factory=list)  # the successors of the current state

    def __post_init__(self) -> None:
        bounds = declared_envelope(self.protocol)  # what the discrete-time model assumes
        self.tick = None if bounds is None else bounds.tick
        self.latency = None if bounds is None else bounds.latency  # the tick
        self.delays = {} if bounds is None else {n: (lo, hi) for n, lo, hi in bounds.delays}

    @property
    def timed(self) -> bool:
        return self.tick is not None

    @property
    def held(self) -> bool | None:
        return None if not self.timed else not self.violations

    # ---- called by the runtime -----------------------------------------------------------
    def enabled(self, t: float, successors: list) -> None:
        """After every change of state: since when each machine has had each receive (by
        queue) enabled, for ``timeout_over_receive``."""
        if not self.timed:
            return
        now: set[tuple[int, tuple]] = set()
        for st, _ in successors:
            if st.cause == "receive":
                msg = st.received[0]
                for mv in st.moves:
                    now.add((mv.machine, (msg.channel, msg.src, msg.dst)))
        self._since = {k: self._since.get(k, t) for k in now}
        self._last = successors

    def observe(self, t: float, index: int, step: Step, entered: list[float],
                successors: list, received: list[tuple[Message, float, float]]) -> None:
        """Check ``step`` applied at ``t`` (index ``index``): ``entered`` are the machines'
        entry times before it, ``successors`` the steps enabled before it, ``received`` each
        FIFO message it consumes with its send and arrival times."""
        if not self.timed or step.kind == "tick":
            return
        tick = self.tick
        assert tick is not None
        for st, _ in successors:  # delayed inputs enabled since the last step
            if st.cause == "input" and st.input in self.delays:
                self._input(t, index, st, st == step, entered)
        if step.cause == "timeout":
            m = step.moves[0].machine
            self._timeout(t, index, m, step.moves[0].src, t - entered[m], tick)
        bound = self.latency
        assert bound is not None
        for msg, sent, arrived in received:
            latency = arrived - sent
            if latency > bound + EPS:
                self._add(t, index, step.moves[0].machine, "message_latency", latency, bound,
                          f"{msg.signal} {msg.src}->{msg.dst} via {msg.channel} arrived "
                          f"{latency:.2f} s after it was sent (tick {tick:g} s)")

    def _input(self, t: float, index: int, st: Step, applied: bool,
               entered: list[float]) -> None:
        m, src = st.moves[0].machine, st.moves[0].src
        lo, hi = self.delays[st.input]
        elapsed = t - entered[m]
        declared = f"(declared {lo:g}-{hi:g} s)"
        if elapsed > hi + EPS and (m, entered[m]) not in self._late:
            self._late.add((m, entered[m]))
            self._add(t, index, m, "input_late", elapsed, hi,
                      f"{st.input} {elapsed:.2f} s after entering {src} {declared}"
                      if applied else f"no {st.input} within {hi:g} s of entering {src}: "
                      f"still enabled, not taken, after {elapsed:.2f} s {declared}", st.input)
        elif applied and elapsed < lo - EPS:
            self._add(t, index, m, "input_early", elapsed, lo,
                      f"{st.input} {elapsed:.2f} s after entering {src} {declared}", st.input)

    def finish(self, t: float, entered: list[float]) -> None:
        """At the end of the run: delayed inputs still enabled past their bound."""
        if self.timed:
            for st, _ in self._last:
                if st.cause == "input" and st.input in self.delays:
                    self._input(t, -1, st, False, entered)

    def _timeout(self, t: float, index: int, m: int, src: str, elapsed: float,
                 tick: float) -> None:
        duration = self.net.machines[m].template.state(src).timeout
        assert duration is not None
        if elapsed < duration - EPS:
            self._add(t, index, m, "timeout_early", elapsed, duration,
                      f"timeout of {src} after {elapsed:.2f} s (declared {duration:g} s)")
        waited = [(t - since, q) for (mm, q), since in self._since.items() if mm == m]
        if waited:
            longest, q = max(waited)
            if longest > tick + EPS:
                self._add(t, index, m, "timeout_over_receive", longest, tick,
                          f"timeout of {src} while a message on {q[0]} {q[1]}->{q[2]} had been "
                          f"receivable for {longest:.2f} s (tick {tick:g} s)")

    def _add(self, t: float, index: int, m: int, kind: str, observed: float, bound: float,
             what: str, name: str | None = None) -> None:
        mach = self.net.machines[m]
        self.violations.append(EnvelopeViolation(t, index, mach.vehicle, mach.full_name, kind,
                                                 observed, bound, what, name))

    # ---- reading -------------------------------------------------------------------------
    def as_json(self) -> dict:
        """metrics.json's ``envelope``: held, the bounds, counts by kind and by input."""
        if not self.timed:
            return {"held": None, "reason": "the protocol declares no 'time:' section: there "
                    "is no verified timing to compare the run with", "violations": {}}
        counts: dict[str, int] = {}
        by_input = {name: {"late": 0, "early": 0} for name in self.delays}
        for v in self.violations:
            counts[v.kind] = counts.get(v.kind, 0) + 1
            if v.input is not None:
                by_input[v.input][v.kind.removeprefix("input_")] += 1
        return {"held": not self.violations, "tick_s": self.tick,
                "delays_s": {k: [lo, hi] for k, (lo, hi) in self.delays.items()},
                "violations": {k: counts[k] for k in KINDS if k in counts},
                "by_input": by_input}


def envelope_line(env: dict) -> str:
    """The summary line of ``hybrid simulate`` for metrics.json's ``envelope``."""
    if env["held"] is None:
        return "  envelope: not checked (untimed protocol: no 'time:' section)"
    tick = env["tick_s"]
    if env["held"]:
        bounds = [f"tick {tick:g} s"] + [f"{k} {lo:g}–{hi:g} s"
                                         for k, (lo, hi) in env["delays_s"].items()]
        return f"  envelope: inside the verified timing ({', '.join(bounds)})"
    parts = []
    for name, c in env["by_input"].items():
        lo, hi = env["delays_s"][name]
        if c["late"]:
            parts.append(f"{c['late']} {name} later than {hi:g} s")
        if c["early"]:
            parts.append(f"{c['early']} {name} earlier than {lo:g} s")
    v = env["violations"]
    words = {"message_latency": ("message", "messages", f"later than {tick:g} s"),
             "timeout_early": ("timeout", "timeouts", "before its duration"),
             "timeout_over_receive": ("timeout", "timeouts",
                                      f"over a message receivable for more than {tick:g} s")}
    for kind, (one, many, text) in words.items():
        if v.get(kind):
            parts.append(f"{v[kind]} {one if v[kind] == 1 else many} {text}")
    return (f"  envelope: LEFT — {', '.join(parts)}; the discrete-time proof does not cover "
            "this run")

