"""How much memory a search may use, and how much it uses: the engines stop, inconclusive and
with their statistics, before the machine (or the container) runs out, instead of being killed
by the system and losing the run.

The budget is `Limits.max_memory` when given, else DEFAULT_FRACTION of `ram_bytes()`: the
machine's physical memory or the container's cgroup limit, whichever is lower."""

from __future__ import annotations

import os
import resource
import sys

CGROUP_LIMITS = ("/sys/fs/cgroup/memory.max",  # cgroup v2: a number or "max"
                 "/sys/fs/cgroup/memory/memory.limit_in_bytes")  # v1: huge when unset
DEFAULT_FRACTION = 0.9


def cgroup_files(proc_cgroup: str, root: str = "/sys/fs/cgroup") -> list[str]:
    """The limit files of this process's cgroup and of its ancestors (a limit set on any of
    them applies), from the text of /proc/self/cgroup: v2 lines "0::/path", v1 lines
    "N:memory:/path"."""
    out = []
    for line in proc_cgroup.splitlines():
        parts = line.split(":", 2)
        if len(parts) != 3:
            continue
        if parts[0] == "0" and parts[1] == "":
            base, name = root, "memory.max"
        elif "memory" in parts[1].split(","):
            base, name = f"{root}/memory", "memory.limit_in_bytes"
        else:
            continue
        steps = [p for p in parts[2].split("/") if p]
        out += [os.path.join(base, *steps[:k], name) for k in range(len(steps), 0, -1)]
    return out


def ram_bytes(limits: tuple[str, ...] | None = None) -> int:
    """The memory this process may use: the machine's physical memory, or the lowest cgroup
    limit over it (the container's, its own cgroup's or an ancestor's: a store sized for the
    host would get the process killed where it should stop); 4 GiB when none can be read.
    `limits`: the cgroup files to read (default: CGROUP_LIMITS and `cgroup_files`)."""
    try:
        ram = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (ValueError, OSError):
        ram = 1 << 32
    if limits is None:
        try:
            with open("/proc/self/cgroup", encoding="utf-8") as f:
                limits = CGROUP_LIMITS + tuple(cgroup_files(f.read()))
        except OSError:
            limits = CGROUP_LIMITS
    for path in limits:
        try:
            with open(path, encoding="ascii") as f:
                text = f.read().strip()
        except OSError:
            continue
        if text.isdigit() and int(text) > 0:
            ram = min(ram, int(text))
    return ram


def address_space_bytes() -> int:
    """The process's address-space limit (`ulimit -v`, RLIMIT_AS; as large as the RAM when
    unlimited): reservations of untouched pages count against it though they cost no RAM."""
    soft, _ = resource.getrlimit(resource.RLIMIT_AS)
    return ram_bytes() if soft == resource.RLIM_INFINITY or soft <= 0 else min(soft,
                                                                                 ram_bytes())


def reservable(max_memory: int | None) -> int:
    """Bytes worth reserving (untouched) for a store: the memory budget, the RAM and the
    address-space limit, whichever is least; half of it, the rest being for everything else."""
    return min(budget(max_memory), address_space_bytes()) // 2


def rss_bytes() -> int:
    """This process's resident memory now (Linux /proc; 0 where it cannot be read, and then
    no memory limit stops a search: the peak would stop every search after a large one)."""
    try:
        with open("/proc/self/statm", encoding="ascii") as f:
            return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")
    except (OSError, ValueError, IndexError):
        return 0


def peak_rss() -> int:
    """This process's peak resident memory so far: Linux's VmHWM, which starts again at exec
    (ru_maxrss keeps the parent's at the fork: a check started by a 700 MiB test run reported
    700 MiB), else ru_maxrss (bytes on macOS, KiB elsewhere)."""
    try:
        with open("/proc/self/status", encoding="ascii") as f:
            for line in f:
                if line.startswith("VmHWM:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return peak if sys.platform == "darwin" else peak * 1024


def budget(max_memory: int | None) -> int:
    """The bytes a search may occupy: `max_memory`, or DEFAULT_FRACTION of `ram_bytes()`."""
    return int(ram_bytes() * DEFAULT_FRACTION) if max_memory is None else max_memory


def over_budget(limit: int) -> str:
    """The inconclusive limit's text, the same from every engine."""
    if limit < 1 << 20:  # --max-memory 64k: not "0 MiB"
        return f"memory limit {limit:,} bytes"
    return f"memory limit {limit / 2**20:,.0f} MiB"

