"""Protocol files (YAML) → `model.Protocol`, reporting every error with its location.

The format is documented in docs/language.md and published as a JSON Schema in
fsmspec/protocol.schema.json. Errors are collected, not raised one by one, so a user sees all of
a file's problems at once.
"""

from __future__ import annotations

import re
from collections.abc import Iterable
from pathlib import Path

from .errors import Collector, Location, SpecError, did_you_mean
from .expr import BOOL, INT, ExprError, Type, assignable, compile_expr
from .invariants import Context, check_text
from .model import (
    ALL,
    ANY,
    PEER,
    SENDER,
    Acquire,
    Action,
    Assign,
    Channel,
    InputDelay,
    InvariantDecl,
    Protocol,
    Release,
    Send,
    StateDecl,
    Template,
    TimeDecl,
    Transition,
    Trigger,
    VarDecl,
)
from .parse_time import check_multiple, parse_inputs, parse_time
from .yamlload import Node, load_yaml, read_yaml_file, unknown_keys

_IDENT = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")
_LABEL = re.compile(r"^[A-Za-z_][A-Za-z0-9_.-]*$")  # invariant names
BUILTINS = ("self", "peer", "degree", "N")
RESERVED = set(BUILTINS) | {PEER, ANY, ALL, SENDER, "true", "false", "True", "False",
                            "and", "or", "not", "if", "else", "timeout", "internal"}
MAX_LOCAL_STATES = 200_000

TOP_KEYS = ("protocol", "description", "time", "signals", "channels", "inputs", "resources",
            "templates", "invariants")
INVARIANT_KEYS = ("expr", "description")
CHANNEL_KEYS = ("kind", "capacity", "lossy", "description")
TEMPLATE_KEYS = ("per", "description", "variables", "states", "transitions")
VAR_KEYS = ("type", "min", "max", "values", "init")
STATE_KEYS = ("initial", "end", "progress", "timeout", "description")
TRANSITION_KEYS = ("name", "from", "to", "on", "guard", "do")
TRIGGER_KEYS = ("receive", "from", "via", "input", "timeout", "internal")
SEND_KEYS = ("send", "to", "via")
ACTION_VERBS = ("send", "set", "acquire", "release")


def load_protocol(path: str | Path) -> Protocol:
    """Load and validate a protocol file; raises SpecError listing every error found."""
    protocol, _ = load_protocol_with_warnings(path)
    return protocol


def load_protocol_with_warnings(path: str | Path) -> tuple[Protocol, tuple]:
    out = Collector(str(path))
    root = read_yaml_file(path, out)
    return _finish(root, out, Path(path).stem)


def parse_protocol_text(text: str, file: str = "<string>") -> tuple[Protocol, tuple]:
    """Parse protocol YAML from a string; returns the protocol and its warnings."""
    out = Collector(file)
    root = load_yaml(text, file, out)
    return _finish(root, out, Path(file).stem)


def _finish(root: Node | None, out: Collector, default_name: str) -> tuple[Protocol, tuple]:
    if root is None:
        out.raise_if_errors()
        raise SpecError(out.items)  # pragma: no cover - load_yaml always reports why
    protocol = _Parser(out, default_name).protocol(root)
    out.raise_if_errors()
    assert protocol is not None
    return protocol, out.warnings


