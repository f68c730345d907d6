"""YAML loading that keeps node positions and rejects duplicate keys.

The loader returns plain Python values wrapped so that every mapping, sequence and scalar knows
its file:line:column; the parser reports errors against those positions.
"""

from __future__ import annotations

import contextlib
import gc
import re
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml
from yaml.composer import Composer
from yaml.constructor import SafeConstructor
from yaml.resolver import Resolver

try:
    from yaml.cyaml import CParser as _CParser
except ImportError:  # PyYAML built without libyaml: the pure-Python loader alone
    _CParser = None

from textio.errors import Collector, Location, SpecError, did_you_mean, quote
from textio.inputs import read_input


@dataclass(frozen=True, slots=True)
class Node:
    """A YAML value with its location; `value` is a dict[str, Node], list[Node] or a scalar."""

    value: Any
    loc: Location
    key_locs: dict[str, Location] | None = None
    quoted: bool = False
    style: str = ""  # a scalar's YAML style: "" plain, "'", '"', "|" or ">"
    raw: str = ""  # a string scalar's source text, quotes and block header included

    def get(self, key: str) -> Node | None:
        return self.value.get(key) if isinstance(self.value, dict) else None

    @property
    def is_map(self) -> bool:
        return isinstance(self.value, dict)

    @property
    def is_seq(self) -> bool:
        return isinstance(self.value, list)

    def kind(self) -> str:
        """What the value is, for 'expected …, got …' messages."""
        v = self.value
        if isinstance(v, dict):
            return "a mapping"
        if isinstance(v, list):
            return "a list"
        if v is None:
            return "nothing"
        return f"{type(v).__name__} {quote(repr(v), 60)}"

    def show(self) -> str:
        """The value as a message quotes it: a scalar's repr (cut at 60 characters), or what
        a collection is — never the nodes inside it."""
        v = self.value
        if isinstance(v, dict | list) or v is None:
            return self.kind()
        return quote(repr(v), 60)

    def plain(self) -> Any:
        """The value without positions (for JSON-schema validation and tests)."""
        if isinstance(self.value, dict):
            return {k: v.plain() for k, v in self.value.items()}
        if isinstance(self.value, list):
            return [v.plain() for v in self.value]
        return self.value


def unknown_keys(node: Node, allowed: tuple[str, ...], path: str, out: Collector) -> None:
    """Report every key of a mapping node that is not `allowed`, with a 'did you mean'."""
    assert node.key_locs is not None
    for key, kloc in node.key_locs.items():
        if key not in allowed:
            hint = did_you_mean(key, allowed) or f"expected one of: {', '.join(allowed)}"
            if " " in key:
                hint += "; a comma inside {...} starts a new key: quote text with commas"
            out.error(kloc, f"{path}.{key}" if path else key, f"unknown key '{quote(key)}'",
                      hint)


def _loc(file: str, mark: yaml.Mark) -> Location:
    return Location(file, mark.line + 1, mark.column + 1)


_CORE = "tag:yaml.org,2002:"
_SCALAR_TAGS = {_CORE + t for t in ("str", "int", "float", "bool", "null")}
_TAGS = {yaml.ScalarNode: _SCALAR_TAGS, yaml.MappingNode: {_CORE + "map"},
         yaml.SequenceNode: {_CORE + "seq"}}
_CORE_TAGS = set().union(*_TAGS.values())
_SHOWN = 60  # characters of a value a message quotes
_STR = _CORE + "str"


def _tag(node: yaml.Node) -> str:
    return str(node.tag).replace(_CORE, "!!")


def _tagged(file: str, node: yaml.Node, out: Collector, path: str) -> bool:
    """Whether `node` carries a tag that it cannot have: a custom or Python tag (`!custom`,
    `!!python/...`, `!!timestamp`), or a core tag of another kind of node (`!!map x`,
    `!!int [1]`); a located error."""
    tag = str(node.tag)
    if tag in _TAGS.get(type(node), ()):
        return False
    if tag in _CORE_TAGS:
        what = {yaml.ScalarNode: "a plain value", yaml.MappingNode: "a mapping",
                yaml.SequenceNode: "a list"}[type(node)]
        out.error(_loc(file, node.start_mark), path,
                  f"cannot read {what} as {_tag(node)}", "write the plain value, without the tag")
        return True
    out.error(_loc(file, node.start_mark), path,
              f"YAML tags are not supported: {quote(_tag(node), _SHOWN)}",
              "write the plain value, without the tag")
    return True


