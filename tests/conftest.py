"""A memory watchdog for the test run: a test whose process grows past a limit ends the run
with the test's name and every thread's stack, instead of being killed by the system with
nothing said (as CI was, twice, by a test oracle that listed a whole product).

The limit is FSMSPEC_TEST_RSS_LIMIT_MIB (default 6144 MiB; 0 turns the watchdog off); the
suite's peak is under 1 GiB. The stored states of the model checker are not what this guards:
the engines stop on their own limits."""

from __future__ import annotations

import faulthandler
import os
import sys
import threading

import pytest

from verify.memory import rss_bytes

LIMIT_MIB = int(os.environ.get("FSMSPEC_TEST_RSS_LIMIT_MIB", "6144"))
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
    if LIMIT_MIB > 0:
        threading.Thread(target=_watch, args=(config, LIMIT_MIB << 20, 0.2), daemon=True,
                         name="memory-watchdog").start()


def pytest_runtest_logstart(nodeid: str, location: tuple) -> None:
    _current["test"] = nodeid
