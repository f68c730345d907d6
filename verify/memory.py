"""How much memory a search may use, and how much it uses: the engines stop, inconclusive and
with their statistics, before the machine (or the container) runs out, instead of being killed
by the system and losing the run.

The budget is `Limits.max_memory` when given, else DEFAULT_FRACTION of `ram_bytes()`: the
machine's physical memory or the container's cgroup limit, whichever is lower."""

from __future__ import annotations

import os
import resource

CGROUP_LIMITS = ("/sys/fs/cgroup/memory.max",  # cgroup v2: a number or "max"
                 "/sys/fs/cgroup/memory/memory.limit_in_bytes")  # v1: huge when unset
DEFAULT_FRACTION = 0.9


def ram_bytes(limits: tuple[str, ...] | None = None) -> int:
    """The memory this process may use: the machine's physical memory, or the container's
    cgroup limit when lower (a store sized for the host would get the process killed where
    it should stop); 4 GiB when neither can be read. `limits`: the cgroup files to read."""
    try:
        ram = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (ValueError, OSError):
        ram = 1 << 32
    for path in CGROUP_LIMITS if limits is None else limits:
        try:
            with open(path, encoding="ascii") as f:
                text = f.read().strip()
        except OSError:
            continue
        if text.isdigit() and int(text) > 0:
            ram = min(ram, int(text))
    return ram


def rss_bytes() -> int:
    """This process's resident memory now (Linux /proc; the peak where it cannot be read)."""
    try:
        with open("/proc/self/statm", encoding="ascii") as f:
            return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")
    except (OSError, ValueError, IndexError):
        return peak_rss()


def peak_rss() -> int:
    """This process's peak resident memory so far."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024


def budget(max_memory: int | None) -> int:
    """The bytes a search may occupy: `max_memory`, or DEFAULT_FRACTION of `ram_bytes()`."""
    return int(ram_bytes() * DEFAULT_FRACTION) if max_memory is None else max_memory


def over_budget(limit: int) -> str:
    """The inconclusive limit's text, the same from every engine."""
    return f"memory limit {limit / 2**20:,.0f} MiB"