def _scalar(file: str, node: yaml.Node, out: Collector, path: str) -> Any:
    """A scalar's value; an explicit tag, or a value its tag cannot hold (`!!int x`), is a
    located error, and the value is the text (so that only that is reported)."""
    if _tagged(file, node, out, path):
        return node.value
    if node.tag == _STR:  # its value is the text (most scalars: names)
        return node.value
    try:
        return _CONSTRUCTOR.construct_object(node)  # type: ignore[arg-type]
    except Exception as exc:  # noqa: BLE001 - PyYAML's constructors raise all kinds
        why = str(exc) if isinstance(exc, ValueError) else ""
        out.error(_loc(file, node.start_mark), path,
                  f"cannot read {quote(repr(node.value), _SHOWN)} as {_tag(node)}",
                  why if "digits" in why else _EXPECTED.get(_tag(node), ""))
        return node.value


_EXPECTED = {"!!bool": "expected true or false",
             "!!int": "expected an integer: digits, 0o octal or 0x hexadecimal",
             "!!float": "expected a number", "!!null": "expected nothing (null or ~)"}


def _key(file: str, node: yaml.ScalarNode, out: Collector, path: str) -> str:
    """A mapping key: names are text, so a key that YAML reads as another value (`null:`,
    `010:`, `true:`, `.inf:`) stays the text it is written as."""
    value = _scalar(file, node, out, path)
    return value if isinstance(value, str) else str(node.value)


def _convert(file: str, node: yaml.Node, out: Collector, path: str, text: str = "") -> Node:
    """`node` as located Nodes (`text`: the source, for a string's raw text where the marks
    do not hold it, as libyaml's do not)."""
    loc = _loc(file, node.start_mark)
    if not isinstance(node, yaml.ScalarNode):
        _tagged(file, node, out, path)
    if isinstance(node, yaml.MappingNode):
        result: dict[str, Node] = {}
        key_locs: dict[str, Location] = {}
        for key_node, value_node in node.value:
            if key_node.tag == "tag:yaml.org,2002:merge":
                out.error(_loc(file, key_node.start_mark), path,
                          "YAML merge keys are not supported")
                continue
            if not isinstance(key_node, yaml.ScalarNode):
                what = "a list" if isinstance(key_node, yaml.SequenceNode) else "a mapping"
                out.error(_loc(file, key_node.start_mark), path,
                          f"a key must be a plain name, got {what}")
                continue
            key = _key(file, key_node, out, path)
            kloc = _loc(file, key_node.start_mark)
            if key in result:
                first = key_locs[key]
                out.error(kloc, f"{path}.{key}" if path else key,
                          f"duplicate key '{quote(key)}'", f"first defined at line {first.line}")
                continue
            key_locs[key] = kloc
            result[key] = _convert(file, value_node, out, f"{path}.{key}" if path else key, text)
        return Node(result, loc, key_locs)
    if isinstance(node, yaml.SequenceNode):
        return Node([_convert(file, v, out, f"{path}[{i}]", text)
                     for i, v in enumerate(node.value)], loc)
    value = _scalar(file, node, out, path)
    style = getattr(node, "style", None) or ""
    raw = ""
    if isinstance(value, str) and node.end_mark is not None:
        raw = (node.start_mark.buffer or text)[node.start_mark.index:node.end_mark.index]
        raw = value if raw == value else raw
    return Node(value, loc, None, style in ("'", '"'), style, raw)


MAX_ALIASED = 100_000  # nodes that aliases repeat (a "billion laughs" file repeats 10^9)


class AliasBomb(yaml.MarkedYAMLError):
    """Aliases that repeat more than MAX_ALIASED nodes, raised at the alias that passes it."""


