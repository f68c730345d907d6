"""Checking a protocol on a topology: one entry point for every search the checker has."""

from __future__ import annotations

import itertools
from collections.abc import Callable, Iterable, Mapping, Sequence
from os import PathLike

import networkx as nx

from fsmspec.checks.compose.livelock import check_compositional_livelock
from fsmspec.checks.compose.safety import applicability, check_compositional
from fsmspec.checks.distributed import check_distributed
from fsmspec.checks.liveness import FAIRNESS, check_livelock
from fsmspec.checks.report import SAFETY, CheckReport, CheckResult, resolve_properties
from fsmspec.checks.stores import check_stored, refusal
from fsmspec.checks.symmetry.livelock import check_livelock_reduced
from fsmspec.checks.symmetry.safety import check_reduced
from fsmspec.checks.unreduced import check_unreduced
from fsmspec.lang.envelope import (
    TimingEnvelope,
    apply_envelope,
    latency_breach,
    load_envelope,
)
from fsmspec.lang.model import Protocol
from fsmspec.lang.parse import load_protocol, load_protocol_variants
from fsmspec.semantics.clocks import require_time
from fsmspec.semantics.network import Network, compile_network, require_machines
from fsmspec.semantics.topology import build_topology
from textio.errors import Diagnostic, SpecError
from verify import Limits, Stats
from verify.stores import STORES

ENGINES = ("auto", "compiled", "python")


def check_network(net: Network, limits: Limits | None = None,
                  progress: Callable[[Stats], None] | None = None,
                  engine: str = "auto",
                  properties: tuple[str, ...] = SAFETY, symmetry: bool = False,
                  compositional: bool = False, search: str = "bfs",
                  coverage: bool = False, store: str = "exact", scheduler=None,
                  workers: int | None = None) -> CheckReport:
    """Explore `net` exhaustively for deadlocks, declared invariants and semantic errors.

    properties: which of "deadlock" and "invariants" to report (semantic errors such as an
    out-of-range assignment are always reported). engine: "compiled" (`fsmspec.checks.safety`, needs
    states that are bytes), "python" (`verify.explore` over `Network.successor_states`), or "auto":
    compiled when it can be. Both explore the same states in the same order and give the same report
    (but for the compiled check's depth-first probe, below). kind of a violation: "deadlock",
    "invariant" or "violation". symmetry: explore one state per orbit of the vehicle permutations
    that preserve `net` and its invariants (`fsmspec.checks.symmetry.safety.check_reduced`).
    compositional: prove the properties link by link (`fsmspec.checks.compose.safety`; holds or
    inconclusive, or violated when a link's own path is a counterexample). search: "bfs" (shortest
    counterexamples) or "dfs" (depth-first, as SPIN; compiled engine, no symmetry; the
    counterexample need not be shortest). Before a compiled breadth-first search (reduced too) a
    depth-first probe stores up to PROBE_STATES states (`probed`): when it finds a violation and the
    breadth-first search then stops at a limit (or Ctrl-C), the verdict is that violation
    (`shortest` False; `at_least`, the length every counterexample has at least), not inconclusive.
    A search that holds reports the control states no reachable state visits (`unreached`) and, with
    `coverage`, the transitions no reachable step takes (`untaken`; one more pass over the states,
    `fsmspec.checks.coverage`).
    store: "exact" (every state kept), or "hashcompact" / "bitstate" (`fsmspec.checks.stores`:
    breadth-first, compiled engine, unreduced; a violation is real and its counterexample
    replays, a "holds" is probabilistic: `CheckReport.store` gives its figures).
    scheduler / workers: the breadth-first search on a Dask cluster (`fsmspec.checks.distributed`:
    a `distributed.Client`, a scheduler's address "tcp://HOST:PORT", or with `workers` alone a
    local cluster of that many processes), the states partitioned by hash over its workers; the
    same report as the single-process search's (`CheckReport.workers`: how many).
    """
    require_machines(net.protocol, net.graph)
    if engine not in ENGINES:
        raise ValueError(f"engine must be one of {ENGINES}")
    unknown = set(properties) - set(SAFETY)
    if unknown:
        raise ValueError(f"check_network checks {SAFETY}, not {sorted(unknown)}")
    if "invariants" in properties:
        net.require_invariants()
    compiled = engine == "compiled" or (engine == "auto" and isinstance(net.initial_state, bytes))
    if store not in STORES:
        raise ValueError(f"store must be one of {STORES}")
    if store != "exact":
        if symmetry or compositional or search != "bfs" or coverage:
            raise ValueError(f"store {store!r} runs the compiled breadth-first search, "
                             "unreduced, without coverage")
        if not compiled:
            raise SpecError([not_bytes(f"--store {store}")])
        return check_stored(net, store, limits, progress, properties)
    if scheduler is not None or workers is not None:
        if symmetry or compositional or search != "bfs" or coverage:
            raise ValueError("the distributed search is the compiled breadth-first search, "
                             "unreduced, with the exact store, without coverage")
        if not compiled:
            raise SpecError([not_bytes("--scheduler")])
        return check_distributed(net, limits, progress, properties, scheduler, workers)
    if compositional:
        if symmetry:
            raise ValueError("choose symmetry or compositional, not both")
        return check_compositional(net, properties, limits, progress, coverage)
    compiled = engine == "compiled" or (engine == "auto" and isinstance(net.initial_state, bytes))
    if search == "dfs" and (symmetry or not compiled):
        raise ValueError("the depth-first search runs on the compiled engine, unreduced")
    if symmetry:
        return check_reduced(net, limits, progress, engine, properties, coverage)
    return check_unreduced(net, limits, progress, compiled, properties, search, coverage)


