"""Reading the fenced blocks of docs/language.md, docs/cli.md and docs/results.md, and running
their console sessions.

A block may be preceded by HTML comments (one per line, blank lines allowed between them and
the fence) that say what the test expects of it:

    <!-- invalid: FRAGMENT -->   the YAML is rejected with a SpecError whose text has FRAGMENT
    <!-- warning: FRAGMENT -->   the YAML is accepted with a warning whose text has FRAGMENT
    <!-- file: PATH -->          the block is the exact content of PATH (relative to the repo)
    <!-- topology -->            the YAML is an edge-list file for --topology, not a protocol

A ```console block holds `$ fsmspec ...` commands, each followed by its expected output
(stderr, then stdout); `$ echo $?` prints the exit status of the command before it. Timings,
rates and memory are normalized before comparing.

    python -m tests.fsmspec_docs.doc_blocks --update   # rewrite the console outputs in place
"""

from __future__ import annotations

import contextlib
import io
import os
import re
import shlex
import sys
from dataclasses import dataclass, field
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
DOC = ROOT / "docs" / "language.md"
# The pages whose blocks are executed: the language reference, the command line, the results.
PAGES = (DOC, ROOT / "docs" / "cli.md", ROOT / "docs" / "results.md",
         ROOT / "docs" / "classic.md")

_FENCE = re.compile(r"^```(\w*)\s*$")
_MARKER = re.compile(r"^<!--\s*([a-z]+)\s*(?::\s*(.*?))?\s*-->\s*$")


@dataclass
class Block:
    lang: str
    text: str
    line: int  # 1-based line of the opening fence
    markers: dict[str, str] = field(default_factory=dict)
    page: str = "docs/language.md"  # relative to the repository

    @property
    def id(self) -> str:
        stem = Path(self.page).stem
        where = f"{self.lang}@L{self.line}"
        return where if stem == "language" else f"{stem}:{where}"


def all_blocks() -> list[Block]:
    """Every fenced block of every executed page (PAGES), in order."""
    return [b for page in PAGES for b in blocks(page)]


def blocks(path: Path = DOC) -> list[Block]:
    """Every fenced block of the document, with the markers written just before it."""
    lines = path.read_text(encoding="utf-8").splitlines()
    out: list[Block] = []
    i = 0
    while i < len(lines):
        m = _FENCE.match(lines[i])
        if not m:
            i += 1
            continue
        start = i
        j = i + 1
        while j < len(lines) and lines[j].rstrip() != "```":
            j += 1
        if j == len(lines):
            raise ValueError(f"{path}:{start + 1}: unclosed code fence")
        markers: dict[str, str] = {}
        k = start - 1
        while k >= 0 and (not lines[k].strip() or _MARKER.match(lines[k])):
            if mm := _MARKER.match(lines[k]):
                markers[mm.group(1)] = mm.group(2) or ""
            k -= 1
        out.append(Block(m.group(1), "\n".join(lines[start + 1:j]) + "\n", start + 1, markers,
                         str(path.relative_to(ROOT))))
        i = j + 1
    return out


# ---- console sessions ----------------------------------------------------------------------

@dataclass
class Command:
    line: str      # without the leading "$ "
    expected: str  # the output written under it


def commands(block: Block) -> list[Command]:
    out: list[Command] = []
    for line in block.text.splitlines():
        if line.startswith("$ "):
            out.append(Command(line[2:], ""))
        elif out:
            out[-1].expected += line + "\n"
        elif line.strip():
            raise ValueError(f"{block.id}: output before the first '$ ' command: {line!r}")
    return out


def run_session(block: Block) -> list[str]:
    """Run the commands of a console block from the repository root; their outputs in order."""
    from fsmspec.cli.main import main

    outputs: list[str] = []
    status = 0
    old = Path.cwd()
    os.chdir(ROOT)
    try:
        for cmd in commands(block):
            if cmd.line.strip() == "echo $?":
                outputs.append(f"{status}\n")
                continue
            argv = shlex.split(cmd.line)
            if argv[0] != "fsmspec":
                raise ValueError(f"{block.id}: only fsmspec commands can run, got {cmd.line!r}")
            err, out = io.StringIO(), io.StringIO()
            with contextlib.redirect_stderr(err), contextlib.redirect_stdout(out):
                try:
                    status = main(argv[1:])
                except SystemExit as exc:  # argparse: --help, usage errors
                    status = exc.code if isinstance(exc.code, int) else 1
            outputs.append(err.getvalue() + out.getvalue())
    finally:
        os.chdir(old)
    return outputs


_NORMALIZE = (
    (re.compile(r"time: [\d.]+ s +(?:[\d,]+ states/s +)?peak memory: \d+ MiB"),
     "time: T s  R states/s  peak memory: M MiB"),
    (re.compile(r" +\d+\.\d+s$", re.M), " Ts"),
    (re.compile(r'"(elapsed_s|states_per_s|peak_rss_bytes)": (?:[\d.]+|null)'), r'"\1": X'),
)


def normalize(text: str) -> str:
    for rx, repl in _NORMALIZE:
        text = rx.sub(repl, text)
    return "\n".join(line.rstrip() for line in text.rstrip("\n").splitlines())


def update(path: Path = DOC) -> int:
    """Rewrite every console block's outputs with what the commands print now."""
    lines = path.read_text(encoding="utf-8").splitlines()
    for block in reversed([b for b in blocks(path) if b.lang == "console"]):
        outputs = run_session(block)
        body: list[str] = []
        for cmd, output in zip(commands(block), outputs, strict=True):
            body.append(f"$ {cmd.line}")
            body.extend(output.rstrip("\n").splitlines())
        end = block.line + len(block.text.splitlines())
        lines[block.line:end] = body
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return 0


if __name__ == "__main__":  # pragma: no cover
    if sys.argv[1:] != ["--update"]:
        sys.exit(__doc__)
    sys.exit(max(update(page) for page in PAGES))
