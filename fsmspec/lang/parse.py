"""Protocol files (YAML) → `model.Protocol`, reporting every error with its location.

The format is documented in docs/language.md and published as a JSON Schema in
fsmspec/protocol.schema.json. Errors are collected, not raised one by one, so a user sees all of
a file's problems at once.
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping, Sequence
from pathlib import Path

from fsmspec.lang.expr import BOOL, INT, ExprError, Type
from fsmspec.lang.invariants import Context, check_text
from fsmspec.lang.model import (
    Channel,
    InvariantDecl,
    Protocol,
    Send,
    StateDecl,
    Template,
    VarDecl,
)
from fsmspec.lang.params import parse_params, resolve, shown
from fsmspec.lang.reader import IDENT, RESERVED, expr_location, is_int, reserved
from fsmspec.lang.timing import check_multiple, parse_inputs, parse_time
from fsmspec.lang.transitions import TransitionReader
from textio.errors import Collector, Location, SpecError, article, did_you_mean, quote
from textio.yamlload import Node, load_yaml, no_gc, read_yaml_file

_LABEL = re.compile(r"[A-Za-z_][A-Za-z0-9_.-]*\Z")  # invariant names
MAX_LOCAL_STATES = 200_000
MAX_CAPACITY = 255  # of a fifo queue: SPIN's largest channel
MAX_CONTENTS = 1 << 16  # the contents a queue's tables list (every sequence of signals)


def queue_contents(signals: int, capacity: int) -> int:
    """How many contents a fifo queue of `capacity` over `signals` signals has (the empty one
    included): the network tables each one (`fsmspec.semantics.network`)."""
    return capacity + 1 if signals <= 1 else (signals ** (capacity + 1) - 1) // (signals - 1)

TOP_KEYS = ("protocol", "description", "params", "attributes", "time", "signals", "channels",
            "inputs", "resources", "templates", "invariants")
INVARIANT_KEYS = ("expr", "description")
CHANNEL_KEYS = ("kind", "capacity", "lossy", "description")
TEMPLATE_KEYS = ("per", "description", "variables", "states", "transitions")
VAR_KEYS = ("type", "min", "max", "values", "init")
STATE_KEYS = ("initial", "end", "progress", "timeout", "description")


Overrides = Mapping[str, int | float]  # parameter name → value (`params:`, `--set`)


def load_protocol(path: str | Path, params: Overrides | None = None) -> Protocol:
    """Load and validate a protocol file, its parameters overridden by `params`; raises
    SpecError listing every error found."""
    protocol, _ = load_protocol_with_warnings(path, params)
    return protocol


def load_protocol_with_warnings(path: str | Path, params: Overrides | None = None
                                ) -> tuple[Protocol, tuple]:
    out = Collector(str(path))
    root = read_yaml_file(path, out, "a protocol file")
    return _finish(root, out, Path(path).stem, params)


def load_protocol_variants(path: str | Path, variants: Sequence[Overrides]
                           ) -> tuple[list[Protocol], tuple]:
    """The protocol once per set of parameter overrides (a `--set` sweep), the file read
    and composed once; the warnings are those of the defaults."""
    out = Collector(str(path))
    root = read_yaml_file(path, out, "a protocol file")
    protocols = []
    warnings: tuple = ()
    for k, v in enumerate(variants):
        p, w = _finish(root, Collector(str(path)) if k else out, Path(path).stem, v)
        protocols.append(p)
        warnings = warnings if k else w
    return protocols, warnings


def parse_protocol_text(text: str, file: str = "<string>", params: Overrides | None = None
                        ) -> tuple[Protocol, tuple]:
    """Parse protocol YAML from a string; returns the protocol and its warnings."""
    out = Collector(file)
    root = load_yaml(text, file, out)
    return _finish(root, out, Path(file).stem, params)


def _finish(root: Node | None, out: Collector, default_name: str,
            params: Overrides | None = None) -> tuple[Protocol, tuple]:
    if root is None:
        out.raise_if_errors()
        raise SpecError(out.items)  # pragma: no cover - load_yaml always reports why
    parser = _Parser(out, default_name)
    parser.overrides = dict(params or {})
    with no_gc():  # a large file's objects, scanned by every collection as they grow
        protocol = parser.protocol(root)
    out.raise_if_errors()
    assert protocol is not None
    return protocol, out.warnings


class _Parser(TransitionReader):
    """Reads a whole protocol file (top level, channels, templates, variables, states)."""

    # ---- top level -----------------------------------------------------------------------
    def protocol(self, root: Node) -> Protocol | None:
        if not root.is_map:
            self.err(root, "", f"expected a mapping at the top of the file, got {root.kind()}")
            return None
        self.keys(root, TOP_KEYS, "")
        name = self.default_name
        if (n := root.get("protocol")) is not None:
            name = self.name(n, "protocol", "protocol") or name
        description = self.text(root.get("description"), "description")
        self.params = parse_params(self, root.get("params"), self.overrides)
        attributes = self.attributes(root.get("attributes"))
        self.attribute_scope = {a.name: a.type for a in attributes}
        if root.get("signals") is None:
            self.err(root, "signals", "missing key 'signals'", "expected a list of signal names")
        self.signals = self.name_list(root.get("signals"), "signals", "signal")
        self.time = parse_time(self, root.get("time"))
        self.inputs, self.delays = parse_inputs(self, root.get("inputs"), self.time)
        self.resources = self.name_list(root.get("resources"), "resources", "resource")
        self._unique_across(root)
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
        self._usage_warnings(templates, root.get("signals"))
        self.peer_warnings(templates)
        invariants = self.invariants(root.get("invariants"), templates)
        return Protocol(name, description, self.signals, tuple(self.channels.values()),
                        self.inputs, self.resources, tuple(templates), self.out.file,
                        self.time, self.delays, invariants, tuple(self.params.values()),
                        attributes)

    def invariants(self, node: Node | None, templates: list[Template]
                   ) -> tuple[InvariantDecl, ...]:
        """`invariants: {name: EXPR | {expr: EXPR, description: TEXT}}`, type-checked."""
        node = self.mapping(node, "invariants", "invariant name → expression")
        if node is None:
            return ()
        ctx = Context.of(templates, self.resources, self.channels.values(), self.constants)
        result = []
        for name, inode in node.value.items():
            path = f"invariants.{name}"
            if not _LABEL.match(name):
                self.err(node.key_locs[name], path,  # type: ignore[index]
                         f"'{quote(name)}' is not a valid invariant name",
                         "use letters, digits, '_', '-' and '.', starting with a letter")
            description = ""
            if inode.is_map:
                self.keys(inode, INVARIANT_KEYS, path)
                description = self.text(inode.get("description"), path + ".description")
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
                loc = expr_location(inode, text, exc.offset)
                self.err(loc, path, f"in invariant '{quote(text)}': {exc.message}", exc.hint)
                continue
            result.append(InvariantDecl(name, text.strip(), description,
                                        expr_location(inode, text, None)))
        return tuple(result)

    def _unique_across(self, root: Node) -> None:
        seen: dict[str, str] = {}
        for kind, names in (("signal", self.signals), ("input", self.inputs),
                            ("resource", self.resources)):
            for n in names:
                if n in seen:
                    self.err(_declared_at(root.get(f"{kind}s"), n), f"{kind}s",
                             f"'{n}' is declared both as {article(seen[n])} and as {article(kind)}")
                seen[n] = kind

    def channel(self, name: str, node: Node, kloc: Location) -> Channel | None:
        path = f"channels.{name}"
        if not IDENT.match(name) or name in RESERVED:
            self.err(kloc, path, f"invalid channel name '{quote(name)}'", reserved(name))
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
            self.err(kind_node, path + ".kind", f"unknown channel kind {kind_node.show()}",
                     did_you_mean(kind if isinstance(kind, str) else "", ("rendezvous", "fifo"))
                     or
                     "expected rendezvous or fifo")
            return None
        capacity = 0
        lossy = self.flag(node.get("lossy"), path + ".lossy")
        cap_node = node.get("capacity")
        if kind == "fifo":
            if cap_node is None:
                self.err(node, path + ".capacity", "a fifo channel needs a 'capacity'",
                         f"expected an integer from 1 to {MAX_CAPACITY}")
                return None
            capacity = resolve(self, cap_node, ("int",))
            if not is_int(capacity) or not 1 <= capacity <= MAX_CAPACITY:
                self.err(cap_node, path + ".capacity",
                         f"capacity must be an integer from 1 to {MAX_CAPACITY}, got "
                         f"{shown(self, cap_node, ('int',))}")
                capacity = 1  # keep the channel, so its uses do not report it as unknown
            elif (contents := queue_contents(len(self.signals), capacity)) > MAX_CONTENTS:
                self.err(cap_node, path + ".capacity", f"a queue of {capacity} messages over "
                         f"{len(self.signals)} signals has {contents:,} possible contents, "
                         f"more than the {MAX_CONTENTS:,} that can be tabled",
                         "use a smaller capacity, or fewer signals")
                capacity = 1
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
        if not IDENT.match(name) or name in RESERVED:
            self.err(kloc, path, f"invalid template name '{quote(name)}'", reserved(name))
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
                         f"{per_node.show()}", did_you_mean(per_node.value if isinstance(
                             per_node.value, str) else "", ("vehicle", "link")))
            else:
                per = per_node.value
        variables = self.variables(node.get("variables"), path + ".variables")
        states = self.states(node.get("states"), path + ".states", node)
        scope: dict[str, Type] = {"self": INT, "degree": INT, "N": INT, **self.attribute_scope}
        if per == "link":
            scope["peer"] = INT
        scope.update({v.name: v.type for v in variables})
        size = len(states) or 1
        for v in variables:
            size *= v.size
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

    def attributes(self, node: Node | None) -> tuple[VarDecl, ...]:
        """`attributes: {NAME: {type, min, max, values, default}}`: per-vehicle constants,
        declared as variables are (`default` for `init`), set per vehicle by the topology."""
        node = self.mapping(node, "attributes", "attribute name → declaration")
        if node is None:
            return ()
        renamed = {}
        for name, anode in node.value.items():
            if anode.is_map and "init" in anode.value:
                self.err(anode.key_locs["init"], f"attributes.{name}",  # type: ignore[index]
                         "unknown key 'init'", "an attribute has a 'default'")
            if anode.is_map and "default" in anode.value:
                value = {("init" if k == "default" else k): v for k, v in anode.value.items()}
                locs = {("init" if k == "default" else k): v
                        for k, v in (anode.key_locs or {}).items()}
                anode = Node(value, anode.loc, locs)
            renamed[name] = anode
        decls = self.variables(Node(renamed, node.loc, node.key_locs), "attributes")
        for d in decls:
            if d.name in self.params:
                self.err(d.loc, f"attributes.{d.name}",
                         f"attribute '{d.name}' has the name of a parameter")
        return decls

    def variables(self, node: Node | None, path: str) -> tuple[VarDecl, ...]:
        node = self.mapping(node, path, "variable name → declaration")
        if node is None:
            return ()
        result = []
        for vname, vnode in node.value.items():
            vpath = f"{path}.{vname}"
            kloc = node.key_locs[vname]  # type: ignore[index]
            if not IDENT.match(vname) or vname in RESERVED:
                self.err(kloc, vpath, f"invalid or reserved variable name '{quote(vname)}'",
                         reserved(vname))
                continue
            if vname in self.params or vname in self.attribute_scope:
                what = "a parameter" if vname in self.params else "a vehicle attribute"
                self.err(kloc, vpath, f"variable '{vname}' has the name of {what}",
                         "rename one of them")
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
                self.err(init_node, path + ".init",
                         f"expected true or false, got {init_node.show()}")
                return None
            return VarDecl(name, BOOL, 0, 1, init, kloc)
        if kind == "int":
            lo_n, hi_n = node.get("min"), node.get("max")
            if lo_n is None or hi_n is None:
                self.err(node, path, "an int variable needs 'min' and 'max'",
                         "bounded integers keep the state space finite")
                return None
            lo, hi = lo_n.value, hi_n.value
            if not is_int(lo) or not is_int(hi) or lo > hi:
                self.err(lo_n, path + ".min", f"expected integers with min <= max, got "
                         f"min={lo_n.show()}, max={hi_n.show()}")
                return None
            init = lo if init_node is None else init_node.value
            if not is_int(init) or not lo <= init <= hi:
                self.err(init_node, path + ".init", f"init must be an integer in [{lo}, {hi}], "
                         f"got {init_node.show()}")
                return None
            return VarDecl(name, INT, lo, hi, init, kloc)
        if kind == "enum":
            values = self.name_list(node.get("values"), path + ".values", "enum value")
            if not values:
                self.err(node, path + ".values", "an enum variable needs a list of 'values'")
                return None
            init = values[0] if init_node is None else init_node.value
            if init not in values:
                self.err(init_node, path + ".init", f"unknown enum value {init_node.show()}",
                         did_you_mean(init if isinstance(init, str) else "", values)
                         or f"expected one of {list(values)}")
                return None
            return VarDecl(name, Type("enum", values), 0, len(values) - 1, init, kloc)
        self.err(tnode, path + ".type", f"unknown variable type {tnode.show()}",
                 did_you_mean(kind if isinstance(kind, str) else "", ("bool", "int", "enum"))
                 or "expected bool, int or enum")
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
            if not IDENT.match(sname) or sname in RESERVED:
                self.err(kloc, spath, f"invalid or reserved state name '{quote(sname)}'",
                         reserved(sname))
                continue
            snode = self.mapping(snode, spath, "state flags")
            if snode is None:
                continue
            self.keys(snode, STATE_KEYS, spath)
            timeout = None
            if (tn := snode.get("timeout")) is not None:
                tv = resolve(self, tn)
                if isinstance(tv, bool) or not isinstance(tv, int | float) \
                        or not 0 < tv < math.inf:
                    self.err(tn, spath + ".timeout", "expected a positive duration in "
                             f"seconds, got {shown(self, tn)}", "or a parameter's name")
                    timeout = 1.0  # keeps its timeout transitions from reporting twice
                else:
                    timeout = float(tv)
                    check_multiple(self, self.time, timeout, tn, spath + ".timeout", "timeout")
            states[sname] = StateDecl(
                sname, self.flag(snode.get("initial"), spath + ".initial"),
                self.flag(snode.get("end"), spath + ".end"),
                self.flag(snode.get("progress"), spath + ".progress"), timeout,
                self.text(snode.get("description"), spath + ".description"), kloc)
        initials = [s for s in states.values() if s.initial]
        if states and len(initials) != 1:
            found = ", ".join(s.name for s in initials) or "none"
            self.err(node, path, f"expected exactly one initial state, found {found}",
                     "mark one state with 'initial: true'")
        if not states:
            self.err(node, path, "no states declared")
        return states

    # ---- warnings ------------------------------------------------------------------------
    def _template_warnings(self, t: Template, path: str) -> None:
        succ: dict[str, set[str]] = {}
        timed = set()
        for tr in t.transitions:
            succ.setdefault(tr.src, set()).add(tr.dst)
            if tr.trigger.kind == "timeout":
                timed.add(tr.src)
        reach = {t.initial.name} if any(s.initial for s in t.states) else set()
        frontier = list(reach)
        while frontier:
            for dst in succ.get(frontier.pop(), ()):
                if dst not in reach:
                    reach.add(dst)
                    frontier.append(dst)
        for s in t.states:
            if reach and s.name not in reach:
                self.out.warning(s.loc, f"{path}.states.{s.name}",
                                 f"state '{s.name}' is unreachable in template '{t.name}'")
            if s.timeout is not None and s.name not in timed:
                self.out.warning(s.loc, f"{path}.states.{s.name}",
                                 f"state '{s.name}' has a timeout but no timeout transition")

    def _usage_warnings(self, templates: list[Template], signals: Node | None) -> None:
        sent = {a.signal for t in templates for tr in t.transitions for a in tr.actions
                if isinstance(a, Send)}
        received = {tr.trigger.name for t in templates for tr in t.transitions
                    if tr.trigger.kind == "receive"}
        for s in self.signals:
            if s in sent and s not in received:
                self.out.warning(_declared_at(signals, s), "signals",
                                 f"signal '{s}' is sent but never received")



def _declared_at(listing: Node | None, name: str) -> Location | None:
    """Where `name` is declared in a list of names (or of `{name: ...}` mappings)."""
    for item in listing.value if listing is not None and listing.is_seq else ():
        named = item.get("name") if item.is_map else item
        if named is not None and named.value == name:
            return named.loc
    return None