def not_bytes(option: str) -> Diagnostic:
    """Why a compiled-only way to check cannot take a network whose states are not bytes."""
    return Diagnostic("error", None, option.split()[0],
                      f"{option} runs the compiled search, and this network's states do not "
                      "fit one byte a slot (a variable of more than 256 values)",
                      f"drop {option}: the exact store's Python engine checks it")


def check_options(protocol: Protocol, properties: tuple[str, ...], symmetry: bool = False,
                  compositional: bool = False, search: str = "bfs",
                  coverage: bool = False, store: str = "exact",
                  distributed: bool = False, fairness: str = "default") -> None:
    """Refuse combinations of the ways to check that cannot run together (a SpecError naming
    the command line's options, which are the keyword arguments of `check`)."""
    errors = []
    if compositional:
        if symmetry:
            errors.append(Diagnostic("error", None, "--symmetry",
                                     "--symmetry and --compositional are two ways to check; "
                                     "choose one"))
        if search != "bfs":
            errors.append(Diagnostic("error", None, "--search",
                                     "--compositional searches each link network "
                                     "breadth-first", "drop --search dfs"))
        errors += applicability(protocol)
    if search == "dfs" and symmetry:
        errors.append(Diagnostic("error", None, "--search", "--search dfs runs unreduced",
                                 "drop --symmetry"))
    if coverage and not set(properties) & set(SAFETY):
        errors.append(Diagnostic("error", None, "--coverage",
                                 "--coverage reports with the search for deadlocks and "
                                 "invariants", "add -p deadlock"))
    if store not in STORES:
        errors.append(Diagnostic("error", None, "--store", f"unknown store '{store}'",
                                 f"expected one of: {', '.join(STORES)}"))
    elif store != "exact":
        for on, what, option, hint in (
                (symmetry, "the symmetry reduction", "--symmetry", ""),
                (compositional, "the compositional check", "--compositional", ""),
                (search != "bfs", "the depth-first search", "--search dfs", ""),
                (coverage, "the coverage report", "--coverage", ""),
                ("livelock" in properties, "the livelock search (it revisits the stored "
                 "states' components)", "-p livelock",
                 "check livelock with --store exact, or drop livelock from -p")):
            if on:
                errors.append(refusal(store, what, option, hint))
    if distributed:
        for on, option in ((symmetry, "--symmetry"), (compositional, "--compositional"),
                           (search != "bfs", "--search dfs"), (coverage, "--coverage"),
                           (store != "exact", f"--store {store}"),
                           ("livelock" in properties, "-p livelock")):
            if on:
                errors.append(Diagnostic(
                    "error", None, "--scheduler", f"the distributed search (--scheduler, "
                    f"--workers) runs the breadth-first search for deadlocks and invariants "
                    f"with the exact store; {option} runs in one process",
                    f"drop {option}, or --scheduler/--workers"))
    if fairness not in FAIRNESS:
        errors.append(Diagnostic("error", None, "--fairness", f"unknown fairness '{fairness}'",
                                 f"expected one of {', '.join(FAIRNESS)}"))
    elif fairness == "weak" and (symmetry or compositional):
        errors.append(Diagnostic("error", None, "--fairness",
                                 "--fairness weak runs the unreduced livelock search",
                                 "drop --symmetry or --compositional"))
    if errors:
        raise SpecError(errors)


def run_checks(net: Network, properties: tuple[str, ...], limits: Limits | None = None,
               progress: Callable[[Stats], None] | None = None, symmetry: bool = False,
               compositional: bool = False, search: str = "bfs", coverage: bool = False,
               engine: str = "auto", store: str = "exact", scheduler=None,
               workers: int | None = None, fairness: str = "default"
               ) -> tuple[CheckReport, ...]:
    """One report for the safety properties asked for (deadlock, invariants: one search), then
    one for livelock if asked; a Ctrl-C in the first leaves the second unstarted."""
    safety = tuple(p for p in properties if p in SAFETY)
    reports = []
    if safety:
        reports.append(check_network(net, limits, progress, engine, safety, symmetry,
                                     compositional, search, coverage, store, scheduler,
                                     workers))
        if reports[-1].limit == "interrupted":
            return tuple(reports)
    if "livelock" in properties:
        if store != "exact":
            raise SpecError([refusal(store, "the livelock search", "-p livelock", "")])
        if scheduler is not None or workers is not None:
            raise ValueError("the livelock search runs in one process")
        reports.append(check_compositional_livelock(net, limits, progress) if compositional
                       else check_livelock_reduced(net, limits, progress) if symmetry
                       else check_livelock(net, limits, progress, fairness=fairness))
    return tuple(reports)


