"""Arena: headers in the buffer, alignment, coalescing, growth, bulk, debug errors, stats."""

from __future__ import annotations

import numpy as np
import pytest
from campaign import cases
from hypothesis import HealthCheck, settings
from hypothesis import strategies as st
from hypothesis.stateful import (
    RuleBasedStateMachine,
    invariant,
    precondition,
    rule,
    run_state_machine_as_test,
)
from sinewy.core.alloc import (
    Arena,
    ArenaError,
    DoubleFreeError,
    ForeignBlockError,
    OverrunError,
)


def header(arena: Arena, handle: int) -> tuple[int, int]:
    """(A, B) header words of a block, read straight from its chunk."""
    chunk, offset = arena.locate(handle)
    words = arena.chunks[chunk].view(np.int64)
    return int(words[(offset >> 3) - 2]), int(words[(offset >> 3) - 1])


def test_headers_live_in_the_buffer_as_boundary_tags() -> None:
    arena = Arena(4096)
    a = arena.alloc(100)  # 112 payload + 16 header = 128
    b = arena.alloc(16)  # 32
    assert header(arena, a)[0] == 0  # first block: no previous
    assert header(arena, a)[1] & ~15 == 128
    assert header(arena, b)[0] == 128  # the boundary tag: size of the block before
    assert header(arena, b)[1] & ~15 == 32
    assert b - a == 128
    # the bytes really are the arena's state: corrupting a header is detected
    words = arena.chunks[0].view(np.int64)
    saved = int(words[(b >> 3) - 1])
    words[(b >> 3) - 1] = 999
    with pytest.raises(ArenaError):
        arena.check()
    words[(b >> 3) - 1] = saved
    arena.check()


@pytest.mark.parametrize("dtype", [np.uint8, np.int16, np.float32, np.float64, np.complex128])
@pytest.mark.parametrize("shape", [1, 3, (7, 3), (5, 4, 4), (0,)])
def test_arrays_are_aligned_views_into_the_arena(dtype: type, shape) -> None:
    arena = Arena(1 << 16)
    arrays = [arena.alloc_array(shape, dtype) for _ in range(3)]
    for array in arrays:
        assert array.ctypes.data % 16 == 0
        assert array.dtype == dtype and array.shape == ((shape,) if isinstance(shape, int)
                                                         else shape)
        assert array.flags.c_contiguous and array.flags.writeable
        chunk, offset = arena.locate(array)
        assert chunk == 0 and offset % 16 == 0
        assert array.size == 0 or np.shares_memory(array, arena.chunks[0])
        assert arena.handle_of(array) == offset
    for i, array in enumerate(arrays):
        array[...] = i + 1
    for i, array in enumerate(arrays):  # no overlap
        assert (array == i + 1).all()
    for array in arrays:
        arena.free_array(array)
    arena.check()
    assert arena.stats().bytes_in_use == 0


def test_neighbours_coalesce_so_freeing_all_leaves_one_block() -> None:
    arena = Arena(1 << 15)
    hs = [arena.alloc(n) for n in (9000, 8500, 10000)]  # large blocks: freed at once
    arena.free(hs[1])
    states = [(b.state, b.capacity) for b in arena.blocks()]
    assert states[:3] == [("used", 9008), ("free", 8512), ("used", 10000)]
    arena.free(hs[0])  # merges with the next free block
    assert [(b.state, b.capacity) for b in arena.blocks()][:2] == [("free", 9008 + 8512 + 16),
                                                                   ("used", 10000)]
    arena.free(hs[2])  # merges with both sides
    blocks = list(arena.blocks())
    assert len(blocks) == 1 and blocks[0].state == "free"
    assert blocks[0].capacity == (1 << 15) - 32  # one header and the end sentinel
    arena.check()


def test_small_frees_are_deferred_then_coalesced_before_failing() -> None:
    arena = Arena(4096, growable=False)
    small = [arena.alloc(48) for _ in range(50)]  # 50 * 64 bytes
    for h in small:
        arena.free(h)
    assert {b.state for b in arena.blocks()} >= {"deferred"}
    assert arena.alloc(48) == small[-1]  # the same size comes straight back
    arena.free(small[-1])
    big = arena.alloc(4000)  # only fits once the deferred blocks are coalesced
    assert arena.locate(big) == (0, 16)
    arena.free(big)
    stats = arena.stats()
    assert stats.free_blocks == 1 and stats.largest_free_block == 4096 - 32
    arena.check()


