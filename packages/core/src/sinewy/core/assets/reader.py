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

from .clipcodec import key_count
from .layout import (
    ALIGN,
    HEADER,
    INFLUENCES,
    MATERIAL_RECORD,
    MESH_CORNER_MAP,
    MESH_FLAGS,
    MESH_SKIN_TO_NODE,
    OPTIONAL_VERTEX_KINDS,
    SPECS,
    STR_REF,
    Kind,
    Owner,
)
from .model import (
    Asset,
    AssetFormatError,
    Clip,
    CollisionMesh,
    ImageData,
    MaterialData,
    Mesh,
    MorphTargets,
    Nodes,
    Skin,
)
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
# The keys all clips decode, together, are at most one per byte of the file plus this: a key
# stored in no bits (every frame keyed, all residual widths 0) still decodes to 16 bytes and
# takes some 200 while decoding, so a file cannot make clips far larger than itself.
KEY_SLACK = 1 << 20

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
_MATERIALS, _JOINTS, _WEIGHTS = (int(kind) for kind in (
    Kind.MESH_MATERIALS, Kind.SKIN_JOINTS, Kind.SKIN_WEIGHTS))
#: The material record's fields that are ``MaterialData`` fields (all but name and reserved).
MATERIAL_FIELDS = [name for name in MATERIAL_RECORD.names if name not in ("name", "reserved")]
_MATERIAL_SCALARS = [name for name in MATERIAL_FIELDS if MATERIAL_RECORD[name].shape == ()]
_MATERIAL_TABLE, _IMAGES, _CHANNELS, _SHAPES = (int(kind) for kind in (
    Kind.MATERIALS, Kind.IMAGES, Kind.BLEND_CHANNELS, Kind.BLEND_SHAPES))
_COLLISION = int(Kind.COLLISION_MESHES)
_COLLISION_PARTS = {"vertex": int(Kind.COLLISION_POSITIONS),
                    "triangle": int(Kind.COLLISION_TRIANGLES), "node": int(Kind.BVH_NODES)}
# In the checked table (sorted by owner, then kind) the asset-level sections are the first rows
# and each mesh's, skin's and clip's sections are runs of consecutive rows, each run from its
# first kind on, in the order ``asset()`` unpacks them.
_ASSET_EXTRA, _MESH_FIRST, _MESH_IDS, _MESH_BLEND, _SKIN_FIRST, _CLIP_FIRST, _CLIP_WEIGHTS = (
    int(kind) for kind in (Kind.MATERIALS, Kind.MESH_POSITIONS, Kind.MESH_MATERIAL_IDS,
                           Kind.BLEND_CHANNELS, Kind.SKIN_JOINTS, Kind.CLIP_TRACKS,
                           Kind.WEIGHT_CHANNEL))
_CLIP_EVENTS = int(Kind.CLIP_EVENT_NAMES)
_MESH_OPTIONAL = [(int(kind), SPECS[kind].field) for kind in OPTIONAL_VERTEX_KINDS]
assert [k for k, spec in sorted(SPECS.items()) if spec.owner == Owner.ASSET] == [
    Kind.STRINGS, Kind.METADATA, Kind.NODE_NAMES, Kind.NODE_PARENTS, Kind.NODE_LEVELS,
    Kind.NODE_TRANSLATION, Kind.NODE_ROTATION, Kind.NODE_SCALE, Kind.NODE_IS_BONE, Kind.MESHES,
    Kind.SKINS, Kind.CLIPS, Kind.MATERIALS, Kind.IMAGES, Kind.IMAGE_DATA, Kind.COLLISION_MESHES,
    Kind.COLLISION_POSITIONS, Kind.COLLISION_TRIANGLES, Kind.BVH_NODES]
assert [SPECS[k].field for k in sorted(SPECS) if SPECS[k].owner != Owner.ASSET
        and k != Kind.MESH_INDICES_U32] == [
    "positions", "normals_oct16", "uvs_unorm16", "indices", "submeshes", "materials",
    "corner_vertices", "joints", "weights_unorm16", "bones", "inverse_bind", "material_ids",
    "morph_targets.channel_shapes", "morph_targets.shape_ranges", "morph_targets.vertices",
    "morph_targets.position_deltas", "morph_targets.normal_deltas", "weight_channel",
    "weight_key_offset", "weight_key_frames", "weight_values", "tracks", "widths", "bits",
    "tangents", "uvs1", "colors", "event_names", "event_times"]
assert max(k for k in SPECS if SPECS[k].owner == Owner.ASSET and k < _MESH_FIRST) < _MESH_FIRST