def check(protocol: Protocol | str | PathLike[str], topology: nx.Graph | str = "ring",
          properties: str | Sequence[str] | None = None, *, vehicles: int | None = None,
          params: Mapping[str, int | float] | None = None, time: str = "untimed",
          symmetry: bool = False, compositional: bool = False,
          search: str = "bfs", coverage: bool = False, limits: Limits | None = None,
          progress: Callable[[Stats], None] | None = None,
          engine: str = "auto", store: str = "exact", scheduler=None,
          workers: int | None = None,
          envelope: TimingEnvelope | str | PathLike[str] | None = None,
          fairness: str = "default") -> CheckResult:
    """Check `protocol` (a Protocol or a file's path) on `topology` (a graph, or what
    `fsmspec check --topology` takes, with `vehicles`) as `fsmspec check` does: the properties
    asked for, or everything the file declares (deadlock; its invariants; livelock when it
    has a progress state), under `time` ("untimed" or "discrete"), with the same options
    (`store`: "exact", "hashcompact" or "bitstate"; `scheduler`, `workers`: on a Dask
    cluster; as `check_network` says); `params` overrides parameters of the file's `params:`
    section (`--set NAME=VALUE`); `fairness` is the livelock search's ("weak": a lost message
    is no progress).
    `envelope` (discrete time only; a TimingEnvelope or an envelope file's path, as
    `--envelope`) replaces the declared input delays by its bounds (`apply_envelope`); a
    latency longer than the tick makes a verdict that holds inconclusive (`envelope_breach`).

        >>> from fsmspec import check
        >>> check("examples/protocols/acs_naive.yaml", "ring", vehicles=3).kind
        'deadlock'
    """
    if not isinstance(protocol, Protocol):
        protocol = load_protocol(protocol, params)
    elif params:
        raise ValueError("params= overrides a protocol file's parameters: pass its path "
                         "(or load_protocol(path, params))")
    protocol, breach = with_envelope(protocol, envelope, time)
    graph = topology if isinstance(topology, nx.Graph) else build_topology(topology, vehicles)
    asked = resolve_properties(properties, protocol, "properties")
    check_options(protocol, asked, symmetry, compositional, search, coverage, store,
                  scheduler is not None or workers is not None, fairness)
    net = compile_network(protocol, graph, time)
    return CheckResult(run_checks(net, asked, limits, progress, symmetry, compositional,
                                  search, coverage, engine, store, scheduler, workers,
                                  fairness),
                       breach or "")


def with_envelope(protocol: Protocol, envelope: TimingEnvelope | str | PathLike[str] | None,
                  time: str) -> tuple[Protocol, str | None]:
    """`protocol` under `envelope`'s bounds and the envelope's latency breach (None if none);
    a usage error (SpecError at --envelope) unless `time` is "discrete"."""
    if envelope is None:
        return protocol, None
    if time != "discrete":
        raise SpecError([Diagnostic("error", None, "--envelope",
                                    "--envelope bounds the discrete-time model",
                                    "add --time discrete")])
    require_time(protocol, time)
    env = envelope if isinstance(envelope, TimingEnvelope) else load_envelope(envelope,
                                                                             protocol)
    return apply_envelope(protocol, env), latency_breach(protocol, env)


def check_params(protocol: str | PathLike[str], params: Mapping[str, Iterable[int | float]],
                 topology: nx.Graph | str = "ring",
                 properties: str | Sequence[str] | None = None, *, vehicles: int | None = None,
                 **options) -> list[tuple[dict[str, int | float], CheckResult]]:
    """`fsmspec check FILE --set NAME=LO..HI ...` as data: `check` of the protocol file for
    every combination of the parameter values in `params` (name → values), each as
    (values, result), in the order of the command's table (the file is read once).

        >>> from fsmspec import check_params
        >>> [(v["T"], r.verdict) for v, r in check_params(
        ...     "examples/protocols/request_timeout.yaml", {"T": [6, 7]}, "line", vehicles=2,
        ...     properties="deadlock", time="discrete")]
        [(6, 'violated'), (7, 'holds')]
    """
    names = list(params)
    combos = [dict(zip(names, c, strict=True))
              for c in itertools.product(*(list(params[n]) for n in names))]
    protocols, _ = load_protocol_variants(protocol, combos)
    return [(values, check(p, topology, properties, vehicles=vehicles, **options))
            for values, p in zip(combos, protocols, strict=True)]


def check_safety(protocol: Protocol, graph: nx.Graph, limits: Limits | None = None,
          progress: Callable[[Stats], None] | None = None, engine: str = "auto",
          properties: tuple[str, ...] = SAFETY, time: str = "untimed",
          symmetry: bool = False, compositional: bool = False,
          search: str = "bfs", coverage: bool = False) -> CheckReport:
    """One safety search (`check_network`) of `protocol` compiled on `graph` under `time`."""
    return check_network(compile_network(protocol, graph, time), limits, progress, engine,
                         properties, symmetry, compositional, search, coverage)
