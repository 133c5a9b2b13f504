"""Checks of an asset against the data model: dtypes and shapes (``prepare_asset``, for the
writer, which also casts to the contract dtypes) and the cross references (``check_asset``, for
the writer and the reader: every index in range, hierarchy order, key pools monotonic)."""

from __future__ import annotations

import json
import math
from dataclasses import replace
from operator import lt, sub
from typing import Any

import numpy as np

from . import validate_mesh
from .layout import INFLUENCES
from .model import ROTATION, Asset, Clip, Mesh, Nodes, Skin


class FieldError(ValueError):
    """An asset field is wrong; ``field`` names it (``meshes[0].indices``)."""

    def __init__(self, field: str, message: str) -> None:
        super().__init__(f"{field}: {message}")
        self.field = field


def prepare_asset(asset: Asset) -> Asset:
    """A copy of ``asset`` with every array in its contract dtype, C-contiguous, after checking
    kinds, shapes and ranges; raises ``FieldError`` naming the field."""
    if not isinstance(asset, Asset):
        raise FieldError("asset", f"expected an Asset, got {type(asset).__name__}")
    nodes = _prepare_nodes(asset.nodes)
    meshes = [_prepare_mesh(m, f"meshes[{i}]") for i, m in enumerate(_list(asset.meshes, "meshes"))]
    skins = [_prepare_skin(s, f"skins[{i}]") for i, s in enumerate(_list(asset.skins, "skins"))]
    clips = [_prepare_clip(c, f"clips[{i}]") for i, c in enumerate(_list(asset.clips, "clips"))]
    if not isinstance(asset.metadata, dict):
        raise FieldError("metadata", f"expected a dict, got {type(asset.metadata).__name__}")
    materials, images = validate_mesh.prepare_materials(asset)
    prepared = Asset(nodes, meshes, skins, clips, _prepare_metadata(asset.metadata), materials,
                     images)
    check_asset(prepared)
    return prepared


def check_asset(asset: Asset) -> None:
    """Cross-reference checks on an asset whose arrays have the contract dtypes and ranks."""
    nodes = asset.nodes
    n = len(nodes.names)
    _check_hierarchy(nodes, n)
    for name in ("parents", "translation", "rotation", "scale", "is_bone"):
        _rows(getattr(nodes, name), n, f"nodes.{name}")
    for i, mesh in enumerate(asset.meshes):
        _check_mesh(mesh, n, f"meshes[{i}]")
        validate_mesh.check_mesh_extras(mesh, len(mesh.positions), len(asset.materials),
                                        f"meshes[{i}]")
    for i, skin in enumerate(asset.skins):
        _check_skin(skin, asset.meshes, n, f"skins[{i}]")
        validate_mesh.check_weights_stored(skin, f"skins[{i}]")
    channels = asset.blend_channel_offsets()[-1]
    for i, clip in enumerate(asset.clips):
        _check_clip(clip, n, f"clips[{i}]")
        validate_mesh.check_weight_tracks(clip, channels, f"clips[{i}]")
    validate_mesh.check_materials(asset)


# ---------------------------------------------------------------- cross references


# the reductions without the wrappers of ndarray.max / .min (many small arrays per load)
_max, _min = np.maximum.reduce, np.minimum.reduce


def _check_hierarchy(nodes: Nodes, n: int) -> None:
    parents, levels = nodes.parents, nodes.levels
    _rows(parents, n, "nodes.parents")
    if n == 0:
        if len(levels):
            raise FieldError("nodes.levels", f"expected no levels for no nodes, got {len(levels)}")
        return
    bounds = levels.ravel().tolist()  # start, end of each level: few, so as Python ints
    starts, ends = bounds[0::2], bounds[1::2]
    if (not bounds or starts[0] != 0 or ends[-1] != n or starts[1:] != ends[:-1]
            or not all(map(lt, starts, ends))):
        _check_parent_order(parents, n)
        if len(levels) == 0:
            raise FieldError("nodes.levels", f"expected at least one level for {n} nodes")
        raise FieldError("nodes.levels", f"expected contiguous non-empty [start, end) rows "
                         f"covering 0..{n}")
    # a node on level d has its parent on level d - 1: in [start of d - 1, start of d), where
    # level -1 is [-1, 0); so -1 <= parent < own row (depth order) as well
    sizes = list(map(sub, ends, starts))
    lowest, below = np.repeat([-1, *starts[:-1]], sizes), np.repeat(starts, sizes)
    if np.count_nonzero((parents < lowest) | (parents >= below)):
        _check_parent_order(parents, n)
        depth = np.repeat(np.arange(len(levels)), sizes)
        node = int(np.flatnonzero((parents < lowest) | (parents >= below))[0])
        raise FieldError("nodes.levels", f"node {node} is at level {int(depth[node])} but its "
                         "parent is not on the level above (roots on level 0)")