def _refs(records: np.ndarray) -> np.ndarray:
    """The ``name`` string references of records as (n, 2) uint32."""
    return np.stack([records["name"]["offset"], records["name"]["length"]], axis=-1)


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
        if group == "collision_meshes":
            return _FIELD_KIND.get((Owner.ASSET, f"{group}.{attribute}"), _COLLISION), 0
        if group in ("materials", "images"):
            return (int(Kind.IMAGE_DATA) if attribute == "data" else _GROUP_TABLE[group]), 0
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
        meshes = [self._mesh(i, record, views, rows)
                  for i, record in enumerate(zip(meshes.tolist(), meshes["geometry_to_node"],
                                                 meshes["uv_range"], meshes["skin_to_node"],
                                                 strict=True))]
        skins = [self._skin(i, mesh, width, views, rows[_SKIN_FIRST, i])
                 for i, (mesh, width) in enumerate(skins.tolist())]
        clips = [self._clip(i, record, views, rows[_CLIP_FIRST, i], rows[_CLIP_WEIGHTS, i],
                            rows[_CLIP_EVENTS, i]) for i, record in enumerate(clips.tolist())]
        self._bound_keys(clips)
        first = rows[_ASSET_EXTRA, 0]
        materials, images = self._materials(*views[first:first + 3])
        first = rows[_COLLISION, 0]
        collision = self._collision_meshes(*views[first:first + 4])
        asset = Asset(nodes, meshes, skins, clips, self._metadata(metadata), materials, images,
                      collision)
        check_asset(asset)
        return asset

    def _bound_keys(self, clips: list[Clip]) -> None:
        """Refuse clips that decode to more keys than the file's size allows (``KEY_SLACK``),
        counted from their records before any key is decoded."""
        limit = len(self.data) + KEY_SLACK
        keys = 0
        for i, clip in enumerate(clips):
            keys += key_count(clip)
            if keys > limit:
                total = keys + sum(key_count(later) for later in clips[i + 1:])
                raise self.table.error(_CLIPS, i, f"the clips decode to {total} keys, more "
                                       f"than the {limit} a {len(self.data)}-byte file may "
                                       "hold (one a byte + 1 Mi)")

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
        mesh = Mesh(self._name(_MESHES, i, name), node, positions, None, None, indices,
                    submeshes, self._text(materials, _MATERIALS, i), corners, matrix,
                    views[rows[_MESH_IDS, i]],
                    skin_to_node if flags & MESH_SKIN_TO_NODE else None,
                    self._morph_targets(i, views, rows[_MESH_BLEND, i]))
        mesh.normals_oct16 = normals
        mesh.uvs_unorm16, mesh.uv_range = uvs, uv_range
        for kind, field in _MESH_OPTIONAL:
            values = views[rows[kind, i]]
            setattr(mesh, field, values if len(values) else None)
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
        if materials["reserved"].any():
            row = int(np.argmax(materials["reserved"]))
            raise self.table.error(_MATERIAL_TABLE, 0, f"materials[{row}].reserved: expected "
                                   "zero")
        # Scalars as Python numbers (double_sided a bool), arrays as views of the records.
        fields = {key: materials[key].tolist() if key in _MATERIAL_SCALARS else materials[key]
                  for key in MATERIAL_FIELDS}
        fields["double_sided"] = [bool(value) for value in fields["double_sided"]]
        made = [MaterialData(name, **{key: value[i] for key, value in fields.items()})
                for i, name in enumerate(names)]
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

    def _collision_meshes(self, records: np.ndarray, positions: np.ndarray,
                          triangles: np.ndarray, bvh: np.ndarray) -> list[CollisionMesh]:
        """Each record's rows of the three shared sections (bounds checked here; indices and
        values by ``check_asset``)."""
        names = self._text(_refs(records), _COLLISION, 0)
        parts = {"vertex": positions, "triangle": triangles, "node": bvh}
        meshes = []
        for i, (name, row) in enumerate(zip(names, records.tolist(), strict=True)):
            node, ranges = row[1], row[2:]
            views = []
            for (part, array), (first, count) in zip(parts.items(),
                                                    zip(ranges[0::2], ranges[1::2], strict=True),
                                                    strict=True):
                if first + count > len(array):
                    raise self.table.error(_COLLISION_PARTS[part], 0, f"collision_meshes[{i}]:"
                                           f" {part} rows {first}..{first + count} lie past its "
                                           f"{len(array)} rows")
                views.append(array[first:first + count])
            meshes.append(CollisionMesh(name, node, *views))
        return meshes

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
              first: int, weights: int, events: int) -> Clip:
        name, duration, sample_rate, source_fps, start_time, frames, _ = record
        tracks, widths, bits = views[first:first + 3]
        names, times = views[events:events + 2]
        return Clip(self._name(_CLIPS, i, name), duration, sample_rate, source_fps,
                    start_time, frames, tracks, widths, bits, *views[weights:weights + 4],
                    self._text(names, _CLIP_EVENTS, i), times)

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
