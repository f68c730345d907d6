"""The protocol parser's transitions: triggers, guards, actions and the rendezvous rules.

Part of `fsmspec.lang.parse` (its `_Parser` extends `TransitionReader`); the format is documented in
docs/language.md, sections "Transitions", "Triggers", "Guards and expressions" and "Actions".
"""

from __future__ import annotations

from fsmspec.lang.expr import INT, ExprError, Type, assignable, compile_expr
from fsmspec.lang.model import (
    ALL,
    ANY,
    PEER,
    SENDER,
    Acquire,
    Action,
    Assign,
    Release,
    Send,
    StateDecl,
    Transition,
    Trigger,
    VarDecl,
    VehicleExpr,
)
from fsmspec.lang.reader import BUILTINS, IDENT, Reader, expr_location, is_int
from textio.errors import did_you_mean, quote
from textio.yamlload import Node

TRANSITION_KEYS = ("name", "from", "to", "on", "guard", "do")
TRIGGER_KEYS = ("receive", "from", "via", "input", "timeout", "internal")
SEND_KEYS = ("send", "to", "via")
ACTION_VERBS = ("send", "set", "acquire", "release")


class TransitionReader(Reader):
    """Reads a template's `transitions:` list against its states, variables and scope."""

    def transitions(self, node: Node | None, path: str, states: dict[str, StateDecl],
                    variables: tuple[VarDecl, ...], scope: dict[str, Type],
                    per: str) -> list[Transition]:
        if node is None or node.value is None:
            return []
        if not node.is_seq:
            self.err(node, path, f"expected a list of transitions, got {node.kind()}")
            return []
        result: list[Transition] = []
        for i, tnode in enumerate(node.value):
            tpath = f"{path}[{i}]"
            tnode = self.mapping(tnode, tpath, "transition")
            if tnode is None:
                continue
            self.keys(tnode, TRANSITION_KEYS, tpath)
            for t in self.transition(tnode, tpath, states, variables, scope, per):
                result.append(Transition(len(result), *t))
        return result

    def transition(self, node: Node, path: str, states: dict[str, StateDecl],
                   variables: tuple[VarDecl, ...], scope: dict[str, Type], per: str) -> list:
        srcs: list[str] = []
        src_node = node.get("from")
        if src_node is None:
            self.err(node, path + ".from", "missing key 'from'", "expected a state name")
        elif src_node.is_seq:
            if not src_node.value:
                self.err(src_node, path + ".from", "an empty list of states: the transition "
                         "would leave none", "name at least one state")
            for j, s in enumerate(src_node.value):
                if (r := self.ref(s, states, f"{path}.from[{j}]", "state")) is not None:
                    srcs.append(r)
        elif (r := self.ref(src_node, states, path + ".from", "state")) is not None:
            srcs.append(r)
        dst_node = node.get("to")
        dst = None
        if dst_node is None:
            self.err(node, path + ".to", "missing key 'to'", "expected a state name")
        else:
            dst = self.ref(dst_node, states, path + ".to", "state")
        trigger = self.trigger(node.get("on"), path + ".on", per)
        guard = None
        if (g := node.get("guard")) is not None:
            guard = self.expr(g, path + ".guard", scope)
            if guard is not None and guard.type.kind != "bool":
                self.err(g, path + ".guard", f"a guard must be bool, got {guard.type}")
                guard = None
        actions = self.actions(node.get("do"), path + ".do", variables, scope, per, trigger)
        name = self.text(node.get("name"), path + ".name")
        if dst is None or trigger is None or actions is None:
            return []
        out = []
        for src in srcs:
            if trigger.kind == "timeout" and states[src].timeout is None:
                self.err(node.get("on"), path + ".on", f"a timeout transition leaves state "
                         f"'{src}', which has no timeout", f"add 'timeout: SECONDS' to {src}")
                continue
            out.append((src, dst, trigger, guard, actions, name, node.loc))
        return out

    def trigger(self, node: Node | None, path: str, per: str) -> Trigger | None:
        if node is None or node.value in ("internal", None):
            return Trigger("internal")
        if node.value == "timeout":
            return Trigger("timeout")
        if not node.is_map:
            self.err(node, path, f"unknown trigger {node.show()}",
                     "expected {receive: SIGNAL, from: ..., via: ...}, {input: NAME}, "
                     "timeout or internal")
            return None
        self.keys(node, TRIGGER_KEYS, path)
        kinds = [k for k in ("receive", "input", "timeout", "internal") if k in node.value]
        if len(kinds) != 1:
            self.err(node, path, "a trigger needs exactly one of receive, input, timeout, "
                     f"internal; got {', '.join(kinds) or 'none'}")
            return None
        kind = kinds[0]
        if kind != "receive":
            for extra in ("from", "via"):
                if extra in node.value:
                    self.err(node.get(extra), f"{path}.{extra}",
                             f"'{extra}' only applies to a receive trigger")
        if kind == "input":
            name = self.ref(node.get("input"), self.inputs, path + ".input", "input")
            return None if name is None else Trigger("input", name)
        if kind in ("timeout", "internal"):
            if node.get(kind).value is not True:
                self.err(node.get(kind), f"{path}.{kind}",
                         f"expected '{kind}: true' (or the plain string '{kind}'), "
                         f"got {node.get(kind).show()}")
                return None
            return Trigger(kind)
        signal = self.ref(node.get("receive"), self.signals, path + ".receive", "signal")
        source = self.endpoint(node.get("from"), path + ".from", per, receive=True)
        channel = self.via(node, path, node.get("receive"))
        if signal is None or source is None or channel is None:
            return None
        if per == "link" and node.get("from") is None:  # `from: peer` by default: see
            self.peer_receives.append((path, signal, channel, node.loc))  # peer_warnings
        return Trigger("receive", signal, source, channel)

    def endpoint(self, node: Node | None, path: str, per: str, receive: bool
                 ) -> str | int | VehicleExpr | None:
        allowed = (PEER, ANY) if receive else (PEER, ALL, SENDER)
        if node is None:
            if per == "link":
                return PEER
            return ANY if receive else None
        v = node.value
        if is_int(v):
            if v < 0:
                self.err(node, path, f"a vehicle id is >= 0, got {v}")
                return None
            return v
        if isinstance(v, str) and v not in allowed and not IDENT.match(v.strip()) \
                or isinstance(v, str) and (v.strip() in self.constants
                                           or v.strip() in self.attribute_scope):
            return self.vehicle_expr(node, path, per)
        if v not in allowed:
            self.err(node, path,
                     f"expected {', '.join(allowed)} or a vehicle id, got {node.show()}",
                     did_you_mean(v, allowed) if isinstance(v, str) else "")
            return None
        if v == PEER and per != "link":
            self.err(node, path, "'peer' is only defined in a template with 'per: link'")
            return None
        return v

    def vehicle_expr(self, node: Node, path: str, per: str) -> VehicleExpr | None:
        """An endpoint given as an int expression over the machine's constants."""
        scope = {"self": INT, "degree": INT, "N": INT, **({"peer": INT} if per == "link" else {}),
                 **self.attribute_scope}
        e = self.expr(node, path, scope)
        if e is None:
            return None
        if e.type.kind != "int":
            self.err(node, path, f"a vehicle expression must be an int, got {e.type}",
                     "e.g. to: (self + 1) % N")
            return None
        return VehicleExpr(e)

    def via(self, node: Node, path: str, anchor: Node | None) -> str | None:
        via = node.get("via")
        if via is None:
            if len(self.channels) == 1:
                return next(iter(self.channels))
            self.err(anchor or node, path + ".via", "missing key 'via'",
                     "name the channel: " + (", ".join(self.channels) or "no channels declared"))
            return None
        return self.ref(via, self.channels, path + ".via", "channel")

    def expr(self, node: Node, path: str, scope: dict[str, Type]):
        text = node.value
        if isinstance(text, bool):
            text = "true" if text else "false"
        if not isinstance(text, str | int):
            self.err(node, path, f"expected an expression, got {node.kind()}")
            return None
        try:
            return compile_expr(str(text), scope, self.constants)
        except ExprError as exc:
            loc = expr_location(node, str(text), exc.offset)
            self.err(loc, path, f"in expression '{quote(text)}': {exc.message}", exc.hint)
            return None

    def actions(self, node: Node | None, path: str, variables: tuple[VarDecl, ...],
                scope: dict[str, Type], per: str, trigger: Trigger | None
                ) -> tuple[Action, ...] | None:
        if node is None or node.value is None:
            return ()
        if not node.is_seq:
            self.err(node, path, f"expected a list of actions, got {node.kind()}")
            return None
        vars_by_name = {v.name: v for v in variables}
        ok = True
        result: list[Action] = []
        for i, anode in enumerate(node.value):
            apath = f"{path}[{i}]"
            if not anode.is_map or len(anode.value) == 0:
                self.err(anode, apath, "expected an action: {send: ...}, {set: {...}}, "
                         "{acquire: RESOURCE} or {release: RESOURCE}")
                ok = False
                continue
            # The verb is the action key wherever it stands: {to: peer, send: req} is a send.
            verb = next((k for k in ACTION_VERBS if k in anode.value), next(iter(anode.value)))
            made = None
            if verb == "send":
                made = self.send(anode, apath, per, trigger)
                made = None if made is None else [made]
            elif verb == "set":
                made = self.assigns(anode, apath, vars_by_name, scope)
            elif verb in ("acquire", "release"):
                self.keys(anode, (verb,), apath)
                r = self.ref(anode.get(verb), self.resources, f"{apath}.{verb}", "resource")
                if r is not None:
                    made = [Acquire(r, anode.loc) if verb == "acquire" else Release(r, anode.loc)]
            else:
                self.err(anode.key_locs[verb], apath, f"unknown action '{verb}'",  # type: ignore
                         did_you_mean(verb, ("send", "set", "acquire", "release")) or
                         "expected send, set, acquire or release")
            if made is None:
                ok = False
            else:
                result.extend(made)
        if ok:
            self.rendezvous_rules(result, node, path, trigger)
        return tuple(result) if ok else None

    def send(self, node: Node, path: str, per: str, trigger: Trigger | None) -> Send | None:
        self.keys(node, SEND_KEYS, path)
        signal = self.ref(node.get("send"), self.signals, path + ".send", "signal")
        to_node = node.get("to")
        to = self.endpoint(to_node, path + ".to", per, receive=False)
        if to_node is None and to is None:
            self.err(node, path + ".to", "missing key 'to'",
                     "expected peer, all, sender or a vehicle id")
        if to == SENDER and trigger is not None and trigger.kind != "receive":
            self.err(to_node, path + ".to", "'sender' needs a transition triggered by receive")
            to = None
        channel = self.via(node, path, node.get("send"))
        if signal is None or to is None or channel is None:
            return None
        return Send(signal, to, channel, node.loc)

    def assigns(self, node: Node, path: str, vars_by_name: dict[str, VarDecl],
                scope: dict[str, Type]) -> list[Assign] | None:
        self.keys(node, ("set",), path)
        body = self.mapping(node.get("set"), path + ".set", "variable → expression")
        if body is None:
            return None
        result = []
        for var, enode in body.value.items():
            vpath = f"{path}.set.{var}"
            if var not in vars_by_name:
                hint = did_you_mean(var, vars_by_name) or (
                    "builtin names are read-only" if var in BUILTINS else "")
                self.err(body.key_locs[var], vpath, f"unknown variable '{var}'", hint)  # type: ignore
                continue
            e = self.expr(enode, vpath, scope)
            if e is None:
                continue
            target = vars_by_name[var].type
            if not assignable(e.type, target):
                self.err(enode, vpath, f"cannot assign {e.type} to '{var}' of type {target}")
                continue
            result.append(Assign(var, e, enode.loc))
        return result if len(result) == len(body.value) else None

    def peer_warnings(self, templates) -> None:
        """Warn where a per-link receive hears only its peer (`from` left out) although the
        protocol sends that signal from machines that do not address their link's peer: a
        per-vehicle machine, or a per-link send to all, an id or an expression. Such a receive
        waits for a message its link never carries (a deadlock with nothing to hint at it)."""
        others: dict[tuple[str, str], str] = {}
        for t in templates:
            for tr in t.transitions:
                for a in tr.actions:
                    if isinstance(a, Send) and (a.to not in (PEER, SENDER) if t.per == "link"
                                                else a.to != SENDER):
                        others.setdefault((a.signal, a.channel), f"template '{t.name}' "
                                          f"({t.per}) sends it to {a.to}")
        for path, signal, channel, loc in self.peer_receives:
            if (why := others.get((signal, channel))) is not None:
                self.out.warning(loc, path, f"this per-link receive of '{signal}' hears only "
                                 f"the link's peer ('from' left out: from: peer), but {why}",
                                 "write from: any if a message from any neighbour will do")

    def rendezvous_rules(self, actions: list[Action], node: Node, path: str,
                         trigger: Trigger | None) -> None:
        rv = [a for a in actions if isinstance(a, Send)
              and self.channels[a.channel].kind == "rendezvous"]
        for a in rv:
            if a.to == ALL:
                self.err(a.loc, path, f"'to: all' needs a fifo channel; '{a.channel}' is "
                         "rendezvous", "send to one vehicle, or declare the channel as fifo")
        if len(rv) > 1:
            self.err(rv[1].loc, path, "a transition may send over a rendezvous channel at "
                     "most once (one joint step)")
        if rv and trigger is not None and trigger.kind == "receive" \
                and self.channels[trigger.channel].kind == "rendezvous":
            self.err(rv[0].loc, path, "a transition triggered by a rendezvous receive cannot "
                     "itself send over a rendezvous channel", "split it into two transitions")
