"""The breadth-first search on a real local Dask cluster (two worker processes, loopback only)
against the single-process search: the same verdict, counts, depth and counterexample; a
worker lost or Ctrl-C ends the check inconclusive, never with a verdict."""

from __future__ import annotations

import json
import os
import signal
from pathlib import Path

import jsonschema
import pytest
from hypothesis import HealthCheck, given, settings

from fsmspec import build_topology, check, compile_network, parse_protocol_text
from fsmspec.checks import distributed
from fsmspec.checks.distributed import explore_distributed
from fsmspec.checks.safety import explore_network
from fsmspec.cli.main import main
from verify import Limits

from .strategies import generated_network, protocol_yaml, topologies

pytest.importorskip("distributed")  # a declared dependency; the import itself is slow
from dask.distributed import Client, LocalCluster  # noqa: E402

EXAMPLES = Path(__file__).parents[2] / "examples" / "protocols"


def start_cluster(workers: int = 2) -> tuple:
    cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                           host="127.0.0.1", dashboard_address=None)
    return cluster, Client(cluster)


@pytest.fixture(scope="module")
def client():
    cluster, client = start_cluster()
    yield client
    client.close()
    cluster.close()


def network(name: str, spec: str, n: int, time: str = "untimed"):
    path = EXAMPLES / f"{name}.yaml"
    protocol, _ = parse_protocol_text(path.read_text(encoding="utf-8"), str(path))
    return compile_network(protocol, build_topology(spec, n), time)


def same(net, client, limits: Limits | None = None) -> None:
    one = explore_network(net, limits or Limits(), threads=1)
    many = explore_distributed(net, client, limits)
    assert (many.verdict, many.kind, many.reason, many.limit) == \
        (one.verdict, one.kind, one.reason, one.limit)
    assert (many.stats.states, many.stats.transitions, many.stats.depth) == \
        (one.stats.states, one.stats.transitions, one.stats.depth)
    assert many.trace == one.trace


@pytest.mark.parametrize("name,spec,n,time", [
    ("acs_naive", "ring", 3, "untimed"), ("scs_naive", "star", 3, "untimed"),
    ("acs", "ring", 2, "discrete"), ("ranging", "line", 2, "untimed")])
def test_examples_same_as_one_process(client, name, spec, n, time):
    same(network(name, spec, n, time), client)


@settings(max_examples=8, deadline=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much,
                                 HealthCheck.function_scoped_fixture])
@given(protocol_yaml(), topologies())
def test_generated_protocols_same_as_one_process(client, text, topo):
    spec, n, _ = topo
    net = generated_network(text, spec, n)
    if net is not None and explore_network(net, Limits(max_states=3000)).verdict != \
            "inconclusive":
        same(net, client)


def test_the_api_runs_on_a_client(client):
    result = check(str(EXAMPLES / "acs_naive.yaml"), "ring", "deadlock", vehicles=3,
                   scheduler=client)
    exact = check(str(EXAMPLES / "acs_naive.yaml"), "ring", "deadlock", vehicles=3)
    assert result.kind == exact.kind == "deadlock"
    assert result.reports[0].workers == 2
    assert len(result.counterexample.steps) == len(exact.counterexample.steps)


def test_limits_stop_inconclusive(client):
    net = network("acs", "ring", 3)
    report = explore_distributed(net, client, Limits(max_states=500))
    assert report.verdict == "inconclusive" and report.limit == "max states 500"
    ticks = iter(range(10**6))
    report = explore_distributed(net, client, Limits(time_limit=3), clock=lambda: next(ticks))
    assert report.verdict == "inconclusive" and report.limit == "time limit 3 s"


def test_ctrl_c_is_inconclusive_and_frees_the_workers(client):
    calls = {"n": 0}

    def clock() -> float:
        calls["n"] += 1
        if calls["n"] == 4:
            raise KeyboardInterrupt
        return 0.0

    report = explore_distributed(network("acs", "ring", 3), client, clock=clock)
    assert report.verdict == "inconclusive" and report.limit == "interrupted"
    held = client.run(lambda: len(__import__("fsmspec.checks.partition").checks.partition.PARTS))
    assert set(held.values()) == {0}


def test_a_killed_worker_ends_inconclusive_never_holds():
    cluster, client = start_cluster()
    try:
        pids = client.run(os.getpid)
        victim = pids[sorted(pids)[1]]
        calls = {"n": 0}

        def clock() -> float:  # kills a worker at the third look between levels
            calls["n"] += 1
            if calls["n"] == 3:
                os.kill(victim, signal.SIGKILL)
            return 0.0

        report = explore_distributed(network("acs", "ring", 3), client, clock=clock)
        assert report.verdict == "inconclusive"
        assert "a worker was lost" in report.limit
    finally:
        client.close()
        cluster.close()


def test_cli_local_cluster(capsys):
    code = main(["check", str(EXAMPLES / "acs_naive.yaml"), "-n", "3", "-p", "deadlock",
                 "--workers", "2", "--json", "-q"])
    doc = json.loads(capsys.readouterr().out)
    jsonschema.validate(doc, json.loads((Path(__file__).parents[2] / "fsmspec" / "cli" /
                                         "check_output.schema.json").read_text("utf-8")))
    run = doc["runs"][0]
    main(["check", str(EXAMPLES / "acs_naive.yaml"), "-n", "3", "-p", "deadlock", "--json",
          "-q"])
    exact = json.loads(capsys.readouterr().out)["runs"][0]
    assert code == 1 and run["workers"] == 2
    for field in ("verdict", "property", "counterexample_length"):
        assert run[field] == exact[field]
    for field in ("states", "transitions", "depth"):
        assert run["statistics"][field] == exact["statistics"][field]


def test_cli_no_scheduler_is_a_located_error(capsys, monkeypatch):
    monkeypatch.setattr(distributed, "CONNECT_TIMEOUT", 1)
    code = main(["check", str(EXAMPLES / "acs_naive.yaml"), "-n", "2", "-p", "deadlock",
                 "--scheduler", "tcp://127.0.0.1:9"])
    err = capsys.readouterr().err
    assert code == 2
    assert "no Dask scheduler answers at tcp://127.0.0.1:9" in err and "dask scheduler" in err


@pytest.mark.parametrize("options", [["--symmetry"], ["--store", "bitstate"], ["-p", "livelock"],
                                     ["--search", "dfs"]])
def test_cli_refuses_what_runs_in_one_process(capsys, options):
    code = main(["check", str(EXAMPLES / "acs.yaml"), "-n", "2", "--workers", "2", *options])
    assert code == 2
    assert "the distributed search" in capsys.readouterr().err
