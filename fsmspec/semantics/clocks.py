"""Discrete clocks: what a machine's clock value enables, forces, and becomes after a tick.

Under `--time discrete` (docs/language.md, section "Time") each machine has a clock that counts
ticks since the machine entered its current control state (a transition back into the same
control state keeps it, as the simulator's timers do: hybrid/comms/runtime.py). The network compiles
the clock into the machine's local state; this module says, per control state and clock value,

- whether a transition's trigger is available: a timeout once the clock reaches its duration,
  an input with a declared delay [MIN, MAX] once it reaches MIN, anything else always;
- whether the step is urgent (time may not pass while an urgent step is enabled): internal
  transitions, receives and due timeouts always, a delayed input once the clock reaches MAX,
  an input without a declared delay never;
- the clock after a tick, capped at the largest constant compared in that control state (a
  larger value enables nothing more), so the state space stays finite.

Untimed, every clock has the single value 0 and every trigger is available, which leaves the
untimed tables exactly as they were before clocks existed.
"""

from __future__ import annotations

from dataclasses import dataclass

from fsmspec.lang.model import Protocol, Template
from textio.errors import Diagnostic, Location, SpecError

TIMES = ("untimed", "discrete")


@dataclass(frozen=True)
class ClockPlan:
    """The clock of one template's machines: per control state (by index), its timeout in
    ticks, its cap, and the delays in ticks of the inputs (by name)."""

    timed: bool
    timeouts: tuple[int | None, ...]
    caps: tuple[int, ...]
    delays: tuple[tuple[str, int, int], ...]

    @property
    def size(self) -> int:
        """Number of clock values a local state distinguishes (1 untimed)."""
        return max(self.caps, default=0) + 1

    def delay(self, name: str) -> tuple[int, int] | None:
        return next(((lo, hi) for n, lo, hi in self.delays if n == name), None)

    def thresholds(self, kind: str, name: str, control: int) -> tuple[int, int | None]:
        """The clock values from which a trigger of `kind` in control state `control` is
        available and urgent (None: never urgent). The network's tables (`trigger`) and the
        Promela export's clock conditions both read them."""
        if kind == "input":
            d = self.delay(name) if self.timed else None
            return (0, None) if d is None else d
        if kind == "timeout" and self.timed:
            return self.timeouts[control] or 0, 0
        return 0, 0

    def trigger(self, kind: str, name: str, control: int, clock: int) -> tuple[bool, bool]:
        """(available, urgent) of a trigger of `kind` in control state `control` at `clock`."""
        available, urgent = self.thresholds(kind, name, control)
        return clock >= available, urgent is not None and clock >= urgent

    def after_tick(self, control: int, clock: int) -> int:
        return min(clock + 1, self.caps[control])


def clock_plan(protocol: Protocol, template: Template, time: str) -> ClockPlan:
    """The clock plan of `template` under `time` ("untimed" or "discrete")."""
    n = len(template.states)
    if time == "untimed":
        return ClockPlan(False, (None,) * n, (0,) * n, ())
    decl = protocol.time
    assert decl is not None  # require_time() was called
    delays = tuple((d.name, decl.ticks(d.lo) or 0, decl.ticks(d.hi) or 0)
                   for d in protocol.delays)
    by_name = {name: (lo, hi) for name, lo, hi in delays}
    timeouts: list[int | None] = []
    caps: list[int] = []
    for s in template.states:
        t = None if s.timeout is None else decl.ticks(s.timeout)
        timeouts.append(t)
        consts = [t or 0] + [v for tr in template.transitions
                             if tr.src == s.name and tr.trigger.kind == "input"
                             for v in by_name.get(tr.trigger.name, ())]
        caps.append(max(consts))
    return ClockPlan(True, tuple(timeouts), tuple(caps), delays)


def require_time(protocol: Protocol, time: str) -> None:
    """Raise SpecError when `time` is unknown, or discrete without a `time:` section."""
    if time not in TIMES:
        raise ValueError(f"time must be one of {TIMES}, got {time!r}")
    if time == "discrete" and protocol.time is None:
        raise SpecError([Diagnostic(
            "error", Location(protocol.file or "<string>", 1, 1), "time",
            "missing key 'time': --time discrete needs the length of a clock tick",
            "add a top-level 'time: {tick: SECONDS}' whose tick divides every timeout")])
    if time == "discrete":
        from fsmspec.lang.parse import MAX_LOCAL_STATES

        for t in protocol.templates:
            size = len(t.states) * clock_plan(protocol, t, time).size
            for v in t.variables:
                size *= v.size
            if size > MAX_LOCAL_STATES:
                raise SpecError([Diagnostic(
                    "error", protocol.time.loc, "time.tick",  # type: ignore[union-attr]
                    f"with this tick, template '{t.name}' has {size} local states (control "
                    f"states × variable values × clock values), more than {MAX_LOCAL_STATES}",
                    "use a larger tick")])


def time_label(protocol: Protocol, time: str) -> str:
    """How a report names the semantics: 'untimed' or 'discrete time, tick 5 s'."""
    if time == "untimed" or protocol.time is None:
        return "untimed"
    return f"discrete time, tick {protocol.time.tick:g} s"
