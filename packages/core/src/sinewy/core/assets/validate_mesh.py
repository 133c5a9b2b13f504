"""Checks of the version-3 mesh data: the two forms of normals, UVs and skin weights, the
optional corner map, material slots, materials and images, blend shapes and blend weight tracks
(``validate.py`` calls these; ``prepare_*`` for the writer, ``check_*`` for both sides)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from . import packing
from . import validate as base
from .model import (
    ALPHA_BLEND,
    ALPHA_MASK,
    ALPHA_OPAQUE,
    MAX_IMAGE_PIXELS,
    TEXTURE_SLOTS,
    Asset,
    Clip,
    ImageData,
    MaterialData,
    Mesh,
    MorphTargets,
    Skin,
    has_form,
)

_F, _I = "f", "iu"  # float and integer dtype kinds (as validate.py)


def prepare_vertex_forms(mesh: Any, where: str, prepared: Mesh) -> None:
    """Set ``prepared``'s stored normals and UVs from ``mesh``'s (checked) stored or float
    form; float normals of any length are normalised (a zero one becomes +Z)."""
    v = len(prepared.positions)
    if has_form(mesh, "normals_oct16"):
        prepared.normals_oct16 = base._array(mesh.normals_oct16, f"{where}.normals_oct16", _I,
                                             np.int16, (2,))
    else:
        normals = base._array(_form(mesh, "normals", where), f"{where}.normals", _F, np.float32,
                              (3,))
        base._rows(normals, v, f"{where}.normals")
        prepared.normals_oct16 = packing.encode_normals(normals)
    if has_form(mesh, "uvs_unorm16"):
        prepared.uvs_unorm16 = base._array(mesh.uvs_unorm16, f"{where}.uvs_unorm16", _I,
                                           np.uint16, (2,))
        value_range = np.asarray(mesh.uv_range)
        if value_range.shape != (4,) or value_range.dtype.kind != "f":
            raise base.FieldError(f"{where}.uv_range", f"expected float (4,), got "
                                  f"{value_range.dtype} {value_range.shape}")
        prepared.uv_range = np.ascontiguousarray(value_range, np.float32)
    else:
        uvs = base._array(_form(mesh, "uvs", where), f"{where}.uvs", _F, np.float32, (2,))
        base._rows(uvs, v, f"{where}.uvs")
        value_range = packing.uv_range(uvs)
        prepared.uvs_unorm16, prepared.uv_range = packing.encode_uvs(uvs, value_range), \
            value_range


def _form(item: Any, name: str, where: str) -> Any:
    try:
        return getattr(item, name)
    except AttributeError:
        raise base.FieldError(f"{where}.{name}", "missing (neither form is set)") from None


def prepare_mesh_extras(mesh: Any, where: str) -> dict[str, Any]:
    """The checked optional mesh fields: corner map, material ids, skin_to_node, morphs."""
    corners = mesh.corner_vertices
    ids = mesh.material_ids
    slots = len(base._list(mesh.materials, f"{where}.materials"))
    return {
        "corner_vertices": None if corners is None else base._array(
            corners, f"{where}.corner_vertices", _I, np.uint32, ()),
        "material_ids": np.full(slots, -1, np.int32) if ids is None else base._array(
            ids, f"{where}.material_ids", _I, np.int32, ()),
        "skin_to_node": None if mesh.skin_to_node is None else base._matrix(
            mesh.skin_to_node, f"{where}.skin_to_node"),
        "morph_targets": None if mesh.morph_targets is None else _prepare_morph_targets(
            mesh.morph_targets, f"{where}.morph_targets"),
        **{field: None if getattr(mesh, field) is None else base._array(
            getattr(mesh, field), f"{where}.{field}", _F, np.float32, (width,))
           for field, width in (("tangents", 4), ("uvs1", 2), ("colors", 4))},
    }


def _prepare_morph_targets(targets: Any, where: str) -> MorphTargets:
    if not isinstance(targets, MorphTargets):
        raise base.FieldError(where, f"expected MorphTargets, got {type(targets).__name__}")
    return MorphTargets(
        channel_names=base._strings(targets.channel_names, f"{where}.channel_names"),
        channel_shapes=base._array(targets.channel_shapes, f"{where}.channel_shapes", _I,
                                   np.uint32, (2,)),
        channel_weights=base._array(targets.channel_weights, f"{where}.channel_weights", _F,
                                    np.float32, ()),
        shape_names=base._strings(targets.shape_names, f"{where}.shape_names"),
        shape_weights=base._array(targets.shape_weights, f"{where}.shape_weights", _F,
                                  np.float32, ()),
        shape_ranges=base._array(targets.shape_ranges, f"{where}.shape_ranges", _I, np.uint32,
                                 (2,)),
        vertices=base._array(targets.vertices, f"{where}.vertices", _I, np.uint32, ()),
        position_deltas=base._array(targets.position_deltas, f"{where}.position_deltas", _F,
                                    np.float32, (3,)),
        normal_deltas=base._array(targets.normal_deltas, f"{where}.normal_deltas", _F,
                                  np.float32, (3,)),
    )


def prepare_weights(skin: Any, where: str, width: tuple[int, ...]) -> np.ndarray:
    """The skin's unorm16 weights: given, or encoded from checked float weights."""
    if has_form(skin, "weights_unorm16"):
        return base._array(skin.weights_unorm16, f"{where}.weights_unorm16", _I, np.uint16,
                           width)
    weights = base._array(_form(skin, "weights", where), f"{where}.weights", _F, np.float32,
                          width)
    base.check_weights(weights, f"{where}.weights")
    return packing.encode_weights(weights)


