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
import zlib
from collections.abc import Callable
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from .layout import (
    ALIGN,
    HEADER,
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

_KINDS = {int(kind): kind for kind in Kind}
_OWNER_TABLE = {Owner.MESH: Kind.MESHES, Owner.SKIN: Kind.SKINS, Owner.CLIP: Kind.CLIPS}
_MESH_KINDS = [k for k, s in SPECS.items() if s.owner == Owner.MESH]
_SKIN_KINDS = [k for k, s in SPECS.items() if s.owner == Owner.SKIN]
_CLIP_KINDS = [k for k, s in SPECS.items() if s.owner == Owner.CLIP]
_INDEX_KINDS = (Kind.MESH_INDICES_U16, Kind.MESH_INDICES_U32)
# kind -> (base dtype, base items per record, record shape) of its numpy view
_VIEWS = {kind: (spec.record.base, int(np.prod(spec.record.shape)), spec.record.shape)
          for kind, spec in SPECS.items()}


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

    ``verify=False`` skips the crc32 of the section payloads (the header and section table are
    always checked, and so is every index); the map stays open while any array is alive.
    """
    mapped = _MappedFile(Path(path), verify)
    try:
        return mapped.asset()
    except FieldError as error:
        kind, owner = mapped.field_sections.get(error.field, (None, 0))
        raise mapped.error(kind, owner, str(error)) from None


def read_sections(path: str | os.PathLike[str], *, verify: bool = True) -> list[SectionInfo]:
    """The checked section table of ``path`` (what ``sinewy asset info`` lists)."""
    mapped = _MappedFile(Path(path), verify)
    return [SectionInfo(kind, owner, *row) for (kind, owner), row in mapped.sections.items()]


class _MappedFile:
    """The map of one file and its checked section table."""

    def __init__(self, path: Path, verify: bool) -> None:
        self.path = path
        self.field_sections: dict[str, tuple[Kind, int]] = {}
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
        self.sections = self._read_table(verify)

    def error(self, kind: Kind | None, owner: int, message: str) -> AssetFormatError:
        if kind is None:
            return AssetFormatError(f"{self.path}: {message}")
        offset, size = self.sections[kind, owner][:2]
        name = kind.name.lower() + (f"[{owner}]" if SPECS[kind].owner != Owner.ASSET else "")
        return AssetFormatError(f"{self.path}: section {name} at offset {offset} "
                                f"({size} bytes): {message}")

    def _read_table(self, verify: bool) -> dict[tuple[Kind, int], tuple[int, int, int, int]]:
        raw = self.map[:HEADER.itemsize]
        header = np.frombuffer(raw, HEADER)[0]
        if header["magic"] != MAGIC:
            raise self.error(None, 0, f"not a .snw file (magic {bytes(header['magic'])!r} at "
                             f"offset 0, expected {MAGIC!r})")
        version, layout = int(header["version"]), int(header["layout_hash"])
        if version != VERSION or layout != LAYOUT_HASH:
            raise self.error(None, 0, f"file has format version {version} layout "
                             f"{layout:#018x}; this reader reads version {VERSION} layout "
                             f"{LAYOUT_HASH:#018x} (convert the source again)")
        unsummed = raw[:36] + bytes(4) + raw[40:]
        if zlib.crc32(unsummed) != int(header["header_crc"]):
            raise self.error(None, 0, "header checksum mismatch at offset 36 (header corrupt)")
        if int(header["file_size"]) != self.size:
            raise self.error(None, 0, f"header says {int(header['file_size'])} bytes at offset "
                             f"24, the file has {self.size} (truncated or extended)")
        count = int(header["section_count"])
        table_end = HEADER.itemsize + count * SECTION.itemsize
        if table_end > self.size:
            raise self.error(None, 0, f"section table of {count} entries at offset 48 runs "
                             f"past the end of the file ({self.size} bytes)")
        table = self.map[HEADER.itemsize:table_end]
        if zlib.crc32(table) != int(header["table_crc"]):
            raise self.error(None, 0, "section table checksum mismatch (table at offset 48 "
                             "corrupt)")
        sections: dict[tuple[Kind, int], tuple[int, int, int, int]] = {}
        spans = []
        for row, (kind_id, owner, offset, size, records, crc) in enumerate(
                np.frombuffer(table, SECTION).tolist()):
            entry = HEADER.itemsize + row * SECTION.itemsize
            where = f"section table entry {row} at offset {entry}"
            kind = _KINDS.get(kind_id)
            if kind is None:
                raise self.error(None, 0, f"{where}: unknown section kind {kind_id}")
            if (kind, owner) in sections:
                raise self.error(None, 0, f"{where}: second {kind.name.lower()}[{owner}] section")
            if SPECS[kind].owner == Owner.ASSET and owner != 0:
                raise self.error(None, 0, f"{where}: {kind.name.lower()} has owner {owner}, "
                                 "expected 0")
            if offset % ALIGN or offset < table_end or offset + size > self.size:
                raise self.error(None, 0, f"{where}: {kind.name.lower()} spans {offset}.."
                                 f"{offset + size}, expected a {ALIGN}-aligned span in "
                                 f"{table_end}..{self.size}")
            if size != records * SPECS[kind].record.itemsize:
                raise self.error(None, 0, f"{where}: {kind.name.lower()} is {size} bytes for "
                                 f"{records} records of {SPECS[kind].record.itemsize} bytes")
            sections[kind, owner] = (offset, size, records, crc)
            spans.append((offset, size))
        spans.sort()
        for (a, a_size), (b, _) in itertools.pairwise(spans):
            if a + a_size > b:
                raise self.error(None, 0, f"sections at offsets {a} and {b} overlap")
        self.sections = sections
        self._check_owners()
        if verify:
            with memoryview(self.map) as view:
                for (kind, owner), (offset, size, _, crc) in sections.items():
                    if zlib.crc32(view[offset:offset + size]) != crc:
                        raise self.error(kind, owner, "checksum mismatch (payload corrupt)")
        return sections

    def _check_owners(self) -> None:
        for kind in SPECS:
            if SPECS[kind].owner == Owner.ASSET and (kind, 0) not in self.sections:
                raise self.error(None, 0, f"missing the {kind.name.lower()} section")
        counts = {owner: self.sections[table, 0][2] for owner, table in _OWNER_TABLE.items()}
        for kind, owner in self.sections:
            table_owner = SPECS[kind].owner
            if table_owner != Owner.ASSET and owner >= counts[table_owner]:
                table = _OWNER_TABLE[table_owner].name.lower()
                raise self.error(kind, owner, f"owner {owner} but the file has "
                                 f"{counts[table_owner]} {table}")
        for owner, kinds in ((Owner.MESH, _MESH_KINDS), (Owner.SKIN, _SKIN_KINDS),
                             (Owner.CLIP, _CLIP_KINDS)):
            for index in range(counts[owner]):
                for kind in kinds:
                    if kind in _INDEX_KINDS:
                        present = sum((k, index) in self.sections for k in _INDEX_KINDS)
                        if present != 1:
                            raise self.error(None, 0, f"mesh {index} needs exactly one "
                                             f"indices section, has {present}")
                    elif (kind, index) not in self.sections:
                        raise self.error(None, 0, f"missing the {kind.name.lower()}[{index}] "
                                         "section")

    # ------------------------------------------------------------ views

    def view(self, kind: Kind, owner: int = 0, field: str = "") -> np.ndarray:
        offset, _, count, _ = self.sections[kind, owner]
        base, items, shape = _VIEWS[kind]
        array = np.frombuffer(self.map, base, count * items, offset)
        if shape:
            array = array.reshape(count, *shape)
        if base == np.bool_ and count and int(array.view(np.uint8).max()) > 1:
            raise self.error(kind, owner, "booleans must be bytes 0 or 1")
        if field:
            self.field_sections[field] = (kind, owner)
        return array

    def asset(self) -> Asset:
        strings = self.strings = bytes(self.view(Kind.STRINGS))
        text = self._decoder(strings)
        nodes = Nodes(
            names=text(Kind.NODE_NAMES, 0),
            **{SPECS[k].field: self.view(k, 0, f"nodes.{SPECS[k].field}") for k in (
                Kind.NODE_PARENTS, Kind.NODE_LEVELS, Kind.NODE_TRANSLATION, Kind.NODE_ROTATION,
                Kind.NODE_SCALE, Kind.NODE_IS_BONE)},
        )
        table = self.view(Kind.MESHES, 0, "meshes")
        meshes = [self._mesh(i, table, text) for i in range(len(table))]
        skins = [self._skin(i, record) for i, record in
                 enumerate(self.view(Kind.SKINS, 0, "skins").tolist())]
        clips = [self._clip(i, record, strings) for i, record in
                 enumerate(self.view(Kind.CLIPS, 0, "clips").tolist())]
        asset = Asset(nodes, meshes, skins, clips, self._metadata())
        check_asset(asset)
        return asset

    def _decoder(self, strings: bytes) -> Callable[[Kind, int], list[str]]:
        def text(kind: Kind, owner: int) -> list[str]:
            refs = self.view(kind, owner)
            if len(refs) and int((refs["offset"].astype(np.int64) + refs["length"]).max()) > \
                    len(strings):
                return [self._string(strings, a, n, kind, owner, i)
                        for i, (a, n) in enumerate(refs.tolist())]  # raises, naming the row
            try:
                return [strings[a:a + n].decode() for a, n in refs.tolist()]
            except UnicodeDecodeError:
                return [self._string(strings, a, n, kind, owner, i)
                        for i, (a, n) in enumerate(refs.tolist())]
        return text

    def _string(self, strings: bytes, start: int, length: int, kind: Kind, owner: int,
                row: int) -> str:
        if start + length > len(strings):
            raise self.error(kind, owner, f"string {row} spans {start}..{start + length}, past "
                             f"the {len(strings)}-byte string table")
        try:
            return strings[start:start + length].decode("utf-8")
        except UnicodeDecodeError:
            raise self.error(kind, owner, f"string {row} is not UTF-8") from None

    def _mesh(self, i: int, table: np.ndarray, text: Callable[[Kind, int], list[str]]) -> Mesh:
        where = f"meshes[{i}]"
        indices = Kind.MESH_INDICES_U16 if (Kind.MESH_INDICES_U16, i) in self.sections else \
            Kind.MESH_INDICES_U32
        start, length = table["name"][i].tolist()
        fields = {SPECS[k].field: self.view(k, i, f"{where}.{SPECS[k].field}") for k in (
            Kind.MESH_POSITIONS, Kind.MESH_NORMALS, Kind.MESH_UVS, indices, Kind.MESH_SUBMESHES,
            Kind.MESH_CORNER_VERTICES)}
        self.field_sections[f"{where}.node"] = (Kind.MESHES, 0)
        return Mesh(
            name=self._string(self.strings, start, length, Kind.MESHES, 0, i),
            node=int(table["node"][i]),
            materials=text(Kind.MESH_MATERIALS, i),
            geometry_to_node=table["geometry_to_node"][i],
            **fields,
        )

    def _skin(self, i: int, record: tuple[int]) -> Skin:
        where = f"skins[{i}]"
        self.field_sections[f"{where}.mesh"] = (Kind.SKINS, 0)
        return Skin(mesh=record[0], **{SPECS[k].field: self.view(k, i, f"{where}.{SPECS[k].field}")
                                       for k in _SKIN_KINDS})

    def _clip(self, i: int, record: tuple[Any, ...], strings: bytes) -> Clip:
        where = f"clips[{i}]"
        (start, length), duration, sample_rate, source_fps, start_time = record
        for name in ("", ".duration", ".sample_rate", ".source_fps", ".start_time"):
            self.field_sections[where + name] = (Kind.CLIPS, 0)
        return Clip(
            name=self._string(strings, start, length, Kind.CLIPS, 0, i),
            duration=duration, sample_rate=sample_rate, source_fps=source_fps,
            start_time=start_time,
            **{SPECS[k].field: self.view(k, i, f"{where}.{SPECS[k].field}") for k in _CLIP_KINDS},
        )

    def _metadata(self) -> dict[str, Any]:
        try:
            metadata = json.loads(bytes(self.view(Kind.METADATA)).decode("utf-8"))
        except (UnicodeDecodeError, ValueError) as error:
            raise self.error(Kind.METADATA, 0, f"expected a UTF-8 JSON object: {error}") from None
        if not isinstance(metadata, dict):
            raise self.error(Kind.METADATA, 0, "expected a JSON object")
        if "source_to_engine" in metadata:
            try:
                matrix = np.array(metadata["source_to_engine"], dtype=np.float32)
            except (TypeError, ValueError):
                matrix = None
            if matrix is None or matrix.shape != (4, 4):
                raise self.error(Kind.METADATA, 0, "source_to_engine is not a 4x4 matrix")
            metadata["source_to_engine"] = matrix
        return metadata
