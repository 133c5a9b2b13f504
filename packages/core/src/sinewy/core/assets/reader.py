"""``load_asset``: a ``.snw`` file as an ``Asset`` of read-only numpy views into one buffer.

The file is read once into an aligned buffer the asset owns, so nothing done to the file later
(truncated, overwritten in place, replaced) can reach the loaded arrays. Every header field,
offset, size and count is checked before a view is made (``table.py``), the text all string
references decode is bounded by the file's size, and the loaded asset goes through the same
cross-reference and value checks as the writer's input, so a bad file raises
``AssetFormatError`` (naming the file, the section, its offset and what was expected) and never
gives a view past the end of the buffer, an index past the end of an array or a NaN.
"""

from __future__ import annotations

import io
import json
import os
import stat
from operator import add
from typing import Any, NamedTuple

import numpy as np

from .layout import ALIGN, HEADER, INFLUENCES, SPECS, STR_REF, Kind, Owner
from .model import Asset, AssetFormatError, Clip, Mesh, Nodes, Skin
from .table import SectionTable
from .validate import (
    METADATA_DEPTH,
    FieldError,
    check_asset,
    check_metadata,
    finite_float,
    source_to_engine_matrix,
)

# The text all string references of a file decode, together (a name referenced twice counts
# twice), is at most the file's size plus this: a file cannot make the reader build more text
# than it holds by pointing many references at one long string.
TEXT_SLACK = 1 << 20

# kind -> (dtype, record shape) of its numpy view: an array of shape (count, *record shape);
# string references as (count, 2) uint32 (offset, length)
_VIEWS = {int(kind): (spec.record.base, spec.record.shape) if spec.record != STR_REF else
          (np.dtype("<u4"), (2,)) for kind, spec in SPECS.items()}
_FIELD_KIND = {(spec.owner, spec.field): int(kind) for kind, spec in SPECS.items()
               if spec.field and kind != Kind.MESH_INDICES_U32}
_GROUP_OWNER = {"meshes": Owner.MESH, "skins": Owner.SKIN, "clips": Owner.CLIP}
_GROUP_TABLE = {"meshes": int(Kind.MESHES), "skins": int(Kind.SKINS), "clips": int(Kind.CLIPS)}
_OPEN_FLAGS = os.O_RDONLY | getattr(os, "O_BINARY", 0) | getattr(os, "O_NONBLOCK", 0)
_NAMES, _IS_BONE, _MESHES, _SKINS, _CLIPS, _METADATA = (int(kind) for kind in (
    Kind.NODE_NAMES, Kind.NODE_IS_BONE, Kind.MESHES, Kind.SKINS, Kind.CLIPS, Kind.METADATA))
_MATERIALS, _JOINTS, _WEIGHTS, _QUANTISED = (int(kind) for kind in (
    Kind.MESH_MATERIALS, Kind.SKIN_JOINTS, Kind.SKIN_WEIGHTS, Kind.TRACK_QUANTISED))
# In the checked table (sorted by owner, then kind) the asset-level sections are the first rows
# and each mesh's, skin's and clip's sections are consecutive rows from its first kind on, in
# the order ``asset()`` unpacks them.
_MESH_FIRST, _SKIN_FIRST, _CLIP_FIRST = (int(kind) for kind in (
    Kind.MESH_POSITIONS, Kind.SKIN_JOINTS, Kind.TRACK_NODE))
assert [k for k, spec in sorted(SPECS.items()) if spec.owner == Owner.ASSET] == [
    Kind.STRINGS, Kind.METADATA, Kind.NODE_NAMES, Kind.NODE_PARENTS, Kind.NODE_LEVELS,
    Kind.NODE_TRANSLATION, Kind.NODE_ROTATION, Kind.NODE_SCALE, Kind.NODE_IS_BONE, Kind.MESHES,
    Kind.SKINS, Kind.CLIPS]
assert [SPECS[k].field for k in sorted(SPECS) if SPECS[k].owner != Owner.ASSET
        and k != Kind.MESH_INDICES_U32] == [
    "positions", "normals", "uvs", "indices", "submeshes", "materials", "corner_vertices",
    "joints", "weights", "bones", "inverse_bind", "track_node", "track_channel",
    "track_quantised", "key_offset", "key_frames", "value_offset", "float_values",
    "quant_values", "track_range"]


def _not_json(constant: str) -> float:
    raise FieldError("metadata", f"{constant} is not a finite number (nor JSON)")


class SectionInfo(NamedTuple):
    """One row of the section table."""

    kind: Kind
    owner: int
    offset: int
    size: int
    count: int
    crc32: int


