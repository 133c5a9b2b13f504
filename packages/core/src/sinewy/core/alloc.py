"""Arena allocator: aligned blocks with boundary tags inside contiguous numpy chunks.

Layout of a chunk (``int64`` words, every block 16-byte aligned)::

    | A B | payload ... | A B | payload ... | ... | A B (end sentinel) |

Each block starts with a 16-byte header stored in the chunk itself: word ``A`` is the size of
the previous block (0 for the first block), word ``B`` is the block's own size (header included,
a multiple of 16) or'ed with a 4-bit state tag (used / free / deferred). ``A`` of the next block
is the boundary tag that lets ``free`` find both neighbours in O(1) and coalesce with them; a
size-0 used sentinel closes every chunk so that coalescing never crosses it.

Free blocks are kept in segregated bins (one per exact size below 8 KiB, one per power of two
above), ordered sets keyed by handle, with a bitmap of the non-empty bins, so finding a block is
O(1). A freed small block first goes to a per-size *deferred* list (its tag says so; neighbours
still see it as taken), and the next request of that size takes it back in a few operations. The
deferred blocks are coalesced into the bins before the arena grows, before it reports
``MemoryError``, and by ``consolidate()`` / ``stats()``; so memory is never lost to them.

A handle is ``chunk << 40 | payload byte offset in the chunk``; ``locate`` splits it, and the
chunk buffers (``chunks``) can be uploaded whole. The arena is not thread-safe.
"""

from __future__ import annotations

import math
import operator
import sys
from collections.abc import Callable, Iterator
from dataclasses import dataclass

import numpy as np
from numpy.typing import DTypeLike
from sinewy.core.errors import SinewyError

__all__ = [
    "Arena",
    "ArenaError",
    "ArenaStats",
    "BlockInfo",
    "DoubleFreeError",
    "ForeignBlockError",
    "OverrunError",
]

ALIGNMENT = 16
HEADER = 16
CHUNK_SHIFT = 40
_OFFSET = (1 << CHUNK_SHIFT) - 1
_CHUNK_ALIGN = 64  # byte alignment of each chunk's start address

# 4-bit state tags in the low bits of word B (sizes are multiples of 16)
_USED = 0b0101
_FREE = 0b1010
_DEFERRED = 0b0110
_STATES = {_USED: "used", _FREE: "free", _DEFERRED: "deferred"}

_SMALL_UNITS = 512  # blocks below 512 * 16 = 8 KiB have an exact-size bin and a deferred list
_LARGE_BASE = _SMALL_UNITS - (_SMALL_UNITS * 16).bit_length()
_NBINS = _SMALL_UNITS + CHUNK_SHIFT + 1

_HEADER_DTYPE = np.dtype("V16")  # one (A, B) header as a unit, for vectorised writes
_CANARY = 0xFD
_POISON = 0xDD
_MIN_CANARY = 8


class ArenaError(SinewyError):
    """A misuse of an ``Arena`` (the message names the block)."""


class DoubleFreeError(ArenaError):
    """A block was freed twice."""


class OverrunError(ArenaError):
    """A write ran past the end of a block (debug mode: its canary changed)."""


class ForeignBlockError(ArenaError):
    """A handle or array that is not a live block of this arena."""


@dataclass(frozen=True, slots=True)
class ArenaStats:
    """A snapshot of an arena's use, in bytes (block sizes include their 16-byte headers)."""

    capacity: int
    chunks: int
    bytes_in_use: int
    peak_bytes_in_use: int
    free_blocks: int
    free_bytes: int
    largest_free_block: int  # the largest payload one ``alloc`` can get without growing


