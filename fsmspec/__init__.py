"""fsmspec: communication protocols of vehicle teams as checkable YAML state machines.

    >>> from fsmspec import check
    >>> result = check("examples/protocols/acs_naive.yaml", "ring", vehicles=2)
    >>> result.verdict, result.kind
    ('violated', 'deadlock')
"""

from fsmspec.checks.api import check, check_network, check_safety
from fsmspec.checks.report import CheckReport, CheckResult
from fsmspec.lang.parse import load_protocol, load_protocol_with_warnings, parse_protocol_text
from fsmspec.output.tracetext import format_table, trace_json
from fsmspec.semantics.network import Machine, Message, Move, Network, Step, compile_network
from fsmspec.semantics.topology import build_topology
from fsmspec.semantics.trace import Counterexample, Trace, label_trace
from textio.errors import (
    EXIT_HOLDS,
    EXIT_INCONCLUSIVE,
    EXIT_INVALID,
    EXIT_VIOLATED,
    Diagnostic,
    SpecError,
)

__all__ = [
    "EXIT_HOLDS", "EXIT_INCONCLUSIVE", "EXIT_INVALID", "EXIT_VIOLATED",
    "CheckReport", "CheckResult", "Counterexample", "Diagnostic", "Machine", "Message", "Move",
    "Network", "SpecError", "Step", "Trace", "build_topology", "check", "check_network",
    "check_safety", "compile_network", "format_table", "label_trace", "load_protocol",
    "load_protocol_with_warnings", "parse_protocol_text", "trace_json",
]
