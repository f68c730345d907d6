"""A memory watchdog for the test run: a test whose process grows past a limit ends the run
with the test's name and every thread's stack, instead of being killed by the system with
nothing said (as CI was, twice, by a test oracle that listed a whole product).

The limit is FSMSPEC_TEST_RSS_LIMIT_MIB (default 6144 MiB or 80 % of the memory, the lower;
0 turns the watchdog off); the suite's peak is under 1 GiB. The stored states of the model
checker are not what this guards: the engines stop on their own limits (`verify.memory`)."""

from __future__ import annotations

import faulthandler
import os
import sys
import threading

import pytest

from verify.memory import ram_bytes, rss_bytes


def _limit_mib(text: str | None) -> int:
    """FSMSPEC_TEST_RSS_LIMIT_MIB, or 6144 MiB, no more than 80 % of the memory (the system
    would kill the run first); a value that is not a whole number is reported, not fatal."""
    default = min(6144, int(0.8 * ram_bytes()) >> 20)
    if text is None:
        return default
    try:
        return int(text)
    except ValueError:
        sys.stderr.write(f"FSMSPEC_TEST_RSS_LIMIT_MIB={text!r} is not a number of MiB; "
                         f"using {default}\n")
        return default


LIMIT_MIB = _limit_mib(os.environ.get("FSMSPEC_TEST_RSS_LIMIT_MIB"))
EXIT_CODE = 70
_current = {"test": "(collecting)"}


def _watch(config: pytest.Config, limit: int, every: float) -> None:
    stop = threading.Event()
    while not stop.wait(every):
        rss = rss_bytes()
        if rss <= limit:
            continue
        capman = config.pluginmanager.getplugin("capturemanager")
        if capman is not None:
            capman.suspend_global_capture(in_=True)
        said = (f"memory watchdog: {_current['test']} grew to {rss >> 20} MiB, past "
                f"FSMSPEC_TEST_RSS_LIMIT_MIB={limit >> 20}")
        sys.stderr.write(f"\n{said}; the stacks:\n")
        sys.stderr.flush()
        faulthandler.dump_traceback(file=sys.stderr, all_threads=True)
        sys.stderr.write(f"{said} (exit {EXIT_CODE})\n")  # again: a log's tail shows this
        sys.stderr.flush()
        os._exit(EXIT_CODE)


def pytest_configure(config: pytest.Config) -> None:
    if LIMIT_MIB > 0 and rss_bytes() > 0:  # 0: not readable here (not Linux)
        threading.Thread(target=_watch, args=(config, LIMIT_MIB << 20, 0.2), daemon=True,
                         name="memory-watchdog").start()


def pytest_runtest_logstart(nodeid: str, location: tuple) -> None:
    _current["test"] = nodeid


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    """The tests marked `slow` (a minute or more of SPIN cross-checks, the oracles) first, so
    that the workers of `-n auto` start on them and finish together (collected last, they were
    the run's tail)."""
    items.sort(key=lambda item: item.get_closest_marker("slow") is None)
