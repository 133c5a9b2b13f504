"""Meshes from the ufbx scene: per-corner attributes, triangles, skin influences, blend shapes
and the mesh node's bind pose (engine space, de-duplicated vertices)."""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np
from sinewy.core.assets import Mesh, MorphTargets
from sinewy.offline.geometry import deduplicate, triangulate
from sinewy.offline.scene import RawSkin

from .. import space
from ..errors import FbxError
from .binding import array, items, matrix, pin


class MeshRead(NamedTuple):
    """One mesh instance as read: the mesh, its skin, counts for the report, the ufbx
    materials of its slots, its blend channels (ufbx, in ``morph_targets`` order) and the
    source-space bind pose of its node (``None`` when the file has none)."""

    mesh: Mesh
    skin: RawSkin | None
    stats: dict[str, int]
    materials: list[Any]
    channels: list[Any]
    bind_pose: np.ndarray | None


def _attribute(vertex_attribute: Any, width: int, corners: int) -> np.ndarray | None:
    """A per-corner attribute (values indexed per corner), or None when the mesh lacks it."""
    if not vertex_attribute.exists:
        return None
    pin(vertex_attribute)
    values = array(vertex_attribute.values, np.float64, width).reshape(-1, width)
    indices = array(vertex_attribute.indices, np.int64)
    if len(indices) != corners or (len(indices) and indices.max() >= len(values)):
        raise FbxError(f"vertex attribute indices out of range ({len(values)} values)")
    return values[indices]


#: ufbx's SkinningMethod names (LINEAR is 0).
_SKINNING = {1: "rigid", 2: "dual-quaternion", 3: "blended dual-quaternion and linear"}


def _skin_influences(
    mesh: Any, control_points: int, bone_index: dict[int, int], warnings: list[str], name: str
) -> tuple[np.ndarray, np.ndarray, list[int], list[np.ndarray]] | None:
    """Per control point (joints (P, M) into the cluster list, weights (P, M)) with all
    influences sorted by weight, plus each kept cluster's node and geometry_to_bone."""
    deformers = items(mesh.skin_deformers)
    if not deformers:
        return None
    if len(deformers) > 1:
        warnings.append(f"mesh {name!r}: {len(deformers)} skin deformers, only the first is used")
    skin = deformers[0]
    method = int(skin.skinning_method)
    if method != 0:
        wanted = _SKINNING.get(method, f"method {method}")
        warnings.append(f"mesh {name!r}: the skin asks for {wanted} skinning; sinewy skins "
                        "with linear blending, so bent or twisted joints differ")
    clusters = items(skin.clusters)
    span = array(skin.vertices, np.float64, 3).reshape(-1, 3)
    pairs = array(skin.weights, np.float64, 2).reshape(-1, 2)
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
    binds = [matrix(c.geometry_to_bone) for c in clusters]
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


def read_mesh(node: Any, row: int, bone_index: dict[int, int], conversion: np.ndarray,
              permutation: np.ndarray, warnings: list[str]) -> MeshRead:
    """The mesh of ``node`` (row ``row`` of the nodes) in engine space."""
    mesh = pin(node.mesh)
    name = node.name or mesh.name
    positions_cp = array(mesh.vertices, np.float64, 3).reshape(-1, 3)
    vertex_of_corner = array(mesh.vertex_indices, np.int64)
    faces = array(mesh.faces, np.int64, 2).reshape(-1, 2)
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
    if items(mesh.cache_deformers):
        warnings.append(f"mesh {name!r}: vertex cache deformers are not supported and were "
                        "ignored")
    shapes = _blend_shapes(mesh, len(positions_cp), warnings, name)

    positions = space.convert_points(conversion, positions).astype(np.float32)
    normals = space.convert_directions(permutation, normals).astype(np.float32)
    uvs = uvs.astype(np.float32)

    influences = _skin_influences(mesh, len(positions_cp), bone_index, warnings, name)
    keys: list[np.ndarray] = [positions, normals, uvs]
    if influences is not None:
        cp_joints, cp_weights, _, _ = influences
        keys += [cp_joints[vertex_of_corner], cp_weights[vertex_of_corner].astype(np.float32)]
    if shapes:  # corners of one position but of two control points may move apart
        keys.append(vertex_of_corner)
    first, corner_vertex = deduplicate(*keys)

    triangles, face_of_triangle = triangulate(positions.astype(np.float64), faces[:, 0],
                                              faces[:, 1])
    if np.linalg.det(permutation) < 0:
        triangles = triangles[:, ::-1]
    skipped = int(np.count_nonzero(faces[:, 1] < 3))
    if skipped:
        warnings.append(f"mesh {name!r}: {skipped} point/line faces skipped (no triangles)")
    face_material = array(mesh.face_material, np.int64)
    materials = items(mesh.materials)
    slots = [m.name for m in materials] or ["default"]
    if len(face_material) != len(faces):
        face_material = np.zeros(len(faces), dtype=np.int64)
    triangle_material = np.clip(face_material[face_of_triangle], 0, len(slots) - 1)
    order = np.argsort(triangle_material, kind="stable")
    vertex_triangles = corner_vertex[triangles[order]].reshape(-1)
    used, starts, counts = np.unique(triangle_material[order], return_index=True,
                                     return_counts=True)
    submeshes = np.stack([starts * 3, counts * 3, used], axis=1).astype(np.int32).reshape(-1, 3)
    index_type = np.uint16 if len(first) <= 65535 else np.uint32
    geometry_to_node = space.convert_matrices(conversion, matrix(node.geometry_to_node))
    result = Mesh(
        name=name,
        node=row,
        positions=positions[first],
        normals=normals[first],
        uvs=uvs[first],
        indices=vertex_triangles.astype(index_type),
        submeshes=submeshes,
        materials=slots,
        corner_vertices=corner_vertex.astype(np.uint32),
        geometry_to_node=geometry_to_node.astype(np.float32),
        morph_targets=_morph_targets(shapes, vertex_of_corner[first], conversion, permutation),
    )
    stats = {"control_points": len(positions_cp), "corners": corners,
             "triangles": len(triangles)}
    channels = [channel for channel, _, _, _ in shapes]
    skin = None
    if influences is not None:
        cp_joints, cp_weights, cluster_bones, binds = influences
        skin = build_skin(cp_joints[vertex_of_corner][first],
                          cp_weights[vertex_of_corner][first], cluster_bones, binds, row,
                          geometry_to_node, conversion, warnings, name)
    return MeshRead(result, skin, stats, materials, channels,
                    _bind_pose(node, mesh) if skin is not None else None)


