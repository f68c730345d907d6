"""The compiled successor relation: the network's tables flattened into one int32 array, and the
one numba kernel that expands a global state.

`Network.expand_state` (hence `successors`, `successor_states`, `violation`, the simulator runtime
and the diagrams) and the compiled checker (`fsmspec.checks.safety`) all call `expand` below, so
there is one implementation of the semantics described in `fsmspec.semantics.network`'s docstring.

`expand(state, prog, rows, partners, loss, out, desc)` writes the successors of `state` (a
uint8 row, or an int32 row when the network's states are tuples) into `out[0:k]` and a
descriptor per step into `desc[0:k]`, and returns k. `rows` picks the entries that start a step
(0: the active ones, 1: the out-of-range assignments), `partners` the passive rendezvous receives
that join one (0: the regular ones, 1: those with an out-of-range assignment), `loss` whether the
loss steps of lossy queues come last, followed (discrete time, with `rows` and `partners` 0) by
the tick step when no urgent step was listed and the tick changes some clock. A descriptor is
    (step kind, machine, entry, partner machine, partner entry, loss slot)
with step kind LOCAL, RV, LOSS or TICK and -1 in the fields a kind does not use; `entry` numbers the
compiled transitions (`Flat.entries`). `out` has `bound + 2` rows: the last two are scratch.
"""

from __future__ import annotations

import numpy as np
from numba import njit

LOCAL, RV, LOSS, TICK = 0, 1, 2, 3
# Effect opcodes of compiled transitions.
PUSH, ACQ, REL = 0, 1, 2

# Header of the flat program (positions of sizes and of the offsets of its tables).
H_NM, H_W, H_LOCBASE, H_MVEH, H_END, H_MATPTR, H_MAT, H_ENT, H_OPS, H_LOSSY, H_NLOSSY, \
    H_NSIG1, H_HAS_OVER, H_HAS_POVER, H_BOUND, H_TICK = range(16)
H_PTR, H_IDS, HEADER = 16, 20, 24  # per row category: offset of its CSR ptr, its first entry
# Row categories (ptr offset at H_PTR + category, first entry number at H_IDS + category).
ACTIVE, OVERFLOW, PASSIVE, PASSIVE_OVERFLOW = 0, 1, 2, 3
# Fields of an entry record.
E_KIND, E_SIG, E_CHAN, E_SRC, E_QSLOT, E_HEAD, E_POP, E_DST, E_OP0, E_NOPS, E_RVCHAN, E_RVDST, \
    E_RVSIG, E_URGENT = range(14)
ENT = 14
OP = 4  # (code, slot, signal, offset of the push table)