class _Aliases:
    """A composer's alias cap: aliases may repeat at most MAX_ALIASED nodes in all."""

    aliased = 0  # nodes repeated by aliases so far (an instance's own once it counts one)
    sizes: dict[int, int]

    def compose_node(self, parent, index):  # type: ignore[no-untyped-def]
        if self.check_event(yaml.AliasEvent):  # type: ignore[attr-defined]
            event = self.peek_event()  # type: ignore[attr-defined]
            node = super().compose_node(parent, index)  # type: ignore[misc]
            if "sizes" not in vars(self):
                self.sizes = {}
            self.aliased += self._size(node)
            if self.aliased > MAX_ALIASED:
                raise AliasBomb(None, None, f"aliases repeat more than {MAX_ALIASED:,} "
                                "nodes (each alias stands for a copy of what its anchor holds)",
                                event.start_mark)
            return node
        return super().compose_node(parent, index)  # type: ignore[misc]

    def _size(self, root: yaml.Node) -> int:
        """How many nodes `root` stands for, aliases expanded (memoised, without recursion)."""
        sizes, active = self.sizes, set()
        stack: list[tuple[yaml.Node, bool]] = [(root, False)]
        while stack:
            node, done = stack.pop()
            kids = [] if isinstance(node, yaml.ScalarNode) else (
                [n for pair in node.value for n in pair] if isinstance(node, yaml.MappingNode)
                else node.value)
            if done:  # a node inside itself (`&a [*a]`) counts once
                sizes[id(node)] = 1 + sum(sizes.get(id(k), 0) for k in kids)
            elif id(node) not in sizes and id(node) not in active:
                active.add(id(node))
                stack.append((node, True))
                stack.extend((k, False) for k in kids if id(k) not in sizes)
        return sizes[id(root)]


class _Loader(_Aliases, yaml.SafeLoader):
    """SafeLoader with the YAML 1.2 core schema: booleans are only true/false (so `on:` stays
    the string "on"), integers are decimal, 0o octal or 0x hexadecimal (`010` is 10; `1_0`,
    `0b11` and `1:30` are strings), floats need no dot (`1e3`), and there are no timestamps
    (`2024-01-01` is a string). Aliases may repeat at most MAX_ALIASED nodes in all."""


if _CParser is not None:
    class _CLoader(_Aliases, Composer, _CParser, SafeConstructor, Resolver):  # type: ignore
        """`_Loader` over libyaml's scanner and parser (several times faster than PyYAML's
        pure-Python ones, which took 100 s for 100,000 transitions): the events come from C,
        the nodes are composed in Python as `_Loader` composes them (the alias cap, and
        nesting that ends in a RecursionError: libyaml's own composer recurses in C, and
        100,000 nested lists crashed the process)."""

        def __init__(self, stream: str) -> None:
            _CParser.__init__(self, stream)
            SafeConstructor.__init__(self)
            Resolver.__init__(self)
            Composer.__init__(self)


_DROPPED = {_CORE + t for t in ("bool", "int", "float", "timestamp")}
_Loader.yaml_implicit_resolvers = {
    ch: [(tag, rx) for tag, rx in resolvers if tag not in _DROPPED]
    for ch, resolvers in yaml.SafeLoader.yaml_implicit_resolvers.items()
}
for _tag_name, _rx, _first in (
        ("bool", r"true|True|TRUE|false|False|FALSE", "tTfF"),
        ("int", r"[-+]?[0-9]+|0o[0-7]+|0x[0-9a-fA-F]+", "-+0123456789"),
        ("float", r"[-+]?(?:\.[0-9]+|[0-9]+(?:\.[0-9]*)?)(?:[eE][-+]?[0-9]+)?"
                  r"|[-+]?\.(?:inf|Inf|INF)|\.(?:nan|NaN|NAN)", "-+.0123456789")):
    for _ch in _first:
        _Loader.yaml_implicit_resolvers.setdefault(_ch, []).append(
            (_CORE + _tag_name, re.compile(rf"^(?:{_rx})$")))

MAX_DIGITS = 100  # of an integer (Python refuses to read more than 4,300)
_INT = {10: re.compile(r"[0-9]+"), 8: re.compile(r"[0-7]+"), 16: re.compile(r"[0-9a-fA-F]+")}


