"""``write_asset``: an ``Asset`` to a ``.snw`` file, validated, deterministic and atomic."""

from __future__ import annotations

import json
import os
import zlib
from pathlib import Path
from typing import Any

import numpy as np

from ..fileio import write_atomic
from .layout import (
    BLEND_CHANNEL_RECORD,
    BLEND_SHAPE_RECORD,
    CLIP_RECORD,
    COLLISION_MESH_RECORD,
    HEADER,
    IMAGE_RECORD,
    LAYOUT_HASH,
    MAGIC,
    MATERIAL_RECORD,
    MESH_CORNER_MAP,
    MESH_RECORD,
    MESH_SKIN_TO_NODE,
    OPTIONAL_VERTEX_KINDS,
    SECTION,
    SKIN_RECORD,
    SPECS,
    STR_REF,
    VERSION,
    Kind,
    aligned,
)
from .model import Asset, AssetFormatError, Mesh
from .table import sort_key
from .validate import FieldError, prepare_asset

Section = tuple[Kind, int, np.ndarray]  # kind, owner, payload (records)


def write_asset(path: str | os.PathLike[str], asset: Asset) -> None:
    """Write ``asset`` to ``path``: the same asset always gives the same bytes.

    The asset is validated first (``AssetFormatError`` naming the field); the file is written
    to a temporary file in the same folder and renamed over ``path``, so a failure never leaves
    a half-written file.
    """
    path = Path(path)
    try:
        prepared = prepare_asset(asset)
    except FieldError as error:
        raise AssetFormatError(f"{path}: cannot write the asset: {error}") from None
    write_atomic(path, encode_asset(prepared))


def encode_asset(asset: Asset) -> bytes:
    """The bytes of the file of a prepared (validated, contract-dtype) asset."""
    strings = _StringTable()
    sections = _sections(asset, strings)
    sections.append((Kind.STRINGS, 0, np.frombuffer(strings.blob(), np.uint8)))
    sections.sort(key=lambda section: sort_key(section[0], section[1]))
    table = np.zeros(len(sections), SECTION)
    offset = aligned(HEADER.itemsize + table.nbytes)
    payloads = []
    for row, (kind, owner, payload) in enumerate(sections):
        raw = np.ascontiguousarray(payload).tobytes()
        table[row] = (kind, owner, offset, len(raw), len(payload), zlib.crc32(raw))
        payloads.append((offset, raw))
        offset = aligned(offset + len(raw))
    out = bytearray(offset)
    for start, raw in payloads:
        out[start:start + len(raw)] = raw
    out[HEADER.itemsize:HEADER.itemsize + table.nbytes] = table.tobytes()
    header = np.zeros((), HEADER)
    header[()] = (MAGIC, VERSION, len(sections), LAYOUT_HASH, offset,
                  zlib.crc32(table.tobytes()), 0, 0)
    header["header_crc"] = zlib.crc32(header.tobytes())
    out[:HEADER.itemsize] = header.tobytes()
    return bytes(out)


class _StringTable:
    """UTF-8 strings, each stored once, in first-use order."""

    def __init__(self) -> None:
        self._refs: dict[str, tuple[int, int]] = {}
        self._parts: list[bytes] = []
        self._size = 0

    def ref(self, text: str) -> tuple[int, int]:
        if text not in self._refs:
            data = text.encode("utf-8")
            self._refs[text] = (self._size, len(data))
            self._parts.append(data)
            self._size += len(data)
        return self._refs[text]

    def refs(self, texts: list[str]) -> np.ndarray:
        return np.array([self.ref(t) for t in texts], STR_REF)

    def blob(self) -> bytes:
        return b"".join(self._parts)


