"""Test helpers: play a raw scene back (world = parent @ T @ R @ S, blend shapes by the core
kernel, linear blend skinning over all influences) and read the reference .obj frames."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import reference_frames
from sinewy.core.math import trs_compose
from sinewy.core.morph import apply_morphs
from sinewy.offline.scene import RawScene


def world_matrices(parents: np.ndarray, t: np.ndarray, r: np.ndarray, s: np.ndarray) -> np.ndarray:
    """Model-space float64 matrices ``world[parent] @ T @ R @ S`` of nodes in depth order."""
    world = trs_compose(*(np.asarray(a, dtype=np.float64) for a in (t, r, s)))
    for i, parent in enumerate(parents):
        if parent >= 0:
            world[i] = world[parent] @ world[i]
    return world


def posed_corners(raw: RawScene, mesh_index: int, world: np.ndarray,
                  weights: np.ndarray | None = None, *,
                  transform_skin: bool = False) -> np.ndarray:
    """World positions (engine space) of every source polygon corner of one mesh, its blend
    channels at ``weights`` (the scene's numbering; default: their rest weights); with
    ``transform_skin``, as a tool of that reference directive draws a skin (the mesh node's
    world in its bind pose from the raw skin)."""
    mesh = raw.meshes[mesh_index]
    positions = mesh.positions.astype(np.float64)
    targets = mesh.morph_targets
    if targets is not None:
        first = sum(m.morph_targets.channel_count for m in raw.meshes[:mesh_index]
                    if m.morph_targets is not None)
        own = targets.channel_weights if weights is None else \
            weights[first:first + targets.channel_count]
        positions, _ = apply_morphs(positions, None, targets, own)
    p = np.c_[positions, np.ones(len(positions))]
    geometry_to_world = world[mesh.node] @ mesh.geometry_to_node.astype(np.float64)
    skin = next((k for k in raw.skins if k.mesh == mesh_index), None)
    if skin is None:
        posed = p @ geometry_to_world.T
    else:
        palette = world[skin.bones] @ skin.inverse_bind.astype(np.float64)
        per_vertex = np.einsum("vm,vmij->vij", skin.weights.astype(np.float64),
                               palette[skin.joints])
        posed = np.einsum("vij,vj->vi", per_vertex, p)
        if transform_skin:
            posed = reference_frames.transform_skin(posed[:, :3], geometry_to_world,
                                                    skin.bind_pose)
    return posed[mesh.corner_vertices, :3]


def read_obj(path: Path) -> tuple[dict[str, np.ndarray], dict[str, str]]:
    """Per group name, the positions of every face corner in order; and the ufbx directives."""
    mesh = reference_frames.read_obj(path)
    return mesh.groups, mesh.directives
