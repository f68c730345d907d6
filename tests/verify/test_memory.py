"""The memory limit (`Limits.max_memory`, `fsmspec check --max-memory`): a search stops,
inconclusive and with its statistics, before the process passes the limit, instead of being
killed by the system and losing the run; the engines measure the process (`verify.memory`)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from fsmspec import build_topology, compile_network, load_protocol
from fsmspec.cli import main
from fsmspec.fastcheck import explore_network
from verify import Limits, bfs, explore, fastbfs
from verify.memory import budget, ram_bytes, rss_bytes

EXAMPLES = Path(__file__).parents[2] / "examples" / "protocols"
ACS_RING_3_DISCRETE = 305_419  # states (README)


@pytest.mark.parametrize("engine_args", [[], ["-p", "livelock"], ["--search", "dfs"]])
def test_the_cli_stops_at_the_memory_limit_with_its_statistics(capsys, engine_args) -> None:
    """1 MiB is below what the process already occupies: the first check stops the search."""
    code = main(["check", str(EXAMPLES / "acs.yaml"), "-n", "3", "--time", "discrete",
                 "--max-memory", "1M", "--json", *engine_args])
    out = json.loads(capsys.readouterr().out)
    assert code == 3 and out["verdict"] == "inconclusive"
    assert out["limit"] == "memory limit 1 MiB"
    assert 0 < out["statistics"]["states"] < ACS_RING_3_DISCRETE


def test_the_explicit_engine_stops_at_the_memory_limit() -> None:
    r = explore([0], lambda s: [s + 1] if s < 100_000 else [],
                limits=Limits(max_memory=1 << 20))
    assert r.verdict == "inconclusive" and r.limit == "memory limit 1 MiB"
    assert 0 < r.stats.states < 100_000
    assert explore([0], lambda s: [s + 1] if s < 100_000 else []).verdict == "violated"


def test_the_store_grows_only_while_the_memory_lasts(monkeypatch) -> None:
    """The compiled store, reserved small here, must grow; with 1 MiB to spare above what the
    process occupies (held still, so only the growth decides) it cannot and the search stops
    before allocating; with 1 GiB it grows and ends."""
    net = compile_network(load_protocol(str(EXAMPLES / "acs.yaml")), build_topology("ring", 3),
                          "discrete")
    monkeypatch.setattr(fastbfs, "ram_bytes", lambda: 1 << 20)  # reserve the least
    now = rss_bytes()
    monkeypatch.setattr(fastbfs, "rss_bytes", lambda: now)
    monkeypatch.setattr(bfs, "rss_bytes", lambda: now)
    r = explore_network(net, Limits(max_memory=now + (1 << 20)))
    assert r.verdict == "inconclusive" and r.limit.startswith("memory limit")
    assert 0 < r.stats.states < ACS_RING_3_DISCRETE
    full = explore_network(net, Limits(max_memory=now + (1 << 30)))
    assert full.verdict == "holds" and full.stats.states == ACS_RING_3_DISCRETE


def test_the_default_budget_is_most_of_the_memory() -> None:
    assert budget(None) == int(0.9 * ram_bytes())
    assert budget(5 << 30) == 5 << 30
    assert Limits().memory == budget(None)


def test_the_livelock_check_names_the_cap_it_took_from_the_memory(monkeypatch, capsys) -> None:
    """Without --max-states the livelock check stores what fits in three quarters of the
    memory and searches it; the report says that cap, not a "max states" never asked for."""
    import fsmspec.liveness as liveness
    monkeypatch.setattr(liveness, "ram_bytes", lambda: 4 << 20)
    code = main(["check", str(EXAMPLES / "acs.yaml"), "-n", "3", "--time", "discrete",
                 "-p", "livelock", "--json"])
    out = json.loads(capsys.readouterr().out)
    net = compile_network(load_protocol(str(EXAMPLES / "acs.yaml")), build_topology("ring", 3),
                          "discrete")
    per_state = liveness.BYTES_PER_STATE_COMPILED + fastbfs.packed_width(
        fastbfs.slot_bits(net._flat.radix))
    cap = (3 << 20) // per_state
    assert code == 3
    assert out["limit"] == f"memory's states cap {cap:,} (75% of 4 MiB at {per_state} bytes " \
        "a state)"
    assert cap <= out["statistics"]["states"] < 2 * cap < ACS_RING_3_DISCRETE  # stopped there
