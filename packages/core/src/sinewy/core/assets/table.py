"""The header and section table of a ``.snw`` file's bytes, checked before any view is made.

The common case, a well-formed file, is checked a column at a time: its rows (sorted by owner
and kind, as the writer writes them) must be exactly the rows a file with its mesh, skin and
clip counts has, and every offset, size and count must pass. Only when that fails is the table
walked row by row, to name the first problem.
"""

from __future__ import annotations

import functools
import itertools
import json
import shlex
import struct
import zlib
from operator import add, le, mul, or_
from typing import NamedTuple, NoReturn

import numpy as np

from .layout import (
    ALIGN,
    CONVERT_AGAIN,
    HEADER,
    LAYOUT_HASH,
    MAGIC,
    SECTION,
    SPECS,
    VERSION,
    Kind,
    Owner,
)
from .model import AssetFormatError

_HEADER = struct.Struct("<8sIIQQII8x")
_ENTRY = struct.Struct("<IIQQII")  # kind, owner, offset, size, count, crc32
assert (_HEADER.size, _ENTRY.size) == (HEADER.itemsize, SECTION.itemsize)
assert ALIGN & (ALIGN - 1) == 0  # a power of two: alignment is a test of the low bits
TABLE_AT = HEADER.itemsize
_U8, _U4 = np.dtype("<u8"), np.dtype("<u4")
_INDICES_16, _INDICES_32 = int(Kind.MESH_INDICES_U16), int(Kind.MESH_INDICES_U32)
_ITEMSIZE = {int(kind): spec.record.itemsize for kind, spec in SPECS.items()}
_GROUP_OF = {int(kind): spec.owner for kind, spec in SPECS.items()}
_ASSET_KINDS = frozenset(k for k, group in _GROUP_OF.items() if group == Owner.ASSET)
_TABLES = (int(Kind.MESHES), int(Kind.SKINS), int(Kind.CLIPS))  # the descriptor sections
_SORTED_KINDS = sorted(k for k in _ITEMSIZE if k != _INDICES_32)  # a mesh has one index kind
_TABLE_ROWS = [sorted(_ASSET_KINDS).index(k) for k in _TABLES]  # rows in a well-formed table
_PER_OWNER = {group: sum(_GROUP_OF[k] == group for k in _SORTED_KINDS)
              for group in (Owner.MESH, Owner.SKIN, Owner.CLIP)}


class _Layout(NamedTuple):
    """The rows of a well-formed table, in the writer's order (``mesh_indices_u16`` standing
    for either index kind)."""

    kinds: list[int]
    owners: list[int]
    itemsizes: list[int]
    rows: dict[tuple[int, int], int]  # (kind, owner) -> row; both index kinds for each mesh


def _layout(meshes: int, skins: int, clips: int) -> _Layout:
    """The layout of these record counts; cached for the usual few hundred records (a cached
    layout of a file of a million sections would hold hundreds of MB after its load)."""
    if meshes + skins + clips <= 1024:
        return _cached_layout(meshes, skins, clips)
    return _build_layout(meshes, skins, clips)


def _build_layout(meshes: int, skins: int, clips: int) -> _Layout:
    owners = {Owner.ASSET: 1, Owner.MESH: meshes, Owner.SKIN: skins, Owner.CLIP: clips}
    pairs = sorted((owner, kind) for kind in _SORTED_KINDS
                   for owner in range(owners[_GROUP_OF[kind]]))
    rows = {(kind, owner): row for row, (owner, kind) in enumerate(pairs)}
    rows |= {(_INDICES_32, owner): row for (kind, owner), row in rows.items()
             if kind == _INDICES_16}
    return _Layout([kind for _, kind in pairs], [owner for owner, _ in pairs],
                   [_ITEMSIZE[kind] for _, kind in pairs], rows)


_cached_layout = functools.lru_cache(maxsize=64)(_build_layout)


def _table_layout(kinds: list[int], owners: list[int], counts: list[int]) -> _Layout | None:
    """The layout these rows must have: the one of their descriptor rows' record counts, if
    the rows are the well-formed ones."""
    if len(kinds) <= max(_TABLE_ROWS):
        return None
    groups = [counts[row] for row in _TABLE_ROWS]
    if len(kinds) != len(_ASSET_KINDS) + sum(map(mul, groups, _PER_OWNER.values())):
        return None
    layout = _layout(*groups)
    if owners != layout.owners:
        return None
    if kinds != layout.kinds:  # equal but for meshes with uint32 indices?
        canonical = [_INDICES_16 if kind == _INDICES_32 else kind for kind in kinds]
        if canonical != layout.kinds:
            return None
        layout = layout._replace(itemsizes=[_ITEMSIZE[kind] for kind in kinds])
    return layout


