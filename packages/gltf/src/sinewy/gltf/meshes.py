"""glTF meshes to engine meshes: every primitive mode to triangles, the primitives of a mesh as
submeshes over one vertex array, flat normals where the file has none, tangents, the skin's
influences and the morph targets (sparse deltas, one blend channel per target).

Vertices keep the file's order (glTF vertices are already unique); ``Mesh.corner_vertices``
maps each triangle corner of the file's index order to its vertex. Texture coordinates turn
from glTF's top-left origin to the engine's bottom-left (``v' = 1 - v``).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from sinewy.core.assets import Mesh, MorphTargets

from .document import Document
from .draco import EXTENSION, DracoPrimitive

TRIANGLES, TRIANGLE_STRIP, TRIANGLE_FAN = 4, 5, 6
_MODE_NAMES = {0: "POINTS", 1: "LINES", 2: "LINE_LOOP", 3: "LINE_STRIP"}


@dataclass
class _Primitive:
    positions: np.ndarray
    normals: np.ndarray | None
    uvs: np.ndarray
    uvs1: np.ndarray | None
    colors: np.ndarray | None
    tangents: np.ndarray | None
    triangles: np.ndarray  # int64 (T, 3) into this primitive's vertices
    joints: np.ndarray | None
    weights: np.ndarray | None
    targets: list[tuple[np.ndarray, np.ndarray]]  # (position, normal) deltas per target
    material: int


@dataclass
class MeshParts:
    """One engine mesh read from a glTF mesh: the mesh, its skin influences over the skin's
    joints (``None`` when the primitives carry none), the report counts and the glTF
    material of each submesh slot."""

    mesh: Mesh
    joints: np.ndarray | None
    weights: np.ndarray | None
    stats: dict[str, int]
    materials: list[int] = field(default_factory=list)


def triangles_of(doc: Document, mode: int, indices: np.ndarray, where: str) -> np.ndarray:
    """Triangle corner indices ``(T, 3)`` of a primitive's index list in ``mode``."""
    count = len(indices)
    if mode == TRIANGLES:
        whole = count - count % 3
        return indices[:whole].reshape(-1, 3)
    if mode in (TRIANGLE_STRIP, TRIANGLE_FAN) and count < 3:
        return np.zeros((0, 3), np.int64)
    i = np.arange(count - 2)
    if mode == TRIANGLE_STRIP:  # the spec: {v_i, v_(i + 1 + i % 2), v_(i + 2 - i % 2)}
        return np.stack([indices[i], indices[i + 1 + i % 2], indices[i + 2 - i % 2]], axis=1)
    if mode == TRIANGLE_FAN:  # the spec: {v_(i + 1), v_(i + 2), v_0}
        return np.stack([indices[i + 1], indices[i + 2], np.full_like(i, indices[0])], axis=1)
    raise doc.fail(f"{where}.mode", f"{mode!r}: expected 0..6")


def _flat(triangles: np.ndarray, positions: np.ndarray) -> np.ndarray:
    """Per-corner unit face normals ``(T * 3, 3)`` (the spec's flat normals)."""
    a, b, c = (positions[triangles[:, k]].astype(np.float64) for k in range(3))
    normal = np.cross(b - a, c - a)
    length = np.linalg.norm(normal, axis=1, keepdims=True)
    unit = np.where(length > 0, normal / np.where(length > 0, length, 1.0), [0.0, 1.0, 0.0])
    return np.repeat(unit, 3, axis=0)


