"""Linear blend skinning on the CPU (numpy), and rigid placement of unskinned meshes.

``skinned = sum_j w_j * (world[bones[joints_j]] @ inverse_bind[joints_j]) @ p`` over a skin's
influences (4 or 8 per vertex): the palette matrices of each vertex are blended first, then
applied once. In an 8-wide skin, influences 5..8 are blended only for the vertices that use them.
Blend shapes (``sinewy.core.morph``) move the positions first; a mesh with ``skin_to_node``
(a Maya skin moved after binding) places the skinned result with ``world[node] @
skin_to_node``.
"""

from __future__ import annotations

import numpy as np
from sinewy.core.assets import Asset, Mesh, Skin
from sinewy.core.morph import apply_morphs, mesh_weights, rest_weights

#: Influences blended for every vertex; wider skins add the rest where their weights are not 0.
_BASE_INFLUENCES = 4


def skin_palette(world: np.ndarray, skin: Skin) -> np.ndarray:
    """Skinning matrices ``(K, 4, 4)``: each bone's world matrix times its inverse bind."""
    return world[np.asarray(skin.bones, dtype=np.intp)] @ skin.inverse_bind


def skin_positions(palette: np.ndarray, skin: Skin, positions: np.ndarray) -> np.ndarray:
    """Positions ``(V, 3)`` in mesh geometry space -> world space, blended over the skin's
    influences (``joints``/``weights`` ``(V, 4)`` or ``(V, 8)``)."""
    rows3 = palette[:, :3, :]
    joints = np.asarray(skin.joints, dtype=np.intp)
    weights = np.asarray(skin.weights)
    base = min(_BASE_INFLUENCES, weights.shape[1])
    blended = np.einsum("vj,vjab->vab", weights[:, :base], rows3[joints[:, :base]])
    if weights.shape[1] > base:
        extra = weights[:, base:]
        used = np.flatnonzero(extra.any(axis=1))
        blended[used] += np.einsum("vj,vjab->vab", extra[used], rows3[joints[used, base:]])
    return np.einsum("vab,vb->va", blended[:, :, :3], positions) + blended[:, :, 3]


def rigid_positions(world: np.ndarray, mesh: Mesh,
                    positions: np.ndarray | None = None) -> np.ndarray:
    """An unskinned mesh's positions (``mesh.positions`` unless given) in world space: node
    world @ geometry_to_node @ p."""
    m = world[mesh.node] @ mesh.geometry_to_node
    return (mesh.positions if positions is None else positions) @ m[:3, :3].T + m[:3, 3]


def mesh_positions(asset: Asset, world: np.ndarray,
                   weights: np.ndarray | None = None) -> list[np.ndarray]:
    """World-space positions ``(V, 3)`` float32 of every mesh of ``asset`` for world matrices
    and blend channel weights (the asset's numbering; default: the rest weights)."""
    skins = {skin.mesh: skin for skin in asset.skins}
    channel_weights = mesh_weights(asset, rest_weights(asset) if weights is None else weights)
    out = []
    for index, mesh in enumerate(asset.meshes):
        positions = mesh.positions
        if mesh.morph_targets is not None:
            positions, _ = apply_morphs(positions, None, mesh.morph_targets,
                                        channel_weights[index])
        skin = skins.get(index)
        if skin is None:
            out.append(rigid_positions(world, mesh, positions).astype(np.float32))
            continue
        skinned = skin_positions(skin_palette(world, skin), skin, positions)
        if mesh.skin_to_node is not None:
            m = world[mesh.node] @ mesh.skin_to_node
            skinned = skinned @ m[:3, :3].T + m[:3, 3]
        out.append(skinned.astype(np.float32))
    return out