def test_a_growable_arena_coalesces_deferred_blocks_before_growing() -> None:
    arena = Arena(1 << 16)
    handles = [arena.alloc(100) for _ in range(400)]  # 400 * 128 bytes
    for h in handles:
        arena.free(h)
    arena.alloc(60_000)
    assert len(arena.chunks) == 1
    arena.check()


def test_fixed_arena_raises_memory_error_naming_sizes() -> None:
    arena = Arena(1024, growable=False)
    arena.alloc(500)
    with pytest.raises(MemoryError, match=r"fixed capacity 1024 bytes.*cannot allocate 600 bytes"):
        arena.alloc(600)
    assert arena.stats().chunks == 1
    arena.check()


def test_growable_arena_adds_chunks() -> None:
    arena = Arena(1024)
    first = arena.alloc(500)
    second = arena.alloc(5000)  # does not fit the first chunk
    stats = arena.stats()
    assert stats.chunks == 2 and len(arena.chunks) == 2
    assert arena.locate(first)[0] == 0 and arena.locate(second) == (1, 16)
    assert arena.chunks[1].ctypes.data % 64 == 0
    view = arena.view(second, 5000, np.uint8)
    view[:] = 7
    assert (arena.chunks[1][16:5016] == 7).all()
    arena.free(first)
    arena.free(second)
    arena.consolidate()
    arena.check()
    assert [b.state for b in arena.blocks()] == ["free", "free"]  # one per chunk


def test_bulk_blocks_have_real_headers_and_free_one_by_one() -> None:
    arena = Arena(1 << 16)
    before = arena.alloc(40)
    handles = arena.alloc_bulk(500, 40)
    assert handles.dtype == np.int64 and len(np.unique(handles)) == 500
    assert (np.diff(handles) == 64).all() and (handles % 16 == 0).all()
    arena.check()
    assert arena.stats().bytes_in_use == 501 * 64
    for h in handles[::2].tolist():
        arena.free(h)
    arena.check()
    arena.free_bulk(handles[1::2])
    arena.free(before)
    arena.check()
    stats = arena.stats()
    assert stats.free_blocks == 1 and stats.bytes_in_use == 0
    assert stats.peak_bytes_in_use == 501 * 64
    assert len(arena.alloc_bulk(0, 8)) == 0


def test_stats_track_use_and_peak() -> None:
    arena = Arena(1 << 16)
    a = arena.alloc(1000)
    b = arena.alloc(10_000)
    stats = arena.stats()
    assert stats.bytes_in_use == 1024 + 10_016 and stats.peak_bytes_in_use == 1024 + 10_016
    assert stats.capacity == 1 << 16 and stats.free_blocks == 1
    assert stats.free_bytes == (1 << 16) - 16 - 1024 - 10_016
    assert stats.largest_free_block == stats.free_bytes - 16
    arena.free(b)
    arena.free(a)
    stats = arena.stats()
    assert stats.bytes_in_use == 0 and stats.peak_bytes_in_use == 1024 + 10_016


def test_bad_requests_are_clear_errors() -> None:
    arena = Arena(4096)
    with pytest.raises(ValueError, match=">= 0"):
        arena.alloc(-1)
    with pytest.raises(TypeError):
        arena.alloc(1.5)
    with pytest.raises(ValueError, match="negative dimension"):
        arena.alloc_array((-1, -2), np.float32)
    with pytest.raises(ValueError, match="at least"):
        Arena(8)
    h = arena.alloc(10)
    with pytest.raises(ValueError, match="needs 32"):
        arena.view(h, 8, np.float32)
    arena.check()


def test_release_mode_catches_double_and_foreign_frees() -> None:
    arena = Arena(1 << 16)
    other = Arena(1 << 16)
    small, large = arena.alloc(64), arena.alloc(20_000)
    arena.free(small)
    arena.free(large)
    with pytest.raises(DoubleFreeError, match=f"{small:#x}"):
        arena.free(small)
    with pytest.raises(DoubleFreeError, match=f"{large:#x}"):
        arena.free(large)
    live = arena.alloc(100)
    for bad in (live + 16, live + 8, 3, -16, 1 << 50, (1 << 40) | 16):
        with pytest.raises(ForeignBlockError, match="not a live block"):
            arena.free(bad)
    with pytest.raises(ForeignBlockError, match="expected an int"):
        arena.free("16")
    with pytest.raises(ForeignBlockError, match="does not live in this arena"):
        arena.free_array(np.zeros(4))
    with pytest.raises(ForeignBlockError):
        arena.free_array(other.alloc_array(4, np.float32))
    arena.check()