def prepare_weight_tracks(clip: Any, where: str) -> dict[str, np.ndarray]:
    """A clip's blend weight track arrays in their contract dtypes."""
    return {
        "weight_channel": base._array(clip.weight_channel, f"{where}.weight_channel", _I,
                                      np.uint32, ()),
        "weight_key_offset": base._array(clip.weight_key_offset, f"{where}.weight_key_offset",
                                         _I, np.uint32, ()),
        "weight_key_frames": base._array(clip.weight_key_frames, f"{where}.weight_key_frames",
                                         _I, np.uint16, ()),
        "weight_values": base._array(clip.weight_values, f"{where}.weight_values", _F,
                                     np.float32, ()),
    }


def prepare_materials(asset: Asset) -> tuple[list[MaterialData], list[ImageData]]:
    """The asset's materials and images, checked and in their contract types."""
    materials = []
    for i, material in enumerate(base._list(asset.materials, "materials")):
        where = f"materials[{i}]"
        if not isinstance(material, MaterialData):
            raise base.FieldError(where, f"expected MaterialData, got {type(material).__name__}")
        materials.append(MaterialData(
            base._text(material.name, f"{where}.name"),
            _vector(material.base_color, f"{where}.base_color", 4),
            _vector(material.emissive, f"{where}.emissive", 3),
            **{key: base._float(getattr(material, key), f"{where}.{key}") for key in (
                "metallic", "roughness", "normal_scale", "occlusion_strength",
                "alpha_cutoff")},
            **{f"{key}_texture": base._int(getattr(material, f"{key}_texture"),
                                           f"{where}.{key}_texture") for key in TEXTURE_SLOTS},
            alpha_mode=base._int(material.alpha_mode, f"{where}.alpha_mode"),
            double_sided=bool(material.double_sided),
            uv_sets=_slots(material.uv_sets, f"{where}.uv_sets", _I, np.uint8, ()),
            uv_transforms=_slots(material.uv_transforms, f"{where}.uv_transforms", _F,
                                 np.float32, (2, 3))))
    images = []
    for i, image in enumerate(base._list(asset.images, "images")):
        where = f"images[{i}]"
        if not isinstance(image, ImageData):
            raise base.FieldError(where, f"expected ImageData, got {type(image).__name__}")
        data = image.data
        if isinstance(data, bytes | bytearray | memoryview):
            data = np.frombuffer(bytes(data), np.uint8)
        images.append(ImageData(base._text(image.name, f"{where}.name"),
                                base._array(data, f"{where}.data", _I, np.uint8, ()),
                                base._int(image.width, f"{where}.width"),
                                base._int(image.height, f"{where}.height")))
    return materials, images


#: How far a stored tangent's length may be from 1.
TANGENT_TOLERANCE = 1e-3


def _check_tangents(tangents: np.ndarray, v: int, field: str) -> None:
    base._rows(tangents, v, field)
    if not np.isfinite(tangents).all():
        raise base.FieldError(field, "expected finite values")
    squares = np.einsum("ij,ij->i", tangents[:, :3], tangents[:, :3])  # no sqrt: |l^2 - 1|
    if len(tangents) and (np.abs(squares - 1).max() > 2 * TANGENT_TOLERANCE or
                          not np.all(np.abs(tangents[:, 3]) == 1)):
        raise base.FieldError(field, "expected unit xyz and handedness w of +1 or -1")


def _slots(value: Any, field: str, kinds: str, dtype: Any, tail: tuple[int, ...]
           ) -> np.ndarray:
    """One ``tail``-shaped value per texture slot (``TEXTURE_SLOTS``)."""
    array = base._array(value, field, kinds, dtype, tail)
    if len(array) != len(TEXTURE_SLOTS):
        raise base.FieldError(field, f"expected {len(TEXTURE_SLOTS)} rows (one per texture "
                              f"slot), got {len(array)}")
    return array