def _primitive(doc: Document, primitive: Any, where: str, target_count: int | None
               ) -> _Primitive | None:
    if not isinstance(primitive, dict):
        raise doc.fail(where, "expected an object")
    attributes = primitive.get("attributes")
    if not isinstance(attributes, dict) or "POSITION" not in attributes:
        raise doc.fail(f"{where}.attributes", "expected an object with POSITION")
    mode = doc.integer(primitive.get("mode", TRIANGLES), f"{where}.mode", high=6)
    if mode in _MODE_NAMES:
        return None

    extensions = primitive.get("extensions") or {}
    draco = DracoPrimitive(doc, extensions[EXTENSION], attributes, where) \
        if EXTENSION in extensions else None

    def attribute(name: str, widths: tuple[int, ...]) -> np.ndarray | None:
        if name not in attributes:
            return None
        values = draco.attribute(name) if draco is not None else None
        if values is None:
            values = doc.accessor(attributes[name], f"{where}.attributes.{name}")
        if values.ndim != 2 or values.shape[1] not in widths or len(values) != len(positions):
            raise doc.fail(f"{where}.attributes.{name}", f"{values.shape}: expected "
                           f"{len(positions)} rows of {' or '.join(map(str, widths))}")
        return values

    positions = draco.attribute("POSITION") if draco is not None else None
    if positions is None:
        positions = doc.accessor(attributes["POSITION"], f"{where}.attributes.POSITION")
    if positions.ndim != 2 or positions.shape[1] != 3:
        raise doc.fail(f"{where}.attributes.POSITION", "expected a VEC3 accessor")
    positions = positions.astype(np.float32)
    count = len(positions)
    if draco is not None and draco.indices is not None:
        indices = draco.indices
        if len(indices) and (indices.min() < 0 or indices.max() >= count):
            raise doc.fail(f"{where}.extensions.{EXTENSION}", f"a face names vertex "
                                                             f"{int(indices.max())} of {count}")
    elif "indices" in primitive:
        indices = doc.accessor(primitive["indices"], f"{where}.indices")
        if indices.shape[1:] != (1,) or indices.dtype.kind != "u":
            raise doc.fail(f"{where}.indices", "expected an unsigned SCALAR accessor")
        indices = indices[:, 0].astype(np.int64)
        if len(indices) and indices.max() >= count:
            raise doc.fail(f"{where}.indices", f"index {int(indices.max())} past the vertex "
                                               f"count {count}")
    else:
        indices = np.arange(count, dtype=np.int64)
    triangles = triangles_of(doc, mode, indices, where)
    uvs = attribute("TEXCOORD_0", (2,))
    uvs = np.zeros((count, 2), np.float32) if uvs is None else _flip_v(uvs)
    uvs1 = attribute("TEXCOORD_1", (2,))
    colors = attribute("COLOR_0", (3, 4))
    if colors is not None:
        colors = colors.astype(np.float32)
        if colors.shape[1] == 3:
            colors = np.column_stack([colors, np.ones(count, np.float32)])
    normals = attribute("NORMAL", (3,))
    tangents = attribute("TANGENT", (4,))
    joints, weights = _influences(doc, attributes, where, count, attribute)
    raw_targets = primitive.get("targets", [])
    if not isinstance(raw_targets, list) or (target_count is not None and
                                             len(raw_targets) != target_count):
        raise doc.fail(f"{where}.targets", f"expected {target_count} morph targets, as the "
                                           "mesh's other primitives")
    targets = []
    for t, target in enumerate(raw_targets):
        if not isinstance(target, dict):
            raise doc.fail(f"{where}.targets[{t}]", "expected an object")
        deltas = []
        for name in ("POSITION", "NORMAL"):
            if name in target:
                delta = doc.accessor(target[name], f"{where}.targets[{t}].{name}")
                if delta.shape != (count, 3):
                    raise doc.fail(f"{where}.targets[{t}].{name}",
                                   f"{delta.shape}: expected ({count}, 3)")
                deltas.append(delta.astype(np.float32))
            else:
                deltas.append(np.zeros((count, 3), np.float32))
        targets.append((deltas[0], deltas[1]))
    material = primitive.get("material", -1)
    if material != -1:
        doc.item("materials", material, f"{where}.material")
    return _Primitive(positions, None if normals is None else normals.astype(np.float32), uvs,
                      None if uvs1 is None else _flip_v(uvs1), colors,
                      None if tangents is None else tangents.astype(np.float32), triangles,
                      joints, weights, targets, material)