def test_stale_handles_inside_a_coalesced_block_are_refused() -> None:
    """Absorbed headers are wiped, so an old handle cannot pass for a block any more."""
    arena = Arena(1 << 16)
    a, b, c = arena.alloc(9000), arena.alloc(9000), arena.alloc(9000)
    arena.free(a)
    arena.free(c)
    arena.free(b)  # merges with both neighbours
    for stale in (a, b, c):
        with pytest.raises(ArenaError):
            arena.free(stale)
    arena.check()
    assert len(list(arena.blocks())) == 1


def test_debug_mode_detects_overrun_double_free_and_foreign_offsets() -> None:
    arena = Arena(1 << 16, debug=True)
    assert arena.debug
    array = arena.alloc_array(10, np.float32)
    chunk, offset = arena.locate(array)
    arena.chunks[chunk][offset + 40] = 1  # one byte past the array
    with pytest.raises(OverrunError, match=rf"{offset:#x}.*40 bytes.*test_alloc.py:\d+.*byte 40"):
        arena.check()
    with pytest.raises(OverrunError, match="overrun"):
        arena.free_array(array)

    h = arena.alloc(33)
    arena.view(h, 33, np.uint8)[:] = 1  # writing its full size is fine
    arena.free(h)
    with pytest.raises(DoubleFreeError, match=f"{h:#x}.*already freed"):
        arena.free(h)
    assert (arena.chunks[0][h:h + 33] == 0xDD).all()  # freed memory is poisoned

    bulk = arena.alloc_bulk(4, 24)
    with pytest.raises(ForeignBlockError, match="not a live block"):
        arena.free(int(bulk[0]) + 16)
    arena.free(bulk[0])  # numpy integers are accepted
    arena.free_bulk(bulk[1:])


def test_leak_report_lists_live_blocks_with_their_sites() -> None:
    arena = Arena(1 << 16, debug=True)
    keep = arena.alloc(100)
    arena.free(arena.alloc(50))
    arr = arena.alloc_array((3, 4), np.float64)
    report = arena.leak_report()
    assert [b.handle for b in report] == [keep, arena.handle_of(arr)]
    assert [b.nbytes for b in report] == [100, 96]
    assert all("test_alloc.py" in str(b) for b in report)
    release = Arena(4096)
    h = release.alloc(10)
    assert [b.handle for b in release.leak_report()] == [h]
    assert release.leak_report()[0].site is None


# -- random alloc/free sequences against a reference model ---------------------------------------

SIZES = st.one_of(st.integers(0, 256), st.integers(0, 5000), st.integers(8000, 40_000))


