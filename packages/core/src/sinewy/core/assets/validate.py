"""Checks of an asset against the data model: dtypes and shapes (``prepare_asset``, for the
writer, which also casts to the contract dtypes), and the cross references and values
(``check_asset``, for the writer and the reader: every index in range, hierarchy order, key
pools monotonic, one skin per mesh, finite floats, normalised weights; ``check_metadata`` and
``source_to_engine_matrix`` for the metadata)."""

from __future__ import annotations

import json
import math
from dataclasses import replace
from operator import attrgetter, lt, sub
from typing import Any

import numpy as np
from sinewy.core.errors import SinewyError

from . import collision, validate_mesh
from .clipcodec import StorageError, storage_layout
from .layout import INFLUENCES, TRACK_RECORD
from .model import Asset, Clip, Mesh, Nodes, Skin


class FieldError(SinewyError, ValueError):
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
                     images, collision.prepare_collision_meshes(asset))
    check_asset(prepared)
    return prepared


def check_asset(asset: Asset) -> None:
    """Cross-reference and value checks on an asset whose arrays have the contract dtypes and
    ranks (its metadata is checked apart: ``check_metadata``)."""
    nodes = asset.nodes
    n = len(nodes.names)
    _check_hierarchy(nodes, n)
    for name in ("parents", "translation", "rotation", "scale", "is_bone"):
        _rows(getattr(nodes, name), n, f"nodes.{name}")
    for i, mesh in enumerate(asset.meshes):
        _check_mesh(mesh, n, f"meshes[{i}]")
        validate_mesh.check_mesh_extras(mesh, len(mesh.positions), len(asset.materials),
                                        f"meshes[{i}]")
    skinned: dict[int, int] = {}  # mesh -> its skin
    for i, skin in enumerate(asset.skins):
        _check_skin(skin, asset.meshes, n, f"skins[{i}]")
        validate_mesh.check_weights_stored(skin, f"skins[{i}]")
        first = skinned.setdefault(skin.mesh, i)
        if first != i:
            raise FieldError(f"skins[{i}].mesh", f"mesh {skin.mesh} already has a skin "
                             f"(skins[{first}])")
    channels = asset.blend_channel_offsets()[-1]
    for i, clip in enumerate(asset.clips):
        _check_clip(clip, n, f"clips[{i}]")
        validate_mesh.check_weight_tracks(clip, channels, f"clips[{i}]")
    validate_mesh.check_materials(asset)
    collision.check_collision_meshes(asset, n)
    _check_finite_fields(asset)


# ---------------------------------------------------------------- values

# The float fields that must hold finite numbers, per part of the asset (NaN or inf would reach
# the pose, the skinning and the renderer as silent garbage). The 16-bit normals, UVs and
# weights are finite by their type (weights' sums: ``check_weights_stored``; float weights given
# to the writer: ``check_weights``); the UV range, blend shapes, weight tracks and clip times by
# their own checks; a clip's stored values by its decode (``clipcodec``).
FINITE_FIELDS = {
    "nodes": ("translation", "rotation", "scale"),
    "meshes": ("positions", "geometry_to_node"),
    "skins": ("inverse_bind",),
}
WEIGHT_TOLERANCE = 1e-3  # how far a vertex's weights may sum from 1
_ONES = {width: np.ones(width, np.float32) for width in INFLUENCES}
METADATA_DEPTH = 64  # JSON containers the metadata may nest, the object itself the first
_SMALL = 1 << 16  # float values up to which one copy and one call check them all
_finite, _count = np.isfinite, np.count_nonzero  # count_nonzero: far cheaper than a reduce
_FINITE_GET = {group: attrgetter(*names) if len(names) > 1 else
               (lambda item, get=attrgetter(*names): (get(item),))
               for group, names in FINITE_FIELDS.items()}  # part -> tuple of its arrays


def _check_finite_fields(asset: Asset) -> None:
    """``check_finite`` on every field of ``FINITE_FIELDS``. The common case, a file of small
    arrays (where each numpy call costs more than its values), is one call on all of them
    flattened together; otherwise field by field, the error naming the first bad one."""
    arrays = list(_FINITE_GET["nodes"](asset.nodes))
    for group in ("meshes", "skins"):
        get = _FINITE_GET[group]
        for item in getattr(asset, group):
            arrays += get(item)
    if sum(array.size for array in arrays) < _SMALL:
        together = np.concatenate(arrays, axis=None) if arrays else np.zeros(0, np.float32)
        if _count(_finite(together)) == together.size:
            return
    parts = [("nodes", "nodes", asset.nodes)] + [
        (group, f"{group}[{i}]", item) for group in ("meshes", "skins")
        for i, item in enumerate(getattr(asset, group))]
    for group, where, item in parts:
        for name in FINITE_FIELDS[group]:
            check_finite(getattr(item, name), f"{where}.{name}")


