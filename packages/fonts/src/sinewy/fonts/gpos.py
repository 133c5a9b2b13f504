"""The GPOS ``kern`` feature's pair adjustments read straight from the table's bytes, for the
glyphs asked for only, in bounded work.

fontTools decompiles a whole subtable into objects, once per offset that points at it, so a
few kilobytes of shared offsets or zero-sized value records become billions of records. Here
each lookup is visited once, each structure (subtable, coverage, class table, pair set) is
read once by its offset, only the covered glyphs asked for are looked up, and every step
counts against ``MAX_WORK``.
"""

from __future__ import annotations

import struct
from collections.abc import Callable, Collection
from typing import Any

from sinewy.core.errors import SinewyError

#: Steps (records read, structures visited, pairs added) one font's kerning may take.
MAX_WORK = 2_000_000
_PAIR_ADJUSTMENT, _EXTENSION = 2, 9


class KerningError(SinewyError, ValueError):
    """A GPOS table that is damaged or needs more than ``MAX_WORK`` steps."""


class _Reader:
    def __init__(self, data: bytes) -> None:
        self.data, self.work = data, 0
        self._memo: dict[tuple[str, int], Any] = {}

    def spend(self, steps: int) -> None:
        self.work += steps
        if self.work > MAX_WORK:
            raise KerningError(f"the GPOS kerning needs more than {MAX_WORK} steps to read")

    def u16(self, offset: int, count: int = 1) -> tuple[int, ...]:
        if offset < 0 or offset + 2 * count > len(self.data):
            raise KerningError(f"offset {offset} (+{2 * count} bytes) is past the GPOS table's "
                               f"end ({len(self.data)} bytes)")
        self.spend(1 + count // 64)
        return struct.unpack_from(f">{count}H", self.data, offset)

    def once(self, kind: str, offset: int, read: Callable[[int], Any]) -> Any:
        key = (kind, offset)
        if key not in self._memo:
            self._memo[key] = read(offset)
        return self._memo[key]


def gpos_kerning(data: bytes, glyphs: Collection[int]) -> dict[tuple[int, int], int] | None:
    """``{(first, second): font units}`` between glyph indices of ``glyphs``: the ``kern``
    feature's pair adjustments (lookup type 2, also in extension lookups), the first subtable
    covering a pair applying within a lookup, lookups adding up; None when the table has no
    ``kern`` feature. Raises ``KerningError``."""
    r = _Reader(data)
    wanted = frozenset(glyphs)
    _, _, _, features, lookups = r.u16(0, 5)
    indices: set[int] = set()
    (count,) = r.u16(features)
    for i in range(count):
        tag = data[features + 2 + 6 * i: features + 6 + 6 * i]
        (offset,) = r.u16(features + 6 + 6 * i)
        if tag == b"kern":
            _, n = r.u16(features + offset, 2)
            indices.update(r.u16(features + offset + 4, n))
    if not indices:
        return None
    pairs: dict[tuple[int, int], int] = {}
    (lookup_count,) = r.u16(lookups)
    for index in sorted(indices):
        if index >= lookup_count:
            raise KerningError(f"the kern feature names lookup {index} of {lookup_count}")
        (offset,) = r.u16(lookups + 2 + 2 * index)
        covered: set[tuple[int, int]] = set()
        for pair, value in _lookup(r, lookups + offset, wanted):
            r.spend(1)
            if pair not in covered:
                covered.add(pair)
                if value:
                    pairs[pair] = pairs.get(pair, 0) + value
    return pairs


def _lookup(r: _Reader, at: int, wanted: frozenset[int]) -> list[tuple[tuple[int, int], int]]:
    kind, _, count = r.u16(at, 3)
    found = []
    for offset in r.u16(at + 6, count):
        start, subtable_kind = at + offset, kind
        if kind == _EXTENSION:
            _, subtable_kind = r.u16(start, 2)
            high, low = r.u16(start + 4, 2)
            start += (high << 16) | low
        if subtable_kind == _PAIR_ADJUSTMENT:
            found += r.once("pairs", start, lambda s: _pair_subtable(r, s, wanted))
    return found


def _value_size(format: int) -> int:
    return 2 * bin(format & 0xFF).count("1")


def _x_advance(r: _Reader, at: int, format: int) -> int:
    if not format & 0x0004:
        return 0
    (value,) = r.u16(at + 2 * bin(format & 0x0003).count("1"))
    return value - 0x10000 if value >= 0x8000 else value


def _pair_subtable(r: _Reader, at: int, wanted: frozenset[int]) -> list[tuple[tuple[int, int],
                                                                             int]]:
    pos_format, coverage, format1, format2 = r.u16(at, 4)
    firsts = r.once("coverage", at + coverage, lambda s: _coverage(r, s, wanted))
    size1, size2 = _value_size(format1), _value_size(format2)
    found = []
    if pos_format == 1:
        (count,) = r.u16(at + 8)
        for first, index in firsts.items():
            if index >= count:
                raise KerningError(f"pair set {index} of a subtable with {count}")
            (offset,) = r.u16(at + 10 + 2 * index)
            seconds = r.once("set", at + offset, lambda s: _pair_set(r, s, format1, size1,
                                                                     size2, wanted))
            found += [((first, second), value) for second, value in seconds]
    elif pos_format == 2:
        class_def1, class_def2, count1, count2 = r.u16(at + 8, 4)
        classes1 = r.once("classes", at + class_def1, lambda s: _classes(r, s, wanted))
        classes2 = r.once("classes", at + class_def2, lambda s: _classes(r, s, wanted))
        record = size1 + size2
        r.spend(len(firsts) * len(wanted))
        for first in firsts:
            row = classes1.get(first, 0)
            for second in wanted:
                column = classes2.get(second, 0)
                if row >= count1 or column >= count2:
                    raise KerningError(f"class {row}, {column} of a {count1} x {count2} table")
                value = _x_advance(r, at + 16 + (row * count2 + column) * record, format1)
                found.append(((first, second), value))
    else:
        raise KerningError(f"pair adjustment format {pos_format}, expected 1 or 2")
    return found


def _pair_set(r: _Reader, at: int, format1: int, size1: int, size2: int,
              wanted: frozenset[int]) -> list[tuple[int, int]]:
    (count,) = r.u16(at)
    record = 2 + size1 + size2
    r.spend(count)
    if at + 2 + count * record > len(r.data):
        raise KerningError(f"a pair set of {count} records runs past the GPOS table's end")
    seconds = struct.unpack_from(f">{count * record // 2}H", r.data, at + 2)[::record // 2]
    return [(second, _x_advance(r, at + 2 + i * record + 2, format1))
            for i, second in enumerate(seconds) if second in wanted]


def _coverage(r: _Reader, at: int, wanted: frozenset[int]) -> dict[int, int]:
    """Coverage index of each wanted glyph the table covers."""
    format, count = r.u16(at, 2)
    if format == 1:
        r.spend(count)
        glyphs = r.u16(at + 4, count)
        return {glyph: i for i, glyph in enumerate(glyphs) if glyph in wanted}
    if format == 2:
        r.spend(count * (1 + len(wanted) // 16))
        found = {}
        for i in range(count):
            start, end, index = r.u16(at + 4 + 6 * i, 3)
            found.update({g: index + g - start for g in wanted if start <= g <= end})
        return found
    raise KerningError(f"coverage format {format}, expected 1 or 2")


def _classes(r: _Reader, at: int, wanted: frozenset[int]) -> dict[int, int]:
    """Class of each wanted glyph (0 where not listed)."""
    (format,) = r.u16(at)
    if format == 1:
        start, count = r.u16(at + 2, 2)
        values = r.u16(at + 6, count)
        return {g: values[g - start] for g in wanted if start <= g < start + count}
    if format == 2:
        (count,) = r.u16(at + 2)
        r.spend(count * (1 + len(wanted) // 16))
        found = {}
        for i in range(count):
            start, end, value = r.u16(at + 4 + 6 * i, 3)
            found.update({g: value for g in wanted if start <= g <= end})
        return found
    raise KerningError(f"class definition format {format}, expected 1 or 2")