def _check_parent_order(parents: np.ndarray, n: int) -> None:
    bad = np.flatnonzero((parents < -1) | (parents >= np.arange(n)))
    if len(bad):
        i = int(bad[0])
        raise FieldError("nodes.parents", f"parents[{i}] = {int(parents[i])}, expected -1 <= "
                         f"parent < {i} (depth order)")


def _check_mesh(mesh: Mesh, n_nodes: int, where: str) -> None:
    _index(mesh.node, n_nodes, f"{where}.node")
    v = len(mesh.positions)
    validate_mesh.check_vertex_forms(mesh, v, where)
    expected = np.uint16 if v <= 65535 else np.uint32
    if mesh.indices.dtype != expected:
        raise FieldError(f"{where}.indices", f"expected {np.dtype(expected)} for {v} vertices, "
                         f"got {mesh.indices.dtype}")
    count = len(mesh.indices)
    if count % 3:
        raise FieldError(f"{where}.indices", f"length {count} is not a multiple of 3")
    _below(mesh.indices, v, f"{where}.indices", "the vertex count")
    materials = len(mesh.materials)
    for first, size, material in mesh.submeshes.tolist():
        if first < 0 or size < 0 or first + size > count:
            raise FieldError(f"{where}.submeshes", f"index ranges must lie in 0..{count}")
        if first % 3 or size % 3:
            raise FieldError(f"{where}.submeshes", "index ranges must start and end on triangles")
        if not -1 <= material < materials:
            raise FieldError(f"{where}.submeshes", f"material must be -1 (none) or in "
                             f"0..{materials - 1}")


def _check_skin(skin: Skin, meshes: list[Mesh], n_nodes: int, where: str) -> None:
    _index(skin.mesh, len(meshes), f"{where}.mesh")
    v = len(meshes[skin.mesh].positions)
    weights = skin.weights_unorm16
    _rows(skin.joints, v, f"{where}.joints")
    _rows(weights, v, f"{where}.weights_unorm16")
    if skin.joints.ndim != 2 or skin.joints.shape[1] not in INFLUENCES:
        raise FieldError(f"{where}.joints", f"expected (V, 4) or (V, 8) influences, got "
                         f"shape {skin.joints.shape}")
    if weights.shape != skin.joints.shape:
        raise FieldError(f"{where}.weights_unorm16", f"expected the shape of joints "
                         f"{skin.joints.shape}, got {weights.shape}")
    k = len(skin.bones)
    _rows(skin.inverse_bind, k, f"{where}.inverse_bind")
    _below(skin.joints, k, f"{where}.joints", "the bone count")
    _indices(skin.bones, n_nodes, f"{where}.bones", "node indices")


