"""The only module that touches the ``ufbx`` binding (0.0.5, memory-unsafe: docs/fbx.md).

``read_scene`` and ``read_info`` run the extraction in a spawned child process (one task per
child): a native crash becomes an ``FbxError`` for the caller, and the scenes that are never freed
die with the child. Inside the child the rules of ``shared/docs/ufbx.md`` hold: every element
wrapper and every native list gets a large extra reference count before use, native lists are
read once by index, data is copied into numpy, and ``scene.free()`` is never called.
"""

from __future__ import annotations

import ctypes
import os
from pathlib import Path
from typing import Any

import numpy as np
from sinewy.core.assets import Mesh, Nodes

from . import space
from .diagnose import diagnose
from .errors import FbxError
from .geometry import deduplicate, triangulate
from .scene import RawClip, RawScene, RawSkin
from .worker import IsolatedWorker, run_isolated

#: Frames per clip that the format's uint16 key frame numbers can address.
MAX_FRAMES = 65536
#: Sample rate used when a file's frame rate is missing or absurd.
FALLBACK_FPS = 30.0

_PIN = 1 << 24


def _pin(obj: Any) -> Any:
    """Give a binding object a large extra reference count so it is never freed (ufbx.md)."""
    if obj is not None:
        ctypes.c_ssize_t.from_address(id(obj)).value += _PIN
    return obj


def _items(native_list: Any) -> list[Any]:
    """A native list read once by index into a Python list, every item pinned."""
    _pin(native_list)
    return [_pin(native_list[i]) for i in range(len(native_list))]


def _array(native_list: Any, dtype: Any, width: int = 0) -> np.ndarray:
    """A copy of a buffer-exporting native list (pinned first) as numpy."""
    _pin(native_list)
    count = len(native_list)
    if count == 0:
        return np.zeros((0, width) if width else (0,), dtype=dtype)
    return np.array(native_list, dtype=dtype, copy=True)


def _matrix(m: Any) -> np.ndarray:
    """A ufbx ``Matrix`` (four columns) as a (4, 4) float64 column-vector matrix."""
    out = np.eye(4)
    for column in range(4):
        out[:3, column] = m[column]
    return out


# ----------------------------------------------------------------------------------------------
# In the child process


def _load(path: str) -> Any:
    import ufbx

    try:
        scene = ufbx.load_file(
            path,
            inherit_mode_handling=ufbx.InheritModeHandling.COMPENSATE,
            file_format=ufbx.FileFormat.FBX,
            generate_missing_normals=True,
        )
    except ufbx.UfbxError as error:
        message = str(error).strip() or type(error).__name__
        hint = diagnose(Path(path).read_bytes())
        raise FbxError(f"not a readable FBX file: {hint or 'the reader rejected its content'} "
                       f"(ufbx: {message})") from None
    _pin(scene)
    _items(scene.elements)
    return scene


def _conversion(scene: Any, warnings: list[str]) -> tuple[np.ndarray, float]:
    """The source axes as a permutation and the unit in metres (with warnings on fallbacks)."""
    settings = scene.settings
    axes = settings.axes
    try:
        permutation = space.axis_permutation(int(axes.right), int(axes.up), int(axes.front))
    except ValueError as error:
        warnings.append(f"scene settings: {error}; assuming Y up, right-handed")
        permutation = np.eye(3)
    unit = float(settings.unit_meters)
    if not np.isfinite(unit) or unit <= 0:
        warnings.append(f"scene settings: unit {unit} m is invalid; assuming centimetres")
        unit = 0.01
    return permutation, unit


def _frame_rate(scene: Any, warnings: list[str]) -> float:
    fps = float(scene.settings.frames_per_second)
    if not np.isfinite(fps) or not 1.0 <= fps <= 1000.0:
        warnings.append(f"scene settings: frame rate {fps} is invalid; sampling at "
                        f"{FALLBACK_FPS:g} Hz")
        return FALLBACK_FPS
    return fps


