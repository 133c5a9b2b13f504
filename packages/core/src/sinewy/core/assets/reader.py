"""``load_asset``: a ``.snw`` file as an ``Asset`` of read-only numpy views into its memory map.

Every header field, offset, size and count is checked before a view is made (``table.py``),
and the loaded asset goes through the same cross-reference checks as the writer's input, so a
bad file raises ``AssetFormatError`` (naming the file, the section, its offset and what was
expected) and never gives a view past the end of the map or an index past the end of an array.
"""

from __future__ import annotations

import json
import mmap
import os
import stat
from operator import add
from typing import Any, NamedTuple

import numpy as np

from .layout import (
    HEADER,
    INFLUENCES,
    MESH_CORNER_MAP,
    MESH_FLAGS,
    MESH_SKIN_TO_NODE,
    SPECS,
    STR_REF,
    Kind,
    Owner,
)
from .model import (
    Asset,
    AssetFormatError,
    Clip,
    ImageData,
    MaterialData,
    Mesh,
    MorphTargets,
    Nodes,
    Skin,
)
from .table import SectionTable
from .validate import FieldError, check_asset

# kind -> (dtype, record shape) of its numpy view: an array of shape (count, *record shape);
# string references as (count, 2) uint32 (offset, length)
_VIEWS = {int(kind): (spec.record.base, spec.record.shape) if spec.record != STR_REF else
          (np.dtype("<u4"), (2,)) for kind, spec in SPECS.items()}
_FIELD_KIND = {(spec.owner, spec.field): int(kind) for kind, spec in SPECS.items()
               if spec.field and kind != Kind.MESH_INDICES_U32}
# fields checked by name that share a section with another field
_FIELD_KIND |= {(Owner.MESH, f"morph_targets.{name}"): int(kind) for name, kind in (
    ("channel_names", Kind.BLEND_CHANNELS), ("channel_weights", Kind.BLEND_CHANNELS),
    ("shape_names", Kind.BLEND_SHAPES), ("shape_weights", Kind.BLEND_SHAPES))}
_GROUP_OWNER = {"meshes": Owner.MESH, "skins": Owner.SKIN, "clips": Owner.CLIP}
_GROUP_TABLE = {"meshes": int(Kind.MESHES), "skins": int(Kind.SKINS), "clips": int(Kind.CLIPS),
                "materials": int(Kind.MATERIALS), "images": int(Kind.IMAGES)}
_OPEN_FLAGS = os.O_RDONLY | getattr(os, "O_BINARY", 0) | getattr(os, "O_NONBLOCK", 0)
_NAMES, _IS_BONE, _MESHES, _SKINS, _CLIPS, _METADATA = (int(kind) for kind in (
    Kind.NODE_NAMES, Kind.NODE_IS_BONE, Kind.MESHES, Kind.SKINS, Kind.CLIPS, Kind.METADATA))
_MATERIALS, _JOINTS, _WEIGHTS, _QUANTISED = (int(kind) for kind in (
    Kind.MESH_MATERIALS, Kind.SKIN_JOINTS, Kind.SKIN_WEIGHTS, Kind.TRACK_QUANTISED))
_MATERIAL_TABLE, _IMAGES, _CHANNELS, _SHAPES = (int(kind) for kind in (
    Kind.MATERIALS, Kind.IMAGES, Kind.BLEND_CHANNELS, Kind.BLEND_SHAPES))
# In the checked table (sorted by owner, then kind) the asset-level sections are the first rows
# and each mesh's, skin's and clip's sections are runs of consecutive rows, each run from its
# first kind on, in the order ``asset()`` unpacks them.
_ASSET_EXTRA, _MESH_FIRST, _MESH_IDS, _MESH_BLEND, _SKIN_FIRST, _CLIP_FIRST, _CLIP_WEIGHTS = (
    int(kind) for kind in (Kind.MATERIALS, Kind.MESH_POSITIONS, Kind.MESH_MATERIAL_IDS,
                           Kind.BLEND_CHANNELS, Kind.SKIN_JOINTS, Kind.TRACK_NODE,
                           Kind.WEIGHT_CHANNEL))
assert [k for k, spec in sorted(SPECS.items()) if spec.owner == Owner.ASSET] == [
    Kind.STRINGS, Kind.METADATA, Kind.NODE_NAMES, Kind.NODE_PARENTS, Kind.NODE_LEVELS,
    Kind.NODE_TRANSLATION, Kind.NODE_ROTATION, Kind.NODE_SCALE, Kind.NODE_IS_BONE, Kind.MESHES,
    Kind.SKINS, Kind.CLIPS, Kind.MATERIALS, Kind.IMAGES, Kind.IMAGE_DATA]
assert [SPECS[k].field for k in sorted(SPECS) if SPECS[k].owner != Owner.ASSET
        and k != Kind.MESH_INDICES_U32] == [
    "positions", "normals_oct16", "uvs_unorm16", "indices", "submeshes", "materials",
    "corner_vertices", "joints", "weights_unorm16", "bones", "inverse_bind", "track_node",
    "track_channel", "track_quantised", "key_offset", "key_frames", "value_offset",
    "float_values", "quant_values", "track_range", "material_ids",
    "morph_targets.channel_shapes", "morph_targets.shape_ranges", "morph_targets.vertices",
    "morph_targets.position_deltas", "morph_targets.normal_deltas", "weight_channel",
    "weight_key_offset", "weight_key_frames", "weight_values"]