def _vector(value: Any, field: str, size: int) -> np.ndarray:
    array = np.asarray(value)
    if array.shape != (size,) or array.dtype.kind not in "fiu":
        raise base.FieldError(field, f"expected ({size},) numbers, got {array.dtype} "
                              f"{array.shape}")
    if not np.isfinite(array).all():
        raise base.FieldError(field, "expected finite values")
    return np.ascontiguousarray(array, np.float32)


# ---------------------------------------------------------------- cross references


def check_vertex_forms(mesh: Mesh, v: int, where: str) -> None:
    """Stored normals and UVs: V rows; a finite UV range with extents >= 0."""
    base._rows(mesh.normals_oct16, v, f"{where}.normals_oct16")
    base._rows(mesh.uvs_unorm16, v, f"{where}.uvs_unorm16")
    low_u, low_v, extent_u, extent_v = mesh.uv_range.tolist()  # few numbers: no numpy calls
    if not all(map(math.isfinite, (low_u, low_v, extent_u, extent_v))) or \
            min(extent_u, extent_v) < 0:
        raise base.FieldError(f"{where}.uv_range", "expected a finite range with extents >= 0")


def check_mesh_extras(mesh: Mesh, v: int, materials: int, where: str) -> None:
    """Corner map, material slots (one id per slot, -1..materials-1), tangents (V rows,
    finite, unit xyz, w = +-1), second UVs and colours (V rows, finite) and blend shapes."""
    if mesh.tangents is not None:
        _check_tangents(np.asarray(mesh.tangents), v, f"{where}.tangents")
    for field in ("uvs1", "colors"):
        values = getattr(mesh, field)
        if values is not None:
            base._rows(values, v, f"{where}.{field}")
            if not np.isfinite(values).all():
                raise base.FieldError(f"{where}.{field}", "expected finite values")
    if mesh.corner_vertices is not None:
        base._below(mesh.corner_vertices, v, f"{where}.corner_vertices", "the vertex count")
    ids = mesh.material_ids
    base._rows(ids, len(mesh.materials), f"{where}.material_ids")
    if len(ids) and (base._min(ids) < -1 or base._max(ids) >= materials):
        raise base.FieldError(f"{where}.material_ids", f"expected -1 (none) or material "
                              f"indices in 0..{materials - 1}")
    if mesh.skin_to_node is not None:
        base.check_finite(mesh.skin_to_node, f"{where}.skin_to_node")
    if mesh.morph_targets is not None:
        _check_morph_targets(mesh.morph_targets, v, f"{where}.morph_targets")


def _check_morph_targets(targets: MorphTargets, v: int, where: str) -> None:
    channels, shapes = targets.channel_shapes, targets.shape_ranges
    base._rows(targets.channel_weights, len(channels), f"{where}.channel_weights")
    base._rows(targets.channel_names, len(channels), f"{where}.channel_names")
    base._rows(targets.shape_weights, len(shapes), f"{where}.shape_weights")
    base._rows(targets.shape_names, len(shapes), f"{where}.shape_names")
    deltas = len(targets.vertices)
    base._rows(targets.position_deltas, deltas, f"{where}.position_deltas")
    base._rows(targets.normal_deltas, deltas, f"{where}.normal_deltas")
    base.check_finite(targets.position_deltas, f"{where}.position_deltas")
    base.check_finite(targets.normal_deltas, f"{where}.normal_deltas")
    first, count = channels[:, 0].astype(np.int64), channels[:, 1].astype(np.int64)
    if len(channels) and (first[0] != 0 or (count < 1).any()
                          or (first[1:] != (first + count)[:-1]).any()
                          or first[-1] + count[-1] != len(shapes)):
        raise base.FieldError(f"{where}.channel_shapes", f"expected consecutive runs of at "
                              f"least one shape covering the {len(shapes)} shapes")
    weights = targets.shape_weights
    if not np.isfinite(weights).all() or (weights == 0).any() or \
            not np.isfinite(targets.channel_weights).all():
        raise base.FieldError(f"{where}.shape_weights", "expected finite, non-zero weights")
    step = np.diff(weights.astype(np.float64)) > 0
    step[first[1:] - 1] = True  # the step between two channels is not a step in weight
    if not step.all():
        raise base.FieldError(f"{where}.shape_weights", "expected increasing full weights "
                              "within each channel")
    start, size = shapes[:, 0].astype(np.int64), shapes[:, 1].astype(np.int64)
    if len(shapes) and (start[0] != 0 or (start[1:] != (start + size)[:-1]).any()
                        or start[-1] + size[-1] != deltas):
        raise base.FieldError(f"{where}.shape_ranges", f"expected consecutive delta ranges "
                              f"covering the {deltas} deltas")
    base._below(targets.vertices, v, f"{where}.vertices", "the vertex count")
    rising = np.diff(targets.vertices.astype(np.int64)) > 0
    rising[start[1:][size[1:] > 0] - 1] = True
    if not rising.all():
        raise base.FieldError(f"{where}.vertices", "expected increasing vertices within each "
                              "shape")