def _transform(t: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    return np.array(t.translation), np.array(t.rotation), np.array(t.scale)


def _read_nodes(
    all_nodes: list[Any], clusters: list[Any], permutation: np.ndarray, unit: float
) -> tuple[Nodes, dict[int, int], np.ndarray]:
    """Nodes (without ufbx's synthetic root) in depth order, the map ufbx typed id -> our row,
    and the rest-pose local TRS in source space (N, 10)."""
    native = [n for n in all_nodes if not n.is_root]
    bones = {c.bone_node.typed_id for c in clusters if c.bone_node is not None}
    order = sorted(range(len(native)), key=lambda i: (native[i].node_depth, i))
    index = {native[i].typed_id: row for row, i in enumerate(order)}
    count = len(order)
    names: list[str] = []
    parents = np.full(count, -1, dtype=np.int32)
    depth = np.zeros(count, dtype=np.int64)
    trs = np.zeros((count, 10))
    is_bone = np.zeros(count, dtype=bool)
    for row, i in enumerate(order):
        node = native[i]
        names.append(node.name)
        parent = node.parent
        if parent is not None and not parent.is_root:
            parents[row] = index[parent.typed_id]
        depth[row] = node.node_depth
        t, r, s = _transform(node.local_transform)
        trs[row] = np.concatenate([t, r, s])
        is_bone[row] = node.bone is not None or node.typed_id in bones
    t, r, s = space.convert_trs(permutation, unit, trs[:, :3], trs[:, 3:7], trs[:, 7:])
    starts = np.flatnonzero(np.diff(depth, prepend=-1))
    ends = np.append(starts[1:], count) if count else starts
    levels = np.stack([starts, ends], axis=1).astype(np.int32)
    nodes = Nodes(
        names=names,
        parents=parents,
        levels=levels.reshape(-1, 2),
        translation=t.astype(np.float32),
        rotation=r.astype(np.float32),
        scale=s.astype(np.float32),
        is_bone=is_bone,
    )
    return nodes, index, trs


def _attribute(vertex_attribute: Any, width: int, corners: int) -> np.ndarray | None:
    """A per-corner attribute (values indexed per corner), or None when the mesh lacks it."""
    if not vertex_attribute.exists:
        return None
    _pin(vertex_attribute)
    values = _array(vertex_attribute.values, np.float64, width).reshape(-1, width)
    indices = _array(vertex_attribute.indices, np.int64)
    if len(indices) != corners or (len(indices) and indices.max() >= len(values)):
        raise FbxError(f"vertex attribute indices out of range ({len(values)} values)")
    return values[indices]


def _skin_influences(
    mesh: Any, control_points: int, bone_index: dict[int, int], warnings: list[str], name: str
) -> tuple[np.ndarray, np.ndarray, list[int], list[np.ndarray]] | None:
    """Per control point (joints (P, M) into the cluster list, weights (P, M)) with all
    influences sorted by weight, plus each kept cluster's node and geometry_to_bone."""
    deformers = _items(mesh.skin_deformers)
    if not deformers:
        return None
    if len(deformers) > 1:
        warnings.append(f"mesh {name!r}: {len(deformers)} skin deformers, only the first is used")
    skin = deformers[0]
    clusters = _items(skin.clusters)
    span = _array(skin.vertices, np.float64, 3).reshape(-1, 3)
    pairs = _array(skin.weights, np.float64, 2).reshape(-1, 2)
    if len(span) != control_points:
        raise FbxError(f"mesh {name!r}: skin has {len(span)} vertices, mesh {control_points}")
    begin = span[:, 0].astype(np.int64)
    count = span[:, 1].astype(np.int64)
    if len(pairs) and (begin + count).max() > len(pairs):
        raise FbxError(f"mesh {name!r}: skin weight ranges exceed the {len(pairs)} weights")
    cluster = pairs[:, 0].astype(np.int64)
    weight = pairs[:, 1]
    if len(cluster) and (cluster.min() < 0 or cluster.max() >= len(clusters)):
        raise FbxError(f"mesh {name!r}: skin weight names cluster {cluster.max()} of "
                       f"{len(clusters)}")
    # Clusters without a bone cannot move anything: drop their weights.
    valid = np.array([c.bone_node is not None for c in clusters], dtype=bool)
    if not valid.all():
        warnings.append(f"mesh {name!r}: {int((~valid).sum())} skin clusters have no bone; "
                        "their weights are dropped")
    bones = [bone_index[c.bone_node.typed_id] if c.bone_node is not None else -1
             for c in clusters]
    binds = [_matrix(c.geometry_to_bone) for c in clusters]
    width = max(1, int(count.max()) if len(count) else 1)
    joints = np.zeros((control_points, width), dtype=np.int32)
    weights = np.zeros((control_points, width))
    slot = np.arange(width)
    mask = slot[None, :] < count[:, None]
    source = np.where(mask, begin[:, None] + slot[None, :], 0)
    if len(pairs):
        joints[mask] = cluster[source[mask]]
        weights[mask] = weight[source[mask]]
    weights[~valid[joints]] = 0.0
    weights[~np.isfinite(weights) | (weights < 0)] = 0.0
    return joints, weights, bones, binds


def _read_mesh(
    node: Any,
    row: int,
    bone_index: dict[int, int],
    conversion: np.ndarray,
    permutation: np.ndarray,
    warnings: list[str],
) -> tuple[Mesh, RawSkin | None, dict[str, int]]:
    mesh = _pin(node.mesh)
    name = node.name or mesh.name
    positions_cp = _array(mesh.vertices, np.float64, 3).reshape(-1, 3)
    vertex_of_corner = _array(mesh.vertex_indices, np.int64)
    faces = _array(mesh.faces, np.int64, 2).reshape(-1, 2)
    corners = len(vertex_of_corner)
    if len(vertex_of_corner) and vertex_of_corner.max() >= len(positions_cp):
        raise FbxError(f"mesh {name!r}: vertex index {vertex_of_corner.max()} of "
                       f"{len(positions_cp)} control points")
    if len(faces) and (faces[:, 0] + faces[:, 1]).max() > corners:
        raise FbxError(f"mesh {name!r}: faces exceed its {corners} polygon corners")
    positions = positions_cp[vertex_of_corner]
    normals = _attribute(mesh.vertex_normal, 3, corners)
    if normals is None:
        normals = np.zeros((corners, 3))
    uvs = _attribute(mesh.vertex_uv, 2, corners)
    if uvs is None:
        uvs = np.zeros((corners, 2))
    if _items(mesh.cache_deformers):
        warnings.append(f"mesh {name!r}: vertex cache deformers are not supported and were "
                        "ignored")
    blend_deformers = _items(mesh.blend_deformers)
    if blend_deformers:
        channels = sum(len(_items(b.channels)) for b in blend_deformers)
        warnings.append(f"mesh {name!r}: {channels} blend shape channels are not supported "
                        "and were ignored (the mesh keeps its base shape)")

    positions = space.convert_points(conversion, positions).astype(np.float32)
    normals = space.convert_directions(permutation, normals).astype(np.float32)
    uvs = uvs.astype(np.float32)

    influences = _skin_influences(mesh, len(positions_cp), bone_index, warnings, name)
    keys: list[np.ndarray] = [positions, normals, uvs]
    if influences is not None:
        cp_joints, cp_weights, _, _ = influences
        keys += [cp_joints[vertex_of_corner], cp_weights[vertex_of_corner].astype(np.float32)]
    first, corner_vertex = deduplicate(*keys)

    triangles, face_of_triangle = triangulate(positions.astype(np.float64), faces[:, 0],
                                              faces[:, 1])
    if np.linalg.det(permutation) < 0:
        triangles = triangles[:, ::-1]
    skipped = int(np.count_nonzero(faces[:, 1] < 3))
    if skipped:
        warnings.append(f"mesh {name!r}: {skipped} point/line faces skipped (no triangles)")
    face_material = _array(mesh.face_material, np.int64)
    materials = [m.name for m in _items(mesh.materials)] or ["default"]
    if len(face_material) != len(faces):
        face_material = np.zeros(len(faces), dtype=np.int64)
    triangle_material = np.clip(face_material[face_of_triangle], 0, len(materials) - 1)
    order = np.argsort(triangle_material, kind="stable")
    vertex_triangles = corner_vertex[triangles[order]].reshape(-1)
    used, starts, counts = np.unique(triangle_material[order], return_index=True,
                                     return_counts=True)
    submeshes = np.stack([starts * 3, counts * 3, used], axis=1).astype(np.int32).reshape(-1, 3)
    index_type = np.uint16 if len(first) <= 65535 else np.uint32
    geometry_to_node = space.convert_matrices(conversion, _matrix(node.geometry_to_node))
    result = Mesh(
        name=name,
        node=row,
        positions=positions[first],
        normals=normals[first],
        uvs=uvs[first],
        indices=vertex_triangles.astype(index_type),
        submeshes=submeshes,
        materials=materials,
        corner_vertices=corner_vertex.astype(np.uint32),
        geometry_to_node=geometry_to_node.astype(np.float32),
    )
    stats = {"control_points": len(positions_cp), "corners": corners,
             "triangles": len(triangles)}
    if influences is None:
        return result, None, stats
    cp_joints, cp_weights, cluster_bones, binds = influences
    skin = _build_skin(cp_joints[vertex_of_corner][first], cp_weights[vertex_of_corner][first],
                       cluster_bones, binds, row, geometry_to_node, conversion, warnings, name)
    return result, skin, stats


def _build_skin(
    joints: np.ndarray,
    weights: np.ndarray,
    cluster_bones: list[int],
    binds: list[np.ndarray],
    mesh_node: int,
    geometry_to_node: np.ndarray,
    conversion: np.ndarray,
    warnings: list[str],
    name: str,
) -> RawSkin:
    """Sort and normalise influences; vertices without any weight follow the mesh node."""
    used = sorted({int(j) for j in np.unique(joints[weights > 0])})
    bones = [cluster_bones[c] for c in used]
    inverse_bind = [space.convert_matrices(conversion, binds[c]) for c in used]
    remap = np.zeros(max(len(cluster_bones), 1), dtype=np.int32)
    remap[used] = np.arange(len(used), dtype=np.int32)
    joints = remap[joints]
    totals = weights.sum(axis=1)
    orphans = totals <= 0
    if orphans.any():
        warnings.append(f"mesh {name!r}: {int(orphans.sum())} vertices have no skin weight; "
                        "they follow the mesh node")
        joints[orphans] = 0
        joints[orphans, 0] = len(bones)
        weights[orphans] = 0.0
        weights[orphans, 0] = 1.0
        totals[orphans] = 1.0
        bones.append(mesh_node)
        inverse_bind.append(geometry_to_node)
    weights = weights / totals[:, None]
    order = np.argsort(-weights, axis=1, kind="stable")
    weights = np.take_along_axis(weights, order, axis=1)
    joints = np.where(weights > 0, np.take_along_axis(joints, order, axis=1), 0)
    return RawSkin(
        mesh=-1,
        joints=joints.astype(np.int32),
        weights=weights.astype(np.float32),
        bones=np.asarray(bones, dtype=np.int32),
        inverse_bind=np.asarray(inverse_bind, dtype=np.float32).reshape(-1, 4, 4),
    )


def _key_arrays(native_keys: Any, width: int) -> tuple[np.ndarray, np.ndarray]:
    keys = _items(native_keys)
    times = np.array([k.time for k in keys], dtype=np.float64)
    values = np.array([tuple(k.value) for k in keys], dtype=np.float64).reshape(-1, width)
    return times, values


def _resample(times: np.ndarray, values: np.ndarray, at: np.ndarray, rotation: bool) -> np.ndarray:
    """Values of baked keys at times ``at``: lerp, or shortest-path slerp for rotations (exact at
    keys); held before the first and after the last key."""
    if len(times) == 1:
        return np.repeat(values, len(at), axis=0)
    upper = np.clip(np.searchsorted(times, at, side="right"), 1, len(times) - 1)
    lower = upper - 1
    span = times[upper] - times[lower]
    f = np.clip((at - times[lower]) / np.where(span > 0, span, 1.0), 0.0, 1.0)[:, None]
    a, b = values[lower], values[upper]
    if not rotation:
        return a + (b - a) * f
    cos = np.sum(a * b, axis=1, keepdims=True)
    b = np.where(cos < 0, -b, b)
    angle = np.arccos(np.clip(np.abs(cos), 0.0, 1.0))
    sin = np.sin(angle)
    small = sin < 1e-6
    wa = np.where(small, 1.0 - f, np.sin((1.0 - f) * angle) / np.where(small, 1.0, sin))
    wb = np.where(small, f, np.sin(f * angle) / np.where(small, 1.0, sin))
    q = wa * a + wb * b
    return q / np.linalg.norm(q, axis=1, keepdims=True)


def _continuous(rotation: np.ndarray) -> np.ndarray:
    """Flip quaternions (F, N, 4) frame to frame onto one hemisphere per node."""
    out = rotation.copy()
    for frame in range(1, len(out)):
        flip = np.sum(out[frame] * out[frame - 1], axis=1) < 0
        out[frame, flip] *= -1
    return out


def _read_clips(
    scene: Any,
    rest: np.ndarray,
    index: dict[int, int],
    permutation: np.ndarray,
    unit: float,
    fps: float,
) -> list[RawClip]:
    import ufbx

    clips = []
    for stack in _items(scene.anim_stacks):
        begin, end = float(stack.time_begin), float(stack.time_end)
        if not (np.isfinite(begin) and np.isfinite(end)) or end < begin:
            raise FbxError(f"stack {stack.name!r}: time range {begin}..{end} s is invalid")
        frames = round((end - begin) * fps) + 1
        if frames > MAX_FRAMES:
            raise FbxError(f"stack {stack.name!r}: {frames} frames at {fps:g} Hz exceed the "
                           f"{MAX_FRAMES} a clip can hold")
        duration = (frames - 1) / fps
        at = begin + np.arange(frames) / fps
        trs = np.repeat(rest[None], frames, axis=0)
        baked = _pin(ufbx.bake_anim(scene, _pin(stack.anim), resample_rate=fps))
        for baked_node in _items(baked.nodes):
            row = index.get(baked_node.typed_id)
            if row is None:
                continue
            for channel, native, width in ((0, baked_node.translation_keys, 3),
                                           (1, baked_node.rotation_keys, 4),
                                           (2, baked_node.scale_keys, 3)):
                times, values = _key_arrays(native, width)
                if len(times):
                    columns = slice(0, 3) if channel == 0 else (
                        slice(3, 7) if channel == 1 else slice(7, 10))
                    trs[:, row, columns] = _resample(times, values, at, channel == 1)
        t, r, s = space.convert_trs(permutation, unit, trs[..., :3], trs[..., 3:7], trs[..., 7:])
        clips.append(RawClip(
            name=stack.name,
            start_time=begin,
            duration=duration,
            sample_rate=fps,
            source_fps=fps,
            translation=t.astype(np.float32),
            rotation=_continuous(r).astype(np.float32),
            scale=s.astype(np.float32),
        ))
    return clips


def extract(path: str) -> RawScene:
    """Read one FBX file into a ``RawScene`` (engine space). Call through ``read_scene``."""
    scene = _load(path)
    warnings = [f"ufbx: {w.description}" for w in _items(scene.metadata.warnings)]
    permutation, unit = _conversion(scene, warnings)
    conversion = space.source_to_engine(permutation, unit)
    fps = _frame_rate(scene, warnings)
    all_nodes = _items(scene.nodes)
    clusters = _items(scene.skin_clusters)
    nodes, index, rest = _read_nodes(all_nodes, clusters, permutation, unit)
    meshes: list[Mesh] = []
    skins: list[RawSkin] = []
    mesh_stats = []
    for node in all_nodes:
        if node.is_root or node.mesh is None:
            continue
        mesh, skin, stats = _read_mesh(node, index[node.typed_id], index, conversion,
                                       permutation, warnings)
        if skin is not None:
            skin.mesh = len(meshes)
            skins.append(skin)
        meshes.append(mesh)
        mesh_stats.append(stats)
    clips = _read_clips(scene, rest, index, permutation, unit, fps)
    metadata = {
        "fbx_version": int(scene.metadata.version),
        "fbx_ascii": bool(scene.metadata.ascii),
        "fbx_creator": scene.metadata.creator,
        "source_axes": space.axis_names(permutation),
        "source_unit_metres": unit,
        "source_fps": fps,
        "source_to_engine": conversion.astype(np.float32).tolist(),
        "mesh_stats": mesh_stats,
        "skin_clusters": len(clusters),
    }
    raw = RawScene(nodes=nodes, meshes=meshes, skins=skins, clips=clips, metadata=metadata,
                   warnings=warnings)
    _check_finite(raw)
    return raw


def _check_finite(raw: RawScene) -> None:
    """Reject NaN or infinite values (corrupt input) naming where they are."""
    fields: list[tuple[str, np.ndarray]] = [
        (f"node rest pose {name}", getattr(raw.nodes, name))
        for name in ("translation", "rotation", "scale")]
    for mesh in raw.meshes:
        fields += [(f"mesh {mesh.name!r} {name}", getattr(mesh, name))
                   for name in ("positions", "normals", "uvs", "geometry_to_node")]
    for skin in raw.skins:
        fields += [(f"skin of mesh {skin.mesh} {name}", getattr(skin, name))
                   for name in ("weights", "inverse_bind")]
    for clip in raw.clips:
        fields += [(f"stack {clip.name!r} {name}", getattr(clip, name))
                   for name in ("translation", "rotation", "scale")]
    for where, values in fields:
        if not np.isfinite(values).all():
            bad = np.argwhere(~np.isfinite(values))[0].tolist()
            raise FbxError(f"{where}: non-finite value at {bad} (expected finite numbers)")


def describe(path: str) -> dict[str, Any]:
    """A summary of an FBX file: version, meshes, bones, clusters, stacks and their keys."""
    scene = _load(path)
    meshes = []
    for mesh in _items(scene.meshes):
        blend = sum(len(_items(b.channels)) for b in _items(mesh.blend_deformers))
        clusters = sum(len(_items(s.clusters)) for s in _items(mesh.skin_deformers))
        meshes.append({"name": mesh.name, "control_points": int(mesh.num_vertices),
                       "corners": int(mesh.num_indices), "faces": int(mesh.num_faces),
                       "triangles": int(mesh.num_triangles), "skin_clusters": clusters,
                       "blend_channels": blend})
    stacks = []
    for stack in _items(scene.anim_stacks):
        keys = 0
        for layer in _items(stack.layers):
            for value in _items(layer.anim_values):
                keys += sum(len(_items(c.keyframes)) for c in value.curves if c is not None)
        stacks.append({"name": stack.name, "start": float(stack.time_begin),
                       "end": float(stack.time_end), "keys": keys})
    settings = scene.settings
    return {
        "version": int(scene.metadata.version),
        "format": "ascii" if scene.metadata.ascii else "binary",
        "creator": scene.metadata.creator,
        "unit_metres": float(settings.unit_meters),
        "fps": float(settings.frames_per_second),
        "nodes": sum(1 for n in _items(scene.nodes) if not n.is_root),
        "bones": len(_items(scene.bones)),
        "skin_clusters": len(_items(scene.skin_clusters)),
        "meshes": meshes,
        "stacks": stacks,
    }


# ----------------------------------------------------------------------------------------------
# In the caller's process


def check_source(path: str | os.PathLike[str]) -> str:
    """``path`` as a string when it is a file to read; else an ``FbxError`` saying what it is."""
    file = Path(path)
    if file.is_dir():
        raise FbxError(f"{file}: is a folder, expected an FBX file")
    if not file.is_file():
        what = "is not a regular file, expected an FBX file" if file.exists() else "no such file"
        raise FbxError(f"{file}: {what}")
    return str(file)


def read_scene(path: str | os.PathLike[str], *, timeout: float = 120.0,
               worker: IsolatedWorker | None = None) -> RawScene:
    """Extract ``path`` in a spawned child (or in ``worker``, restarted when it dies)."""
    name = check_source(path)
    if worker is not None:
        return worker.call(extract, name, label=name, timeout=timeout)
    return run_isolated(extract, name, label=name, timeout=timeout)


def read_info(path: str | os.PathLike[str], *, timeout: float = 60.0) -> dict[str, Any]:
    """``describe`` of ``path``, run in a spawned child."""
    name = check_source(path)
    return run_isolated(describe, name, label=name, timeout=timeout)