def _check_clip(clip: Clip, n_nodes: int, where: str) -> None:
    for name in ("duration", "sample_rate", "source_fps", "start_time"):
        value = getattr(clip, name)
        if not math.isfinite(value):
            raise FieldError(f"{where}.{name}", f"expected a finite number, got {value}")
    for name, value, least, strict in (("duration", clip.duration, 0.0, False),
                                       ("sample_rate", clip.sample_rate, 0.0, True),
                                       ("source_fps", clip.source_fps, 0.0, False)):
        if value < least or (strict and value == least):
            bound = ">" if strict else ">="
            raise FieldError(f"{where}.{name}", f"expected {bound} {least:g}, got {value}")
    k = len(clip.track_node)
    for name in ("track_channel", "track_quantised", "value_offset", "track_range"):
        _rows(getattr(clip, name), k, f"{where}.{name}")
    _rows(clip.key_offset, k + 1, f"{where}.key_offset")
    if k == 0:
        if clip.key_offset[0] != 0 or len(clip.key_frames):
            raise FieldError(f"{where}.key_offset", "expected [0] and no keys for no tracks")
        return
    track_range = clip.track_range
    if (np.count_nonzero(np.isfinite(track_range)) != track_range.size
            or _min(track_range[:, 3:], axis=None) < 0):
        raise FieldError(f"{where}.track_range", "expected finite ranges with extent >= 0")
    _indices(clip.track_node, n_nodes, f"{where}.track_node", "node indices")
    channels = clip.track_channel
    if _max(channels) > 2:
        raise FieldError(f"{where}.track_channel", "expected channels (translation, rotation, "
                         "scale) in 0..2")
    if len(set((clip.track_node * 3 + channels).tolist())) != k:
        raise FieldError(f"{where}.track_node", "two tracks animate the same node channel")
    offsets = clip.key_offset.astype(np.int64)
    counts = offsets[1:] - offsets[:-1]
    if offsets[0] != 0 or offsets[-1] != len(clip.key_frames) or _min(counts) < 1:
        raise FieldError(f"{where}.key_offset", f"expected 0, increasing by at least 1 key per "
                         f"track, ending at {len(clip.key_frames)} (the key count)")
    frames = clip.key_frames
    backwards = frames[1:] <= frames[:-1]
    backwards[offsets[1:-1] - 1] = False  # the step between two tracks is not a step in time
    if np.count_nonzero(backwards):
        key = int(np.flatnonzero(backwards)[0]) + 1
        raise FieldError(f"{where}.key_frames", f"key {key}: frame numbers must increase "
                         "within a track")
    rotation = channels == ROTATION
    quantised = clip.track_quantised
    ends = clip.value_offset + counts * (3 + rotation)
    pool = np.where(quantised, len(clip.quant_values), len(clip.float_values))
    if np.count_nonzero(ends > pool):
        track = int(np.flatnonzero(ends > pool)[0])
        name = "quant_values" if quantised[track] else "float_values"
        raise FieldError(f"{where}.value_offset", f"track {track} ends at {int(ends[track])}, "
                         f"past the {int(pool[track])} values of {name}")
    # the 4th number of each key of a quantised rotation track is the dropped component: its
    # place is the track's first value + 3 + 4 * (key - its first key), for the keys of those
    # tracks in order (other tracks repeat 0 times)
    keys = counts * (quantised & rotation)
    before = np.cumsum(keys)
    if before[-1]:
        where_index = np.repeat(clip.value_offset + 3 - 4 * (before - keys), keys)
        where_index += np.arange(0, 4 * len(where_index), 4)
        if _max(clip.quant_values[where_index]) > 3:
            raise FieldError(f"{where}.quant_values", "a quantised rotation's dropped component "
                             "index is not in 0..3")


def _indices(array: np.ndarray, n: int, field: str, what: str) -> None:
    """Signed indices all in 0..n-1 (one pass: negative ones are huge when read unsigned)."""
    if len(array) and _max(array.view(np.uint32)) >= n:
        raise FieldError(field, f"expected {what} in 0..{n - 1}")


def _check_weights(weights: np.ndarray, field: str) -> None:
    if not np.isfinite(weights).all() or (weights < 0).any():
        raise FieldError(field, "expected finite non-negative weights")
    sums = weights.sum(axis=1, dtype=np.float64)
    bad = np.flatnonzero(np.abs(sums - 1.0) > 1e-3)
    if len(bad):
        raise FieldError(field, f"row {int(bad[0])} sums to {sums[bad[0]]:.6g}, expected 1 "
                         "(normalised)")


def _rows(array: np.ndarray, n: int, field: str) -> None:
    if len(array) != n:
        raise FieldError(field, f"expected {n} rows, got {len(array)}")


def _index(value: int, n: int, field: str) -> None:
    if not 0 <= value < n:
        raise FieldError(field, f"{value} is out of range 0..{n - 1}")


