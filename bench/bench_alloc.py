"""Arena benchmarks: ``alloc.single`` and ``alloc.bulk``.

``alloc.single``: one ``free(alloc(n))`` pair for sizes drawn from 64..4096 bytes, in steady state
(every size has been used before, so the pair takes a deferred block back: the path a frame loop
sees). Baseline: ``np.empty(n, np.uint8)`` of the same sizes, created and dropped.

``alloc.bulk``: ``alloc_bulk(100_000, 64)`` per block, headers written with numpy, from a
coalesced arena. Baseline: 100k single ``alloc(64)`` calls from the same coalesced arena.
"""

from __future__ import annotations

import random

import numpy as np
from _common import best_time, record
from sinewy.core.alloc import Arena

PAIRS = 2000
BULK = 100_000


def bench_single() -> None:
    rng = random.Random(7)
    sizes = [rng.randrange(64, 4097) for _ in range(PAIRS)]
    arena = Arena(1 << 24)
    alloc, free = arena.alloc, arena.free

    def pairs() -> None:
        for n in sizes:
            free(alloc(n))

    def baseline() -> None:
        empty, uint8 = np.empty, np.uint8
        for n in sizes:
            empty(n, uint8)

    pairs()  # warm: each size now has a freed block to reuse
    value = best_time(pairs, repeat=9, number=5) / PAIRS * 1e9
    base = best_time(baseline, repeat=9, number=5) / PAIRS * 1e9
    record("alloc.single", value, "ns", "np.empty of the same sizes", base,
           {"sizes": "64..4096 uniform", "pairs": PAIRS, "state": "steady (deferred reuse)",
            "goal_ns": 250})


def bench_bulk() -> None:
    arena = Arena(BULK * 64 + (1 << 16))

    made: list = []

    def free_and_coalesce() -> None:
        while made:
            arena.free_bulk(made.pop())
        arena.consolidate()

    def best_of(make) -> float:
        timing = best_time(lambda: made.append(make()), repeat=5, setup=free_and_coalesce)
        free_and_coalesce()
        return timing / BULK * 1e9

    value = best_of(lambda: arena.alloc_bulk(BULK, 48))  # 48 + 16 header = 64-byte blocks
    alloc = arena.alloc
    base = best_of(lambda: [alloc(48) for _ in range(BULK)])
    arena.consolidate()
    assert arena.stats().bytes_in_use == 0
    record("alloc.bulk", value, "ns/block", "100k single allocs", base,
           {"count": BULK, "block_bytes": 64, "goal_ns": 2})


def bench_array() -> None:
    """``alloc_array``/``free_array`` of float32 ``(n, 3)`` arrays against ``np.empty``: what a
    system that wants a usable array pays."""
    rng = random.Random(11)
    rows = [rng.randrange(4, 342) for _ in range(PAIRS)]  # 48..4104 bytes
    arena = Arena(1 << 24)
    alloc_array, free_array, f32 = arena.alloc_array, arena.free_array, np.float32

    def pairs() -> None:
        for n in rows:
            free_array(alloc_array((n, 3), f32))

    def baseline() -> None:
        empty = np.empty
        for n in rows:
            empty((n, 3), f32)

    pairs()
    value = best_time(pairs, repeat=9, number=5) / PAIRS * 1e9
    base = best_time(baseline, repeat=9, number=5) / PAIRS * 1e9
    record("alloc.array", value, "ns", "np.empty of the same arrays", base,
           {"shapes": "(4..341, 3) float32", "pairs": PAIRS, "state": "steady (deferred reuse)"})


if __name__ == "__main__":
    bench_single()
    bench_bulk()
    bench_array()
