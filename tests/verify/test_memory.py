"""The memory limit (`Limits.max_memory`, `fsmspec check --max-memory`): a search stops,
inconclusive and with its statistics, before the process passes the limit, instead of being
killed by the system and losing the run; the engines measure the process (`verify.memory`)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from fsmspec import build_topology, compile_network, load_protocol
from fsmspec.checks.safety import explore_network
from fsmspec.cli.main import build_parser, main
from verify import Limits, bfs, explore, fastbfs, memory
from verify.memory import budget, cgroup_files, ram_bytes, rss_bytes

EXAMPLES = Path(__file__).parents[2] / "examples" / "protocols"
ACS_RING_3_DISCRETE = 305_419  # states (README)


@pytest.mark.parametrize("engine_args", [[], ["-p", "livelock"], ["--search", "dfs"]])
def test_the_cli_stops_at_the_memory_limit_with_its_statistics(capsys, engine_args) -> None:
    """1 MiB is below what the process already occupies: the first check stops the search."""
    code = main(["check", str(EXAMPLES / "acs_v2.yaml"), "-n", "3", "--time", "discrete",
                 "--max-memory", "1M", "--json", "-p", "deadlock,invariants", *engine_args])
    out = json.loads(capsys.readouterr().out)["runs"][0]
    assert code == 3 and out["verdict"] == "inconclusive"
    # the livelock check stores at most what fits (at least 1,000 states) and searches them
    assert out["limit"] == "memory limit 1 MiB" or engine_args and out["limit"].startswith(
        "memory's states cap 1,000 ")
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
    net = compile_network(load_protocol(str(EXAMPLES / "acs_v2.yaml")), build_topology("ring", 3),
                          "discrete")
    monkeypatch.setattr(fastbfs, "reservable", lambda _: 1 << 20)  # reserve the least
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


def test_the_livelock_check_names_the_cap_it_took_from_the_memory(capsys) -> None:
    """Without --max-states the livelock check stores what fits in three quarters of the
    memory left under the limit and searches it; the report says that cap, not a "max
    states" never asked for. (acs_v2 on the ring of 4 has 20.8 M states under discrete time.)"""
    import fsmspec.checks.liveness as liveness
    limit = rss_bytes() + (64 << 20)
    code = main(["check", str(EXAMPLES / "acs_v2.yaml"), "-n", "4", "--time", "discrete",
                 "-p", "livelock", "--json", "--max-memory", f"{limit >> 10}k"])
    out = json.loads(capsys.readouterr().out)["runs"][0]
    net = compile_network(load_protocol(str(EXAMPLES / "acs_v2.yaml")), build_topology("ring", 4),
                          "discrete")
    per_state = liveness.BYTES_PER_STATE_COMPILED + fastbfs.packed_width(
        fastbfs.slot_bits(net.program.radix))
    assert code == 3 and out["verdict"] == "inconclusive", out
    words = out["limit"].split()
    assert out["limit"].startswith("memory's states cap ") and out["limit"].endswith(
        f"MiB left under the memory limit, at {per_state} bytes a state)"), out["limit"]
    cap, left = int(words[3].replace(",", "")), int(words[7].replace(",", ""))
    assert 0 < left <= 64 and abs(cap - (3 * left << 20) // (4 * per_state)) < cap // 50
    assert cap <= out["statistics"]["states"] < 2 * cap < 20_000_000  # stopped there


def test_the_memory_is_the_containers_when_its_limit_is_lower(tmp_path) -> None:
    """A cgroup limit (v2 "memory.max", v1 "memory.limit_in_bytes") below the machine's memory
    is what stores are sized for; "max", an unset v1 limit (a huge number) and unreadable
    files leave the machine's memory."""
    machine = memory.ram_bytes(())
    v2, v1 = tmp_path / "memory.max", tmp_path / "memory.limit_in_bytes"
    v2.write_text("max\n")
    v1.write_text("9223372036854771712\n")
    assert memory.ram_bytes((str(v2), str(v1), str(tmp_path / "absent"))) == machine
    v2.write_text(f"{machine // 4}\n")
    assert memory.ram_bytes((str(v2), str(v1))) == machine // 4
    v1.write_text("1073741824\n")
    assert memory.ram_bytes((str(v2), str(v1))) == min(machine // 4, 1 << 30)



def test_a_limit_on_the_process_cgroup_or_an_ancestor_counts(tmp_path) -> None:
    text = "12:cpu,cpuacct:/a\n4:memory:/jobs/job7\n0::/user.slice/run-1.scope\n"
    files = cgroup_files(text, str(tmp_path))
    assert files == [str(tmp_path / "memory/jobs/job7/memory.limit_in_bytes"),
                     str(tmp_path / "memory/jobs/memory.limit_in_bytes"),
                     str(tmp_path / "user.slice/run-1.scope/memory.max"),
                     str(tmp_path / "user.slice/memory.max")]
    machine = memory.ram_bytes(())
    (tmp_path / "user.slice").mkdir()
    (tmp_path / "user.slice/memory.max").write_text(f"{machine // 3}\n")
    assert memory.ram_bytes(tuple(files)) == machine // 3  # an ancestor's limit, v2
    (tmp_path / "memory/jobs/job7").mkdir(parents=True)
    (tmp_path / "memory/jobs/job7/memory.limit_in_bytes").write_text(f"{machine // 5}\n")
    assert memory.ram_bytes(tuple(files)) == machine // 5  # the process's own, v1


@pytest.mark.parametrize("text,size", [("512M", 512 << 20), ("8G", 8 << 30), ("1.5GiB", 3 << 29),
                                       ("100", 100 << 20), ("4096B", 4096), ("64k", 64 << 10),
                                       ("7Mb", 7 << 20), ("1 T", 1 << 40)])
def test_memory_sizes_read_as_spin_users_write_them(text, size) -> None:
    """A unit (K, M, G, T, with or without iB / B), bytes with B alone, and MiB without
    one, as SPIN's -DMEMLIM."""
    args = build_parser().parse_args(["check", "p.yaml", "--max-memory", text])
    assert args.max_memory == size


def test_a_livelock_whose_lasso_does_not_fit_is_said_so(monkeypatch, capsys) -> None:
    """The fair component is found, but listing its steps for the lasso would pass the limit
    (held at it from the first listing on): inconclusive, saying that a livelock exists, not
    that none was found."""
    import fsmspec.checks.liveness as liveness
    retry = str(Path(__file__).parents[2] / "docs" / "examples" / "retry.yaml")
    args = ["check", retry, "-n", "2", "-t", "line", "-p", "livelock", "--max-states", "100000",
            "--max-memory", "1T"]
    assert main(args) == 1  # a livelock, with its lasso
    capsys.readouterr()
    listing = liveness.fairscc.component_edges

    def listed_at_the_limit(*a):
        monkeypatch.setattr(bfs, "rss_bytes", lambda: 1 << 40)
        return listing(*a)

    monkeypatch.setattr(liveness.fairscc, "component_edges", listed_at_the_limit)
    assert main(args) == 3
    out = capsys.readouterr().out
    assert "verdict: INCONCLUSIVE — stopped at the memory limit 1,048,576 MiB: a weakly fair " \
           "cycle without progress lies among the " in out
    assert "the lasso through it does not fit in the memory left" in out


def test_progress_on_a_terminal_shows_the_memory_against_its_limit(monkeypatch, capsys) -> None:
    monkeypatch.setattr("sys.stderr.isatty", lambda: True)
    assert main(["check", str(EXAMPLES / "acs_v2.yaml"), "-n", "4", "--time", "discrete",
                 "--max-states", "3000000", "--max-memory", "20G"]) == 3  # a few seconds
    err = capsys.readouterr().err
    assert "\rN=4 ring: " in err and " states/s, " in err and " of 20,480 MiB" in err


@pytest.mark.parametrize("args", [(), ("--search", "dfs"),
                                  ("-p", "livelock", "--time", "discrete")])
def test_a_check_runs_under_an_address_space_limit(args) -> None:
    """Regression: the store reserved untouched pages for half the RAM whatever the limits, so
    under `ulimit -v` (RLIMIT_AS: HPC nodes, some containers) every check died with a
    MemoryError. Now the reservation keeps within the address space and --max-memory."""
    import resource
    import subprocess
    import sys

    limit = 4 << 30
    if resource.getrlimit(resource.RLIMIT_AS)[0] not in (resource.RLIM_INFINITY, -1) and \
            resource.getrlimit(resource.RLIMIT_AS)[0] < limit:
        pytest.skip("this process already runs under a smaller address-space limit")

    def cap() -> None:
        resource.setrlimit(resource.RLIMIT_AS, (limit, limit))

    acs = str(Path(__file__).resolve().parents[2] / "examples" / "protocols" / "acs_v2.yaml")
    done = subprocess.run(
        [sys.executable, "-c", "import sys; from fsmspec.cli.main import main; sys.exit(main("
         "sys.argv[1:]))", "check", acs, "-n", "3", "-q", "-p", "deadlock,invariants", *args],
        preexec_fn=cap, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-2000:]
    assert "HOLDS" in done.stdout


def test_a_limit_below_a_mebibyte_is_said_in_bytes() -> None:
    """`--max-memory 1K` stopped the search with "memory limit 0 MiB"."""
    assert memory.over_budget(1024) == "memory limit 1,024 bytes"
    assert memory.over_budget(1 << 20) == "memory limit 1 MiB"