def _construct_int(loader: yaml.SafeLoader, node: yaml.ScalarNode) -> int:
    """A YAML 1.2 core integer: [-+]digits, 0o octal or 0x hexadecimal."""
    text = str(loader.construct_scalar(node))
    sign, digits = (-1, text[1:]) if text[:1] == "-" else (1, text[1:] if text[:1] == "+"
                                                            else text)
    base = {"0o": 8, "0x": 16}.get(digits[:2], 10)
    if base != 10:
        digits = digits[2:]
    if not _INT[base].fullmatch(digits):
        raise ValueError(_EXPECTED["!!int"])
    if len(digits) > MAX_DIGITS:
        raise ValueError(f"an integer has at most {MAX_DIGITS} digits")
    return sign * int(digits, base)


_Loader.add_constructor(_CORE + "int", _construct_int)
if _CParser is not None:
    _CLoader.yaml_implicit_resolvers = _Loader.yaml_implicit_resolvers
_CONSTRUCTOR = _Loader("")
MAX_NESTING = 100  # lists and mappings inside each other (PyYAML's composer recurses)


def _compose(text: str) -> yaml.Node | None:
    """The node tree of `text`: composed from libyaml's events where PyYAML has libyaml; a
    syntax error is then found again by PyYAML's own parser, whose messages (and positions)
    the error reports give."""
    if _CParser is None:
        return yaml.compose(text, Loader=_Loader)
    try:
        return yaml.compose(text, Loader=_CLoader)
    except (AliasBomb, RecursionError):
        raise
    except yaml.YAMLError:
        return yaml.compose(text, Loader=_Loader)  # raises its error (or, if none, reads it)


def load_yaml(text: str, file: str, out: Collector) -> Node | None:
    """Parse YAML text into located nodes; syntax errors go to `out` with their position."""
    text = text.removeprefix("\ufeff")  # libyaml's marks count from after a BOM
    with no_gc():
        return _load(text, file, out)


@contextlib.contextmanager
def no_gc() -> Iterator[None]:
    """Python's cyclic collector paused: the node trees hold no cycles, and collections while
    they grow (a million nodes for 100,000 transitions) took most of the loading time."""
    was = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if was:
            gc.enable()


class _Unusual(Exception):  # noqa: N818 - a signal, not an error
    """What `_plain_nodes` does not read: the full reader then reads the file."""


def _plain_nodes(text: str, file: str) -> Node | None:
    """The located nodes of a file that needs no diagnostic, built straight from libyaml's
    events (no node tree, no marks kept: a third of the memory, and quicker); None for any
    other file (a syntax error, an anchor or alias, a tag, a merge key, a key that is not a
    plain scalar, a duplicate key, nesting past MAX_NESTING, a value its tag cannot hold,
    not one document), which `_load` then reads as it always has, with its diagnostics."""
    if _CParser is None:
        return None
    parser = _CParser(text)
    resolve, construct = _CONSTRUCTOR.resolve, _CONSTRUCTOR.construct_object
    stack: list[list] = []  # [value, loc, key_locs or None, key waiting for its value]
    root: Node | None = None
    try:
        parser.get_event()  # StreamStart
        if not parser.check_event(yaml.DocumentStartEvent):
            return None
        parser.get_event()
        while True:
            event = parser.get_event()
            kind = type(event)
            if kind is yaml.DocumentEndEvent:
                break
            if getattr(event, "anchor", None) is not None or kind is yaml.AliasEvent:
                raise _Unusual
            mark = event.start_mark
            loc = Location(file, mark.line + 1, mark.column + 1)
            if kind is yaml.ScalarEvent:
                if event.tag not in (None, "!"):
                    raise _Unusual
                tag = resolve(yaml.ScalarNode, event.value, event.implicit)
                if stack and stack[-1][2] is not None and stack[-1][3] is None:  # a key
                    if tag != _STR:
                        construct(yaml.ScalarNode(tag, event.value, mark, event.end_mark))
                    if event.value in stack[-1][0] or tag == _CORE + "merge":
                        raise _Unusual
                    stack[-1][3] = event.value
                    stack[-1][2][event.value] = loc
                    continue
                value = event.value if tag == _STR else construct(
                    yaml.ScalarNode(tag, event.value, mark, event.end_mark))
                style = event.style or ""
                raw = text[mark.index:event.end_mark.index] if isinstance(value, str) else ""
                raw = value if raw == value else raw  # one string, not two (most names)
                node = Node(value, loc, None, style in ("'", '"'), style, raw)
            elif kind is yaml.SequenceStartEvent or kind is yaml.MappingStartEvent:
                if event.tag not in (None, "!") or len(stack) >= MAX_NESTING:
                    raise _Unusual
                if stack and stack[-1][2] is not None and stack[-1][3] is None:
                    raise _Unusual  # a key that is a collection
                seq = kind is yaml.SequenceStartEvent
                stack.append([[] if seq else {}, loc, None if seq else {}, None])
                continue
            elif kind is yaml.SequenceEndEvent or kind is yaml.MappingEndEvent:
                value, loc, key_locs, _ = stack.pop()
                node = Node(value, loc, key_locs)
            else:
                raise _Unusual
            if not stack:
                root = node
            elif stack[-1][2] is None:
                stack[-1][0].append(node)
            else:
                stack[-1][0][stack[-1][3]] = node
                stack[-1][3] = None
        if not parser.check_event(yaml.StreamEndEvent):
            return None
    except (_Unusual, yaml.YAMLError, ValueError, TypeError, OverflowError):
        return None
    return root


