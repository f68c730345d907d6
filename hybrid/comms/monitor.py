"""Runtime monitor: every discrete step of a run must be a step of the verified network.

The monitor does not trust the runtime: for each applied step it recomputes
``net.successors(before)`` and requires the pair (step, after) among them, then checks
``net.violation(after)`` (the protocol's semantic invariants, e.g. a variable out of range) and
the runtime's own bookkeeping (one in-flight packet per queued message). A failed check raises
:class:`MonitorViolation`, which stops the run with a report.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from fsmspec.semantics.network import Network, State, Step


@dataclass(frozen=True)
class Violation:
    """What went wrong, when, and the global states around it (JSON-ready)."""

    time: float
    kind: str  # "not-a-transition" | "invariant" | "bookkeeping" | "zeno"
    message: str
    step: str
    before: dict
    after: dict | None = None

    def report(self) -> str:
        """The finding, the step and the states around it: every machine's control state and
        variables before, and after only what the step changed (the rest is as before)."""
        before = machine_states(self.before)
        lines = [f"monitor violation at t = {self.time:.2f} s ({self.kind}): {self.message}",
                 f"  step: {self.step}", f"  state before: {', '.join(before.values())}"]
        if self.after is not None:
            after = machine_states(self.after)
            changed = [text for name, text in after.items() if before.get(name) != text]
            lines.append("  state after:  " + (", ".join(changed) + " (other machines as "
                                              "before)" if changed else "machines as before"))
        return "\n".join(lines)

    def as_json(self) -> dict:
        return {"time": self.time, "kind": self.kind, "message": self.message,
                "step": self.step, "before": self.before, "after": self.after}


class MonitorViolation(Exception):
    """Raised by :class:`Monitor` checks; carries the :class:`Violation`."""

    def __init__(self, violation: Violation) -> None:
        self.violation = violation
        super().__init__(violation.report())


@dataclass
class Monitor:
    """Checks applied steps against the verified network ``net``."""

    net: Network
    checked: int = 0
    _seen: set = field(default_factory=set)

    def check_step(self, t: float, before: State, step: Step, after: State) -> None:
        """Raise unless ``before --step--> after`` is a transition of the network."""
        self.checked += 1
        if (step, after) not in self.net.successors(before):
            enabled = any(s == step for s, _ in self.net.successors(before))
            why = ("the step is enabled but leads elsewhere" if enabled
                   else "the step is not enabled in this state")
            self._raise(t, "not-a-transition", why, step, before, after)
        problem = self.net.violation(after)
        if problem is not None:
            self._raise(t, "invariant", problem, step, before, after)

    def check_queues(self, t: float, state: State, in_flight: dict) -> None:
        """Each queued message has exactly one packet in flight in the runtime."""
        for q in self.net.queues:
            queued = len(self.net.queue(state, *q))
            flying = len(in_flight.get(q, ()))
            if queued != flying:
                self._raise(t, "bookkeeping",
                            f"queue {q[0]}:{q[1]}->{q[2]} holds {queued} messages but the "
                            f"runtime tracks {flying} packets", None, state, None)

    def _raise(self, t: float, kind: str, message: str, step: Step | None, before: State,
               after: State | None) -> None:
        raise MonitorViolation(Violation(
            t, kind, message, describe_step(self.net, step) if step else "",
            self.net.describe(before), None if after is None else self.net.describe(after)))


def machine_states(described: dict) -> dict[str, str]:
    """Each machine of a described global state as ``name=Control(var=value,...)``, the
    notation of fsmspec's counterexample tables."""
    variables = described.get("variables", {})
    out = {}
    for name, control in described["machines"].items():
        vals = ",".join(f"{k}={v}" for k, v in variables.get(name, {}).items())
        out[name] = f"{name}={control}" + (f"({vals})" if vals else "")
    return out


def describe_step(net: Network, step: Step) -> str:
    """One line: moves, messages sent, received or lost."""
    if step.kind == "loss" and step.lost is not None:
        m = step.lost
        return f"loss of {m.signal} {m.src}->{m.dst} on {m.channel}"
    parts = []
    for mv in step.moves:
        mach = net.machines[mv.machine]
        parts.append(f"{mach.full_name}: {mv.src}->{mv.dst}")
    trig = step.input or step.cause
    sent = ", ".join(f"!{m.signal} {m.src}->{m.dst}" for m in step.sent)
    recv = ", ".join(f"?{m.signal} {m.src}->{m.dst}" for m in step.received)
    return "; ".join(parts) + f" [{trig}]" + (f" {sent}" if sent else "") + \
        (f" {recv}" if recv else "")