def _sections(asset: Asset, strings: _StringTable) -> list[Section]:
    """Every section but the string table."""
    nodes = asset.nodes
    metadata = json.dumps(asset.metadata, sort_keys=True, separators=(",", ":")).encode()
    out: list[Section] = [
        (Kind.METADATA, 0, np.frombuffer(metadata, np.uint8)),
        (Kind.NODE_NAMES, 0, strings.refs(nodes.names)),
    ]
    out += [(kind, 0, getattr(nodes, SPECS[kind].field)) for kind in (
        Kind.NODE_PARENTS, Kind.NODE_LEVELS, Kind.NODE_TRANSLATION, Kind.NODE_ROTATION,
        Kind.NODE_SCALE, Kind.NODE_IS_BONE)]
    meshes = np.array([_mesh_record(m, strings) for m in asset.meshes], MESH_RECORD)
    skins = np.array([(s.mesh, s.influences) for s in asset.skins], SKIN_RECORD)
    clips = np.array([(strings.ref(c.name), c.duration, c.sample_rate, c.source_fps,
                       c.start_time, c.frames, 0) for c in asset.clips], CLIP_RECORD)
    out += [(Kind.MESHES, 0, meshes), (Kind.SKINS, 0, skins), (Kind.CLIPS, 0, clips)]
    for i, mesh in enumerate(asset.meshes):
        indices = Kind.MESH_INDICES_U16 if mesh.indices.dtype == np.uint16 else \
            Kind.MESH_INDICES_U32
        out += [(kind, i, getattr(mesh, SPECS[kind].field)) for kind in (
            Kind.MESH_POSITIONS, Kind.MESH_NORMALS, Kind.MESH_UVS, indices, Kind.MESH_SUBMESHES,
            Kind.MESH_MATERIAL_IDS)]
        corners = mesh.corner_vertices
        out += [(Kind.MESH_MATERIALS, i, strings.refs(mesh.materials)),
                (Kind.MESH_CORNER_VERTICES, i, np.zeros(0, np.uint32) if corners is None
                 else corners)]
        out += _blend_sections(i, mesh, strings)
        for kind, width in OPTIONAL_VERTEX_KINDS.items():
            values = getattr(mesh, SPECS[kind].field)
            out.append((kind, i, np.zeros((0, width), np.float32) if values is None
                        else values))
    for i, skin in enumerate(asset.skins):  # joints and weights: V * influences records
        out += [(Kind.SKIN_JOINTS, i, skin.joints.reshape(-1)),
                (Kind.SKIN_WEIGHTS, i, skin.weights_unorm16.reshape(-1)),
                (Kind.SKIN_BONES, i, skin.bones), (Kind.SKIN_INVERSE_BIND, i, skin.inverse_bind)]
    for i, clip in enumerate(asset.clips):
        out += [(kind, i, getattr(clip, SPECS[kind].field)) for kind in (
            Kind.WEIGHT_CHANNEL, Kind.WEIGHT_KEY_OFFSET, Kind.WEIGHT_KEY_FRAMES,
            Kind.WEIGHT_VALUES, Kind.CLIP_TRACKS, Kind.CLIP_WIDTHS, Kind.CLIP_BITS)]
        out += [(Kind.CLIP_EVENT_NAMES, i, strings.refs(clip.event_names)),
                (Kind.CLIP_EVENT_TIMES, i, np.asarray(clip.event_times, np.float64))]
    return out + _material_sections(asset, strings) + _collision_sections(asset, strings)


def _mesh_record(mesh: Mesh, strings: _StringTable) -> tuple[Any, ...]:
    flags = (MESH_CORNER_MAP if mesh.corner_vertices is not None else 0) | \
        (MESH_SKIN_TO_NODE if mesh.skin_to_node is not None else 0)
    skin_to_node = np.eye(4, dtype=np.float32) if mesh.skin_to_node is None else \
        mesh.skin_to_node
    return (strings.ref(mesh.name), mesh.node, flags, mesh.geometry_to_node, mesh.uv_range,
            skin_to_node)