def _load(text: str, file: str, out: Collector) -> Node | None:
    plain = _plain_nodes(text, file)
    if plain is not None:
        return plain
    try:
        root = _compose(text)
    except AliasBomb as exc:
        assert exc.problem_mark is not None
        out.error(_loc(file, exc.problem_mark), "", str(exc.problem),
                  "write the values out, or use fewer aliases")
        return None
    except RecursionError:
        out.error(Location(file, 1, 1), "", f"YAML nested too deeply (at most {MAX_NESTING} "
                  "levels of lists and mappings)")
        return None
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        loc = _loc(file, mark) if mark else Location(file, 1, 1)
        problem = exc.problem or "invalid YAML"
        message = f"{exc.context}, {problem}" if exc.context else problem
        hint = ""
        if exc.context_mark is not None and exc.problem_mark is not None and (
                exc.context_mark.line, exc.context_mark.column) != (exc.problem_mark.line,
                                                                    exc.problem_mark.column):
            hint = (f"the context is at line {exc.context_mark.line + 1}, column "
                    f"{exc.context_mark.column + 1}")
        out.error(loc, "", f"YAML syntax error: {message}", hint)
        return None
    except yaml.YAMLError as exc:  # pragma: no cover - non-marked errors are rare
        out.error(Location(file, 1, 1), "", f"YAML error: {exc}")
        return None
    if root is None:
        out.error(Location(file, 1, 1), "", "the file is empty", "expected a mapping")
        return None
    deep = _too_deep(root)
    if deep is not None:
        out.error(_loc(file, deep.start_mark), "", f"YAML nested more than {MAX_NESTING} "
                  "levels deep (lists and mappings inside each other)")
        return None
    return _convert(file, root, out, "", text)


def _too_deep(root: yaml.Node) -> yaml.Node | None:
    """The first node nested deeper than MAX_NESTING, found without recursion."""
    stack = [(root, 1)]
    while stack:
        node, depth = stack.pop()
        if depth > MAX_NESTING:
            return node
        if isinstance(node, yaml.MappingNode):
            stack.extend((n, depth + 1) for pair in node.value for n in pair)
        elif isinstance(node, yaml.SequenceNode):
            stack.extend((n, depth + 1) for n in node.value)
    return None


MAX_FILE_BYTES = 64 << 20  # a YAML input larger than this is no protocol (nor an endless one)


def read_yaml_file(path: str | Path, out: Collector,
                   what: str = "a YAML protocol or topology file") -> Node | None:
    """Read (`textio.inputs.read_input`, capped at ``MAX_FILE_BYTES``) and parse a YAML file;
    a file that cannot be read is a located error in ``out`` and None."""
    try:
        text = read_input(path, what, limit=MAX_FILE_BYTES)
    except SpecError as exc:
        out.items.extend(exc.diagnostics)
        return None
    return load_yaml(text, str(path), out)