@dataclass(frozen=True, slots=True)
class BlockInfo:
    """One block as found by walking the headers."""

    handle: int
    chunk: int
    offset: int  # byte offset of the payload in its chunk
    capacity: int  # payload bytes
    state: str  # "used", "free" or "deferred"
    nbytes: int | None = None  # requested size (debug mode)
    site: str | None = None  # where it was allocated (debug mode)

    def __str__(self) -> str:
        where = f" allocated at {self.site}" if self.site else ""
        size = self.nbytes if self.nbytes is not None else self.capacity
        return (f"block {self.handle:#x} (chunk {self.chunk}, offset {self.offset}, "
                f"{size} bytes){where}")


#: The dtypes arrays are most made of, looked up without ``np.dtype``'s parsing.
_DTYPES = {t: np.dtype(t) for t in (np.float32, np.float64, np.int32, np.int64, np.uint8,
                                    np.uint32, np.intp)}


def _bin(size: int) -> int:
    """The bin of a block of ``size`` bytes."""
    units = size >> 4
    return units if units < _SMALL_UNITS else _LARGE_BASE + size.bit_length()


def _caller() -> str:
    """``file:line`` of the first caller outside this module."""
    frame = sys._getframe(1)
    while frame is not None and frame.f_code.co_filename == __file__:
        frame = frame.f_back
    return "?" if frame is None else f"{frame.f_code.co_filename}:{frame.f_lineno}"


