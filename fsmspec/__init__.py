"""fsmspec: communication protocols of vehicle teams as checkable YAML state machines.

    >>> from fsmspec import load_protocol, build_topology, check
    >>> report = check(load_protocol("examples/protocols/acs_naive.yaml"),
    ...                build_topology("ring", 2))
    >>> report.verdict, report.kind
    ('violated', 'deadlock')

The names below load their modules on first use (PEP 562), so that `import fsmspec` and the
command line's start (`fsmspec --help`, `fsmspec validate`) do not import numba, scipy or
networkx; `from fsmspec import check` imports what `check` needs, then.
"""

from __future__ import annotations

from textio.lazy import lazy_exports

_MODULES = {
    "EXIT_HOLDS": "textio.errors", "EXIT_INCONCLUSIVE": "textio.errors",
    "EXIT_INVALID": "textio.errors", "EXIT_VIOLATED": "textio.errors",
    "Diagnostic": "textio.errors", "SpecError": "textio.errors",
    "CheckReport": "fsmspec.checks.report", "CheckResult": "fsmspec.checks.report",
    "check": "fsmspec.checks.api", "check_network": "fsmspec.checks.api",
    "check_safety": "fsmspec.checks.api", "check_params": "fsmspec.checks.api",
    "load_protocol": "fsmspec.lang.parse", "load_protocol_with_warnings": "fsmspec.lang.parse",
    "parse_protocol_text": "fsmspec.lang.parse", "load_protocol_variants": "fsmspec.lang.parse",
    "TimingEnvelope": "fsmspec.lang.envelope", "load_envelope": "fsmspec.lang.envelope",
    "apply_envelope": "fsmspec.lang.envelope", "declared_envelope": "fsmspec.lang.envelope",
    "format_table": "fsmspec.output.tracetext", "trace_json": "fsmspec.output.tracetext",
    "Machine": "fsmspec.semantics.network", "Message": "fsmspec.semantics.network",
    "Move": "fsmspec.semantics.network", "Network": "fsmspec.semantics.network",
    "Step": "fsmspec.semantics.network", "compile_network": "fsmspec.semantics.network",
    "build_topology": "fsmspec.semantics.topology",
    "Trace": "fsmspec.semantics.trace", "label_trace": "fsmspec.semantics.trace",
    "Counterexample": "fsmspec.semantics.trace",
}

__all__ = sorted(_MODULES)


__getattr__, __dir__ = lazy_exports(globals(), _MODULES)