def load_asset(path: str | os.PathLike[str], *, verify: bool = True) -> Asset:
    """Read ``path`` and return its asset; arrays are read-only views of one buffer holding
    the file's bytes, which stays alive while any of them is.

    ``verify=False`` skips the crc32 of the section payloads (the header and the section table
    are always checked, and so is every index and value).
    """
    reader = _Reader(os.fspath(path), verify)
    try:
        return reader.asset()
    except FieldError as error:
        kind, owner = reader.section_of(error.field)
        raise reader.table.error(kind, owner, str(error)) from None


def read_sections(path: str | os.PathLike[str], *, verify: bool = True) -> list[SectionInfo]:
    """The checked section table of ``path`` in file order (what ``sinewy asset info`` lists)."""
    table = _Reader(os.fspath(path), verify).table
    return [SectionInfo(Kind(kind), *rest) for kind, *rest in table.sections()]


def _read_file(path: str) -> np.ndarray:
    """The bytes of a regular file of at least a header's length, read into one read-only
    ``ALIGN``-aligned buffer of its own."""
    try:
        fd = os.open(path, _OPEN_FLAGS)  # non-blocking: a FIFO is refused, not waited on
        try:
            info = os.fstat(fd)
            if not stat.S_ISREG(info.st_mode):
                raise AssetFormatError(f"{path}: cannot read: not a regular file")
            size = info.st_size
            if size < HEADER.itemsize:
                raise AssetFormatError(f"{path}: file is {size} bytes, shorter than "
                                       f"the {HEADER.itemsize}-byte header")
            whole = np.empty(size + ALIGN, np.uint8)
            skip = -whole.__array_interface__["data"][0] % ALIGN
            done = _read_into(fd, whole[skip:skip + size])
        finally:
            os.close(fd)
    except OSError as error:
        raise AssetFormatError(f"{path}: cannot read: {error.strerror or error}") from None
    if done != size:
        raise AssetFormatError(f"{path}: cannot read: read {done} of {size} bytes (the file "
                               "changed while being read)")
    whole.flags.writeable = False  # the views' base: read-only as well
    return whole[skip:skip + size]


def _read_into(fd: int, data: np.ndarray) -> int:
    """Bytes read from ``fd`` into ``data``, until it is full or the file ends."""
    done = 0
    with io.FileIO(fd, closefd=False) as file, memoryview(data) as view:
        while done < len(view):
            got = file.readinto(view[done:])
            if not got:
                break
            done += got
    return done