class Flat:
    """The tables of a Network as one int32 program, plus the entry objects by number."""

    def __init__(self, net) -> None:
        nm = len(net.machines)
        width = len(net.initial_state)
        sizes = [mi.size for mi in net.machine_info]
        locbase = np.concatenate([[0], np.cumsum(sizes)]).astype(np.int64)
        nloc = int(locbase[-1])
        data: list[int] = []

        def put(values) -> int:
            off = HEADER + len(data)
            data.extend(int(v) for v in values)
            return off

        # Queue tables: head/pop per channel, push as content * (nsig + 1) + signal.
        nsig1 = len(net.signals) + 1
        head_off = {c: put(t) for c, t in net.head_tables.items()}
        pop_off = {c: put(t) for c, t in net.pop_tables.items()}
        push_off = {c: put(v for row in t for v in row) for c, t in net.push_tables.items()}
        self.entries: list = []
        number: dict[int, int] = {}
        ops: list[int] = []
        records: list[int] = []

        def entry_id(e) -> int:
            if id(e) in number:
                return number[id(e)]
            number[id(e)] = len(self.entries)
            self.entries.append(e)
            op0 = len(ops) // OP
            for op in e.ops:
                if op[0] == PUSH:
                    chan = net.slot_channel[op[1]]
                    ops.extend((PUSH, op[1], op[2], push_off[chan]))
                else:
                    ops.extend((op[0], op[1], 0, 0))
            rv = e.rendezvous or (-1, -1, -1)
            records.extend((e.kind, e.signal, e.channel, e.source, e.qslot,
                            head_off.get(e.channel, 0), pop_off.get(e.channel, 0), e.dst_local,
                            op0, len(e.ops), *rv, int(e.urgent)))
            return number[id(e)]

        cats = (net.active_rows, net.overflow_rows, net.passive_rows, net.passive_overflow_rows)
        ptrs, ids = [], []
        for table in cats:
            ptr, lst = [0], []
            for t in table:
                for row in t:
                    lst.extend(entry_id(e) for e in row)
                    ptr.append(len(lst))
            ptrs.append(put(ptr))
            # Entries are numbered in this order, so the entry at ptr position p is base + p.
            assert lst == list(range(lst[0], lst[0] + len(lst))) if lst else True
            ids.append(lst[0] if lst else 0)
        assert len(ptr) == nloc + 1
        end = put(int(flag) for t in net.end_states for flag in t)
        matptr = put(np.cumsum([0] + [len(net.machines_at[v]) for v in range(net.n)]))
        mat = put(m for v in range(net.n) for m in net.machines_at[v])
        lossy = put(v for slot in net.lossy_slots for v in (slot, pop_off[net.slot_channel[slot]]))
        ent = put(records)
        op_off = put(ops)
        bound = self._bound(net, cats)
        header = [0] * HEADER
        header[H_NM], header[H_W], header[H_NLOSSY], header[H_NSIG1] = \
            nm, width, len(net.lossy_slots), nsig1
        header[H_LOCBASE] = put(locbase[:-1])
        header[H_MVEH] = put(m.vehicle for m in net.machines)
        header[H_END], header[H_MATPTR], header[H_MAT], header[H_ENT], header[H_OPS], \
            header[H_LOSSY], header[H_BOUND] = end, matptr, mat, ent, op_off, lossy, bound
        # Discrete time: the local state after a tick, per machine and local state (0: untimed).
        header[H_TICK] = put(v for t in net.after_tick for v in t) if net.timed else 0
        header[H_HAS_OVER] = int(any(e for t in net.overflow_rows for row in t for e in row))
        header[H_HAS_POVER] = int(any(e for t in net.passive_overflow_rows for row in t
                                      for e in row))
        header[H_PTR:H_PTR + 4] = ptrs
        header[H_IDS:H_IDS + 4] = ids
        self.prog = np.array(header + data, dtype=np.int32)
        self.width = width
        self.bound = bound
        self.dtype = np.uint8 if net.pack is bytes else np.int32
        # The values a slot can hold: 0 .. radix - 1.
        self.radix = [mi.size for mi in net.machine_info] + \
            [len(net.queue_contents[net.slot_channel[net.queue_slot[q]]]) for q in net.queues] + \
            [nm + 1] * len(net.resource_slots)

    @staticmethod
    def _bound(net, cats) -> int:
        """An upper bound of the number of steps `expand` lists, in any mode."""
        longest = [[max((len(r) for r in t), default=0) for t in table] for table in cats]
        starts = max(sum(longest[ACTIVE]), sum(longest[OVERFLOW]))
        joins = max(max(sum(longest[c][m] for m in net.machines_at[v]) for v in range(net.n))
                    for c in (PASSIVE, PASSIVE_OVERFLOW))
        return starts * max(1, joins) + len(net.lossy_slots) + 1 + int(net.timed)  # tick

    def buffers(self, copies: int | None = None):
        """The successor rows and step descriptions `expand` writes (with `copies`, that many
        stacked: one per thread). Zeroed pages are only reserved: a large bound costs what is
        used."""
        lead = () if copies is None else (copies,)
        return (np.zeros((*lead, self.bound + 2, self.width), dtype=self.dtype),
                np.zeros((*lead, self.bound, 6), dtype=np.int32))


@njit(cache=True, inline="always")
def _effects(out, r, m, eb, prog) -> bool:
    """Apply the local effects of the entry record at `eb` for machine m to row out[r]; False
    if blocked. Rows are indexed in place, never sliced: a slice is an array view whose
    reference count numba updates atomically, which took half the expansion time."""
    out[r, m] = prog[eb + E_DST]
    op = prog[H_OPS] + prog[eb + E_OP0] * OP
    nsig1 = prog[H_NSIG1]
    for _ in range(prog[eb + E_NOPS]):
        code, slot = prog[op], prog[op + 1]
        if code == 0:  # PUSH
            q = prog[prog[op + 3] + np.int64(out[r, slot]) * nsig1 + prog[op + 2]]
            if q < 0:
                return False  # the FIFO is full: the send blocks
            out[r, slot] = q
        elif code == 1:  # ACQ
            if out[r, slot] != 0:
                return False
            out[r, slot] = m + 1
        else:  # REL
            if out[r, slot] != m + 1:
                return False
            out[r, slot] = 0
        op += OP
    return True


@njit(cache=True, inline="always")
def _describe(desc, k, kind, m, e, m2, e2, slot) -> None:
    desc[k, 0], desc[k, 1], desc[k, 2], desc[k, 3], desc[k, 4], desc[k, 5] = \
        kind, m, e, m2, e2, slot


