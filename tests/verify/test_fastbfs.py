"""verify.fastbfs's packed rows and hash table, on random rows: packing is lossless and hashes
what it stores, and the table finds every row again, across growth, at the index it was given."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from verify import fastbfs

radices = st.lists(st.integers(1, 256), min_size=1, max_size=40)


@settings(max_examples=200, deadline=None)
@given(radices, st.randoms(use_true_random=False))
def test_pack_is_lossless_and_hashes_the_bytes(radix, rnd):
    bits = fastbfs.slot_bits(radix)
    width = (int(bits[0].sum()) + 7) // 8 or 1
    assert width == fastbfs.packed_width(bits)
    row = np.array([rnd.randrange(r) for r in radix], np.uint8)
    out = np.zeros(width, np.uint8)
    h = fastbfs.pack(row, bits, out)
    assert h == fastbfs.row_hash(out)
    back = np.zeros_like(row)
    fastbfs.unpack(out, bits, back)
    assert (back == row).all()


@settings(max_examples=30, deadline=None)
@given(st.integers(1, 12), st.integers(1, 20_000), st.integers(0, 2**32 - 1))
def test_table_finds_every_row_across_growth(width, count, seed):
    # Rows come from a seeded generator, not from hypothesis's own entropy: 20,000 rows of 12
    # bytes drawn through st.randoms exceed its per-example data limit (HealthCheck.data_too_large).
    drawn = np.random.default_rng(seed).integers(0, 256, (count, width), dtype=np.uint8)
    rows = list(dict.fromkeys(bytes(r) for r in drawn))
    store = np.zeros((len(rows) + 1, width), np.uint8)
    table = fastbfs.new_table(1)
    for n, r in enumerate(rows):
        if (n + 1) * 10 > (table.shape[0] - 1) * fastbfs.FILL_TENTHS:
            table = fastbfs.new_table(n + 1)
            fastbfs.rehash(store, n, table)
        assert fastbfs.add(store, table, n, np.frombuffer(r, np.uint8)) == n
    for n, r in enumerate(rows):
        assert fastbfs.add(store, table, len(rows), np.frombuffer(r, np.uint8)) == n
    assert int((table[:-1] != 0).sum()) == len(rows)