def _below(array: np.ndarray, limit: int, field: str, what: str) -> None:
    if array.size and _max(array, axis=None) >= limit:
        raise FieldError(field, f"value {int(array.max())} is not below {what} ({limit})")


# ---------------------------------------------------------------- dtypes and shapes

_FLOAT, _INT, _BOOL = "f", "iu", "b"


def _array(value: Any, field: str, kinds: str, dtype: Any, tail: tuple[int, ...]) -> np.ndarray:
    """``value`` as a C-contiguous ``dtype`` array of shape ``(n, *tail)`` (or exactly ``tail``
    when ``tail`` starts with -2, meaning a fixed shape)."""
    array = np.asarray(value)
    if array.dtype.kind not in kinds:
        raise FieldError(field, f"expected {np.dtype(dtype)} data, got {array.dtype}")
    if array.ndim != 1 + len(tail) or tuple(array.shape[1:]) != tail:
        shape = ", ".join(["n", *map(str, tail)])
        raise FieldError(field, f"expected shape ({shape}), got {array.shape}")
    if kinds == _INT and array.size:
        info = np.iinfo(dtype)
        lo, hi = int(array.min()), int(array.max())
        if lo < info.min or hi > info.max:
            raise FieldError(field, f"values {lo}..{hi} do not fit {np.dtype(dtype)}")
    if kinds == _FLOAT and not np.isfinite(array).all():
        raise FieldError(field, "expected finite values")
    return np.ascontiguousarray(array, dtype=dtype)


def _matrix(value: Any, field: str) -> np.ndarray:
    array = np.asarray(value)
    if array.shape != (4, 4) or array.dtype.kind != "f":
        raise FieldError(field, f"expected a float (4, 4) matrix, got {array.dtype} {array.shape}")
    if not np.isfinite(array).all():
        raise FieldError(field, "expected finite values")
    return np.ascontiguousarray(array, dtype=np.float32)


def _strings(value: Any, field: str) -> list[str]:
    items = _list(value, field)
    for i, item in enumerate(items):
        _text(item, f"{field}[{i}]")
    return items


def _text(value: Any, field: str) -> str:
    """``value`` when it is a str that UTF-8 can encode (no lone surrogates)."""
    if not isinstance(value, str):
        raise FieldError(field, f"expected a str, got {type(value).__name__}")
    if not value.isascii():
        try:
            value.encode("utf-8")
        except UnicodeEncodeError as error:
            raise FieldError(field, f"expected text UTF-8 can encode, got {value!r} "
                                    f"({error.reason} at {error.start})") from None
    return value


def _list(value: Any, field: str) -> list[Any]:
    if not isinstance(value, list | tuple):
        raise FieldError(field, f"expected a list, got {type(value).__name__}")
    return list(value)


def _int(value: Any, field: str) -> int:
    if isinstance(value, bool) or not isinstance(value, int | np.integer):
        raise FieldError(field, f"expected an int, got {type(value).__name__}")
    return int(value)


def _float(value: Any, field: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float | np.integer | np.floating):
        raise FieldError(field, f"expected a number, got {type(value).__name__}")
    return float(value)


def _prepare_nodes(nodes: Any) -> Nodes:
    if not isinstance(nodes, Nodes):
        raise FieldError("nodes", f"expected Nodes, got {type(nodes).__name__}")
    return Nodes(
        names=_strings(nodes.names, "nodes.names"),
        parents=_array(nodes.parents, "nodes.parents", _INT, np.int32, ()),
        levels=_array(nodes.levels, "nodes.levels", _INT, np.int32, (2,)),
        translation=_array(nodes.translation, "nodes.translation", _FLOAT, np.float32, (3,)),
        rotation=_array(nodes.rotation, "nodes.rotation", _FLOAT, np.float32, (4,)),
        scale=_array(nodes.scale, "nodes.scale", _FLOAT, np.float32, (3,)),
        is_bone=_array(nodes.is_bone, "nodes.is_bone", _BOOL, np.bool_, ()),
    )


