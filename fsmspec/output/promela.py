"""Export a compiled network as a Promela model for SPIN, with the semantics of
`fsmspec.semantics.network`.

The mapping (also in docs/promela.md):

- Machine instances. One `active proctype` per machine instance (template × vehicle, or
  template × link); `self`, `peer`, `degree` and `N` are constants in its body. Each control
  state is a labelled location `S_<state>`; a state declared `end` also carries an `end_<state>`
  label (SPIN's valid end state), a `progress` state a `progress_<state>` label. The variables of
  a machine are globals `m<k>_<var>` (bool, int, enum values as small ints), and its control
  state is mirrored in the global `st_<k>` (a function of the location, so it adds no state) so
  that a rendezvous sender can test whether its partner is ready.
- Transitions. Every transition is one option of the location's `if`, one `d_step` (one SPIN
  step, no intermediate state): its first statement is the whole enabling condition — the
  trigger (untimed, internal, input and timeout triggers are plain nondeterministic options;
  SPIN's `timeout` keyword is *not* used since it means "everything is blocked"), the clock
  condition under discrete time (below), the guard, room in every FIFO it sends into, every
  resource it acquires free and every resource it releases its own, and the range of every
  int it assigns. A receive from `any` neighbour is one option per neighbour. Then come the
  effects in order, then `goto` the target location (SPIN follows jump chains, so the `goto`
  is no step).
- Channels. A FIFO channel is one Promela channel `q_<chan>_<i>_<j>` of the declared capacity per
  directed edge (i, j), of `mtype` signals; a receive is a head match: `q?[sig]` in the
  condition and `q?sig` among the effects. A lossy FIFO may lose its head message at any time:
  a daemon process `lossy` has one option `q?_` per lossy queue.
- Rendezvous. A rendezvous channel is one capacity-0 Promela channel `rv_<chan>_<i>_<j>` of
  `{mtype, byte}` per directed edge. A joint step is one option of the *sender* per matching
  receive transition of a machine at the destination: `atomic { cond_sender && st_<r> == src &&
  cond_receiver -> effects_sender; rv!sig,tid }`, where `tid` numbers the receive transition,
  which does `atomic { rv?sig,tid -> effects_receiver }`. The handshake passes control straight
  to the receiver, and SPIN stores neither the states inside the atomic sequences nor the
  handshake state: one stored state per joint step, sender effects first.
- Discrete time (a network compiled with `time="discrete"`, `fsmspec export --time discrete`).
  A machine whose control states compare a clock has a global `byte c_<k>`: a timeout option
  needs `c_<k> >= ticks`, a delayed input `c_<k> >= MIN`, and a transition to another control
  state sets `c_<k> = 0`. A process `tick` has one `d_step`: when no urgent option is
  executable (`URGENT`: the disjunction, over machines and locations, of `st_<k> == loc` and
  the option's condition — internal transitions, receives and due timeouts, a delayed input
  once `c_<k> >= MAX`, a joint step when its sender's trigger is urgent) and some clock is
  below its control state's cap (`CAP_<k>`), every clock below its cap advances by one. So
  SPIN's states are fsmspec's (a clock is part of a machine's local state, `tick` has one
  location), and under `-f` the `tick` process is the time agent of `fsmspec.checks.liveness`.
- Resources. One global owner `own_<vehicle>_<resource>` (0 free, else machine index + 1).
- Violations. An assignment out of an int variable's range is a separate option, with the same
  condition except that the range fails, doing `assert(false)` and staying put; so a violation is
  SPIN's "assertion violated", and the option, a self-loop, adds no state.
- Livelocks (`export_promela(net, livelock=True)`, `fsmspec export --livelock`). A `progress`
  state's location carries a `progress_<state>` label, so SPIN's progress states (some process
  at a progress label) are exactly fsmspec's; the `lossy` daemon goes through a location
  `progress_loss` after each loss, since a loss counts as progress (`fsmspec.checks.liveness`). That
  location adds states, so the safety export leaves it out. The `assert(false)` options of
  out-of-range assignments are left out too: with `-A` they would be self-loops, while an
  out-of-range assignment is no step (violations are the deadlock check's business).
  `gcc -DNP -DNFAIR=<processes + 3>` and `./pan -l -f` (weak fairness, process by process:
  SPIN's processes are fsmspec's agents, the daemon being the loss agent, `tick` time) report a
  non-progress cycle exactly when `check_livelock` reports a livelock
  (tests/promela/test_spin_livelock.py).
- Deadlocks. Every process rests at a location; SPIN's "invalid end state" is a state where no
  option is executable and some process is not at an `end` label — exactly a deadlock here. The
  `lossy` daemon sits at an `end` label.

State count: with `-DNOREDUCE` the global states SPIN stores are in one-to-one correspondence with
the reachable states of `fsmspec.semantics.network` (locations and `st_<k>` are functions of the
control states, variables and queues and owners are the same data), so SPIN's "states, stored"
equals `check(...).stats.states` of a full exploration, with offset 0, when SPIN's search runs to
completion (`-A -E`: assertion failures and invalid end states do not stop the search).

Not mapped: a division by zero (a violation in fsmspec) evaluates to 0 in the Promela model.
"""