class ArenaMachine(RuleBasedStateMachine):
    """Alloc/free/bulk/array sequences on a small arena, checked against a model of live blocks."""

    debug = False
    growable = True

    def __init__(self) -> None:
        super().__init__()
        self.arena = Arena(1 << 15, growable=self.growable, debug=self.debug)
        self.live: dict[int, tuple[int, int]] = {}  # handle -> (nbytes, fill byte)
        self.freed: set[int] = set()
        self.peak = 0
        self.counter = 0

    def _fill(self, handle: int, nbytes: int) -> None:
        self.counter += 1
        fill = self.counter % 251
        chunk, offset = self.arena.locate(handle)
        assert offset % 16 == 0 and (self.arena.chunks[chunk].ctypes.data + offset) % 16 == 0
        for other, (n, _) in self.live.items():  # no overlap with any live block
            c, o = self.arena.locate(other)
            assert c != chunk or o + max(n, 1) <= offset or offset + max(nbytes, 1) <= o
        self.arena.chunks[chunk][offset:offset + nbytes] = fill
        self.live[handle] = (nbytes, fill)
        self.freed.discard(handle)

    def _new(self, nbytes: int, make) -> None:
        try:
            handle = make()
        except MemoryError:
            assert not self.growable
            largest = self.arena.stats().largest_free_block
            assert largest < max(16, -(-nbytes // 16) * 16)
            return
        self._fill(handle, nbytes)

    @rule(nbytes=SIZES)
    def alloc(self, nbytes: int) -> None:
        self._new(nbytes, lambda: self.arena.alloc(nbytes))

    @rule(n=st.integers(0, 3000))
    def alloc_array(self, n: int) -> None:
        def make() -> int:
            return self.arena.handle_of(self.arena.alloc_array((n, 2), np.float32))
        self._new(n * 8, make)

    @rule(count=st.integers(1, 40), nbytes=st.integers(0, 300))
    def alloc_bulk(self, count: int, nbytes: int) -> None:
        try:
            handles = self.arena.alloc_bulk(count, nbytes).tolist()
        except MemoryError:
            assert not self.growable
            return
        for handle in handles:
            self._fill(handle, nbytes)

    @precondition(lambda self: self.live)
    @rule(pick=st.integers(0, 10_000))
    def free(self, pick: int) -> None:
        handle = sorted(self.live)[pick % len(self.live)]
        nbytes, fill = self.live.pop(handle)
        chunk, offset = self.arena.locate(handle)
        assert (self.arena.chunks[chunk][offset:offset + nbytes] == fill).all()
        self.arena.free(handle)
        self.freed.add(handle)

    @precondition(lambda self: self.freed)
    @rule(pick=st.integers(0, 10_000))
    def free_again(self, pick: int) -> None:
        handle = sorted(self.freed)[pick % len(self.freed)]
        with pytest.raises(DoubleFreeError if self.debug else ArenaError):
            self.arena.free(handle)

    @rule()
    def free_everything(self) -> None:
        for handle in list(self.live):
            self.arena.free(handle)
        self.freed |= set(self.live)
        self.live.clear()
        stats = self.arena.stats()
        blocks = list(self.arena.blocks())
        assert [b.state for b in blocks] == ["free"] * stats.chunks
        assert [b.capacity for b in blocks] == [len(c) - 32 for c in self.arena.chunks]
        assert stats.bytes_in_use == 0 and stats.free_blocks == stats.chunks

    @invariant()
    def consistent(self) -> None:
        self.arena.check()
        report = self.arena.leak_report()
        assert sorted(b.handle for b in report) == sorted(self.live)
        extra = 8 if self.debug else 0
        for block in report:
            nbytes = self.live[block.handle][0]
            assert nbytes <= block.capacity <= max(16, -(-(nbytes + extra) // 16) * 16) + 16
        self.peak = max(self.peak, sum(b.capacity + 16 for b in report))

    @rule()
    def inspect_stats(self) -> None:
        """Stats coalesce the deferred blocks first (so the invariant alone keeps them)."""
        in_use = sum(b.capacity + 16 for b in self.arena.leak_report())
        stats = self.arena.stats()
        assert stats.bytes_in_use == in_use and stats.peak_bytes_in_use == self.peak
        free = [b.capacity for b in self.arena.blocks() if b.state == "free"]
        assert stats.free_blocks == len(free) and stats.largest_free_block == max(free, default=0)
        assert stats.capacity == sum(len(c) for c in self.arena.chunks)


class DebugArenaMachine(ArenaMachine):
    debug = True


class FixedArenaMachine(ArenaMachine):
    growable = False


_settings = settings(max_examples=40, stateful_step_count=40, deadline=None,
                     suppress_health_check=[HealthCheck.too_slow])
TestArena = ArenaMachine.TestCase
TestArena.settings = _settings
TestDebugArena = DebugArenaMachine.TestCase
TestDebugArena.settings = _settings
TestFixedArena = FixedArenaMachine.TestCase
TestFixedArena.settings = _settings


@pytest.mark.slow
@pytest.mark.parametrize("machine", [ArenaMachine, DebugArenaMachine, FixedArenaMachine])
def test_long_random_sequences(machine: type[ArenaMachine]) -> None:
    run_state_machine_as_test(machine, settings=settings(
        max_examples=cases(500, 10), stateful_step_count=80, deadline=None,
        suppress_health_check=[HealthCheck.too_slow]))


def test_free_array_takes_the_handle_alloc_array_kept() -> None:
    """``free_array`` finds an ``alloc_array`` array's block without reading its address (the
    kept handle), so many pairs reuse one block; a second free and a view are still refused."""
    arena = Arena(1 << 16)
    first = arena.alloc_array((5, 3), np.float32)
    handle = arena.handle_of(first)
    assert arena.locate(first) == (0, handle & ((1 << 40) - 1))
    arena.free_array(first)
    for _ in range(100):
        again = arena.alloc_array((5, 3), np.float32)
        assert arena.handle_of(again) == handle  # the deferred block taken back
        arena.free_array(again)
    with pytest.raises(DoubleFreeError):
        arena.free_array(again)
    live = arena.alloc_array(16, np.float64)
    with pytest.raises(ArenaError):
        arena.free_array(live[2:])  # not the start of a block
    arena.free_array(live)
    assert arena.stats().bytes_in_use == 0
    arena.check()