def _prepare_mesh(mesh: Any, where: str) -> Mesh:
    if not isinstance(mesh, Mesh):
        raise FieldError(where, f"expected a Mesh, got {type(mesh).__name__}")
    positions = _array(mesh.positions, f"{where}.positions", _FLOAT, np.float32, (3,))
    index_dtype = np.uint16 if len(positions) <= 65535 else np.uint32
    prepared = Mesh(
        name=_text(mesh.name, f"{where}.name"),
        node=_int(mesh.node, f"{where}.node"),
        positions=positions,
        normals=None,
        uvs=None,
        indices=_array(mesh.indices, f"{where}.indices", _INT, index_dtype, ()),
        submeshes=_array(mesh.submeshes, f"{where}.submeshes", _INT, np.int32, (3,)),
        materials=_strings(mesh.materials, f"{where}.materials"),
        geometry_to_node=_matrix(mesh.geometry_to_node, f"{where}.geometry_to_node"),
        **validate_mesh.prepare_mesh_extras(mesh, where),
    )
    validate_mesh.prepare_vertex_forms(mesh, where, prepared)
    return prepared


def _prepare_skin(skin: Any, where: str) -> Skin:
    if not isinstance(skin, Skin):
        raise FieldError(where, f"expected a Skin, got {type(skin).__name__}")
    shape = np.shape(skin.joints)
    if len(shape) != 2 or shape[1] not in INFLUENCES:
        raise FieldError(f"{where}.joints", f"expected shape (n, 4) or (n, 8), got {shape}")
    prepared = Skin(
        mesh=_int(skin.mesh, f"{where}.mesh"),
        joints=_array(skin.joints, f"{where}.joints", _INT, np.uint16, shape[1:]),
        weights=None,
        bones=_array(skin.bones, f"{where}.bones", _INT, np.int32, ()),
        inverse_bind=_array(skin.inverse_bind, f"{where}.inverse_bind", _FLOAT, np.float32,
                            (4, 4)),
    )
    prepared.weights_unorm16 = validate_mesh.prepare_weights(skin, where, shape[1:])
    return prepared


def _prepare_clip(clip: Any, where: str) -> Clip:
    if not isinstance(clip, Clip):
        raise FieldError(where, f"expected a Clip, got {type(clip).__name__}")
    return replace(
        clip,
        name=_text(clip.name, f"{where}.name"),
        duration=_float(clip.duration, f"{where}.duration"),
        sample_rate=_float(clip.sample_rate, f"{where}.sample_rate"),
        source_fps=_float(clip.source_fps, f"{where}.source_fps"),
        start_time=_float(clip.start_time, f"{where}.start_time"),
        track_node=_array(clip.track_node, f"{where}.track_node", _INT, np.int32, ()),
        track_channel=_array(clip.track_channel, f"{where}.track_channel", _INT, np.uint8, ()),
        track_quantised=_array(clip.track_quantised, f"{where}.track_quantised", _BOOL,
                               np.bool_, ()),
        key_offset=_array(clip.key_offset, f"{where}.key_offset", _INT, np.uint32, ()),
        key_frames=_array(clip.key_frames, f"{where}.key_frames", _INT, np.uint16, ()),
        value_offset=_array(clip.value_offset, f"{where}.value_offset", _INT, np.uint32, ()),
        float_values=_array(clip.float_values, f"{where}.float_values", _FLOAT, np.float32, ()),
        quant_values=_array(clip.quant_values, f"{where}.quant_values", _INT, np.uint16, ()),
        track_range=_array(clip.track_range, f"{where}.track_range", _FLOAT, np.float32, (6,)),
        **validate_mesh.prepare_weight_tracks(clip, where),
    )


def _prepare_metadata(metadata: dict[str, Any]) -> dict[str, Any]:
    """Metadata with numpy values as plain lists/numbers; it must be JSON-serialisable."""
    def plain(value: Any) -> Any:
        if isinstance(value, np.ndarray | np.generic):
            return value.tolist()
        raise TypeError(f"{type(value).__name__} is not JSON-serialisable")

    try:
        text = json.dumps(metadata, sort_keys=True, default=plain, allow_nan=False)
    except (TypeError, ValueError, RecursionError) as error:
        raise FieldError("metadata", f"expected JSON-serialisable values: {error}") from None
    if "source_to_engine" in metadata:
        _matrix(metadata["source_to_engine"], "metadata.source_to_engine")
    return json.loads(text)