class _Parser:
    def __init__(self, out: Collector, default_name: str) -> None:
        self.out = out
        self.default_name = default_name
        self.signals: tuple[str, ...] = ()
        self.channels: dict[str, Channel] = {}
        self.inputs: tuple[str, ...] = ()
        self.delays: tuple[InputDelay, ...] = ()
        self.time: TimeDecl | None = None
        self.resources: tuple[str, ...] = ()

    # ---- helpers -------------------------------------------------------------------------
    def err(self, node: Node | Location | None, path: str, msg: str, hint: str = "") -> None:
        loc = node.loc if isinstance(node, Node) else node
        self.out.error(loc, path, msg, hint)

    def keys(self, node: Node, allowed: Iterable[str], path: str) -> None:
        unknown_keys(node, tuple(allowed), path, self.out)

    def mapping(self, node: Node | None, path: str, what: str) -> Node | None:
        if node is None:
            return None
        if node.value is None:
            return Node({}, node.loc, {})
        if not node.is_map:
            self.err(node, path, f"expected a mapping ({what}), got {node.kind()}")
            return None
        return node

    def name(self, node: Node, path: str, what: str) -> str | None:
        v = node.value
        if not isinstance(v, str) or not _IDENT.match(v):
            self.err(node, path, f"expected a {what} name (letters, digits, _), got {v!r}")
            return None
        if v in RESERVED:
            self.err(node, path, f"'{v}' is reserved and cannot be used as a {what} name")
            return None
        return v

    def name_list(self, node: Node | None, path: str, what: str) -> tuple[str, ...]:
        if node is None or node.value is None:
            return ()
        if not node.is_seq:
            self.err(node, path, f"expected a list of {what} names, got {node.kind()}")
            return ()
        names: list[str] = []
        for i, item in enumerate(node.value):
            n = self.name(item, f"{path}[{i}]", what)
            if n is None:
                continue
            if n in names:
                self.err(item, f"{path}[{i}]", f"duplicate {what} '{n}'")
                continue
            names.append(n)
        return tuple(names)

    def flag(self, node: Node | None, path: str) -> bool:
        if node is None:
            return False
        if not isinstance(node.value, bool):
            self.err(node, path, f"expected true or false, got {node.value!r}")
            return False
        return node.value

    def ref(self, node: Node | None, known: Iterable[str], path: str, what: str) -> str | None:
        if node is None:
            return None
        known = tuple(known)
        if not isinstance(node.value, str) or node.value not in known:
            hint = did_you_mean(str(node.value), known)
            if not hint:
                hint = f"declared {what}s: {', '.join(known)}" if known else f"no {what}s declared"
            self.err(node, path, f"unknown {what} '{node.value}'", hint)
            return None
        return node.value

    # ---- top level -----------------------------------------------------------------------
    def protocol(self, root: Node) -> Protocol | None:
        if not root.is_map:
            self.err(root, "", f"expected a mapping at the top of the file, got {root.kind()}")
            return None
        self.keys(root, TOP_KEYS, "")
        name = self.default_name
        if (n := root.get("protocol")) is not None:
            name = self.name(n, "protocol", "protocol") or name
        description = _text(root.get("description"))
        if root.get("signals") is None:
            self.err(root, "signals", "missing key 'signals'", "expected a list of signal names")
        self.signals = self.name_list(root.get("signals"), "signals", "signal")
        self.time = parse_time(self, root.get("time"))
        self.inputs, self.delays = parse_inputs(self, root.get("inputs"), self.time)
        self.resources = self.name_list(root.get("resources"), "resources", "resource")
        self._unique_across()
        channels = self.mapping(root.get("channels"), "channels", "channel name → settings")
        if channels is not None:
            for cname, cnode in channels.value.items():
                ch = self.channel(cname, cnode, channels.key_locs[cname])  # type: ignore[index]
                if ch is not None:
                    self.channels[cname] = ch
        templates_node = self.mapping(root.get("templates"), "templates", "template name → body")
        if templates_node is None:
            if root.get("templates") is None:
                self.err(root, "templates", "missing key 'templates'",
                         "expected at least one machine template")
            return None
        templates = []
        for tname, tnode in templates_node.value.items():
            kloc = templates_node.key_locs[tname]  # type: ignore[index]
            t = self.template(tname, tnode, kloc)
            if t is not None:
                templates.append(t)
        if not templates_node.value:
            self.err(templates_node, "templates", "no templates declared",
                     "expected at least one machine template")
        self._usage_warnings(templates)
        invariants = self.invariants(root.get("invariants"), templates)
        return Protocol(name, description, self.signals, tuple(self.channels.values()),
                        self.inputs, self.resources, tuple(templates), self.out.file,
                        self.time, self.delays, invariants)

    def invariants(self, node: Node | None, templates: list[Template]
                   ) -> tuple[InvariantDecl, ...]:
        """`invariants: {name: EXPR | {expr: EXPR, description: TEXT}}`, type-checked."""
        node = self.mapping(node, "invariants", "invariant name → expression")
        if node is None:
            return ()
        ctx = Context.of(templates, self.resources, self.channels.values())
        result = []
        for name, inode in node.value.items():
            path = f"invariants.{name}"
            if not _LABEL.match(name):
                self.err(node.key_locs[name], path,  # type: ignore[index]
                         f"'{name}' is not a valid invariant name",
                         "use letters, digits, '_', '-' and '.', starting with a letter")
            description = ""
            if inode.is_map:
                self.keys(inode, INVARIANT_KEYS, path)
                description = _text(inode.get("description"))
                if inode.get("expr") is None:
                    self.err(inode, path, "missing key 'expr'", "expected the invariant's "
                             "expression, e.g. expr: \"all(... for i in vehicles)\"")
                    continue
                inode = inode.get("expr")  # type: ignore[assignment]
                path += ".expr"
            text = inode.value
            if isinstance(text, bool):
                text = "true" if text else "false"
            if not isinstance(text, str):
                self.err(inode, path, f"expected an expression, got {inode.kind()}")
                continue
            try:
                check_text(text, ctx)
            except ExprError as exc:
                shift = exc.offset + (1 if inode.quoted else 0)
                loc = Location(inode.loc.file, inode.loc.line, inode.loc.column + shift)
                self.err(loc, path, f"in invariant '{text}': {exc.message}", exc.hint)
                continue
            shift = 1 if inode.quoted else 0
            result.append(InvariantDecl(name, text.strip(), description,
                                        Location(inode.loc.file, inode.loc.line,
                                                 inode.loc.column + shift)))
        return tuple(result)

    def _unique_across(self) -> None:
        seen: dict[str, str] = {}
        for kind, names in (("signal", self.signals), ("input", self.inputs),
                            ("resource", self.resources)):
            for n in names:
                if n in seen:
                    self.err(None, f"{kind}s", f"'{n}' is declared both as {_a(seen[n])} and "
                             f"as {_a(kind)}")
                seen[n] = kind

    def channel(self, name: str, node: Node, kloc: Location) -> Channel | None:
        path = f"channels.{name}"
        if not _IDENT.match(name) or name in RESERVED:
            self.err(kloc, path, f"invalid channel name '{name}'")
            return None
        node = self.mapping(node, path, "channel settings")  # type: ignore[assignment]
        if node is None:
            return None
        self.keys(node, CHANNEL_KEYS, path)
        kind_node = node.get("kind")
        if kind_node is None:
            self.err(node, path + ".kind", "missing key 'kind'", "expected rendezvous or fifo")
            return None
        kind = kind_node.value
        if kind not in ("rendezvous", "fifo"):
            self.err(kind_node, path + ".kind", f"unknown channel kind {kind!r}",
                     did_you_mean(str(kind), ("rendezvous", "fifo")) or
                     "expected rendezvous or fifo")
            return None
        capacity = 0
        lossy = self.flag(node.get("lossy"), path + ".lossy")
        cap_node = node.get("capacity")
        if kind == "fifo":
            if cap_node is None:
                self.err(node, path + ".capacity", "a fifo channel needs a 'capacity'",
                         "expected an integer from 1 to 8")
                return None
            capacity = cap_node.value
            if not _is_int(capacity) or not 1 <= capacity <= 8:
                self.err(cap_node, path + ".capacity",
                         f"capacity must be an integer from 1 to 8, got {capacity!r}")
                capacity = 1  # keep the channel, so its uses do not report it as unknown
        else:
            if cap_node is not None:
                self.err(cap_node, path + ".capacity", "a rendezvous channel has no capacity",
                         "use kind: fifo for a buffered channel")
            if lossy:
                self.err(node.get("lossy"), path + ".lossy",
                         "a rendezvous channel cannot be lossy", "use kind: fifo")
        return Channel(name, kind, capacity, lossy, node.loc)

    # ---- templates -----------------------------------------------------------------------
    def template(self, name: str, node: Node, kloc: Location) -> Template | None:
        path = f"templates.{name}"
        if not _IDENT.match(name) or name in RESERVED:
            self.err(kloc, path, f"invalid template name '{name}'")
            return None
        node = self.mapping(node, path, "template body")  # type: ignore[assignment]
        if node is None:
            return None
        self.keys(node, TEMPLATE_KEYS, path)
        per_node = node.get("per")
        per = "vehicle"
        if per_node is not None:
            if per_node.value not in ("vehicle", "link"):
                self.err(per_node, path + ".per", f"expected vehicle or link, got "
                         f"{per_node.value!r}", did_you_mean(str(per_node.value),
                                                             ("vehicle", "link")))
            else:
                per = per_node.value
        variables = self.variables(node.get("variables"), path + ".variables")
        states = self.states(node.get("states"), path + ".states", node)
        scope: dict[str, Type] = {"self": INT, "degree": INT, "N": INT}
        if per == "link":
            scope["peer"] = INT
        scope.update({v.name: v.type for v in variables})
        size = len(states) or 1
        for v in variables:
            size *= len(v.domain)
        if size > MAX_LOCAL_STATES:
            self.err(node, path, f"the template has {size} local states (control states × "
                     f"variable values), more than {MAX_LOCAL_STATES}",
                     "narrow the integer ranges")
        transitions = self.transitions(node.get("transitions"), path + ".transitions",
                                       states, variables, scope, per)
        if not states:
            return None
        template = Template(name, per, variables, tuple(states.values()), tuple(transitions),
                            kloc)
        self._template_warnings(template, path)
        return template

    def variables(self, node: Node | None, path: str) -> tuple[VarDecl, ...]:
        node = self.mapping(node, path, "variable name → declaration")
        if node is None:
            return ()
        result = []
        for vname, vnode in node.value.items():
            vpath = f"{path}.{vname}"
            kloc = node.key_locs[vname]  # type: ignore[index]
            if not _IDENT.match(vname) or vname in RESERVED:
                self.err(kloc, vpath, f"invalid or reserved variable name '{vname}'")
                continue
            vnode = self.mapping(vnode, vpath, "variable declaration")
            if vnode is None:
                continue
            self.keys(vnode, VAR_KEYS, vpath)
            decl = self.variable(vname, vnode, vpath, kloc)
            if decl is not None:
                result.append(decl)
        return tuple(result)

    def variable(self, name: str, node: Node, path: str, kloc: Location) -> VarDecl | None:
        tnode = node.get("type")
        if tnode is None:
            self.err(node, path + ".type", "missing key 'type'", "expected bool, int or enum")
            return None
        kind = tnode.value
        init_node = node.get("init")
        if kind == "bool":
            init = False if init_node is None else init_node.value
            if not isinstance(init, bool):
                self.err(init_node, path + ".init", f"expected true or false, got {init!r}")
                return None
            return VarDecl(name, BOOL, 0, 1, init, kloc)
        if kind == "int":
            lo_n, hi_n = node.get("min"), node.get("max")
            if lo_n is None or hi_n is None:
                self.err(node, path, "an int variable needs 'min' and 'max'",
                         "bounded integers keep the state space finite")
                return None
            lo, hi = lo_n.value, hi_n.value
            if not _is_int(lo) or not _is_int(hi) or lo > hi:
                self.err(lo_n, path + ".min", f"expected integers with min <= max, got "
                         f"min={lo!r}, max={hi!r}")
                return None
            init = lo if init_node is None else init_node.value
            if not _is_int(init) or not lo <= init <= hi:
                self.err(init_node, path + ".init", f"init must be an integer in [{lo}, {hi}], "
                         f"got {init!r}")
                return None
            return VarDecl(name, INT, lo, hi, init, kloc)
        if kind == "enum":
            values = self.name_list(node.get("values"), path + ".values", "enum value")
            if not values:
                self.err(node, path + ".values", "an enum variable needs a list of 'values'")
                return None
            init = values[0] if init_node is None else init_node.value
            if init not in values:
                self.err(init_node, path + ".init", f"unknown enum value {init!r}",
                         did_you_mean(str(init), values) or f"expected one of {list(values)}")
                return None
            return VarDecl(name, Type("enum", values), 0, len(values) - 1, init, kloc)
        self.err(tnode, path + ".type", f"unknown variable type {kind!r}",
                 did_you_mean(str(kind), ("bool", "int", "enum")) or "expected bool, int or enum")
        return None

    def states(self, node: Node | None, path: str, parent: Node) -> dict[str, StateDecl]:
        if node is None:
            self.err(parent, path, "missing key 'states'", "expected a mapping of states")
            return {}
        node = self.mapping(node, path, "state name → flags")  # type: ignore[assignment]
        if node is None:
            return {}
        states: dict[str, StateDecl] = {}
        for sname, snode in node.value.items():
            spath = f"{path}.{sname}"
            kloc = node.key_locs[sname]  # type: ignore[index]
            if not _IDENT.match(sname) or sname in RESERVED:
                self.err(kloc, spath, f"invalid or reserved state name '{sname}'")
                continue
            snode = self.mapping(snode, spath, "state flags")
            if snode is None:
                continue
            self.keys(snode, STATE_KEYS, spath)
            timeout = None
            if (tn := snode.get("timeout")) is not None:
                if isinstance(tn.value, bool) or not isinstance(tn.value, int | float) \
                        or tn.value <= 0:
                    self.err(tn, spath + ".timeout",
                             f"expected a positive duration in seconds, got {tn.value!r}")
                    timeout = 1.0  # keeps its timeout transitions from reporting twice
                else:
                    timeout = float(tn.value)
                    check_multiple(self, self.time, timeout, tn, spath + ".timeout", "timeout")
            states[sname] = StateDecl(
                sname, self.flag(snode.get("initial"), spath + ".initial"),
                self.flag(snode.get("end"), spath + ".end"),
                self.flag(snode.get("progress"), spath + ".progress"), timeout,
                _text(snode.get("description")), kloc)
        initials = [s for s in states.values() if s.initial]
        if states and len(initials) != 1:
            found = ", ".join(s.name for s in initials) or "none"
            self.err(node, path, f"expected exactly one initial state, found {found}",
                     "mark one state with 'initial: true'")
        if not states:
            self.err(node, path, "no states declared")
        return states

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
        name = _text(node.get("name"))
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
            self.err(node, path, f"unknown trigger {node.value!r}",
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
                         f"got {node.get(kind).value!r}")
                return None
            return Trigger(kind)
        signal = self.ref(node.get("receive"), self.signals, path + ".receive", "signal")
        source = self.endpoint(node.get("from"), path + ".from", per, receive=True)
        channel = self.via(node, path, node.get("receive"))
        if signal is None or source is None or channel is None:
            return None
        return Trigger("receive", signal, source, channel)

    def endpoint(self, node: Node | None, path: str, per: str, receive: bool) -> str | int | None:
        allowed = (PEER, ANY) if receive else (PEER, ALL, SENDER)
        if node is None:
            if per == "link":
                return PEER
            return ANY if receive else None
        v = node.value
        if _is_int(v):
            if v < 0:
                self.err(node, path, f"a vehicle id is >= 0, got {v}")
                return None
            return v
        if v not in allowed:
            self.err(node, path, f"expected {', '.join(allowed)} or a vehicle id, got {v!r}",
                     did_you_mean(str(v), allowed))
            return None
        if v == PEER and per != "link":
            self.err(node, path, "'peer' is only defined in a template with 'per: link'")
            return None
        return v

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
            return compile_expr(str(text), scope)
        except ExprError as exc:
            shift = exc.offset + (1 if node.quoted else 0)
            loc = Location(node.loc.file, node.loc.line, node.loc.column + shift)
            self.err(loc, path, f"in expression '{text}': {exc.message}", exc.hint)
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

    # ---- warnings ------------------------------------------------------------------------
    def _template_warnings(self, t: Template, path: str) -> None:
        reach = {t.initial.name} if any(s.initial for s in t.states) else set()
        frontier = list(reach)
        while frontier:
            s = frontier.pop()
            for tr in t.transitions:
                if tr.src == s and tr.dst not in reach:
                    reach.add(tr.dst)
                    frontier.append(tr.dst)
        for s in t.states:
            if reach and s.name not in reach:
                self.out.warning(s.loc, f"{path}.states.{s.name}",
                                 f"state '{s.name}' is unreachable in template '{t.name}'")
            if s.timeout is not None and not any(
                    tr.src == s.name and tr.trigger.kind == "timeout" for tr in t.transitions):
                self.out.warning(s.loc, f"{path}.states.{s.name}",
                                 f"state '{s.name}' has a timeout but no timeout transition")

    def _usage_warnings(self, templates: list[Template]) -> None:
        sent = {a.signal for t in templates for tr in t.transitions for a in tr.actions
                if isinstance(a, Send)}
        received = {tr.trigger.name for t in templates for tr in t.transitions
                    if tr.trigger.kind == "receive"}
        for s in self.signals:
            if s in sent and s not in received:
                self.out.warning(None, "signals", f"signal '{s}' is sent but never received")


def _a(word: str) -> str:
    return f"an {word}" if word[0] in "aeiou" else f"a {word}"


def _text(node: Node | None) -> str:
    return "" if node is None or node.value is None else str(node.value)


def _is_int(v: object) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)
