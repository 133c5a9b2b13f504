"""Extraction of a whole scene (nodes, meshes, skins, clips, materials) into a ``RawScene``,
and the summary ``sinewy-fbx info`` prints; ``read_scene`` and ``read_info`` run them in an
isolated child process."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np
from sinewy.core.assets import Mesh, Nodes
from sinewy.core.math import trs_compose, world_matrices
from sinewy.offline.errors import ConvertError
from sinewy.offline.scene import RawScene, RawSkin
from sinewy.offline.worker import IsolatedWorker, run_isolated

from .. import space
from ..errors import FbxError
from .binding import conversion, frame_rate, items, load, local_trs
from .clips import read_clips
from .materials import MaterialTable
from .meshes import read_mesh

#: How far from identity the Maya skin correction may be and still be left out.
_IDENTITY_TOLERANCE = 1e-5


# ----------------------------------------------------------------------------------------------
# In the child process


def _read_nodes(
    native: list[Any], clusters: list[Any], permutation: np.ndarray, unit: float
) -> tuple[Nodes, list[Any], np.ndarray]:
    """Nodes (without ufbx's synthetic root) in depth order, the ufbx node of each row, and
    the rest-pose local TRS in source space (N, 10)."""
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
        trs[row] = local_trs(node)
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
    return nodes, [native[i] for i in order], trs


def extract(path: str, texture_dirs: tuple[str, ...] = ()) -> RawScene:
    """Read one FBX file into a ``RawScene`` (engine space), its texture files looked for in
    its folder, then ``texture_dirs``. Call through ``read_scene``."""
    scene = load(path)
    warnings = [f"ufbx: {w.description}" for w in items(scene.metadata.warnings)]
    permutation, unit = conversion(scene, warnings)
    to_engine = space.source_to_engine(permutation, unit)
    fps = frame_rate(scene, warnings)
    clusters = items(scene.skin_clusters)
    nodes, native, rest = _read_nodes([n for n in items(scene.nodes) if not n.is_root], clusters,
                                      permutation, unit)
    rows = {node.typed_id: row for row, node in enumerate(native)}
    table = MaterialTable(Path(path), warnings, texture_dirs)
    meshes: list[Mesh] = []
    skins: list[RawSkin] = []
    mesh_stats, channels = [], []
    for node in items(scene.nodes):
        if node.is_root or node.mesh is None:
            continue
        read = read_mesh(node, rows[node.typed_id], rows, to_engine, permutation, warnings)
        read.mesh.material_ids = table.slots(read.materials)
        if read.skin is not None:
            read.skin.mesh = len(meshes)
            if read.bind_pose is not None:
                read.skin.bind_pose = space.convert_matrices(to_engine, read.bind_pose)
            skins.append(read.skin)
        meshes.append(read.mesh)
        mesh_stats.append(read.stats)
        channels += read.channels
    clips = read_clips(scene, native, rest, permutation, unit, fps, channels)
    if scene.metadata.original_application.name == "Maya":
        for skin in skins:
            if skin.bind_pose is not None:
                mesh = meshes[skin.mesh]
                mesh.skin_to_node = _skin_to_node(nodes, clips, mesh, skin.bind_pose)
    metadata = {
        "fbx_version": int(scene.metadata.version),
        "fbx_ascii": bool(scene.metadata.ascii),
        "fbx_creator": scene.metadata.creator,
        "source_axes": space.axis_names(permutation),
        "source_unit_metres": unit,
        "source_fps": fps,
        "source_to_engine": to_engine.astype(np.float32).tolist(),
        "mesh_stats": mesh_stats,
        "skin_clusters": len(clusters),
    }
    raw = RawScene(nodes=nodes, meshes=meshes, skins=skins, clips=clips, metadata=metadata,
                   warnings=warnings, materials=table.materials, images=table.images)
    _check_finite(raw)
    return raw


def _skin_to_node(nodes: Nodes, clips: list[Any], mesh: Mesh, bind: np.ndarray
                  ) -> np.ndarray | None:
    """Maya draws a skinned mesh at ``geometry_to_world @ inverse(bind pose of its node) @
    skinned``: moved (or animated) after binding, the skin follows the node a second time.
    That is ``world[node] @ skin_to_node @ skinned`` with ``skin_to_node = geometry_to_node @
    inverse(bind)``; ``None`` where it is the identity at rest and in every frame."""
    skin_to_node = mesh.geometry_to_node.astype(np.float64) @ np.linalg.inv(bind)
    poses = [(nodes.translation[None], nodes.rotation[None], nodes.scale[None])]
    poses += [(c.translation, c.rotation, c.scale) for c in clips]
    for t, r, s in poses:
        local = trs_compose(*(np.asarray(a, np.float64) for a in (t, r, s)))
        world = world_matrices(local, nodes.parents, nodes.levels)[:, mesh.node]
        if np.abs(world @ skin_to_node - np.eye(4)).max() > _IDENTITY_TOLERANCE:
            return skin_to_node.astype(np.float32)
    return None


def _check_finite(raw: RawScene) -> None:
    """Reject NaN or infinite values (corrupt input) naming where they are."""
    fields: list[tuple[str, np.ndarray]] = [
        (f"node rest pose {name}", getattr(raw.nodes, name))
        for name in ("translation", "rotation", "scale")]
    for mesh in raw.meshes:
        fields += [(f"mesh {mesh.name!r} {name}", getattr(mesh, name))
                   for name in ("positions", "normals", "uvs", "geometry_to_node")]
        if mesh.skin_to_node is not None:
            fields.append((f"mesh {mesh.name!r} bind pose", mesh.skin_to_node))
        if mesh.morph_targets is not None:
            fields += [(f"mesh {mesh.name!r} blend shape {name}",
                        getattr(mesh.morph_targets, name))
                       for name in ("channel_weights", "position_deltas", "normal_deltas")]
    for skin in raw.skins:
        fields += [(f"skin of mesh {skin.mesh} {name}", getattr(skin, name))
                   for name in ("weights", "inverse_bind")]
    for clip in raw.clips:
        fields += [(f"stack {clip.name!r} {name}", getattr(clip, name))
                   for name in ("translation", "rotation", "scale", "weights")]
    for where, values in fields:
        if not np.isfinite(values).all():
            bad = np.argwhere(~np.isfinite(values))[0].tolist()
            raise FbxError(f"{where}: non-finite value at {bad} (expected finite numbers)")


def describe(path: str) -> dict[str, Any]:
    """A summary of an FBX file: version, meshes, bones, clusters, stacks and their keys."""
    scene = load(path)
    meshes = []
    for mesh in items(scene.meshes):
        blend = sum(len(items(b.channels)) for b in items(mesh.blend_deformers))
        clusters = sum(len(items(s.clusters)) for s in items(mesh.skin_deformers))
        meshes.append({"name": mesh.name, "control_points": int(mesh.num_vertices),
                       "corners": int(mesh.num_indices), "faces": int(mesh.num_faces),
                       "triangles": int(mesh.num_triangles), "skin_clusters": clusters,
                       "blend_channels": blend})
    stacks = []
    for stack in items(scene.anim_stacks):
        keys = 0
        for layer in items(stack.layers):
            for value in items(layer.anim_values):
                keys += sum(len(items(c.keyframes)) for c in value.curves if c is not None)
        stacks.append({"name": stack.name, "start": float(stack.time_begin),
                       "end": float(stack.time_end), "keys": keys})
    settings = scene.settings
    return {
        "version": int(scene.metadata.version),
        "format": "ascii" if scene.metadata.ascii else "binary",
        "creator": scene.metadata.creator,
        "unit_metres": float(settings.unit_meters),
        "fps": float(settings.frames_per_second),
        "nodes": sum(1 for n in items(scene.nodes) if not n.is_root),
        "bones": len(items(scene.bones)),
        "skin_clusters": len(items(scene.skin_clusters)),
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
               worker: IsolatedWorker | None = None,
               texture_dirs: tuple[str, ...] = ()) -> RawScene:
    """Extract ``path`` in a spawned child (or in ``worker``, restarted when it dies)."""
    name = check_source(path)
    try:
        if worker is not None:
            return worker.call(extract, name, texture_dirs, label=name, timeout=timeout)
        return run_isolated(extract, name, texture_dirs, label=name, timeout=timeout)
    except FbxError:
        raise
    except ConvertError as error:  # the child failed, crashed or timed out
        raise FbxError(str(error)) from None


def read_info(path: str | os.PathLike[str], *, timeout: float = 60.0) -> dict[str, Any]:
    """``describe`` of ``path``, run in a spawned child."""
    name = check_source(path)
    try:
        return run_isolated(describe, name, label=name, timeout=timeout)
    except FbxError:
        raise
    except ConvertError as error:
        raise FbxError(str(error)) from None