from __future__ import annotations

import itertools
import re

from fsmspec.lang.model import (
    ALL,
    ANY,
    PEER,
    SENDER,
    Acquire,
    Assign,
    Release,
    Send,
    Transition,
    VehicleExpr,
)
from fsmspec.output.promela_expr import Expr, InvariantExpr, conj, ident
from fsmspec.semantics.clocks import ClockPlan, clock_plan
from fsmspec.semantics.network import Network, require_machines

_PRELUDE = """\
/* floor division and modulo with Python's semantics (a zero divisor gives 0) */
#define FDIV(a, b) ((b) == 0 -> 0 : ((a) / (b) - \\
    ((((a) % (b)) != 0 && (((a) < 0) != ((b) < 0))) -> 1 : 0)))
#define FMOD(a, b) ((b) == 0 -> 0 : ((a) - (b) * FDIV(a, b)))
"""



def ctype(lo: int, hi: int) -> str:
    """The narrowest Promela integer type holding lo..hi (`spin_limits` refuses wider)."""
    if 0 <= lo and hi <= 255:
        return "byte"
    return "short" if -(1 << 15) <= lo and hi < 1 << 15 else "int"


class Exporter:
    def __init__(self, net: Network, livelock: bool = False) -> None:
        self.net = net
        self.livelock = livelock
        self.weak = False  # livelock under plain weak fairness: no progress label on a loss
        self.p = net.protocol
        enum_values: list[str] = []
        for t in (*self.p.templates, None):
            for d in t.variables if t is not None else self.p.attributes:
                if d.type.kind == "enum":
                    enum_values += [v for v in d.type.values if v not in enum_values]
        self.enum_ids = {v: i for i, v in enumerate(enum_values)}
        self.mindex = {(m.vehicle, m.template.name, m.peer): m.index for m in net.machines}
        self.tids: dict[tuple[int, int, int], int] = {}  # (machine, transition, source) -> tid
        self.plans: list[ClockPlan] = [clock_plan(self.p, m.template, net.time)
                                       for m in net.machines]
        # discrete time: per machine, (location, condition) of each option that is urgent
        # when its condition holds (keeps the tick from happening; `fsmspec.semantics.clocks`)
        self.urgent: list[list[tuple[int, str]]] = [[] for _ in net.machines]
        names = [ident(f"v{m.vehicle}_{m.template.name}" + (f"_{m.peer}" if m.peer is not None
                                                            else "")) for m in net.machines]
        twice = {n for n in names if names.count(n) > 1}  # v0_a_1: a for peer 1, or a_1
        self.procs = [f"{n}_m{k}" if n in twice else n for k, n in enumerate(names)]

    # ---- names ---------------------------------------------------------------------------
    def proc(self, k: int) -> str:
        return self.procs[k]

    @staticmethod
    def var(k: int, name: str) -> str:
        return f"m{k}_{name}"

    @staticmethod
    def queue(chan: str, i: int, j: int) -> str:
        return f"q_{ident(chan)}_{i}_{j}"

    @staticmethod
    def rv(chan: str, i: int, j: int) -> str:
        return f"rv_{ident(chan)}_{i}_{j}"

    def clock(self, k: int) -> str | None:
        """The clock variable of machine k under discrete time (None: it has none, untimed
        or no control state of its template compares it)."""
        return f"c_{k}" if self.plans[k].size > 1 else None

    @staticmethod
    def sig(s: str) -> str:
        return f"s_{ident(s)}"

    @staticmethod
    def own(v: int, r: str) -> str:
        return f"own_{v}_{ident(r)}"

    def builtins(self, k: int) -> dict:
        return self.net.builtins(self.net.machines[k])

    def names(self, k: int) -> dict[str, str]:
        out = {name: str(v) for name, v in self.p.constants.items()}
        out.update({name: str(self.enum_ids[v] if isinstance(v, str) else int(v))
                    for name, v in self.builtins(k).items()})
        out.update({d.name: self.var(k, d.name) for d in self.net.machines[k].template.variables})
        return out

    # ---- transitions ---------------------------------------------------------------------
    def live(self, k: int, tr: Transition) -> bool:
        """Whether the guard of `tr` holds for some valuation (as the compiler prunes)."""
        if tr.guard is None:
            return True
        decls = self.net.machines[k].template.variables
        for combo in itertools.product(*[d.domain for d in decls]):
            env = {**self.builtins(k), **{d.name: v for d, v in zip(decls, combo, strict=True)}}
            try:
                if tr.guard.evaluate(env):
                    return True
            except ZeroDivisionError:
                return True
        return False

    def endpoints(self, k: int, who, sender: int) -> tuple[int, ...]:
        m = self.net.machines[k]
        if who == SENDER:
            return (sender,)
        if who == PEER:
            return (m.peer,)  # type: ignore[return-value]
        if who in (ANY, ALL):
            return self.net.neighbours[m.vehicle]
        if isinstance(who, VehicleExpr):
            return (who.evaluate(self.builtins(k)),)
        return (who,)

    def parts(self, k: int, tr: Transition, sender: int) -> dict:
        """Enabling condition, range condition, effects and rendezvous of `tr` from `sender`."""
        m = self.net.machines[k]
        expr = Expr(self.names(k), self.enum_ids)
        cond: list[str] = []
        effects: list[str] = []
        trig = tr.trigger
        if trig.kind == "receive" and self.p.channel(trig.channel).kind == "fifo":
            q = self.queue(trig.channel, sender, m.vehicle)
            cond.append(f"{q}?[{self.sig(trig.name)}]")
            effects.append(f"{q}?{self.sig(trig.name)}")
        # the clock values from which the trigger is available and urgent
        # (`fsmspec.semantics.clocks`; without a clock variable every threshold is 0: the clock
        # is always 0)
        clock = self.clock(k)
        control = [st.name for st in m.template.states].index(tr.src)
        available, at = self.plans[k].thresholds(trig.kind, trig.name, control)
        urgent = None if at is None else f"{clock} >= {at}" if at else "true"
        if available:
            cond.append(f"{clock} >= {available}")
        if clock is not None and tr.src != tr.dst:  # another control state restarts the clock
            effects.append(f"{clock} = 0")
        if tr.guard is not None:
            cond.append(expr(tr.guard.text))
        # assignments: the range of each value, substituting earlier assignments
        subst = dict(self.names(k))
        ranges: list[str] = []
        decl = {d.name: d for d in m.template.variables}
        for a in tr.actions:
            if isinstance(a, Assign):
                value = Expr(subst, self.enum_ids)(a.expr.text)
                d = decl[a.var]
                if d.type.kind == "int":
                    ranges.append(f"{d.lo} <= {value} && {value} <= {d.hi}")
                subst[a.var] = f"({value})"
                effects.append(f"{self.var(k, a.var)} = {expr(a.expr.text)}")
        # sends, acquires, releases in order; the conditions for them not to block
        pushes: dict[str, int] = {}
        res_state: dict[str, str] = {}  # resource -> "free" | "mine" after the ops so far
        rendezvous = None
        blocked = False
        for a in tr.actions:
            if isinstance(a, Send):
                c = self.p.channel(a.channel)
                dsts = self.endpoints(k, a.to, sender)
                if c.kind == "rendezvous":
                    rendezvous = (a.channel, dsts[0], a.signal) if dsts else None
                    continue
                for w in dsts:
                    q = self.queue(a.channel, m.vehicle, w)
                    pushes[q] = pushes.get(q, 0) + 1
                    if pushes[q] > c.capacity:
                        blocked = True
                    effects.append(f"{q}!{self.sig(a.signal)}")
            elif isinstance(a, (Acquire, Release)):
                o = self.own(m.vehicle, a.resource)
                now = res_state.get(o)
                if isinstance(a, Acquire):
                    if now is None:
                        cond.append(f"{o} == 0")
                    elif now == "mine":
                        blocked = True
                    res_state[o] = "mine"
                    effects.append(f"{o} = {k + 1}")
                else:
                    if now is None:
                        cond.append(f"{o} == {k + 1}")
                    elif now == "free":
                        blocked = True
                    res_state[o] = "free"
                    effects.append(f"{o} = 0")
        for q, count in pushes.items():
            cond.append(f"len({q}) <= {self.chan_capacity(q) - count}")
        if blocked:
            cond = ["false"]
        return {"cond": conj(cond), "range": conj(ranges), "effects": effects,
                "rendezvous": rendezvous, "urgent": urgent}

    def chan_capacity(self, q: str) -> int:
        return self.qcap[q]

    def passive_tids(self) -> None:
        """The passive rendezvous receives, (vehicle, channel, source, signal) -> receivers,
        and their ids (a rendezvous message's second field names the receive it joins)."""
        net, p = self.net, self.p
        self.passive: dict[tuple, list[tuple[int, Transition]]] = {}
        for m in net.machines:
            for tr in m.template.transitions:
                trig = tr.trigger
                if trig.kind == "receive" and p.channel(trig.channel).kind == "rendezvous" \
                        and self.live(m.index, tr):
                    for src in self.sources(m.index, tr):
                        key = (m.vehicle, trig.channel, src, trig.name)
                        self.passive.setdefault(key, []).append((m.index, tr))
                        self.tids[(m.index, tr.index, src)] = len(self.tids)
        self.tid_type = ctype(0, max(len(self.tids) - 1, 0))

    def sources(self, k: int, tr: Transition) -> tuple[int, ...]:
        if tr.trigger.kind != "receive":
            return (-1,)
        return self.endpoints(k, tr.trigger.source, -1)

    # ---- the model -----------------------------------------------------------------------
    def export(self) -> str:
        net, p = self.net, self.p
        self.passive_tids()  # the rendezvous channels' field type needs their count
        self.qcap = {self.queue(c, i, j): p.channel(c).capacity for c, i, j in net.queues}
        out = [f"/* Promela model of protocol '{p.name}' exported by fsmspec: N={net.n}, edges "
               f"{sorted(net.graph.edges)}. See fsmspec/output/promela.py for the mapping. */", "",
               _PRELUDE]
        out.append("mtype = { " + ", ".join(self.sig(s) for s in p.signals or ("none",)) + " };")
        for c, i, j in net.queues:
            out.append(f"chan {self.queue(c, i, j)} = [{max(p.channel(c).capacity, 1)}] of "
                       f"{{ mtype }};")
        for c in p.channels:
            if c.kind == "rendezvous":
                for i in range(net.n):
                    for j in net.neighbours[i]:
                        out.append(f"chan {self.rv(c.name, i, j)} = [0] of "
                                   f"{{ mtype, {self.tid_type} }};")
        owner = ctype(0, len(net.machines))  # 0 free, else the owner's index + 1
        for v, r in net.resource_slots:
            out.append(f"{owner} {self.own(v, r)} = 0;")
        enum = ctype(0, max(len(self.enum_ids) - 1, 0))
        for m in net.machines:
            t = m.template
            out.append(f"{ctype(0, len(t.states) - 1)} st_{m.index} = "
                       f"{[s.name for s in t.states].index(t.initial.name)};"
                       f"  /* control state of {m.full_name} */")
            if (clock := self.clock(m.index)) is not None:
                out.append(f"{ctype(0, self.plans[m.index].size - 1)} {clock} = 0;  /* clock of "
                           f"{m.full_name}: ticks in its control state, up to the state's cap */")
            for d in t.variables:
                typ = {"bool": "bool", "int": "int", "enum": enum}[d.type.kind]
                init = ("true" if d.init else "false") if d.type.kind == "bool" else \
                    (self.enum_ids[d.init] if d.type.kind == "enum" else d.init)
                out.append(f"{typ} {self.var(m.index, d.name)} = {init};  "
                           f"/* {m.full_name}.{d.name} */")
        out.append("")
        for m in net.machines:
            out += self.proctype(m.index)
        lossy = [(c, i, j) for c, i, j in net.queues if p.channel(c).lossy]
        if lossy:
            out += ["", "active proctype lossy() {  /* a lossy FIFO may drop its head */",
                    "end_lossy:", "  do"]
            if self.livelock and not self.weak:  # a loss counts as progress (check_livelock)
                out += [f"  :: {self.queue(c, i, j)}?_; goto progress_loss" for c, i, j in lossy]
                out += ["  od;", "progress_loss:", "  goto end_lossy", "}"]
            else:
                out += [f"  :: {self.queue(c, i, j)}?_" for c, i, j in lossy]
                out += ["  od", "}"]
        if net.timed:
            out += self.tick_process()
        if not self.livelock:  # SPIN's non-progress search would stop at the assert
            out += self.invariant_monitor()
        return "\n".join(out) + "\n"

    def tick_process(self) -> list[str]:
        """Discrete time: a process whose one step is the tick — every clock advances by one up
        to its control state's cap — when no urgent step is enabled and some clock changes
        (`fsmspec.semantics.network`, the tick step). Written after the machines, whose options fill
        `self.urgent`."""
        defines, advance, update = [], [], []
        for m in self.net.machines:
            k, clock = m.index, self.clock(m.index)
            if clock is None:
                continue
            caps = self.plans[k].caps
            cap = str(caps[-1])
            for si in range(len(caps) - 2, -1, -1):
                if caps[si] != caps[-1]:
                    cap = f"(st_{k} == {si} -> {caps[si]} : {cap})"
            defines.append(f"#define CAP_{k} {cap}")
            advance.append(f"{clock} < CAP_{k}")
            update.append(f"{clock} = ({clock} < CAP_{k} -> {clock} + 1 : {clock})")
        if not advance:  # no clock ever changes: there is no tick
            return []
        urgent = [f"(st_{k} == {loc} && {cond})" for k, options in enumerate(self.urgent)
                  for loc, cond in options]
        defines.append(f"#define URGENT ({' || '.join(urgent) or 'false'})")
        return ["", "/* discrete time: time passes when no urgent step is enabled */", *defines,
                "active proctype tick() {", "end_tick:", "  do",
                f"  :: d_step {{ !URGENT && ({' || '.join(advance)}) -> {'; '.join(update)} }}",
                "  od", "}"]

    def invariant_monitor(self) -> list[str]:
        """A monitor process that asserts the conjunction of the declared invariants. It waits
        at an end label, so it changes no verdict and, until an invariant fails, no state."""
        if not self.net.conjuncts:
            return []
        tr = InvariantExpr(self)
        invs = self.p.invariants
        body = " &&\n      ".join(f"{tr.invariant(i.expr)}  /* {i.name} */" for i in invs)
        return ["", "active proctype invariants() {  /* the protocol's declared invariants */",
                "end_invariants:", f"  atomic {{ !(\n      {body}) -> assert(false) }}", "}"]

    def proctype(self, k: int) -> list[str]:
        m = self.net.machines[k]
        t = m.template
        names = [s.name for s in t.states]
        out = ["", f"active proctype {self.proc(k)}() {{  /* machine {k}: {m.full_name} */"]
        # the initial state's location comes first: a process starts there
        order = sorted(range(len(t.states)), key=lambda i: not t.states[i].initial)
        for si in order:
            s = t.states[si]
            labels = f"S_{ident(s.name)}: "
            if s.end:
                labels += f"end_{ident(s.name)}: "
            if s.progress:
                labels += f"progress_{ident(s.name)}: "
            options = []
            for tr in t.transitions:
                if tr.src != s.name or not self.live(k, tr):
                    continue
                trig = tr.trigger
                if trig.kind == "receive" and self.p.channel(trig.channel).kind == "rendezvous":
                    for src in self.sources(k, tr):
                        tid = self.tids[(k, tr.index, src)]
                        pt = self.parts(k, tr, src)
                        effects = [*pt["effects"], f"st_{k} = {names.index(tr.dst)}"]
                        options.append(
                            f":: atomic {{ {self.rv(trig.channel, src, m.vehicle)}?"
                            f"{self.sig(trig.name)},{tid} -> {'; '.join(effects)} }}; "
                            f"goto S_{ident(tr.dst)}")
                    continue
                for src in self.sources(k, tr):
                    options += self.active_options(k, tr, src, names)
            out.append(f"{labels}/* {si} */")
            if options:
                out.append("  if")
                out += ["  " + o for o in options]
                out.append("  fi;")
            else:
                out.append("  false;")
        out.append("}")
        return out

    def active_options(self, k: int, tr: Transition, src: int, names: list[str]) -> list[str]:
        m = self.net.machines[k]
        pt = self.parts(k, tr, src)
        here = f"goto S_{ident(tr.src)}"
        there = f"goto S_{ident(tr.dst)}"
        label = tr.label().replace("*/", "* /")
        st_set = f"st_{k} = {names.index(tr.dst)}"
        loc = names.index(tr.src)
        if pt["rendezvous"] is None:
            if pt["urgent"] is not None:
                self.urgent[k].append((loc, conj([pt["cond"], pt["range"], pt["urgent"]])))
            effects = "; ".join([*pt["effects"], st_set])
            opts = [f":: d_step {{ {conj([pt['cond'], pt['range']])} -> {effects} }}; {there}"
                    f"  /* {label} */"]
            if pt["range"] != "true" and not self.livelock:
                opts.append(f":: d_step {{ {conj([pt['cond'], '!(' + pt['range'] + ')'])} -> "
                            f"assert(false) }}; {here}  /* out of range: {label} */")
            return opts
        chan, dst, sig = pt["rendezvous"]
        opts = []
        for m2, tr2 in self.passive.get((dst, chan, m.vehicle, sig), []):
            p2 = self.parts(m2, tr2, m.vehicle)
            names2 = [s.name for s in self.net.machines[m2].template.states]
            ready = conj([pt["cond"], f"st_{m2} == {names2.index(tr2.src)}", p2["cond"]])
            tid = self.tids[(m2, tr2.index, m.vehicle)]
            effects = "; ".join([*pt["effects"], st_set,
                                 f"{self.rv(chan, m.vehicle, dst)}!{self.sig(sig)},{tid}"])
            ok = conj([pt["range"], p2["range"]])
            if pt["urgent"] is not None:  # a joint step is as urgent as its sender's trigger
                self.urgent[k].append((loc, conj([ready, ok, pt["urgent"]])))
            opts.append(f":: atomic {{ {conj([ready, ok])} -> {effects} }}; {there}"
                        f"  /* {label} with {self.net.machines[m2].full_name} */")
            if ok != "true" and not self.livelock:
                opts.append(f":: d_step {{ {conj([ready, '!(' + ok + ')'])} -> assert(false) }}; "
                            f"{here}  /* out of range: {label} */")
        return opts



