"""The protocol model: frozen dataclasses produced by the parser and consumed by the compiler.

A protocol declares signals, channels, input events, per-vehicle resources and machine templates.
A template is instantiated once per vehicle (`per: vehicle`) or once per (vehicle, neighbour) link
(`per: link`, where `peer` names the neighbour).
"""

from __future__ import annotations

from dataclasses import dataclass

from fsmspec.lang.expr import Expr, Type
from textio.errors import Location

# Where a message comes from / goes to.
PEER = "peer"      # the link's neighbour (per-link templates only)
ANY = "any"        # any neighbour (receive only)
ALL = "all"        # every neighbour (send only; FIFO channels)
SENDER = "sender"  # the vehicle whose message triggered this transition (send only)
# The invariant language's functions and the domains its quantifiers range over
# (fsmspec.lang.invariants); protocol names may not take them (fsmspec.lang.reader.RESERVED).
INVARIANT_FUNCS = ("all", "any", "sum", "implies", "owns", "queued")
INVARIANT_DOMAINS = ("vehicles", "neighbours")


@dataclass(frozen=True)
class VehicleExpr:
    """An endpoint computed per machine: `to: (self + 1) % N`, an int expression over self,
    N, degree, peer, the parameters and the vehicle attributes (no variables), evaluated when
    the network is compiled, where it must name a neighbour."""

    expr: Expr

    def __str__(self) -> str:
        return self.expr.text

    def evaluate(self, builtins: dict) -> int:
        return int(self.expr.evaluate(builtins))  # type: ignore[call-overload]


@dataclass(frozen=True)
class VarDecl:
    """A finite-domain local variable: bool, bounded int, or enum."""

    name: str
    type: Type
    lo: int
    hi: int
    init: bool | int | str
    loc: Location | None = None

    @property
    def size(self) -> int:
        """How many values the variable takes (computed, not listed: a wide int range is
        refused by its size before its domain is ever built)."""
        if self.type.kind == "bool":
            return 2
        if self.type.kind == "int":
            return self.hi - self.lo + 1
        return len(self.type.values)

    @property
    def domain(self) -> tuple[bool | int | str, ...]:
        if self.type.kind == "bool":
            return (False, True)
        if self.type.kind == "int":
            return tuple(range(self.lo, self.hi + 1))
        return self.type.values


@dataclass(frozen=True)
class StateDecl:
    """A control state and its flags."""

    name: str
    initial: bool = False
    end: bool = False          # resting here is not a deadlock
    progress: bool = False     # entering it counts as progress
    timeout: float | None = None  # seconds; untimed checking treats expiry as an event
    description: str = ""
    loc: Location | None = None


@dataclass(frozen=True)
class Trigger:
    """What makes a transition fire.

    kind: "receive" (a signal from `source` over `channel`), "input" (an event of the continuous
    world named `name`), "timeout", or "internal" (no trigger).
    source: PEER, ANY, a vehicle id, or a VehicleExpr.
    """

    kind: str
    name: str = ""
    source: str | int | VehicleExpr = ANY
    channel: str = ""

    def label(self) -> str:
        if self.kind == "receive":
            return f"?{self.name}<-{self.source}"
        if self.kind == "input":
            return self.name
        return self.kind if self.kind == "timeout" else ""


@dataclass(frozen=True)
class Send:
    signal: str
    to: str | int | VehicleExpr  # PEER, ALL, SENDER, a vehicle id or an expression
    channel: str
    loc: Location | None = None

    def label(self) -> str:
        return f"!{self.signal}->{self.to}"


@dataclass(frozen=True)
class Assign:
    var: str
    expr: Expr
    loc: Location | None = None

    def label(self) -> str:
        return f"{self.var}:={self.expr.text}"


@dataclass(frozen=True)
class Acquire:
    resource: str
    loc: Location | None = None

    def label(self) -> str:
        return f"acquire {self.resource}"


@dataclass(frozen=True)
class Release:
    resource: str
    loc: Location | None = None

    def label(self) -> str:
        return f"release {self.resource}"


Action = Send | Assign | Acquire | Release


@dataclass(frozen=True)
class Transition:
    """One edge of a template: src --trigger [guard] / actions--> dst."""

    index: int
    src: str
    dst: str
    trigger: Trigger
    guard: Expr | None
    actions: tuple[Action, ...]
    name: str = ""
    loc: Location | None = None

    def label(self) -> str:
        """`trigger [guard] / actions`, the label used in traces and diagrams."""
        parts = [self.trigger.label()]
        if self.guard is not None:
            parts.append(f"[{self.guard.text}]")
        if self.actions:
            parts.append("/ " + "; ".join(a.label() for a in self.actions))
        return " ".join(p for p in parts if p)