def _blend_sections(i: int, mesh: Mesh, strings: _StringTable) -> list[Section]:
    """A mesh's blend channels, shapes and deltas (no records for a mesh without)."""
    targets = mesh.morph_targets
    if targets is None:
        return [(Kind.BLEND_CHANNELS, i, np.zeros(0, BLEND_CHANNEL_RECORD)),
                (Kind.BLEND_SHAPES, i, np.zeros(0, BLEND_SHAPE_RECORD)),
                (Kind.BLEND_VERTICES, i, np.zeros(0, np.uint32)),
                (Kind.BLEND_POSITION_DELTAS, i, np.zeros((0, 3), np.float32)),
                (Kind.BLEND_NORMAL_DELTAS, i, np.zeros((0, 3), np.float32))]
    channels = np.zeros(targets.channel_count, BLEND_CHANNEL_RECORD)
    channels["name"] = strings.refs(targets.channel_names)
    channels["first_shape"], channels["shape_count"] = targets.channel_shapes.T
    channels["weight"] = targets.channel_weights
    shapes = np.zeros(len(targets.shape_names), BLEND_SHAPE_RECORD)
    shapes["name"] = strings.refs(targets.shape_names)
    shapes["full_weight"] = targets.shape_weights
    shapes["first"], shapes["count"] = targets.shape_ranges.T
    return [(Kind.BLEND_CHANNELS, i, channels), (Kind.BLEND_SHAPES, i, shapes),
            (Kind.BLEND_VERTICES, i, targets.vertices),
            (Kind.BLEND_POSITION_DELTAS, i, targets.position_deltas),
            (Kind.BLEND_NORMAL_DELTAS, i, targets.normal_deltas)]


def _material_sections(asset: Asset, strings: _StringTable) -> list[Section]:
    """The materials, the image records and the images' bytes, one after another."""
    materials = np.zeros(len(asset.materials), MATERIAL_RECORD)
    materials["name"] = strings.refs([m.name for m in asset.materials])
    for field in MATERIAL_RECORD.names[1:]:
        if field != "reserved" and asset.materials:
            materials[field] = [getattr(m, field) for m in asset.materials]
    sizes = [len(image.data) for image in asset.images]
    starts = np.cumsum([0, *sizes])[:-1].tolist()
    images = np.array([(strings.ref(image.name), image.width, image.height, start, size)
                       for image, start, size in zip(asset.images, starts, sizes, strict=True)],
                      IMAGE_RECORD)
    data = np.concatenate([np.zeros(0, np.uint8), *(image.data for image in asset.images)])
    return [(Kind.MATERIALS, 0, materials), (Kind.IMAGES, 0, images),
            (Kind.IMAGE_DATA, 0, data)]


def _collision_sections(asset: Asset, strings: _StringTable) -> list[Section]:
    """The collision mesh records and every mesh's positions, triangles and tree nodes, one
    mesh's rows after another's."""
    meshes = asset.collision_meshes
    sizes = [(len(m.positions), len(m.triangles), len(m.bvh)) for m in meshes]
    starts = np.cumsum([(0, 0, 0), *sizes], axis=0)[:-1].tolist() if meshes else []
    records = np.array([(strings.ref(m.name), m.node, first[0], size[0], first[1], size[1],
                         first[2], size[2])
                        for m, first, size in zip(meshes, starts, sizes, strict=True)],
                       COLLISION_MESH_RECORD)
    parts = [(Kind.COLLISION_POSITIONS, "positions", np.zeros((0, 3), np.float32)),
             (Kind.COLLISION_TRIANGLES, "triangles", np.zeros((0, 3), np.uint32)),
             (Kind.BVH_NODES, "bvh", np.zeros(0, SPECS[Kind.BVH_NODES].record))]
    return [(Kind.COLLISION_MESHES, 0, records)] + [
        (kind, 0, np.concatenate([empty, *(getattr(m, name) for m in meshes)]))
        for kind, name, empty in parts]