def check_finite(array: np.ndarray, field: str) -> None:
    """Every value of a float array finite; the error names the first row that is not."""
    if _count(_finite(array)) != array.size:
        rows = array.reshape(len(array), -1)
        row = int(np.flatnonzero(~_finite(rows).all(axis=1))[0])
        raise FieldError(field, f"row {row} holds {_numbers(rows[row])}, expected finite "
                         "numbers")


def check_weights(weights: np.ndarray, field: str) -> None:
    """Skin weights (V, influences): non-negative, each row summing to 1 within
    ``WEIGHT_TOLERANCE``; the error names the first bad row (NaN is neither)."""
    if not len(weights):
        return
    # NaN is not >= 0; past that the sums cannot be NaN. The sums as a float32 matrix-vector
    # product (far faster than a reduction over rows of 4 or 8): their rounding error, below
    # 1e-6, is far below the tolerance.
    if _count(weights >= 0) == weights.size:
        sums = weights.dot(_ONES[weights.shape[1]])
        if _count(np.abs(sums - 1.0) <= WEIGHT_TOLERANCE) == len(sums):
            return
    finite = _finite(weights).all(axis=1)
    negative = (weights < 0).any(axis=1)
    sums = np.add.reduce(np.where(finite[:, None], weights, 0), axis=1, dtype=np.float64)
    row = int(np.flatnonzero(~finite | negative | (np.abs(sums - 1.0) > WEIGHT_TOLERANCE))[0])
    values = _numbers(weights[row])
    if not finite[row]:
        raise FieldError(field, f"row {row} is not finite: {values}")
    if negative[row]:
        raise FieldError(field, f"row {row} has a negative weight: {values}")
    raise FieldError(field, f"row {row} sums to {sums[row]:.6g}, expected 1 (normalised)")


def _numbers(row: np.ndarray) -> str:
    return "[" + ", ".join(f"{value:.7g}" for value in row.tolist()) + "]"


def check_metadata(metadata: dict[str, Any]) -> None:
    """Metadata the reader reads back as it was written: containers nested at most
    ``METADATA_DEPTH`` levels deep (the object itself the first) and finite numbers only
    (JSON has no NaN or infinity; ``1e999`` would read as one). Walked without recursion."""
    stack: list[tuple[Any, int]] = [(metadata, 1)]
    while stack:
        item, depth = stack.pop()
        if depth > METADATA_DEPTH:
            raise FieldError("metadata", f"nested deeper than {METADATA_DEPTH} levels")
        for child in item.values() if isinstance(item, dict) else item:
            if isinstance(child, dict | list):
                stack.append((child, depth + 1))
            elif isinstance(child, float) and child - child:  # NaN for inf and NaN
                raise FieldError("metadata", f"{child} is not a finite number")


def finite_float(text: str) -> float:
    """A JSON number as a float, refused unless finite (the reader's ``parse_float``)."""
    value = float(text)
    if value - value:  # NaN for inf and NaN, else 0.0
        raise FieldError("metadata", f"{text[:40]} is not a finite number")
    return value


def source_to_engine_matrix(value: Any) -> np.ndarray:
    """``metadata["source_to_engine"]`` (nested JSON lists) as the float32 (4, 4) array the
    asset holds, after checking that it is an affine transform that can be inverted
    (``sinewy-anim pose --source-space`` applies its inverse): finite float32 numbers, last row
    ``0 0 0 1`` and a linear part whose determinant is at least 1e-6 of its largest entry
    cubed (so any rotation, mirror or unit scale, and no collapsed axis). Plain Python on 16
    numbers: cheaper than numpy here."""
    field = "metadata.source_to_engine"
    if not (type(value) is list and len(value) == 4 and all(
            type(row) is list and len(row) == 4 for row in value)):
        raise FieldError(field, f"expected a 4x4 matrix of numbers, got {_describe(value)}")
    flat = value[0] + value[1] + value[2] + value[3]
    if not {type(x) for x in flat} <= _NUMBER:
        raise FieldError(field, f"expected a 4x4 matrix of numbers, got {_describe(value)}")
    # the range first: it compares big ints exactly, and after it every number is a float
    if not (max(map(abs, flat)) <= _FLOAT32_MAX and all(map(math.isfinite, flat))):
        raise FieldError(field, f"expected finite float32 numbers, got {value}")
    a, b, c, _, d, e, f, _, g, h, i, _ = flat[:12]
    det = a * (e * i - f * h) - b * (d * i - f * g) + c * (d * h - e * g)
    largest = max(map(abs, (a, b, c, d, e, f, g, h, i)))
    if not abs(det) >= 1e-6 * largest ** 3 or largest == 0:
        raise FieldError(field, f"not invertible: its 3x3 part {[r[:3] for r in value[:3]]} "
                         f"has determinant {det:.3g}")
    if flat[12:] != [0, 0, 0, 1]:
        raise FieldError(field, f"last row is {value[3]}, expected [0, 0, 0, 1] (affine)")
    return np.array(value, np.float32)