class Arena:
    """A growable (or fixed) arena of 16-byte aligned blocks.

    ``alloc(nbytes) -> handle`` and ``free(handle)`` are bound at construction (the debug
    variants when ``debug=True``: canaries after each block, exact live-block tracking, freed
    memory poisoned, errors naming the block and where it was allocated).
    """

    alloc: Callable[[int], int]
    """``alloc(nbytes) -> handle``: a block of at least ``nbytes``, 16-byte aligned."""
    free: Callable[[int], None]
    """``free(handle)``: give a block back (``ArenaError`` if it is not a live block)."""

    __slots__ = (
        "_addresses",
        "_arrays",
        "_bins",
        "_chunks",
        "_debug",
        "_deferred",
        "_freed",
        "_growable",
        "_headers",
        "_in_use",
        "_live",
        "_mask",
        "_peak",
        "_words",
        "alloc",
        "free",
    )

    def __init__(self, capacity: int, *, growable: bool = True, debug: bool = False) -> None:
        capacity = operator.index(capacity)
        if capacity < 2 * HEADER + ALIGNMENT:
            raise ValueError(f"Arena capacity must be at least {2 * HEADER + ALIGNMENT} bytes, "
                             f"got {capacity}")
        self._growable = growable
        self._debug = debug
        self._chunks: list[np.ndarray] = []
        self._addresses: list[int] = []
        self._words: dict[int, memoryview] = {}
        self._headers: list[np.ndarray] = []
        self._bins: list[dict[int, None]] = [{} for _ in range(_NBINS)]
        # block size in 16-byte units -> deferred handles (a dict: bad sizes miss, never wrap)
        self._deferred: dict[int, list[int]] = {u: [] for u in range(2, _SMALL_UNITS)}
        self._mask = 0
        self._in_use = 0
        self._peak = 0
        self._live: dict[int, tuple[int, str]] = {}
        self._freed: set[int] = set()
        # id(array) -> (handle, array) of each live ``alloc_array`` array: its handle without
        # reading its address (held, so the id stays its own until ``free_array``)
        self._arrays: dict[int, tuple[int, np.ndarray]] = {}
        self._add_chunk(capacity)
        if debug:
            self.alloc = self._alloc_debug
            self.free = self._free_debug
        else:
            self.alloc = self._alloc
            self.free = self._free

    # -- the hot path -------------------------------------------------------------------------

    def _alloc(self, nbytes: int) -> int:
        """Allocate ``nbytes`` (16-byte aligned); returns the block's handle."""
        try:  # the fast path: take back a deferred block of exactly this size
            units = (nbytes + 31) >> 4
            handle = self._deferred[units].pop()
        except (IndexError, KeyError, TypeError):
            pass
        else:
            size = units << 4
            self._words[handle >> 40][((handle & _OFFSET) >> 3) - 1] = size | _USED
            in_use = self._in_use + size
            self._in_use = in_use
            if in_use > self._peak:
                self._peak = in_use
            return handle
        return self._alloc_general(nbytes)

    def _free(self, handle: int) -> None:
        """Free the block ``handle``."""
        try:
            words = self._words[handle >> 40]
            i = ((handle & _OFFSET) >> 3) - 1
            tag = words[i]
            size = tag ^ _USED
            if tag & 15 != _USED or size <= 0 or words[i + (size >> 3) - 1] != size:
                raise IndexError  # not a used block whose boundary tag agrees
        except (IndexError, KeyError, TypeError):
            raise self._bad_handle(handle) from None
        units = size >> 4
        self._in_use -= size
        if units < _SMALL_UNITS:
            words[i] = size | _DEFERRED
            self._deferred[units].append(handle)
        else:
            self._release(words, handle >> 40, i - 1, size)

    # -- the general path ---------------------------------------------------------------------

    def _alloc_general(self, nbytes: int) -> int:
        nbytes = operator.index(nbytes)
        if nbytes < 0:
            raise ValueError(f"Arena.alloc: nbytes must be >= 0, got {nbytes}")
        size = HEADER + max(ALIGNMENT, -(-nbytes // ALIGNMENT) * ALIGNMENT)
        handle = self._take(size)
        if handle is None:
            self.consolidate()
            handle = self._take(size)
        if handle is None:
            if not self._growable:
                largest = self._largest_free()
                raise MemoryError(
                    f"Arena is full (fixed capacity {self.capacity} bytes): cannot allocate "
                    f"{nbytes} bytes; largest free block {largest} bytes")
            self._add_chunk(max(size + HEADER, self.capacity))
            handle = self._take(size)
            assert handle is not None
        words = self._words[handle >> 40]
        in_use = self._in_use + (words[((handle & _OFFSET) >> 3) - 1] & ~15)
        self._in_use = in_use
        if in_use > self._peak:
            self._peak = in_use
        return handle

    def _take(self, size: int) -> int | None:
        """Carve a used block of at least ``size`` bytes out of the bins, or None."""
        first = _bin(size)
        mask = self._mask >> first
        while mask:
            low = mask & -mask
            index = first + low.bit_length() - 1
            mask ^= low
            bin_ = self._bins[index]
            handle = None
            if index == first and index >= _SMALL_UNITS:  # this large bin may hold smaller ones
                for candidate in bin_:
                    if self._size_of(candidate) >= size:
                        handle = candidate
                        break
                if handle is None:
                    continue
            else:
                handle = next(reversed(bin_))
            self._unbin(handle, index)
            k = handle >> 40
            words = self._words[k]
            i = ((handle & _OFFSET) >> 3) - 2
            have = words[i + 1] & ~15
            rest = have - size
            if rest >= HEADER + ALIGNMENT:
                words[i + 1] = size | _USED
                j = i + (size >> 3)
                words[j] = size
                self._bin_free(words, k, j, rest)
            else:
                words[i + 1] = have | _USED
            return handle
        return None

    def _release(self, words: memoryview, k: int, i: int, size: int) -> None:
        """Return the block whose header starts at word ``i`` to the bins, coalescing."""
        nxt = i + (size >> 3)
        tag = words[nxt + 1]
        if tag & 15 == _FREE:
            nsize = tag & ~15
            self._unbin((k << 40) | ((nxt + 2) << 3), _bin(nsize))
            words[nxt + 1] = 0  # an absorbed header must not look like a block any more
            size += nsize
        prev_size = words[i]
        if prev_size:
            p = i - (prev_size >> 3)
            if words[p + 1] & 15 == _FREE:
                self._unbin((k << 40) | ((p + 2) << 3), _bin(prev_size))
                words[i + 1] = 0
                i = p
                size += prev_size
        self._bin_free(words, k, i, size)

    def _bin_free(self, words: memoryview, k: int, i: int, size: int) -> None:
        """Mark the block at word ``i`` free with ``size`` bytes and put it in its bin."""
        words[i + 1] = size | _FREE
        words[i + (size >> 3)] = size
        index = _bin(size)
        self._bins[index][(k << 40) | ((i + 2) << 3)] = None
        self._mask |= 1 << index

    def _unbin(self, handle: int, index: int) -> None:
        bin_ = self._bins[index]
        del bin_[handle]
        if not bin_:
            self._mask &= ~(1 << index)

    def _size_of(self, handle: int) -> int:
        return self._words[handle >> 40][((handle & _OFFSET) >> 3) - 1] & ~15

    def _add_chunk(self, capacity: int) -> None:
        k = len(self._chunks)
        capacity = -(-capacity // ALIGNMENT) * ALIGNMENT
        if capacity > _OFFSET:
            raise MemoryError(f"Arena chunk of {capacity} bytes exceeds the 1 TiB chunk limit")
        raw = np.empty(capacity + _CHUNK_ALIGN, np.uint8)
        raw.fill(0)  # touch every page now, not on first use in a frame
        start = -raw.ctypes.data % _CHUNK_ALIGN
        chunk = raw[start:start + capacity]
        self._chunks.append(chunk)
        self._addresses.append(chunk.ctypes.data)
        self._words[k] = memoryview(chunk).cast("q")
        self._headers.append(chunk.view(_HEADER_DTYPE))
        words = self._words[k]
        end = (capacity - HEADER) >> 3
        words[end + 1] = _USED  # the size-0 sentinel
        self._bin_free(words, k, 0, capacity - HEADER)

    def consolidate(self) -> None:
        """Coalesce every deferred block into the bins (done before growing or failing)."""
        for deferred in self._deferred.values():
            while deferred:
                handle = deferred.pop()
                k = handle >> 40
                words = self._words[k]
                i = ((handle & _OFFSET) >> 3) - 2
                self._release(words, k, i, words[i + 1] & ~15)

    # -- debug mode ---------------------------------------------------------------------------

    def _alloc_debug(self, nbytes: int) -> int:
        nbytes = operator.index(nbytes)
        if nbytes < 0:
            raise ValueError(f"Arena.alloc: nbytes must be >= 0, got {nbytes}")
        handle = self._alloc(nbytes + _MIN_CANARY)
        self._arm(handle, nbytes, _caller())
        return handle

    def _arm(self, handle: int, nbytes: int, site: str) -> None:
        """Debug bookkeeping of a new block: canary after ``nbytes``, live record."""
        k, offset = handle >> 40, handle & _OFFSET
        capacity = self._size_of(handle) - HEADER
        self._chunks[k][offset + nbytes:offset + capacity] = _CANARY
        self._live[handle] = (nbytes, site)
        self._freed.discard(handle)

    def _free_debug(self, handle: int) -> None:
        if isinstance(handle, np.integer):
            handle = int(handle)
        record = self._live.get(handle) if isinstance(handle, int) else None
        if record is None:
            raise self._bad_handle(handle)
        self._check_canary(handle, *record)
        k, offset = handle >> 40, handle & _OFFSET
        self._chunks[k][offset:offset + self._size_of(handle) - HEADER] = _POISON
        self._free(handle)
        del self._live[handle]
        self._freed.add(handle)

    def _check_canary(self, handle: int, nbytes: int, site: str) -> None:
        k, offset = handle >> 40, handle & _OFFSET
        capacity = self._size_of(handle) - HEADER
        tail = self._chunks[k][offset + nbytes:offset + capacity]
        bad = np.flatnonzero(tail != _CANARY)
        if bad.size:
            info = self._info(handle)
            raise OverrunError(f"{info} was overrun: its canary at byte {nbytes + int(bad[0])} "
                               f"(past its {nbytes} bytes) was written")

    def _info(self, handle: int) -> BlockInfo:
        k, offset = handle >> 40, handle & _OFFSET
        words = self._words[k]
        tag = words[(offset >> 3) - 1]
        nbytes, site = self._live.get(handle, (None, None))
        return BlockInfo(handle, k, offset, (tag & ~15) - HEADER, _STATES.get(tag & 15, "?"),
                         nbytes, site)

    def _bad_handle(self, handle: object) -> ArenaError:
        """The error for freeing ``handle``, which is not a live block."""
        if not isinstance(handle, int | np.integer):
            return ForeignBlockError(f"Arena.free: expected an int handle, got "
                                     f"{type(handle).__name__}")
        handle = int(handle)
        name = f"block {handle:#x} (chunk {handle >> 40}, offset {handle & _OFFSET})"
        if handle in self._freed:
            return DoubleFreeError(f"Arena.free: {name} was already freed")
        if not self._debug and handle >= 0 and (handle >> 40) in self._words:
            for block in self.blocks():
                if block.handle == handle and block.state != "used":
                    return DoubleFreeError(f"Arena.free: {name} is not allocated "
                                           f"(already freed?)")
        return ForeignBlockError(f"Arena.free: {name} is not a live block of this arena")

    def _is_used(self, handle: int) -> bool:
        """Whether ``handle`` names a used block (its tag and boundary tag agree)."""
        try:
            words = self._words[handle >> 40]
            i = ((handle & _OFFSET) >> 3) - 1
            size = words[i] ^ _USED
            return bool(words[i] & 15 == _USED and size > 0
                        and words[i + (size >> 3) - 1] == size and handle & 15 == 0)
        except (IndexError, KeyError, TypeError):
            return False

    # -- arrays and bulk ----------------------------------------------------------------------

    def alloc_array(self, shape: int | tuple[int, ...], dtype: DTypeLike) -> np.ndarray:
        """A new C-contiguous array of ``shape`` and ``dtype`` living in the arena (16-aligned);
        give it back with ``free_array``."""
        if shape.__class__ is not tuple:
            shape = (shape,) if isinstance(shape, int | np.integer) else tuple(shape)
        dtype = _DTYPES.get(dtype) or np.dtype(dtype)
        count = 1
        for n in shape:  # (a float dimension fails in frombuffer, as in np.empty)
            if n < 0:
                raise ValueError(f"Arena.alloc_array: negative dimension in shape {shape}")
            count *= n
        handle = self.alloc(count * dtype.itemsize)
        # (frombuffer: a third of the ndarray(buffer=, offset=) constructor's cost)
        array = np.frombuffer(self._chunks[handle >> 40], dtype, count, handle & _OFFSET)
        if len(shape) != 1:
            array = array.reshape(shape)
        self._arrays[id(array)] = (handle, array)
        return array

    def free_array(self, array: np.ndarray) -> None:
        """Free the block of an array made by ``alloc_array``."""
        made = self._arrays.pop(id(array), None)
        self.free(made[0] if made is not None else self._address_handle(array))

    def view(self, handle: int, shape: int | tuple[int, ...], dtype: DTypeLike) -> np.ndarray:
        """An array of ``shape`` and ``dtype`` over the payload of the live block ``handle``."""
        shape = (shape,) if isinstance(shape, int | np.integer) else tuple(shape)
        dtype = np.dtype(dtype)
        handle = int(handle)
        if not self._is_used(handle):
            raise ForeignBlockError(f"Arena.view: {handle:#x} is not a live block of this arena")
        info = self._info(handle)
        nbytes = math.prod(shape) * dtype.itemsize
        limit = info.nbytes if info.nbytes is not None else info.capacity
        if nbytes > limit:
            raise ValueError(f"Arena.view: {info} holds {limit} bytes, shape {shape} of {dtype} "
                             f"needs {nbytes}")
        return np.ndarray(shape, dtype, buffer=self._chunks[info.chunk], offset=info.offset)

    def handle_of(self, array: np.ndarray) -> int:
        """The handle of the block whose payload ``array`` starts at (a dictionary look-up for a
        live ``alloc_array`` array; any other array by its address)."""
        made = self._arrays.get(id(array))
        return made[0] if made is not None else self._address_handle(array)

    def _address_handle(self, array: object) -> int:
        if not isinstance(array, np.ndarray):
            raise ForeignBlockError(f"expected a numpy array from Arena.alloc_array, got "
                                    f"{type(array).__name__}")
        address = array.__array_interface__["data"][0]
        for k, base in enumerate(self._addresses):
            if base <= address < base + len(self._chunks[k]):
                return (k << 40) | (address - base)
        raise ForeignBlockError(f"array at address {address:#x} does not live in this arena")

    def locate(self, item: int | np.ndarray) -> tuple[int, int]:
        """``(chunk index, byte offset of the payload in that chunk)`` of a handle or array."""
        handle = self.handle_of(item) if isinstance(item, np.ndarray) else int(item)
        return handle >> 40, handle & _OFFSET

    def alloc_bulk(self, count: int, nbytes: int) -> np.ndarray:
        """``count`` blocks of ``nbytes`` each, carved from one region; returns int64 handles.

        The headers are written with numpy in one pass; each block is freed on its own.
        """
        count = operator.index(count)
        nbytes = operator.index(nbytes)
        if count < 0 or nbytes < 0:
            raise ValueError(f"Arena.alloc_bulk: count and nbytes must be >= 0, got "
                             f"{count}, {nbytes}")
        if count == 0:
            return np.empty(0, np.int64)
        payload = nbytes + _MIN_CANARY if self._debug else nbytes
        size = HEADER + max(ALIGNMENT, -(-payload // ALIGNMENT) * ALIGNMENT)
        region = self._alloc(count * size - HEADER)
        k = region >> 40
        words, headers = self._words[k], self._headers[k]
        first = ((region & _OFFSET) >> 4) - 1  # 16-byte header slot of the first block
        step = size >> 4
        end = first + count * step
        total = words[2 * first + 1] & ~15
        prev_size = words[2 * first]
        # one strided pass writes both header words (A, B) of every block
        headers[first:end:step] = np.array([size, size | _USED], np.int64).view(_HEADER_DTYPE)[0]
        words[2 * first] = prev_size
        tail = total - count * size
        if tail:  # the rounding slack of the region becomes part of the last block
            words[2 * (end - step) + 1] = (size + tail) | _USED
        words[2 * first + (total >> 3)] = size + tail
        handles = np.arange(region, region + count * size, size, dtype=np.int64)
        if self._debug:
            site = _caller()
            for handle in handles.tolist():
                self._arm(handle, nbytes, site)
        return handles

    def free_bulk(self, handles: np.ndarray | list[int]) -> None:
        """Free many blocks (for example the handles of ``alloc_bulk``)."""
        free = self.free
        for handle in np.asarray(handles, np.int64).tolist():
            free(handle)

    # -- inspection ---------------------------------------------------------------------------

    @property
    def chunks(self) -> list[np.ndarray]:
        """The chunk buffers (``uint8``, 64-byte aligned), in chunk order, for uploads."""
        return list(self._chunks)

    @property
    def capacity(self) -> int:
        """Total bytes of all chunks."""
        return sum(len(chunk) for chunk in self._chunks)

    @property
    def debug(self) -> bool:
        """Whether the checking variants (canaries, live-block table, poisoning) are bound."""
        return self._debug

    def blocks(self) -> Iterator[BlockInfo]:
        """Every block of every chunk, in address order, found by walking the headers."""
        for k, words in self._words.items():
            end = (len(self._chunks[k]) - HEADER) >> 3
            i = 0
            while i < end:
                tag = words[i + 1]
                size = tag & ~15
                handle = (k << 40) | ((i + 2) << 3)
                nbytes, site = self._live.get(handle, (None, None))
                yield BlockInfo(handle, k, (i + 2) << 3, size - HEADER,
                                _STATES.get(tag & 15, "?"), nbytes, site)
                if size <= 0:
                    raise ArenaError(f"Arena: corrupt header at chunk {k}, offset {i << 3}: "
                                     f"block size {size}")
                i += size >> 3

    def _largest_free(self) -> int:
        largest = 0
        if self._mask:
            index = self._mask.bit_length() - 1
            largest = max(self._size_of(handle) for handle in self._bins[index]) - HEADER
        return largest

    def stats(self) -> ArenaStats:
        """Use of the arena, after coalescing the deferred blocks."""
        self.consolidate()
        free_blocks = sum(len(bin_) for bin_ in self._bins)
        free_bytes = sum(self._size_of(h) for bin_ in self._bins for h in bin_)
        return ArenaStats(self.capacity, len(self._chunks), self._in_use, self._peak,
                          free_blocks, free_bytes, self._largest_free())

    def leak_report(self) -> list[BlockInfo]:
        """The blocks still allocated (at shutdown: the leaks), in address order."""
        return [block for block in self.blocks() if block.state == "used"]

    def check(self) -> None:
        """Verify every header, boundary tag, bin, deferred list and (debug) canary.

        Raises ``ArenaError`` (``OverrunError`` for a changed canary) naming the first bad block.
        """
        binned = {h for bin_ in self._bins for h in bin_}
        deferred = {h for lst in self._deferred.values() for h in lst}
        counts = {"free": 0, "deferred": 0, "used": 0}
        in_use = 0
        last: dict[int, BlockInfo] = {}
        for block in self.blocks():
            previous = last.get(block.chunk)
            i = (block.offset >> 3) - 2
            size = block.capacity + HEADER
            tag = self._words[block.chunk][i]
            expected = previous.capacity + HEADER if previous else 0
            if tag != expected:
                raise ArenaError(f"Arena.check: {block} has boundary tag {tag}, "
                                 f"the previous block is {expected} bytes")
            if block.state == "?":
                raise ArenaError(f"Arena.check: {block} has a corrupt state tag")
            counts[block.state] += 1
            if block.state == "free":
                if previous and previous.state == "free":
                    raise ArenaError(f"Arena.check: {block} follows a free block uncoalesced")
                if block.handle not in self._bins[_bin(size)]:
                    raise ArenaError(f"Arena.check: free {block} is missing from its bin")
            elif block.state == "deferred":
                if block.handle not in deferred:
                    raise ArenaError(f"Arena.check: deferred {block} is not in its list")
            else:
                in_use += size
                if self._debug:
                    record = self._live.get(block.handle)
                    if record is None:
                        raise ArenaError(f"Arena.check: used {block} is not recorded live")
                    self._check_canary(block.handle, *record)
            last[block.chunk] = block
        for k, words in self._words.items():
            end = (len(self._chunks[k]) - HEADER) >> 3
            size = last[k].capacity + HEADER
            if words[end] != size or words[end + 1] != _USED:
                raise ArenaError(f"Arena.check: the end sentinel of chunk {k} is corrupt")
        if counts["free"] != len(binned) or counts["deferred"] != len(deferred):
            raise ArenaError(f"Arena.check: bins hold {len(binned)} blocks and deferred lists "
                             f"{len(deferred)}, the headers say {counts['free']} and "
                             f"{counts['deferred']}")
        if in_use != self._in_use:
            raise ArenaError(f"Arena.check: used blocks total {in_use} bytes, "
                             f"the counter says {self._in_use}")
        if self._debug and len(self._live) != counts["used"]:
            raise ArenaError(f"Arena.check: {len(self._live)} live records, "
                             f"{counts['used']} used blocks")

    def __repr__(self) -> str:
        return (f"Arena(capacity={self.capacity}, chunks={len(self._chunks)}, "
                f"in_use={self._in_use}, growable={self._growable}, debug={self._debug})")
