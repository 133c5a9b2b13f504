"""``load_asset``: a ``.snw`` file as an ``Asset`` of read-only numpy views into its memory map.

Every header field, offset, size and count is checked before a view is made, and the loaded
asset goes through the same cross-reference checks as the writer's input, so a bad file raises
``AssetFormatError`` (naming the file, the section, its offset and what was expected) and never
gives a view past the end of the map or an index past the end of an array.
"""

from __future__ import annotations

import itertools
import json
import mmap
import os
import struct
import zlib
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from .layout import (
    ALIGN,
    HEADER,
    INFLUENCES,
    LAYOUT_HASH,
    MAGIC,
    SECTION,
    SPECS,
    VERSION,
    Kind,
    Owner,
)
from .model import Asset, AssetFormatError, Clip, Mesh, Nodes, Skin
from .validate import FieldError, check_asset

_HEADER = struct.Struct("<8sIIQQII8x")
_ENTRY = struct.Struct("<IIQQII")
assert (_HEADER.size, _ENTRY.size) == (HEADER.itemsize, SECTION.itemsize)
_TABLE_AT = HEADER.itemsize
_ITEMSIZE = {int(kind): spec.record.itemsize for kind, spec in SPECS.items()}
# kind -> (dtype, record shape) of its numpy view: an array of shape (count, *record shape)
_VIEWS = {int(kind): (spec.record.base, spec.record.shape) for kind, spec in SPECS.items()}
_GROUP_OF = {int(kind): spec.owner for kind, spec in SPECS.items()}
_ASSET_KINDS = frozenset(int(k) for k, s in SPECS.items() if s.owner == Owner.ASSET)
_OWNED = {owner: [int(k) for k, s in SPECS.items() if s.owner == owner]
          for owner in (Owner.MESH, Owner.SKIN, Owner.CLIP)}
_INDICES_16, _INDICES_32 = int(Kind.MESH_INDICES_U16), int(Kind.MESH_INDICES_U32)
_GROUP_OWNER = {"meshes": Owner.MESH, "skins": Owner.SKIN, "clips": Owner.CLIP}
_GROUP_TABLE = {"meshes": int(Kind.MESHES), "skins": int(Kind.SKINS), "clips": int(Kind.CLIPS)}
_FIELD_KIND = {(spec.owner, spec.field): int(kind) for kind, spec in SPECS.items()
               if spec.field and kind != Kind.MESH_INDICES_U32}
_K = {kind.name: int(kind) for kind in Kind}  # int kind numbers by name, for the hot path


class SectionInfo(NamedTuple):
    """One row of the section table."""

    kind: Kind
    owner: int
    offset: int
    size: int
    count: int
    crc32: int


def load_asset(path: str | os.PathLike[str], *, verify: bool = True) -> Asset:
    """Map ``path`` and return its asset; arrays are read-only views sharing the map's memory.

    ``verify=False`` skips the crc32 of the section payloads (the header and the section table
    are always checked, and so is every index); the map stays open while any array is alive.
    """
    mapped = _MappedFile(Path(path), verify)
    try:
        return mapped.asset()
    except FieldError as error:
        kind, owner = mapped.section_of(error.field)
        raise mapped.error(kind, owner, str(error)) from None


def read_sections(path: str | os.PathLike[str], *, verify: bool = True) -> list[SectionInfo]:
    """The checked section table of ``path`` in file order (what ``sinewy asset info`` lists)."""
    mapped = _MappedFile(Path(path), verify)
    rows = sorted(mapped.sections.items(), key=lambda item: item[1][0])
    return [SectionInfo(Kind(kind), owner, *row) for (kind, owner), row in rows]