def convert_again(path: str, data: memoryview, count: int) -> str:
    """The command that converts the source of a file of another version again: its metadata's
    ``source`` where a metadata section (kind 2 in every version) can be read, else SOURCE."""
    source = "SOURCE"
    try:
        raw = bytes(data[TABLE_AT:TABLE_AT + min(count, 4096) * SECTION.itemsize])
        for kind, _, offset, size, _, _ in _ENTRY.iter_unpack(raw[:len(raw) // 32 * 32]):
            if kind == Kind.METADATA and offset + size <= len(data) and size < 1 << 24:
                name = json.loads(bytes(data[offset:offset + size]).decode()).get("source")
                if isinstance(name, str) and name.strip() and name.isprintable():
                    source = shlex.quote(name)
                break
    except (ValueError, AttributeError, RecursionError):
        pass
    return CONVERT_AGAIN.format(source=source, output=shlex.quote(path))


def sort_key(kind: int, owner: int) -> tuple[int, int]:
    """Where the writer puts section (kind, owner) in the table and the file: by owner, then
    kind (the order the reader checks first)."""
    return owner, _INDICES_16 if kind == _INDICES_32 else kind


class SectionTable:
    """The checked header and section table of a file's bytes.

    ``rows[kind, owner]`` is the row of a section in the table sorted by ``sort_key``; the
    lists ``kinds``, ``owners``, ``offsets``, ``sizes``, ``counts`` and ``crcs`` are the
    columns of that table.
    """

    def __init__(self, path: str, data: memoryview) -> None:
        self.path, size = path, len(data)
        self.rows: dict[tuple[int, int], int] = {}
        magic, version, count, layout_hash, file_size, table_crc, header_crc = \
            _HEADER.unpack_from(data)
        if magic != MAGIC:
            raise self.error(None, 0, f"not a .snw file (magic {magic!r} at offset 0, "
                             f"expected {MAGIC!r})")
        if version != VERSION or layout_hash != LAYOUT_HASH:
            raise self.error(None, 0, f"file has format version {version} layout "
                             f"{layout_hash:#018x}; this reader reads version {VERSION} layout "
                             f"{LAYOUT_HASH:#018x}: convert the source again with "
                             f"`{convert_again(path, data, count)}`")
        if zlib.crc32(data[40:48], zlib.crc32(bytes(4), zlib.crc32(data[:36]))) != header_crc:
            raise self.error(None, 0, "header checksum mismatch at offset 36 (header corrupt)")
        if file_size != size:
            raise self.error(None, 0, f"header says {file_size} bytes at offset 24, the file "
                             f"has {size} (truncated or extended)")
        table_end = TABLE_AT + count * SECTION.itemsize
        if table_end > size:
            raise self.error(None, 0, f"section table of {count} entries at offset "
                             f"{TABLE_AT} runs past the end of the file ({size} bytes)")
        raw = data[TABLE_AT:table_end]
        if zlib.crc32(raw) != table_crc:
            raise self.error(None, 0, f"section table checksum mismatch (table at offset "
                             f"{TABLE_AT} corrupt)")
        self._check(raw, count, table_end, size)

    def _check(self, raw: bytes, count: int, table_end: int, size: int) -> None:
        """Check the table a column at a time; on any failure ``_explain`` names the problem."""
        words, halves = np.frombuffer(raw, _U8), np.frombuffer(raw, _U4)
        columns = [halves[0::8].tolist(), halves[1::8].tolist(), words[1::4].tolist(),
                   words[2::4].tolist(), halves[6::8].tolist(), halves[7::8].tolist()]
        layout = _table_layout(columns[0], columns[1], columns[4])
        if layout is None:  # not in the writer's order?
            order = sorted(range(count), key=lambda row: sort_key(columns[0][row],
                                                                   columns[1][row]))
            columns = [[column[row] for row in order] for column in columns]
            layout = _table_layout(columns[0], columns[1], columns[4])
            if layout is None:
                self._explain(raw, table_end, size)  # a kind, owner or count is wrong
        kinds, owners, offsets, sizes, counts, crcs = columns
        if (list(map(mul, counts, layout.itemsizes)) != sizes
                or functools.reduce(or_, offsets) & (ALIGN - 1)):
            self._explain(raw, table_end, size)
        starts, ends = offsets, list(map(add, offsets, sizes))
        if not all(map(le, ends, starts[1:])):  # not in file order, or overlapping
            spans = sorted(zip(offsets, sizes, strict=True))  # empty before full at an offset
            starts, ends = [start for start, _ in spans], list(itertools.starmap(add, spans))
            if not all(map(le, ends, starts[1:])):
                self._explain(raw, table_end, size)
        if starts[0] < table_end or ends[-1] > size:  # in file order: the first, the last
            self._explain(raw, table_end, size)
        self.rows = layout.rows
        self.kinds, self.owners, self.offsets, self.sizes = kinds, owners, offsets, sizes
        self.counts, self.crcs = counts, crcs
        # the padding: before the first payload, between payloads (in file order), after the last
        self.gaps = [(a, b) for a, b in zip([table_end, *ends], [*starts, size], strict=True)
                     if b > a]

    def sections(self) -> list[tuple[int, int, int, int, int, int]]:
        """Rows (kind, owner, offset, size, count, crc32) in file order."""
        rows = zip(self.kinds, self.owners, self.offsets, self.sizes, self.counts, self.crcs,
                   strict=True)
        return sorted(rows, key=lambda row: (row[2], row[3]))

    def verify(self, data: memoryview) -> None:
        """Compare the crc32 of every payload with the table's, and check that the padding
        between them is zero (as the writer leaves it), so that no byte goes unchecked."""
        crc32 = zlib.crc32
        for row, (start, size, crc) in enumerate(zip(self.offsets, self.sizes, self.crcs,
                                                     strict=True)):
            if crc32(data[start:start + size]) != crc:
                raise self.error(self.kinds[row], self.owners[row],
                                 "checksum mismatch (payload corrupt)")
        for start, end in self.gaps:
            if any(data[start:end]):
                raise self.error(None, 0, f"padding at offsets {start}..{end - 1} is not "
                                          "zero (file corrupt)")

    def error(self, kind: int | None, owner: int, message: str) -> AssetFormatError:
        """An error naming the file and, where given, the section and its offset."""
        if kind is None:
            return AssetFormatError(f"{self.path}: {message}")
        row = self.rows[kind, owner]
        return AssetFormatError(f"{self.path}: section {section_name(self.kinds[row], owner)} "
                                f"at offset {self.offsets[row]} ({self.sizes[row]} bytes): "
                                f"{message}")


    # ------------------------------------------------------------ naming the problem

    def _explain(self, raw: bytes, table_end: int, size: int) -> NoReturn:
        """Walk the table in file order and raise the error naming its first problem."""
        sections: dict[tuple[int, int], tuple[int, int, int]] = {}
        for row, entry in enumerate(_ENTRY.iter_unpack(raw)):
            kind, owner, offset, length, records, _ = entry
            itemsize = _ITEMSIZE.get(kind)
            if (itemsize is None or offset % ALIGN or offset < table_end or offset + length > size
                    or length != records * itemsize or (owner and kind in _ASSET_KINDS)
                    or (kind, owner) in sections):
                raise self.error(None, 0, _entry_problem(row, entry, table_end, size, sections))
            sections[kind, owner] = (offset, length, records)
        spans = sorted(entry[:2] for entry in sections.values())
        for (start, length), (after, _) in itertools.pairwise(spans):
            if start + length > after:
                raise self.error(None, 0, f"sections at offsets {start} and {after} overlap")
        for kind in sorted(_ASSET_KINDS):
            if (kind, 0) not in sections:
                raise self.error(None, 0, f"missing the {Kind(kind).name.lower()} section")
        counts = {group: sections[table, 0][2] for group, table in
                  zip((Owner.MESH, Owner.SKIN, Owner.CLIP), _TABLES, strict=True)}
        for (kind, owner), (offset, length, _) in sections.items():
            group = _GROUP_OF[kind]
            if group != Owner.ASSET and owner >= counts[group]:
                raise self.error(None, 0, f"section {section_name(kind, owner)} at offset "
                                 f"{offset} ({length} bytes): owner {owner}, but the file has "
                                 f"{counts[group]} {group.name.lower()} records")
        for kind in _SORTED_KINDS:
            group = _GROUP_OF[kind]
            for owner in range(counts.get(group, 1)):
                if kind == _INDICES_16:
                    if ((kind, owner) in sections) == ((_INDICES_32, owner) in sections):
                        raise self.error(None, 0, f"mesh {owner} needs exactly one of the "
                                         "mesh_indices_u16 / _u32 sections")
                elif (kind, owner) not in sections:
                    raise self.error(None, 0, "missing the "
                                     f"{section_name(kind, owner)} section")
        raise self.error(None, 0, "inconsistent section table")  # not reached by any known file


def _entry_problem(row: int, entry: tuple[int, ...], table_end: int, size: int,
                   sections: dict[tuple[int, int], tuple[int, int, int]]) -> str:
    kind, owner, offset, length, records, _ = entry
    where = f"section table entry {row} at offset {TABLE_AT + row * SECTION.itemsize}"
    if kind not in _ITEMSIZE:
        return f"{where}: unknown section kind {kind}"
    name = Kind(kind).name.lower()
    if (kind, owner) in sections:
        return f"{where}: second {section_name(kind, owner)} section"
    if owner and kind in _ASSET_KINDS:
        return f"{where}: {name} has owner {owner}, expected 0"
    if length != records * _ITEMSIZE[kind]:
        return f"{where}: {name} is {length} bytes for {records} records of {_ITEMSIZE[kind]}"
    return (f"{where}: {name} spans {offset}..{offset + length}, expected a {ALIGN}-aligned "
            f"span in {table_end}..{size}")


def section_name(kind: int, owner: int) -> str:
    """``mesh_positions[0]``, or ``strings`` for an asset-level kind."""
    name = Kind(kind).name.lower()
    return name if _GROUP_OF[kind] == Owner.ASSET else f"{name}[{owner}]"