def check_weights_stored(skin: Skin, where: str) -> None:
    """unorm16 weights whose rows sum to exactly 65535."""
    sums = skin.weights_unorm16.sum(axis=1, dtype=np.uint32)
    if len(sums) and (base._min(sums) != 65535 or base._max(sums) != 65535):
        row = int(np.flatnonzero(sums != 65535)[0])
        raise base.FieldError(f"{where}.weights_unorm16", f"row {row} sums to {int(sums[row])},"
                              " expected 65535")


def check_weight_tracks(clip: Clip, channels: int, where: str) -> None:
    """Tracks of distinct channels below ``channels``; keys as for transform tracks."""
    tracks = clip.weight_channel
    base._rows(clip.weight_key_offset, len(tracks) + 1, f"{where}.weight_key_offset")
    if not len(tracks):
        if clip.weight_key_offset[0] != 0 or len(clip.weight_key_frames) or \
                len(clip.weight_values):
            raise base.FieldError(f"{where}.weight_key_offset", "expected [0] and no keys for "
                                  "no tracks")
        return
    base._below(tracks, channels, f"{where}.weight_channel", "the blend channel count")
    if len(np.unique(tracks)) != len(tracks):
        raise base.FieldError(f"{where}.weight_channel", "two tracks animate the same channel")
    offsets = clip.weight_key_offset.astype(np.int64)
    keys = len(clip.weight_key_frames)
    base._rows(clip.weight_values, keys, f"{where}.weight_values")
    if offsets[0] != 0 or offsets[-1] != keys or (np.diff(offsets) < 1).any():
        raise base.FieldError(f"{where}.weight_key_offset", f"expected 0, increasing by at "
                              f"least 1 key per track, ending at {keys} (the key count)")
    rising = np.diff(clip.weight_key_frames.astype(np.int64)) > 0
    rising[offsets[1:-1] - 1] = True
    if not rising.all():
        raise base.FieldError(f"{where}.weight_key_frames", "frame numbers must increase within "
                              "a track")
    if int(clip.weight_key_frames.max()) >= clip.frames:
        raise base.FieldError(f"{where}.weight_key_frames", f"frame numbers must be below "
                              f"{clip.frames} (the clip's frames)")
    if not np.isfinite(clip.weight_values).all():
        raise base.FieldError(f"{where}.weight_values", "expected finite values")


def check_materials(asset: Asset) -> None:
    """Texture indices in range; each image's data starts like a PNG or a JPEG file."""
    for i, material in enumerate(asset.materials):
        where = f"materials[{i}]"
        for slot in TEXTURE_SLOTS:
            if not -1 <= getattr(material, f"{slot}_texture") < len(asset.images):
                raise base.FieldError(f"{where}.{slot}_texture", f"expected -1 (none) or an "
                                      f"image index in 0..{len(asset.images) - 1}")
        if material.alpha_mode not in (ALPHA_OPAQUE, ALPHA_MASK, ALPHA_BLEND):
            raise base.FieldError(f"{where}.alpha_mode", "expected 0 (OPAQUE), 1 (MASK) or 2 "
                                  "(BLEND)")
        if int(np.max(material.uv_sets)) > 1:
            raise base.FieldError(f"{where}.uv_sets", "expected UV set 0 or 1 per texture")
        for key in ("normal_scale", "occlusion_strength", "alpha_cutoff"):
            if not math.isfinite(getattr(material, key)):
                raise base.FieldError(f"{where}.{key}", "expected a finite number")
        if not np.isfinite(material.uv_transforms).all():
            raise base.FieldError(f"{where}.uv_transforms", "expected finite values")
    for i, image in enumerate(asset.images):
        if not image.format:
            raise base.FieldError(f"images[{i}].data", "expected PNG or JPEG file bytes")
        if not 0 < image.width <= 65536 or not 0 < image.height <= 65536:
            raise base.FieldError(f"images[{i}]", f"size {image.width}x{image.height}, "
                                  "expected 1..65536 pixels each way")
        if image.width * image.height > MAX_IMAGE_PIXELS:
            raise base.FieldError(f"images[{i}]", f"size {image.width}x{image.height}, expected "
                                  f"at most {MAX_IMAGE_PIXELS} pixels")