@njit(cache=True)
def expand(state, prog, rows, partners, loss, out, desc) -> int:
    """Successors of `state` into out[0:k], step descriptors into desc[0:k]; returns k."""
    nm, width = prog[H_NM], prog[H_W]
    locbase, ent = prog[H_LOCBASE], prog[H_ENT]
    ptr, ids = prog[H_PTR + rows], prog[H_IDS + rows]
    pptr, pids = prog[H_PTR + PASSIVE + partners], prog[H_IDS + PASSIVE + partners]
    sc = out.shape[0] - 1  # the scratch row
    k = 0
    urgent = False
    for m in range(nm):
        lb = prog[locbase + m] + np.int64(state[m])
        for p in range(prog[ptr + lb], prog[ptr + lb + 1]):
            e = ids + p
            eb = ent + e * ENT
            qslot = prog[eb + E_QSLOT]
            if qslot >= 0 and prog[prog[eb + E_HEAD] + np.int64(state[qslot])] != prog[eb + E_SIG]:
                continue  # the head of the queue is not this entry's signal
            for i in range(width):
                out[k, i] = state[i]
            if qslot >= 0:
                out[k, qslot] = prog[prog[eb + E_POP] + np.int64(state[qslot])]
            if not _effects(out, k, m, eb, prog):
                continue
            chan = prog[eb + E_RVCHAN]
            if chan < 0:
                _describe(desc, k, LOCAL, m, e, -1, -1, -1)
                k += 1
                urgent = urgent or prog[eb + E_URGENT] != 0
                continue
            for i in range(width):
                out[sc, i] = out[k, i]
            dst, sig = prog[eb + E_RVDST], prog[eb + E_RVSIG]
            v = prog[prog[H_MVEH] + m]
            for mi in range(prog[prog[H_MATPTR] + dst], prog[prog[H_MATPTR] + dst + 1]):
                m2 = prog[prog[H_MAT] + mi]
                lb2 = prog[locbase + m2] + np.int64(out[sc, m2])
                for p2 in range(prog[pptr + lb2], prog[pptr + lb2 + 1]):
                    e2 = pids + p2
                    eb2 = ent + e2 * ENT
                    if prog[eb2 + E_CHAN] == chan and prog[eb2 + E_SIG] == sig \
                            and prog[eb2 + E_SRC] == v:
                        for i in range(width):
                            out[k, i] = out[sc, i]
                        if _effects(out, k, m2, eb2, prog):
                            _describe(desc, k, RV, m, e, m2, e2, -1)
                            k += 1
                            urgent = urgent or prog[eb + E_URGENT] != 0
    if loss:
        lossy = prog[H_LOSSY]
        for i in range(prog[H_NLOSSY]):
            slot, pop = prog[lossy + 2 * i], prog[lossy + 2 * i + 1]
            q = np.int64(state[slot])
            if q:
                for j in range(width):
                    out[k, j] = state[j]
                out[k, slot] = prog[pop + q]
                _describe(desc, k, LOSS, -1, -1, -1, -1, slot)
                k += 1
    tick = prog[H_TICK]
    if tick and loss and rows == ACTIVE and partners == 0 and not urgent:
        changed = False
        for i in range(width):
            out[k, i] = state[i]
        for m in range(nm):
            after = prog[tick + prog[locbase + m] + np.int64(state[m])]
            if after != state[m]:
                out[k, m] = after
                changed = True
        if changed:
            _describe(desc, k, TICK, -1, -1, -1, -1, -1)
            k += 1
    return k


@njit(cache=True)
def all_end(state, prog) -> bool:
    """Every machine rests in an `end` state."""
    locbase, end = prog[H_LOCBASE], prog[H_END]
    for m in range(prog[H_NM]):
        if prog[end + prog[locbase + m] + np.int64(state[m])] == 0:
            return False
    return True


@njit(cache=True)
def violates(state, prog, out, desc) -> bool:
    """Whether `Network.violation(state)` is not None (clobbers out and desc)."""
    if prog[H_HAS_OVER] and expand(state, prog, OVERFLOW, 0, False, out, desc) > 0:
        return True
    if not prog[H_HAS_POVER]:
        return False
    locbase, pptr = prog[H_LOCBASE], prog[H_PTR + PASSIVE_OVERFLOW]
    armed = False
    for m in range(prog[H_NM]):
        lb = prog[locbase + m] + np.int64(state[m])
        if prog[pptr + lb + 1] > prog[pptr + lb]:
            armed = True
    if not armed:
        return False
    for rows in (ACTIVE, OVERFLOW):
        k = expand(state, prog, rows, 1, False, out, desc)
        for i in range(k):
            if desc[i, 0] == RV:
                return True
    return False