assert max(k for k in SPECS if SPECS[k].owner == Owner.ASSET and k < _MESH_FIRST) < _MESH_FIRST


def _refs(records: np.ndarray) -> np.ndarray:
    """The ``name`` string references of records as (n, 2) uint32."""
    return np.stack([records["name"]["offset"], records["name"]["length"]], axis=-1)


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


def _map_file(path: str) -> tuple[mmap.mmap, int]:
    """The read-only map of a regular file of at least a header's length, and its length."""
    try:
        fd = os.open(path, _OPEN_FLAGS)  # non-blocking: a FIFO is refused, not waited on
        try:
            info = os.fstat(fd)
            if not stat.S_ISREG(info.st_mode):
                raise AssetFormatError(f"{path}: cannot read: not a regular file")
            if info.st_size < HEADER.itemsize:
                raise AssetFormatError(f"{path}: file is {info.st_size} bytes, shorter than "
                                       f"the {HEADER.itemsize}-byte header")
            return mmap.mmap(fd, 0, access=mmap.ACCESS_READ), info.st_size
        finally:
            os.close(fd)
    except OSError as error:
        raise AssetFormatError(f"{path}: cannot read: {error.strerror or error}") from None


class _Reader:
    """One mapped file, its checked section table and the views that make its asset."""

    def __init__(self, path: str, verify: bool) -> None:
        self.path = path
        self.map, size = _map_file(path)
        self.table = SectionTable(path, self.map, size)
        if verify:
            self.table.verify(self.map)

    def section_of(self, field: str) -> tuple[int | None, int]:
        """The section holding a model field path such as ``meshes[0].indices``."""
        head, _, attribute = field.partition(".")
        group, _, index = head.partition("[")
        if group == "nodes":
            return _FIELD_KIND.get((Owner.ASSET, attribute)), 0
        if group in ("materials", "images"):
            return (int(Kind.IMAGE_DATA) if attribute == "data" else _GROUP_TABLE[group]), 0
        if group not in _GROUP_OWNER:
            return None, 0
        kind = _FIELD_KIND.get((_GROUP_OWNER[group], attribute))
        if kind is None:
            return _GROUP_TABLE[group], 0  # a field of the descriptor record
        return kind, int(index.rstrip("]") or 0)

    def asset(self) -> Asset:
        table, rows, data = self.table, self.table.rows, self.map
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
        meshes = [self._mesh(i, record, views, rows)
                  for i, record in enumerate(zip(meshes.tolist(), meshes["geometry_to_node"],
                                                 meshes["uv_range"], meshes["skin_to_node"],
                                                 strict=True))]
        skins = [self._skin(i, mesh, width, views, rows[_SKIN_FIRST, i])
                 for i, (mesh, width) in enumerate(skins.tolist())]
        clips = [self._clip(i, record, views, rows[_CLIP_FIRST, i], rows[_CLIP_WEIGHTS, i])
                 for i, record in enumerate(clips.tolist())]
        first = rows[_ASSET_EXTRA, 0]
        materials, images = self._materials(*views[first:first + 3])
        asset = Asset(nodes, meshes, skins, clips, self._metadata(metadata), materials, images)
        check_asset(asset)
        return asset

    def _bools(self, array: np.ndarray, kind: int, owner: int) -> np.ndarray:
        if len(array) and np.maximum.reduce(array.view(np.uint8)) > 1:
            raise self.table.error(kind, owner, "booleans must be bytes 0 or 1")
        return array

    def _text(self, refs: np.ndarray, kind: int, owner: int) -> list[str]:
        """The strings of (n, 2) uint32 string references."""
        flat = refs.ravel().tolist()
        starts = flat[0::2]
        ends = list(map(add, starts, flat[1::2]))
        if ends and max(ends) > len(self.strings):
            for i, (start, end) in enumerate(zip(starts, ends, strict=True)):
                self._string(kind, owner, i, (start, end - start))  # raises, naming the string
        if self.ascii is not None:  # byte offsets are character offsets
            text = self.ascii
            return [text[start:end] for start, end in zip(starts, ends, strict=True)]
        return [self._string(kind, owner, i, (start, end - start))
                for i, (start, end) in enumerate(zip(starts, ends, strict=True))]

    def _string(self, kind: int, owner: int, row: int, ref: tuple[int, int]) -> str:
        start, length = ref
        if start + length > len(self.strings):
            raise self.table.error(kind, owner, f"string {row} spans {start}..{start + length}, "
                                   f"past the {len(self.strings)}-byte string table")
        try:
            return self.strings[start:start + length].decode()
        except UnicodeDecodeError:
            raise self.table.error(kind, owner, f"string {row} is not UTF-8") from None

    def _mesh(self, i: int, record: tuple[Any, ...], views: list[np.ndarray],
              rows: dict[tuple[int, int], int]) -> Mesh:
        (name, node, flags, *_), matrix, uv_range, skin_to_node = record
        if flags & ~MESH_FLAGS:
            raise self.table.error(_MESHES, 0, f"meshes[{i}].flags: {flags:#x}, expected bits "
                                   f"of {MESH_FLAGS:#x}")
        first = rows[_MESH_FIRST, i]
        positions, normals, uvs, indices, submeshes, materials, corners = views[first:first + 7]
        if not flags & MESH_CORNER_MAP:
            if len(corners):
                raise self.table.error(int(Kind.MESH_CORNER_VERTICES), i, f"{len(corners)} "
                                       "corners, but the mesh record says none are stored")
            corners = None
        mesh = Mesh(self._string(_MESHES, 0, i, name), node, positions, None, None, indices,
                    submeshes, self._text(materials, _MATERIALS, i), corners, matrix,
                    views[rows[_MESH_IDS, i]],
                    skin_to_node if flags & MESH_SKIN_TO_NODE else None,
                    self._morph_targets(i, views, rows[_MESH_BLEND, i]))
        mesh.normals_oct16 = normals
        mesh.uvs_unorm16, mesh.uv_range = uvs, uv_range
        return mesh

    def _morph_targets(self, i: int, views: list[np.ndarray], first: int) -> MorphTargets | None:
        channels, shapes, vertices, positions, normals = views[first:first + 5]
        if not len(channels) and not len(shapes) and not len(vertices):
            return None
        return MorphTargets(
            self._text(_refs(channels), _CHANNELS, i),
            np.stack([channels["first_shape"], channels["shape_count"]], axis=-1),
            channels["weight"], self._text(_refs(shapes), _SHAPES, i), shapes["full_weight"],
            np.stack([shapes["first"], shapes["count"]], axis=-1), vertices, positions, normals)

    def _materials(self, materials: np.ndarray, images: np.ndarray, data: np.ndarray
                   ) -> tuple[list[MaterialData], list[ImageData]]:
        if not len(materials) and not len(images):
            return [], []
        names = self._text(_refs(materials), _MATERIAL_TABLE, 0)
        made = [MaterialData(name, base, emissive, metallic, roughness, texture)
                for name, base, emissive, metallic, roughness, texture in zip(
                    names, materials["base_color"], materials["emissive"],
                    materials["metallic"].tolist(), materials["roughness"].tolist(),
                    materials["base_color_texture"].tolist(), strict=True)]
        image_names = self._text(_refs(images), _IMAGES, 0)
        pictures = []
        for i, (name, width, height, start, size) in enumerate(zip(
                image_names, images["width"].tolist(), images["height"].tolist(),
                images["offset"].tolist(), images["size"].tolist(), strict=True)):
            if start + size > len(data):
                raise self.table.error(_IMAGES, 0, f"images[{i}]: bytes {start}..{start + size}"
                                       f" lie past the {len(data)} bytes of image_data")
            pictures.append(ImageData(name, data[start:start + size], width, height))
        return made, pictures

    def _skin(self, i: int, mesh: int, width: int, views: list[np.ndarray], first: int) -> Skin:
        if width not in INFLUENCES:
            raise self.table.error(_SKINS, 0, f"skins[{i}].influences: {width}, expected 4 or 8")
        joints, weights, bones, inverse_bind = views[first:first + 4]
        for kind, array in ((_JOINTS, joints), (_WEIGHTS, weights)):
            if len(array) % width:
                raise self.table.error(kind, i, f"{len(array)} values are not whole vertices "
                                       f"of {width} influences")
        skin = Skin(mesh, joints.reshape(-1, width), None, bones, inverse_bind)
        skin.weights_unorm16 = weights.reshape(-1, width)
        return skin

    def _clip(self, i: int, record: tuple[Any, ...], views: list[np.ndarray],
              first: int, weights: int) -> Clip:
        name, duration, sample_rate, source_fps, start_time = record
        node, channel, quantised, key_offset, key_frames, value_offset, floats, quants, ranges = \
            views[first:first + 9]
        return Clip(self._string(_CLIPS, 0, i, name), duration, sample_rate, source_fps,
                    start_time, node, channel, self._bools(quantised, _QUANTISED, i), key_offset,
                    key_frames, value_offset, floats, quants, ranges, *views[weights:weights + 4])

    def _metadata(self, data: np.ndarray) -> dict[str, Any]:
        table = self.table
        try:
            metadata = json.loads(data.tobytes().decode("utf-8"))
        except (ValueError, RecursionError) as error:  # UnicodeDecodeError is a ValueError
            raise table.error(_METADATA, 0, f"expected a UTF-8 JSON object: {error}") from None
        if not isinstance(metadata, dict):
            raise table.error(_METADATA, 0, "expected a JSON object")
        if "source_to_engine" in metadata:
            try:
                matrix = np.array(metadata["source_to_engine"], dtype=np.float32)
            except (TypeError, ValueError):
                matrix = None
            if matrix is None or matrix.shape != (4, 4):
                raise table.error(_METADATA, 0, "source_to_engine is not a 4x4 matrix")
            metadata["source_to_engine"] = matrix
        return metadata

