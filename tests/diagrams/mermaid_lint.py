"""A structural check of the Mermaid text fsmspec writes (a subset of Mermaid's grammar).

Every line must be one of the statement forms the renderers use; every id must be declared
before use; texts must hold no character that ends a statement (`;`, a newline, a `#` that is
not an entity code, a state description's `:`) nor a raw double quote.
"""

from __future__ import annotations

import html
import re

ID = r"[A-Za-z][A-Za-z0-9_]*"
ENTITY = re.compile(r"#(\w+);")
_STATE_TEXT = r"[^:;\"\n]*"
_SEQ_TEXT = r"[^;\"\n]*"


class MermaidError(AssertionError):
    pass


# Mermaid replaces entity codes by placeholders before it parses (mermaidAPI encodeEntities),
# so their ';' does not end a statement; the lint does the same.
_OPEN, _CLOSE = "\ufb02\u00b0", "\u00b6\u00df"
_PLACEHOLDER = re.compile(_OPEN + r"(\w+)" + _CLOSE)


def _encode(line: str) -> str:
    return ENTITY.sub(lambda m: f"{_OPEN}{m.group(1)}{_CLOSE}", line)


def decode(text: str) -> str:
    """What Mermaid displays for a text with entity codes (#quot; → ", #59; → ;)."""
    text = _PLACEHOLDER.sub(lambda m: f"#{m.group(1)};", text)
    return html.unescape(ENTITY.sub(lambda m: f"&#{m.group(1)};" if m.group(1).isdigit()
                                    else f"&{m.group(1)};", text))


def _check_text(text: str, where: str) -> None:
    rest = _PLACEHOLDER.sub("", text)
    if "#" in rest:
        raise MermaidError(f"{where}: raw '#' in {text!r}")
    if "<" in rest:
        raise MermaidError(f"{where}: raw '<' in {text!r}")


def lint_state_diagram(text: str) -> dict:
    """Check a stateDiagram-v2; return its states {id: name}, descriptions and transitions."""
    lines = text.split("\n")
    if lines[-1] != "":
        raise MermaidError("no final newline")
    lines = lines[:-1]
    if lines[0] != "stateDiagram-v2":
        raise MermaidError(f"first line is {lines[0]!r}")
    states: dict[str, str] = {}
    descr: dict[str, list[str]] = {}
    edges: list[tuple[str, str, str]] = []
    starts: list[str] = []
    classes: dict[str, set[str]] = {}
    defined: set[str] = set()
    for k, line in enumerate(lines[1:], 2):
        where = f"line {k}"
        body = _encode(line.strip())
        if m := re.fullmatch(r"%%(?!\{).*", body):
            continue
        if m := re.fullmatch(rf'state "({_STATE_TEXT.replace(":", "")})" as ({ID})', body):
            name, sid = m.groups()
            if sid in states:
                raise MermaidError(f"{where}: state {sid} declared twice")
            _check_text(name, where)
            states[sid] = decode(name)
            continue
        if m := re.fullmatch(rf"\[\*\] --> ({ID})", body):
            starts.append(m.group(1))
        elif m := re.fullmatch(rf"({ID}) --> ({ID})(?: : ({_STATE_TEXT}))?", body):
            a, b, label = m.groups()
            if label is not None:
                _check_text(label, where)
            edges.append((a, b, decode(label or "")))
        elif m := re.fullmatch(rf"({ID}) : ({_STATE_TEXT})", body):
            sid, d = m.groups()
            _check_text(d, where)
            descr.setdefault(sid, []).append(decode(d))
        elif m := re.fullmatch(rf"classDef ({ID}) ([a-z-]+:[^;\s]+(?: [^;,\s]+)*"
                               rf"(?:,[a-z-]+:[^;,\s]+(?: [^;,\s]+)*)*)", body):
            defined.add(m.group(1))
            continue
        elif m := re.fullmatch(rf"class ({ID}(?:,{ID})*) ({ID})", body):
            ids, cls = m.groups()
            if cls not in defined:
                raise MermaidError(f"{where}: class {cls} used before classDef")
            for i in ids.split(","):
                classes.setdefault(cls, set()).add(i)
            continue
        else:
            raise MermaidError(f"{where}: not a statement: {line!r}")
        used = [m.group(1)] if body.startswith("[*]") else \
            [x for x in re.findall(ID, body.split(" : ")[0]) if x != "--"]
        for sid in used:
            if sid not in states:
                raise MermaidError(f"{where}: {sid} used before it is declared")
    for cls_ids in classes.values():
        for sid in cls_ids:
            if sid not in states:
                raise MermaidError(f"class on unknown state {sid}")
    return {"states": states, "descriptions": descr, "edges": edges, "starts": starts,
            "classes": classes}


def lint_sequence(text: str) -> dict:
    """Check a sequenceDiagram; return its participants, messages and notes."""
    lines = text.split("\n")
    if lines[-1] != "" or lines[0] != "sequenceDiagram":
        raise MermaidError("not a sequenceDiagram with a final newline")
    parts: list[str] = []
    messages: list[tuple[str, str, str, str]] = []
    notes: list[tuple[tuple[str, ...], str]] = []
    for k, line in enumerate(lines[1:-1], 2):
        where = f"line {k}"
        body = _encode(line.strip())
        if re.fullmatch(r"%%(?!\{).*", body):
            continue
        if m := re.fullmatch(rf"participant ({ID}) as ([^;:#\n]+)", body):
            if m.group(1) in parts:
                raise MermaidError(f"{where}: participant declared twice")
            parts.append(m.group(1))
            continue
        if m := re.fullmatch(rf"({ID})(-\)|->>|-x)({ID}): ({_SEQ_TEXT})", body):
            a, arrow, b, txt = m.groups()
            used = [a, b]
            _check_text(txt, where)
            messages.append((a, arrow, b, decode(txt)))
        elif m := re.fullmatch(rf"Note over ({ID})(?:,({ID}))?: ({_SEQ_TEXT})", body):
            a, b, txt = m.groups()
            used = [a] + ([b] if b else [])
            lines = txt.split("<br>")  # the renderer's line breaks (mermaid.note_text)
            for part in lines:
                _check_text(part, where)
            notes.append((tuple(used), " ".join(decode(part) for part in lines)))
        else:
            raise MermaidError(f"{where}: not a statement: {line!r}")
        for p in used:
            if p not in parts:
                raise MermaidError(f"{where}: {p} is not a participant")
    return {"participants": parts, "messages": messages, "notes": notes}