_NUMBER = {int, float}  # JSON numbers (bool is neither)
_FLOAT32_MAX = float(np.finfo(np.float32).max)


def _describe(value: Any) -> str:
    if isinstance(value, list):
        return f"a list of {len(value)}: {str(value)[:80]}"
    return type(value).__name__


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
    check_clip_tracks(clip, n_nodes, where)
    _check_events(clip, where)


def _check_events(clip: Clip, where: str) -> None:
    """One time per event name, each a finite number of seconds within the clip."""
    times = clip.event_times
    if len(times) != len(clip.event_names):
        raise FieldError(f"{where}.event_times", f"{len(times)} times for "
                         f"{len(clip.event_names)} event names: expected one each")
    bad = ~np.isfinite(times) | (times < 0) | (times > clip.duration)
    if bad.any():
        e = int(np.flatnonzero(bad)[0])
        raise FieldError(f"{where}.event_times[{e}]", f"{float(times[e])!r}: expected seconds "
                         f"in 0..{clip.duration:g} (the clip's duration)")


def check_clip_tracks(clip: Clip, n_nodes: int, where: str) -> None:
    """The track storage of a clip: nodes in range, one track per node channel, and every
    record, key set and width consistent with the stream's length (``clipcodec``)."""
    try:
        storage_layout(clip)
    except StorageError as error:
        raise FieldError(f"{where}.{error.field}", str(error)) from None
    nodes, channels = clip.tracks["node"], clip.tracks["channel"]
    if len(nodes) and int(_max(nodes)) >= n_nodes:
        raise FieldError(f"{where}.tracks", f"expected node indices in 0..{n_nodes - 1}")
    pairs = np.sort(nodes.astype(np.int64) * 3 + channels)
    if np.count_nonzero(pairs[1:] == pairs[:-1]):
        raise FieldError(f"{where}.tracks", "two tracks animate the same node channel")


def _indices(array: np.ndarray, n: int, field: str, what: str) -> None:
    """Signed indices all in 0..n-1 (one pass: negative ones are huge when read unsigned)."""
    if len(array) and _max(array.view(np.uint32)) >= n:
        raise FieldError(field, f"expected {what} in 0..{n - 1}")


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
    with np.errstate(over="ignore"):  # a float beyond float32 becomes inf: check_asset refuses it
        return np.ascontiguousarray(array, dtype=dtype)


def _matrix(value: Any, field: str) -> np.ndarray:
    array = np.asarray(value)
    if array.shape != (4, 4) or array.dtype.kind != "f":
        raise FieldError(field, f"expected a float (4, 4) matrix, got {array.dtype} {array.shape}")
    with np.errstate(over="ignore"):  # as in _array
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
    tracks = np.asarray(clip.tracks)
    if tracks.dtype != TRACK_RECORD or tracks.ndim != 1:
        raise FieldError(f"{where}.tracks", f"expected a 1-D array of track records "
                         f"{TRACK_RECORD.descr}, got {tracks.dtype} {tracks.shape}")
    return replace(
        clip,
        name=_text(clip.name, f"{where}.name"),
        duration=_float(clip.duration, f"{where}.duration"),
        sample_rate=_float(clip.sample_rate, f"{where}.sample_rate"),
        source_fps=_float(clip.source_fps, f"{where}.source_fps"),
        start_time=_float(clip.start_time, f"{where}.start_time"),
        frames=_int(clip.frames, f"{where}.frames"),
        tracks=np.ascontiguousarray(tracks),
        widths=_array(clip.widths, f"{where}.widths", _INT, np.uint8, ()),
        bits=_array(clip.bits, f"{where}.bits", _INT, np.uint8, ()),
        **validate_mesh.prepare_weight_tracks(clip, where),
        event_names=_strings(clip.event_names, f"{where}.event_names"),
        event_times=_array(clip.event_times, f"{where}.event_times", _FLOAT + _INT, np.float64,
                           ()),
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
    plain_metadata = json.loads(text)
    check_metadata(plain_metadata)
    if "source_to_engine" in plain_metadata:
        source_to_engine_matrix(plain_metadata["source_to_engine"])
    return plain_metadata