def export_promela(net: Network, livelock: bool = False, fairness: str = "default") -> str:
    """The Promela text of a compiled network, untimed or under discrete time (see the module
    docstring for the mapping); `livelock`: for SPIN's non-progress search, a loss step passes
    a `progress` label (and the invariant monitor is left out), but for `fairness` "weak"
    (`check_livelock(..., fairness="weak")`: a loss is no progress)."""
    require_machines(net.protocol, net.graph)  # SPIN: "no runable process"
    if not livelock:
        net.require_invariants()  # their monitor asserts them
    exporter = Exporter(net, livelock)
    exporter.weak = fairness == "weak"
    text = exporter.export()
    spin_limits(net, text)
    return text


SPIN_MAX = 255  # processes, channels and mtype names a SPIN model may have (pan's MAXPROC...)


def spin_limits(net: Network, text: str) -> None:
    """Raise a SpecError where the model would pass what SPIN can represent: its int is 32
    bits, and a model has at most SPIN_MAX processes, channels and signal names (past them
    spin or pan refuses it, or a value wraps round silently)."""
    from textio.errors import Diagnostic, SpecError

    errors = [Diagnostic("error", d.loc, f"templates.{t.name}.variables.{d.name}",
                         f"the range {d.lo}..{d.hi} passes SPIN's 32-bit int, so the model "
                         "cannot hold it", f"keep it within {-(1 << 31)}..{(1 << 31) - 1}")
              for t in net.protocol.templates for d in t.variables
              if d.type.kind == "int" and (d.lo < -(1 << 31) or d.hi >= 1 << 31)]
    if len(net.protocol.signals) > SPIN_MAX:
        errors.append(Diagnostic("error", None, "signals",
                                 f"{len(net.protocol.signals)} signals: SPIN's mtype holds at "
                                 f"most {SPIN_MAX}"))
    for what, count in zip(("processes", "channels"), declared(text), strict=True):
        if count > SPIN_MAX:
            errors.append(Diagnostic(
                "error", None, "--vehicles", f"the model of N={net.n} has {count:,} {what}; "
                f"SPIN runs at most {SPIN_MAX}", "export a smaller team (fsmspec check has no "
                "such limit)"))
    if errors:
        raise SpecError(errors)