@dataclass(frozen=True)
class Template:
    """A machine template, instantiated per vehicle or per link."""

    name: str
    per: str  # "vehicle" | "link"
    variables: tuple[VarDecl, ...]
    states: tuple[StateDecl, ...]
    transitions: tuple[Transition, ...]
    loc: Location | None = None

    def state(self, name: str) -> StateDecl:
        return next(s for s in self.states if s.name == name)

    @property
    def initial(self) -> StateDecl:
        return next(s for s in self.states if s.initial)


@dataclass(frozen=True)
class Channel:
    """A named channel: `rendezvous` (joint step) or `fifo` of `capacity` per directed pair."""

    name: str
    kind: str  # "rendezvous" | "fifo"
    capacity: int = 0
    lossy: bool = False
    loc: Location | None = None


@dataclass(frozen=True)
class InvariantDecl:
    """A named boolean expression over the global state (see `fsmspec.lang.invariants`)."""

    name: str
    expr: str
    description: str = ""
    loc: Location | None = None  # of the expression text


MAX_TICKS = 1 << 31  # of a timeout or a delay bound: the clocks count ticks in machine integers


@dataclass(frozen=True)
class TimeDecl:
    """The `time:` section: the length of one tick of the discrete clocks, in seconds."""

    tick: float
    loc: Location | None = None

    def ticks(self, seconds: float) -> int | None:
        """`seconds` as a whole number of ticks, None when it is not a multiple of the tick
        or is more than MAX_TICKS ticks (the parser reports those)."""
        q = seconds / self.tick
        if not abs(q) <= MAX_TICKS:  # also NaN, and inf (1e308 / 0.5)
            return None
        n = round(q)
        if n == 0 and seconds != 0:  # 20 s at a tick of 1e308 s: no tick, not an instant
            return None
        # float noise only (0.3 / 0.1 is 2.9999999999999996): 1e-9 s at a 5 s tick was taken
        # for 0 ticks, 5.000000001 s for one
        return n if abs(q - n) <= 1e-12 * max(1.0, abs(q)) else None


@dataclass(frozen=True)
class InputDelay:
    """Declared bounds of an input: it happens between `lo` and `hi` seconds after the waiting
    machine entered its state (used by the discrete-time semantics only)."""

    name: str
    lo: float
    hi: float
    loc: Location | None = None


@dataclass(frozen=True)
class ParamDecl:
    """A named constant of the protocol (`params:`): an integer, or a duration in seconds,
    with its declared range; `value` is the one in effect (the default, or an override of
    `fsmspec check --set`), substituted wherever the name is used."""

    name: str
    kind: str  # "int" | "duration"
    default: int | float
    lo: int | float
    hi: int | float
    value: int | float
    loc: Location | None = None


@dataclass(frozen=True)
class Protocol:
    """A whole protocol file."""

    name: str
    description: str
    signals: tuple[str, ...]
    channels: tuple[Channel, ...]
    inputs: tuple[str, ...]
    resources: tuple[str, ...]
    templates: tuple[Template, ...]
    file: str = ""
    time: TimeDecl | None = None
    delays: tuple[InputDelay, ...] = ()
    invariants: tuple[InvariantDecl, ...] = ()
    params: tuple[ParamDecl, ...] = ()
    attributes: tuple[VarDecl, ...] = ()  # per-vehicle constants; `init` is the default

    def attribute_values(self, graph_node: dict) -> dict[str, bool | int | str]:
        """A vehicle's attributes: the defaults, updated by its graph node's `attributes`
        (the topology file's `vehicles:`, or `fsmspec check --attr`)."""
        given = graph_node.get("attributes", {})
        return {a.name: given.get(a.name, a.init) for a in self.attributes}

    @property
    def constants(self) -> dict[str, int]:
        """The integer parameters by name, with their values (what expressions may read)."""
        return {p.name: int(p.value) for p in self.params if p.kind == "int"}

    def channel(self, name: str) -> Channel:
        return next(c for c in self.channels if c.name == name)

    def template(self, name: str) -> Template:
        return next(t for t in self.templates if t.name == name)

    def delay(self, name: str) -> InputDelay | None:
        """The declared delay of input `name`, None when it may happen at any time."""
        return next((d for d in self.delays if d.name == name), None)