class _MappedFile:
    """The map of one file and its checked section table ``{(kind, owner): (offset, size,
    count, crc32)}``."""

    def __init__(self, path: Path, verify: bool) -> None:
        self.path = path
        self.sections: dict[tuple[int, int], tuple[int, int, int, int]] = {}
        try:
            with path.open("rb") as file:
                size = os.fstat(file.fileno()).st_size
                if size < HEADER.itemsize:
                    raise self.error(None, 0, f"file is {size} bytes, shorter than the "
                                     f"{HEADER.itemsize}-byte header")
                self.map = mmap.mmap(file.fileno(), 0, access=mmap.ACCESS_READ)
        except OSError as error:
            raise AssetFormatError(f"{path}: cannot read: {error.strerror or error}") from None
        self.size = size
        self._read_table()
        self._check_owners()
        if verify:
            self._verify()

    def error(self, kind: int | None, owner: int, message: str) -> AssetFormatError:
        """An error naming the file and, where given, the section and its offset."""
        if kind is None:
            return AssetFormatError(f"{self.path}: {message}")
        offset, size = self.sections[kind, owner][:2]
        return AssetFormatError(f"{self.path}: section {_section_name(kind, owner)} at offset "
                                f"{offset} ({size} bytes): {message}")

    def section_of(self, field: str) -> tuple[int | None, int]:
        """The section holding a model field path such as ``meshes[0].indices``."""
        head, _, attribute = field.partition(".")
        group, _, index = head.partition("[")
        if group == "nodes":
            return _FIELD_KIND.get((Owner.ASSET, attribute)), 0
        if group not in _GROUP_OWNER:
            return None, 0
        owner = int(index.rstrip("]") or 0)
        kind = _FIELD_KIND.get((_GROUP_OWNER[group], attribute))
        if kind is None:
            return _GROUP_TABLE[group], 0  # a field of the descriptor record
        if kind == _INDICES_16 and (kind, owner) not in self.sections:
            kind = _INDICES_32
        return kind, owner

    def _read_table(self) -> None:
        raw = self.map[:HEADER.itemsize]
        magic, version, count, layout, file_size, table_crc, header_crc = _HEADER.unpack(raw)
        if magic != MAGIC:
            raise self.error(None, 0, f"not a .snw file (magic {magic!r} at offset 0, "
                             f"expected {MAGIC!r})")
        if version != VERSION or layout != LAYOUT_HASH:
            raise self.error(None, 0, f"file has format version {version} layout "
                             f"{layout:#018x}; this reader reads version {VERSION} layout "
                             f"{LAYOUT_HASH:#018x} (convert the source again)")
        if zlib.crc32(raw[:36] + bytes(4) + raw[40:]) != header_crc:
            raise self.error(None, 0, "header checksum mismatch at offset 36 (header corrupt)")
        if file_size != self.size:
            raise self.error(None, 0, f"header says {file_size} bytes at offset 24, the file "
                             f"has {self.size} (truncated or extended)")
        table_end = _TABLE_AT + count * SECTION.itemsize
        if table_end > self.size:
            raise self.error(None, 0, f"section table of {count} entries at offset "
                             f"{_TABLE_AT} runs past the end of the file ({self.size} bytes)")
        table = self.map[_TABLE_AT:table_end]
        if zlib.crc32(table) != table_crc:
            raise self.error(None, 0, f"section table checksum mismatch (table at offset "
                             f"{_TABLE_AT} corrupt)")
        sections, itemsizes, end = self.sections, _ITEMSIZE, self.size
        for row, entry in enumerate(_ENTRY.iter_unpack(table)):
            kind, owner, offset, size, records, _ = entry
            itemsize = itemsizes.get(kind)
            if (itemsize is None or offset % ALIGN or offset < table_end or offset + size > end
                    or size != records * itemsize or (owner and kind in _ASSET_KINDS)
                    or (kind, owner) in sections):
                raise self.error(None, 0, self._entry_problem(row, entry, table_end))
            sections[kind, owner] = entry[2:]
        spans = sorted(entry[:2] for entry in sections.values())
        for (start, size), (after, _) in itertools.pairwise(spans):
            if start + size > after:
                raise self.error(None, 0, f"sections at offsets {start} and {after} overlap")

    def _entry_problem(self, row: int, entry: tuple[int, ...], table_end: int) -> str:
        kind, owner, offset, size, records, _ = entry
        where = f"section table entry {row} at offset {_TABLE_AT + row * SECTION.itemsize}"
        if kind not in _ITEMSIZE:
            return f"{where}: unknown section kind {kind}"
        name = Kind(kind).name.lower()
        if (kind, owner) in self.sections:
            return f"{where}: second {_section_name(kind, owner)} section"
        if owner and kind in _ASSET_KINDS:
            return f"{where}: {name} has owner {owner}, expected 0"
        if size != records * _ITEMSIZE[kind]:
            return f"{where}: {name} is {size} bytes for {records} records of {_ITEMSIZE[kind]}"
        return (f"{where}: {name} spans {offset}..{offset + size}, expected a {ALIGN}-aligned "
                f"span in {table_end}..{self.size}")

    def _check_owners(self) -> None:
        """Every required section is present, and no owner is past its table."""
        sections = self.sections
        meshes, skins, clips = (sections.get((_K[name], 0), (0, 0, -1))[2]
                                for name in ("MESHES", "SKINS", "CLIPS"))
        expected = len(_ASSET_KINDS) + meshes * (len(_OWNED[Owner.MESH]) - 1) + \
            skins * len(_OWNED[Owner.SKIN]) + clips * len(_OWNED[Owner.CLIP])
        limits = (1, meshes, skins, clips)  # by Owner: the asset-level kinds have owner 0
        if (len(sections) == expected and min(limits) >= 0
                and all(owner < limits[_GROUP_OF[kind]] for kind, owner in sections)
                and not any((_INDICES_32, i) in sections for i in range(meshes)
                            if (_INDICES_16, i) in sections)):
            # unique valid (kind, owner) pairs, at most one index kind per mesh, and as many
            # as the required ones: so every required section is present
            return
        self._explain_owners()

    def _explain_owners(self) -> None:
        """Raise the error naming the first missing, doubled or orphaned section."""
        sections = self.sections
        for kind in _ASSET_KINDS:
            if (kind, 0) not in sections:
                raise self.error(None, 0, f"missing the {Kind(kind).name.lower()} section")
        counts = {Owner.MESH: sections[_K["MESHES"], 0][2], Owner.SKIN: sections[_K["SKINS"], 0][2],
                  Owner.CLIP: sections[_K["CLIPS"], 0][2]}
        for kind, owner in sections:
            group = _GROUP_OF[kind]
            if group != Owner.ASSET and owner >= counts[group]:
                raise self.error(kind, owner, f"owner {owner}, but the file has "
                                 f"{counts[group]} {group.name.lower()} records")
        for group, kinds in _OWNED.items():
            for owner in range(counts[group]):
                for kind in kinds:
                    if kind in (_INDICES_16, _INDICES_32):
                        if ((_INDICES_16, owner) in sections) == ((_INDICES_32, owner) in sections):
                            raise self.error(None, 0, f"mesh {owner} needs exactly one of the "
                                             "mesh_indices_u16 / _u32 sections")
                    elif (kind, owner) not in sections:
                        raise self.error(None, 0, "missing the "
                                         f"{_section_name(kind, owner)} section")
        raise self.error(None, 0, "inconsistent section table")  # not reached by any known file

    def _verify(self) -> None:
        with memoryview(self.map) as whole:
            for (kind, owner), (offset, size, _, crc) in self.sections.items():
                if zlib.crc32(whole[offset:offset + size]) != crc:
                    raise self.error(kind, owner, "checksum mismatch (payload corrupt)")

    # ------------------------------------------------------------ views

    def view(self, kind: int, owner: int = 0) -> np.ndarray:
        """The read-only array of one section (checked by ``_read_table``)."""
        offset, _, count, _ = self.sections[kind, owner]
        dtype, shape = _VIEWS[kind]
        return np.ndarray((count, *shape), dtype, self.map, offset)

    def _bools(self, kind: int, owner: int = 0) -> np.ndarray:
        array = self.view(kind, owner)
        if len(array) and int(array.view(np.uint8).max()) > 1:
            raise self.error(kind, owner, "booleans must be bytes 0 or 1")
        return array

    def asset(self) -> Asset:
        offset, size = self.sections[_K["STRINGS"], 0][:2]
        self.strings = self.map[offset:offset + size]
        self.ascii = self.strings.decode("ascii") if self.strings.isascii() else None
        view, k = self.view, _K
        nodes = Nodes(self._text(k["NODE_NAMES"], 0), view(k["NODE_PARENTS"]),
                      view(k["NODE_LEVELS"]), view(k["NODE_TRANSLATION"]),
                      view(k["NODE_ROTATION"]), view(k["NODE_SCALE"]),
                      self._bools(k["NODE_IS_BONE"]))
        meshes = self.view(k["MESHES"])
        meshes = [self._mesh(i, meshes) for i in range(len(meshes))]
        skins = [self._skin(i, mesh, width)
                 for i, (mesh, width) in enumerate(self.view(k["SKINS"]).tolist())]
        clips = [self._clip(i, record) for i, record in enumerate(self.view(k["CLIPS"]).tolist())]
        asset = Asset(nodes, meshes, skins, clips, self._metadata())
        check_asset(asset)
        return asset

    def _text(self, kind: int, owner: int) -> list[str]:
        """The strings a section of string references names."""
        refs = self.view(kind, owner).tolist()
        if refs and max(start + length for start, length in refs) > len(self.strings):
            for row, ref in enumerate(refs):
                self._string(kind, owner, row, ref)  # raises, naming the string
        if self.ascii is not None:  # byte offsets are character offsets
            text = self.ascii
            return [text[start:start + length] for start, length in refs]
        return [self._string(kind, owner, row, ref) for row, ref in enumerate(refs)]

    def _string(self, kind: int, owner: int, row: int, ref: tuple[int, int]) -> str:
        start, length = ref
        if start + length > len(self.strings):
            raise self.error(kind, owner, f"string {row} spans {start}..{start + length}, past "
                             f"the {len(self.strings)}-byte string table")
        try:
            return self.strings[start:start + length].decode()
        except UnicodeDecodeError:
            raise self.error(kind, owner, f"string {row} is not UTF-8") from None

    def _mesh(self, i: int, table: np.ndarray) -> Mesh:
        view, k = self.view, _K
        indices = _INDICES_16 if (_INDICES_16, i) in self.sections else _INDICES_32
        return Mesh(
            name=self._string(k["MESHES"], 0, i, table["name"][i].tolist()),
            node=int(table["node"][i]),
            positions=view(k["MESH_POSITIONS"], i), normals=view(k["MESH_NORMALS"], i),
            uvs=view(k["MESH_UVS"], i), indices=view(indices, i),
            submeshes=view(k["MESH_SUBMESHES"], i), materials=self._text(k["MESH_MATERIALS"], i),
            corner_vertices=view(k["MESH_CORNER_VERTICES"], i),
            geometry_to_node=table["geometry_to_node"][i],
        )

    def _skin(self, i: int, mesh: int, width: int) -> Skin:
        view, k = self.view, _K
        if width not in INFLUENCES:
            raise self.error(k["SKINS"], 0, f"skins[{i}].influences: {width}, expected 4 or 8")
        joints, weights = view(k["SKIN_JOINTS"], i), view(k["SKIN_WEIGHTS"], i)
        for kind, array in ((k["SKIN_JOINTS"], joints), (k["SKIN_WEIGHTS"], weights)):
            if len(array) % width:
                raise self.error(kind, i, f"{len(array)} values are not whole vertices of "
                                 f"{width} influences")
        return Skin(mesh, joints.reshape(-1, width), weights.reshape(-1, width),
                    view(k["SKIN_BONES"], i), view(k["SKIN_INVERSE_BIND"], i))

    def _clip(self, i: int, record: tuple[Any, ...]) -> Clip:
        view, k = self.view, _K
        name, duration, sample_rate, source_fps, start_time = record
        return Clip(
            self._string(k["CLIPS"], 0, i, name), duration, sample_rate, source_fps, start_time,
            track_node=view(k["TRACK_NODE"], i), track_channel=view(k["TRACK_CHANNEL"], i),
            track_quantised=self._bools(k["TRACK_QUANTISED"], i),
            key_offset=view(k["KEY_OFFSET"], i), key_frames=view(k["KEY_FRAMES"], i),
            value_offset=view(k["VALUE_OFFSET"], i), float_values=view(k["FLOAT_VALUES"], i),
            quant_values=view(k["QUANT_VALUES"], i), track_range=view(k["TRACK_RANGE"], i),
        )

    def _metadata(self) -> dict[str, Any]:
        offset, size = self.sections[_K["METADATA"], 0][:2]
        try:
            metadata = json.loads(self.map[offset:offset + size].decode("utf-8"))
        except (ValueError, RecursionError) as error:  # UnicodeDecodeError is a ValueError
            raise self.error(_K["METADATA"], 0, f"expected a UTF-8 JSON object: {error}") \
                from None
        if not isinstance(metadata, dict):
            raise self.error(_K["METADATA"], 0, "expected a JSON object")
        if "source_to_engine" in metadata:
            try:
                matrix = np.array(metadata["source_to_engine"], dtype=np.float32)
            except (TypeError, ValueError):
                matrix = None
            if matrix is None or matrix.shape != (4, 4):
                raise self.error(_K["METADATA"], 0, "source_to_engine is not a 4x4 matrix")
            metadata["source_to_engine"] = matrix
        return metadata


def _section_name(kind: int, owner: int) -> str:
    name = Kind(kind).name.lower()
    return name if SPECS[Kind(kind)].owner == Owner.ASSET else f"{name}[{owner}]"