def declared(text: str) -> tuple[int, int]:
    """The processes and channels an exported model declares (one line each)."""
    return (len(re.findall(r"^active proctype ", text, re.M)),
            len(re.findall(r"^chan ", text, re.M)))


def pan_flags(text: str, livelock: bool = False) -> list[str]:
    """The gcc flags that build SPIN's verifier `pan` for exported model `text`: exact storage,
    safety or weakly fair non-progress search, and, when pan's default of 1,024 bytes might not
    hold the state vector, `-DVECTORSZ` (pan stops at depth 0 with "VECTORSZ too small" and
    "errors: 1" otherwise: the complete graph of 7 of acs_naive needs 1,028)."""
    processes, channels = declared(text)
    flags = ["-DNOREDUCE", *(["-DNP", f"-DNFAIR={processes + 3}"] if livelock else ["-DSAFETY"])]
    # A bound, not the size: 16 bytes a process, 4 a variable, 8 a channel and 4 a field of
    # each of its slots, 64 for pan's own fields.
    variables = len(re.findall(r"^\s*(?:bit|bool|byte|short|int|mtype)\s+\w", text, re.M))
    slots = sum((int(k) or 1) * (fields.count(",") + 1) for k, fields in
                re.findall(r"^chan \w+ = \[(\d+)\] of \{([^}]*)\}", text, re.M))
    bound = 16 * (processes + 1) + 4 * variables + 8 * channels + 4 * slots + 64
    if bound > 1024:
        flags.append(f"-DVECTORSZ={1 << (bound - 1).bit_length()}")
    return flags






