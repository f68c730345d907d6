"""The JSON Schema (draft 2020-12) of protocol files, for editors and external tools.

    # yaml-language-server: $schema=https://.../fsmspec/protocol.schema.json

The schema checks the shape of a file (keys, value types, channel settings, trigger and action
forms, name syntax). The parser checks more: references between names, exactly one initial
state, int ranges, expression types and the rendezvous rules (docs/language.md).
"""

from __future__ import annotations

import json
from functools import cache
from importlib import resources
from pathlib import Path

SCHEMA_FILE = "protocol.schema.json"


def schema_path() -> Path:
    """Where the schema file lies (inside the installed package)."""
    return Path(str(resources.files("fsmspec.lang").joinpath(SCHEMA_FILE)))


@cache
def _schema_text() -> str:
    return resources.files("fsmspec.lang").joinpath(SCHEMA_FILE).read_text(encoding="utf-8")


def protocol_schema() -> dict:
    """The protocol JSON Schema as a fresh dict (callers may modify it)."""
    return json.loads(_schema_text())