class _Reader:
    """One file read into a buffer, its checked section table and the views that make its
    asset."""

    def __init__(self, path: str, verify: bool) -> None:
        self.path = path
        self.data = _read_file(path)
        self.bytes = memoryview(self.data)  # views made from it cost half those of the array
        self.table = SectionTable(path, self.bytes)
        if verify:
            self.table.verify(self.bytes)
        self.text_limit = self.text_left = len(self.data) + TEXT_SLACK

    def section_of(self, field: str) -> tuple[int | None, int]:
        """The section holding a model field path such as ``meshes[0].indices``."""
        head, _, attribute = field.partition(".")
        group, _, index = head.partition("[")
        if group == "metadata":
            return _METADATA, 0
        if group == "nodes":
            return _FIELD_KIND.get((Owner.ASSET, attribute)), 0
        if group not in _GROUP_OWNER:
            return None, 0
        kind = _FIELD_KIND.get((_GROUP_OWNER[group], attribute))
        if kind is None:
            return _GROUP_TABLE[group], 0  # a field of the descriptor record
        return kind, int(index.rstrip("]") or 0)

    def asset(self) -> Asset:
        table, rows, data = self.table, self.table.rows, self.bytes
        views = []  # of every section, in table order
        for kind, count, offset in zip(table.kinds, table.counts, table.offsets, strict=True):
            dtype, shape = _VIEWS[kind]
            views.append(np.ndarray((count, *shape), dtype, data, offset))
        strings, metadata, names, parents, levels, translation, rotation, scale, is_bone, \
            meshes, skins, clips = views[:12]
        self.strings = strings.tobytes()
        self.ascii = self.strings.decode("ascii") if self.strings.isascii() else None
        nodes = Nodes(self._text(names, _NAMES, 0), parents, levels, translation, rotation,
                      scale, self._bools(is_bone, _IS_BONE, 0))
        meshes = [self._mesh(i, name, node, matrix, views, rows[_MESH_FIRST, i])
                  for i, ((name, node, _, _), matrix) in enumerate(zip(
                      meshes.tolist(), meshes["geometry_to_node"], strict=True))]
        skins = [self._skin(i, mesh, width, views, rows[_SKIN_FIRST, i])
                 for i, (mesh, width) in enumerate(skins.tolist())]
        clips = [self._clip(i, record, views, rows[_CLIP_FIRST, i])
                 for i, record in enumerate(clips.tolist())]
        asset = Asset(nodes, meshes, skins, clips, self._metadata(metadata))
        check_asset(asset)
        return asset

    def _bools(self, array: np.ndarray, kind: int, owner: int) -> np.ndarray:
        if len(array) and np.maximum.reduce(array.view(np.uint8)) > 1:
            raise self.table.error(kind, owner, "booleans must be bytes 0 or 1")
        return array

    def _spend(self, length: int, kind: int, owner: int) -> None:
        """Count ``length`` bytes of text against the file's limit before decoding them."""
        self.text_left -= length
        if self.text_left < 0:
            raise self.table.error(kind, owner, f"string references decode more than "
                                   f"{self.text_limit} bytes of text, the limit for a "
                                   f"{len(self.data)}-byte file (its size + 1 MiB)")

    def _text(self, refs: np.ndarray, kind: int, owner: int) -> list[str]:
        """The strings of (n, 2) uint32 string references."""
        flat = refs.ravel().tolist()
        starts, lengths = flat[0::2], flat[1::2]
        self._spend(sum(lengths), kind, owner)
        ends = list(map(add, starts, lengths))
        if self.ascii is None or (ends and max(ends) > len(self.strings)):
            return [self._string(kind, owner, i, ref)  # raises at a bad one, naming it
                    for i, ref in enumerate(zip(starts, lengths, strict=True))]
        text = self.ascii  # byte offsets are character offsets
        return [text[start:end] for start, end in zip(starts, ends, strict=True)]

    def _name(self, kind: int, row: int, ref: tuple[int, int]) -> str:
        """The name of record ``row`` of a descriptor section."""
        self._spend(ref[1], kind, 0)
        return self._string(kind, 0, row, ref)

    def _string(self, kind: int, owner: int, row: int, ref: tuple[int, int]) -> str:
        start, length = ref
        if start + length > len(self.strings):
            raise self.table.error(kind, owner, f"string {row} spans {start}..{start + length}, "
                                   f"past the {len(self.strings)}-byte string table")
        try:
            return self.strings[start:start + length].decode()
        except UnicodeDecodeError:
            raise self.table.error(kind, owner, f"string {row} is not UTF-8") from None

    def _mesh(self, i: int, name: tuple[int, int], node: int, matrix: np.ndarray,
              views: list[np.ndarray], first: int) -> Mesh:
        positions, normals, uvs, indices, submeshes, materials, corners = views[first:first + 7]
        return Mesh(self._name(_MESHES, i, name), node, positions, normals, uvs, indices,
                    submeshes, self._text(materials, _MATERIALS, i), corners, matrix)

    def _skin(self, i: int, mesh: int, width: int, views: list[np.ndarray], first: int) -> Skin:
        if width not in INFLUENCES:
            raise self.table.error(_SKINS, 0, f"skins[{i}].influences: {width}, expected 4 or 8")
        joints, weights, bones, inverse_bind = views[first:first + 4]
        for kind, array in ((_JOINTS, joints), (_WEIGHTS, weights)):
            if len(array) % width:
                raise self.table.error(kind, i, f"{len(array)} values are not whole vertices "
                                       f"of {width} influences")
        return Skin(mesh, joints.reshape(-1, width), weights.reshape(-1, width), bones,
                    inverse_bind)

    def _clip(self, i: int, record: tuple[Any, ...], views: list[np.ndarray],
              first: int) -> Clip:
        name, duration, sample_rate, source_fps, start_time = record
        node, channel, quantised, key_offset, key_frames, value_offset, floats, quants, ranges = \
            views[first:first + 9]
        return Clip(self._name(_CLIPS, i, name), duration, sample_rate, source_fps,
                    start_time, node, channel, self._bools(quantised, _QUANTISED, i), key_offset,
                    key_frames, value_offset, floats, quants, ranges)

    def _metadata(self, data: np.ndarray) -> dict[str, Any]:
        table, text = self.table, data.tobytes()
        try:  # every float finite as it is parsed; NaN and Infinity are not JSON
            metadata = json.loads(text.decode("utf-8"), parse_float=finite_float,
                                  parse_constant=_not_json)
        except RecursionError:  # nested far deeper than METADATA_DEPTH
            raise FieldError("metadata", f"nested deeper than {METADATA_DEPTH} levels") from None
        except FieldError:
            raise
        except ValueError as error:  # UnicodeDecodeError is a ValueError
            raise table.error(_METADATA, 0, f"expected a UTF-8 JSON object: {error}") from None
        if not isinstance(metadata, dict):
            raise table.error(_METADATA, 0, "expected a JSON object")
        if text.count(b"[") + text.count(b"{") > METADATA_DEPTH:  # else it cannot be deeper
            check_metadata(metadata)
        if "source_to_engine" in metadata:
            metadata["source_to_engine"] = source_to_engine_matrix(metadata["source_to_engine"])
        return metadata