def build_skin(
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



# (name, full weight, control points (n,), position offsets (n, 3), normal offsets (n, 3))
Shape = tuple[str, float, np.ndarray, np.ndarray, np.ndarray]


def _blend_shapes(mesh: Any, control_points: int, warnings: list[str], name: str
                  ) -> list[tuple[Any, str, float, list[Shape]]]:
    """Every blend channel of the mesh's blend deformers with its shapes in increasing full
    weight (ufbx sorts them), in source space per control point. Channels without a usable
    shape are dropped with a warning."""
    channels = []
    for deformer in items(mesh.blend_deformers):
        for channel in items(deformer.channels):
            shapes: list[Shape] = []
            for key in items(channel.keyframes):
                shape = pin(key.shape)
                weight = float(key.target_weight)
                if shape is None or not np.isfinite(weight) or weight == 0 or (
                        shapes and weight <= shapes[-1][1]):
                    warnings.append(f"mesh {name!r}: blend channel {channel.name!r}: a shape at "
                                    f"full weight {weight} was dropped (expected increasing, "
                                    "non-zero weights)")
                    continue
                vertices = array(shape.offset_vertices, np.int64)
                offsets = array(shape.position_offsets, np.float64, 3).reshape(-1, 3)
                normals = array(shape.normal_offsets, np.float64, 3).reshape(-1, 3)
                scale = array(shape.offset_weights, np.float64)
                if len(offsets) != len(vertices) or (
                        len(vertices) and not 0 <= vertices.min() <= vertices.max()
                        < control_points):
                    raise FbxError(f"mesh {name!r}: blend shape {shape.name!r} offsets do not "
                                   f"match its vertices in 0..{control_points - 1}")
                if len(normals) != len(vertices):
                    normals = np.zeros_like(offsets)
                if len(scale) == len(vertices):  # per-vertex full weights (Blender)
                    offsets, normals = offsets * scale[:, None], normals * scale[:, None]
                shapes.append((shape.name, weight, vertices, offsets, normals))
            if shapes:
                channels.append((channel, channel.name, float(channel.weight), shapes))
            else:
                warnings.append(f"mesh {name!r}: blend channel {channel.name!r} has no shape "
                                "and was dropped")
    return channels


def _morph_targets(channels: list[tuple[Any, str, float, list[Shape]]],
                   control_point: np.ndarray, conversion: np.ndarray,
                   permutation: np.ndarray) -> MorphTargets | None:
    """The channels' shapes on the de-duplicated vertices (``control_point[v]`` is vertex v's),
    in engine space, keeping only the vertices a shape moves."""
    if not channels:
        return None
    points = int(control_point.max(initial=-1)) + 1
    channel_shapes, shape_names, shape_weights, ranges = [], [], [], []
    vertices, position_deltas, normal_deltas = [], [], []
    total = 0
    for _, _, _, shapes in channels:
        channel_shapes.append((len(shape_names), len(shapes)))
        for shape_name, weight, cps, offsets, normals in shapes:
            dense = np.zeros((max(points, int(cps.max(initial=-1)) + 1), 6))
            np.add.at(dense, cps, np.c_[offsets, normals])
            moved = dense[control_point]
            kept = np.flatnonzero(np.any(moved != 0, axis=1))
            shape_names.append(shape_name)
            shape_weights.append(weight)
            ranges.append((total, len(kept)))
            total += len(kept)
            vertices.append(kept)
            position_deltas.append(moved[kept, :3] @ conversion[:3, :3].T)
            normal_deltas.append(moved[kept, 3:] @ permutation.T)
    return MorphTargets(
        channel_names=[channel_name for _, channel_name, _, _ in channels],
        channel_shapes=np.array(channel_shapes, np.uint32).reshape(-1, 2),
        channel_weights=np.array([weight for _, _, weight, _ in channels], np.float32),
        shape_names=shape_names,
        shape_weights=np.array(shape_weights, np.float32),
        shape_ranges=np.array(ranges, np.uint32).reshape(-1, 2),
        vertices=np.concatenate(vertices).astype(np.uint32),
        position_deltas=np.concatenate(position_deltas).astype(np.float32),
        normal_deltas=np.concatenate(normal_deltas).astype(np.float32),
    )


def _bind_pose(node: Any, mesh: Any) -> np.ndarray | None:
    """The source-space world matrix of the mesh node in its bind pose; for an instanced mesh,
    another instance's when this node has none (as Maya shares one skin)."""
    for owner in (node, *items(mesh.instances)):
        pose = pin(owner.bind_pose)
        if pose is None:
            continue
        for bone in items(pose.bone_poses):
            if bone.bone_node is not None and bone.bone_node.typed_id == owner.typed_id:
                return matrix(bone.bone_to_world)
    return None