def _influences(doc: Document, attributes: dict[str, Any], where: str, count: int,
                attribute: Any) -> tuple[np.ndarray | None, np.ndarray | None]:
    """JOINTS_n / WEIGHTS_n side by side ``(V, 4n)``, or ``(None, None)``."""
    joints, weights = [], []
    for n in range(8):
        if f"JOINTS_{n}" not in attributes:
            break
        if f"WEIGHTS_{n}" not in attributes:
            raise doc.fail(f"{where}.attributes", f"JOINTS_{n} without WEIGHTS_{n}")
        j = attribute(f"JOINTS_{n}", (4,))
        w = attribute(f"WEIGHTS_{n}", (4,))
        if j.shape != (count, 4) or j.dtype.kind != "u" or w.shape != (count, 4):
            raise doc.fail(f"{where}.attributes.JOINTS_{n}", f"expected {count} unsigned VEC4 "
                           "joints and VEC4 weights")
        joints.append(j.astype(np.int64))
        weights.append(w.astype(np.float64))
    if not joints:
        return None, None
    return np.concatenate(joints, axis=1), np.concatenate(weights, axis=1)


def read_mesh(doc: Document, index: int, node: int, name: str, warnings: list[str]
              ) -> MeshParts | None:
    """The glTF mesh ``index`` as one engine mesh on node row ``node`` (``None`` when it has no
    triangles)."""
    gltf_mesh = doc.item("meshes", index, "node.mesh")
    where = f"meshes[{index}]"
    primitives = gltf_mesh.get("primitives")
    if not isinstance(primitives, list) or not primitives:
        raise doc.fail(f"{where}.primitives", "expected a non-empty array")
    parts: list[_Primitive] = []
    target_count = None
    for p, primitive in enumerate(primitives):
        read = _primitive(doc, primitive, f"{where}.primitives[{p}]", target_count)
        if read is None:
            mode = _MODE_NAMES[primitive.get("mode")]
            warnings.append(f"{where}.primitives[{p}]: mode {mode} has no triangles, skipped")
            continue
        target_count = len(read.targets)
        parts.append(read)
    if not parts:
        return None
    if any((p.joints is None) != (parts[0].joints is None) for p in parts):
        raise doc.fail(f"{where}.primitives", "some primitives have JOINTS_0 and some not")
    # Flat normals: a primitive without normals gets one vertex per corner.
    for part in parts:
        if part.normals is None:
            corners = part.triangles.reshape(-1)
            part.normals = _flat(part.triangles, part.positions).astype(np.float32)
            for key in ("positions", "uvs", "uvs1", "colors", "tangents", "joints", "weights"):
                value = getattr(part, key)
                if value is not None:
                    setattr(part, key, value[corners])
            part.targets = [(pd[corners], nd[corners]) for pd, nd in part.targets]
            part.triangles = np.arange(len(corners)).reshape(-1, 3)
    first, corner_maps, submeshes, slots, offsets = 0, [], [], [], [0]
    for slot, part in enumerate(parts):
        corner_maps.append(part.triangles.reshape(-1) + offsets[-1])
        submeshes.append((first, part.triangles.size, slot))
        first += part.triangles.size
        slots.append(part.material)
        offsets.append(offsets[-1] + len(part.positions))
    vertices = offsets[-1]
    corners = np.concatenate(corner_maps)
    index_type = np.uint16 if vertices <= 65535 else np.uint32
    tangents = None
    if all(p.tangents is not None for p in parts):
        tangents = np.concatenate([p.tangents for p in parts])
        tangents[:, :3] = _unit(tangents[:, :3])
        tangents[:, 3] = np.where(tangents[:, 3] < 0, -1.0, 1.0)
    mesh = Mesh(
        uvs1=_joined([p.uvs1 for p in parts], [len(p.positions) for p in parts], 2, 0.0),
        colors=_joined([p.colors for p in parts], [len(p.positions) for p in parts], 4, 1.0),
        name=str(gltf_mesh.get("name") or name),
        node=node,
        positions=np.concatenate([p.positions for p in parts]),
        normals=_unit(np.concatenate([p.normals for p in parts])),
        uvs=np.concatenate([p.uvs for p in parts]),
        indices=corners.astype(index_type),
        submeshes=np.array(submeshes, np.int32).reshape(-1, 3),
        materials=[f"material{s}" if s >= 0 else "default" for s in slots],
        corner_vertices=corners.astype(np.uint32),
        tangents=tangents,
    )
    mesh.morph_targets = _morph_targets(doc, gltf_mesh, parts, target_count or 0)
    joints = weights = None
    if parts[0].joints is not None:
        joints = np.concatenate([p.joints for p in parts])
        weights = np.concatenate([p.weights for p in parts])
    stats = {"corners": len(corners), "triangles": int(len(corners) // 3),
             "vertices": int(vertices)}
    return MeshParts(mesh, joints, weights, stats, slots)


def _flip_v(uvs: np.ndarray) -> np.ndarray:
    """glTF texture coordinates (origin top left) in the engine's (bottom left)."""
    return np.column_stack([uvs[:, 0], 1.0 - uvs[:, 1]]).astype(np.float32)


def _joined(values: list[np.ndarray | None], counts: list[int], width: int, fill: float
            ) -> np.ndarray | None:
    """An optional attribute over all primitives (``fill`` where one lacks it), or None."""
    if all(v is None for v in values):
        return None
    return np.concatenate([np.full((n, width), fill, np.float32) if v is None else v
                           for v, n in zip(values, counts, strict=True)])


def _unit(normals: np.ndarray) -> np.ndarray:
    length = np.linalg.norm(normals, axis=1, keepdims=True)
    return np.where(length > 0, normals / np.where(length > 0, length, 1), [0, 1, 0]
                    ).astype(np.float32)


def _morph_targets(doc: Document, gltf_mesh: dict[str, Any], parts: list[_Primitive],
                   count: int) -> MorphTargets | None:
    """One blend channel per target (one shape at full weight 1), sparse deltas."""
    if not count:
        return None
    extras = gltf_mesh.get("extras")
    names = extras.get("targetNames") if isinstance(extras, dict) else None
    if not (isinstance(names, list) and len(names) == count and
            all(isinstance(n, str) for n in names)):
        names = [f"target{t}" for t in range(count)]
    default = gltf_mesh.get("weights", [0.0] * count)
    weights = doc.vector(default, count, "mesh.weights")
    vertices, position_deltas, normal_deltas, ranges = [], [], [], []
    for t in range(count):
        positions = np.concatenate([p.targets[t][0] for p in parts])
        normals = np.concatenate([p.targets[t][1] for p in parts])
        moved = np.flatnonzero(np.any(positions != 0, axis=1) | np.any(normals != 0, axis=1))
        ranges.append((sum(len(v) for v in vertices), len(moved)))
        vertices.append(moved)
        position_deltas.append(positions[moved])
        normal_deltas.append(normals[moved])
    return MorphTargets(
        channel_names=list(names),
        channel_shapes=np.stack([np.arange(count), np.ones(count)], axis=1).astype(np.uint32),
        channel_weights=weights.astype(np.float32),
        shape_names=list(names),
        shape_weights=np.ones(count, np.float32),
        shape_ranges=np.array(ranges, np.uint32).reshape(-1, 2),
        vertices=np.concatenate(vertices).astype(np.uint32),
        position_deltas=np.concatenate(position_deltas).reshape(-1, 3),
        normal_deltas=np.concatenate(normal_deltas).reshape(-1, 3),
    )
